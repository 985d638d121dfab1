"""Simulate a built diagram with Drake's Simulator and collect what the run produced.

:func:`simulate` flies any diagram built by :func:`lvnav.builder.assemble` (or
:func:`lvnav.diagram.build_diagram`) through :func:`lvnav.flight.fly`, from staging event to
staging event so that the truth state is captured exactly at each (just before the event's
update), and returns the :class:`RunResult` whose :func:`summary` ``lvnav run`` writes;
:func:`run` is ``simulate(build_diagram(scenario))``.
"""

import math
import time
from dataclasses import dataclass, field

import numpy as np

from lvnav import clock
from lvnav import messages as msg
from lvnav.analysis.navigation_error import error_at
from lvnav.analysis.orbit import osculating_elements
from lvnav.diagram import BuiltDiagram, build_diagram
from lvnav.earth import A_M
from lvnav.flight import fly, truth_now
from lvnav.frames import geodetic_from_xyz
from lvnav.messages import StageEvent
from lvnav.scenario import Scenario


@dataclass
class RunResult:
    """What one run produced: logs on a common time base, events, and timing."""

    scenario: Scenario
    t_s: np.ndarray  # log times (s from lift-off)
    truth: np.ndarray  # (n, TRUTH_STATE.size)
    flight: np.ndarray  # (n, FLIGHT_QUANTITIES.size)
    events: list[StageEvent]
    event_states: dict[str, np.ndarray]  # truth state just before each timeline event
    final_state: np.ndarray
    sim_time_s: float
    wall_time_s: float
    built: BuiltDiagram | None = field(default=None, repr=False)
    injection_plan: object | None = None  # the 4th stage's plan, when guidance made one
    tvc_at_limit: np.ndarray | None = None  # (n, 3): time, pitch and yaw limit flags
    guidance_t_s: np.ndarray | None = None
    guidance_command: np.ndarray | None = None
    navigation_error: np.ndarray | None = None  # (n, NAVIGATION_ERROR.size), one row per t
    gps_error: np.ndarray | None = None  # the receiver's own solution against the truth, the same
    gps_status: np.ndarray | None = None  # (n, GPS_STATUS.size): t, satellites used, PDOP, valid
    filter_status: np.ndarray | None = None  # (n, FILTER_STATUS.size) of an integration scheme
    ins_error: np.ndarray | None = None  # the INS alone beside a scheme, NAVIGATION_ERROR rows


def run(scenario: Scenario, progress=None) -> RunResult:
    """Build the diagram of ``scenario`` and simulate it (:func:`simulate`)."""
    return simulate(build_diagram(scenario), progress)


def simulate(built: BuiltDiagram, progress=None) -> RunResult:
    """Simulate a built diagram to ``simulation.end_time_s``, or further: to 5 s past the last
    burn of the upper stage's injection plan when guidance has planned one ending later.

    The loggers that the diagram carries (``built.loggers``: truth and flight always; the
    others when their systems fly) fill the result; its wall time counts the build's.

    Args:
        progress: optional callable ``progress(t_s, end_s)`` called between segments.
    """
    wall0 = time.perf_counter()
    scenario = built.scenario
    start = built.params.start_time_s
    flown = fly(built, progress)
    context = flown.simulator.get_context()
    end = flown.end_s
    final_state = truth_now(built, context)

    truth_log = built.loggers["truth"].FindLog(context)
    flight_log = built.loggers["flight"].FindLog(context)
    t = truth_log.sample_times()
    events = list(flown.timeline_events)
    guidance = built.systems.get("Guidance")
    program = built.systems.get("OpenLoopAttitudeProgram")
    if program is not None and scenario.vehicle.stages[-1].kind == "liquid":
        burns = scenario.open_loop.upper_stage_burns_s
        name = scenario.vehicle.stages[-1].name.lower()
        for k, (t0, dur) in enumerate(burns, start=1):
            if t0 < end:
                events.append(StageEvent(f"{name}_ignition_{k}", float(t0)))
            if t0 + dur <= end:
                events.append(StageEvent(f"{name}_cutoff_{k}", float(t0 + dur)))
    events.sort(key=lambda e: e.t_s)
    extras = {}
    if guidance is not None:
        g_ctx = guidance.GetMyContextFromRoot(context)
        extras["injection_plan"] = guidance.GetOutputPort("injection_plan").Eval(g_ctx)
        plan = extras["injection_plan"]
        if plan is not None and scenario.vehicle.stages[-1].kind == "liquid":
            name = scenario.vehicle.stages[-1].name.lower()
            for k, burn in enumerate(plan.burns, start=1):
                if burn.start_s <= end:
                    events.append(StageEvent(f"{name}_ignition_{k}", float(burn.start_s)))
                if burn.end_s <= end:
                    events.append(StageEvent(f"{name}_cutoff_{k}", float(burn.end_s)))
            events.sort(key=lambda e: e.t_s)
        log = built.loggers["tvc"].FindLog(context)
        extras["tvc_at_limit"] = np.column_stack([log.sample_times(), log.data().T])
        log = built.loggers["guidance"].FindLog(context)
        extras["guidance_t_s"] = log.sample_times().copy()
        extras["guidance_command"] = log.data().T.copy()
    if "navigation_error" in built.loggers:
        extras["navigation_error"] = _navigation_error_rows(
            built.loggers["navigation_error"].FindLog(context).data().T)
    if "ins_error" in built.loggers:
        extras["ins_error"] = _navigation_error_rows(
            built.loggers["ins_error"].FindLog(context).data().T)
    if "filter_status" in built.loggers:
        extras["filter_status"] = built.loggers["filter_status"].FindLog(context).data().T.copy()
    if "gps_error" in built.loggers:
        extras["gps_error"] = _navigation_error_rows(
            built.loggers["gps_error"].FindLog(context).data().T)
        status = built.loggers["gps_status"].FindLog(context).data().T
        status = status[np.isfinite(status[:, 0])]
        _, first = np.unique(status[:, 0], return_index=True)
        extras["gps_status"] = status[np.sort(first)].copy()
    return RunResult(
        scenario=scenario,
        t_s=t.copy(),
        truth=truth_log.data().T.copy(),
        flight=flight_log.data().T.copy(),
        events=events,
        event_states=flown.event_states,
        final_state=final_state,
        sim_time_s=float(context.get_time() - start),
        wall_time_s=time.perf_counter() - wall0 + built.build_wall_time_s,
        built=built,
        **extras,
    )


def _navigation_error_rows(data: np.ndarray) -> np.ndarray:
    """The logged comparisons, each once (the logger may see one comparison twice)."""
    ne = msg.NAVIGATION_ERROR
    rows = data[data[:, ne.index("valid")] > 0.5]
    _, first = np.unique(rows[:, ne.index("t")], return_index=True)
    return rows[np.sort(first)].copy()


def terminal_point_s(result: RunResult) -> tuple[str, float]:
    """The 3rd stage's terminal point: (event name, time) of the last solid stage's
    separation, where the paper measures the navigation accuracy."""
    stages = result.built.params.timeline.solid_stages
    name = result.scenario.vehicle.stages[len(stages) - 1].name.lower()
    return f"{name}_separation", float(stages[-1].separation_s)


def navigation_error_summary(result: RunResult) -> dict | None:
    """The navigation error at the 3rd stage's terminal point, the Z9 separation (None without
    an INS): :func:`lvnav.analysis.navigation_error.error_at` (``position_m`` is |dr|, the norm
    of the position error the paper's 3.1 km is compared with; ``radius_m`` its radial
    component), with an integration scheme the filter's sigmas, rejections and mean NIS per
    dof, the time-averaged NEES (for reading: no bound applies to a time average), and
    ``nees_check``, the run's own NEES check of position and velocity over the ascent
    (:func:`lvnav.analysis.consistency.run_nees_check`: ``flag`` "high" or "low" when its NEES
    leaves its bounds)."""
    if result.navigation_error is None or len(result.navigation_error) < 2:
        return None
    ne = msg.NAVIGATION_ERROR
    name, t_sep = terminal_point_s(result)
    at = error_at(result.navigation_error[:, ne.index("t")], result.navigation_error, t_sep)
    if at is None:
        return None
    out = {"event": name, "source": result.scenario.navigation,
           "scheme": result.scenario.integration, **at}
    fs = result.filter_status
    if fs is not None and len(fs) >= 2:
        from lvnav.navigation.integrated import FILTER_STATUS as FS

        t = fs[:, FS.index("t")]
        sp = np.array([np.interp(t_sep, t, fs[:, FS.sigma_p_L.start + k]) for k in range(3)])
        sv = np.array([np.interp(t_sep, t, fs[:, FS.sigma_v_L.start + k]) for k in range(3)])
        before = t <= t_sep
        out["position_sigma_m"] = float(np.linalg.norm(sp))
        out["velocity_sigma_m_s"] = float(np.linalg.norm(sv))
        out["position_sigma_L_m"] = [float(x) for x in sp]
        out["velocity_sigma_L_m_s"] = [float(x) for x in sv]
        out["rejected_measurements"] = int(fs[before][-1, FS.index("n_rejected_total")]
                                           if before.any() else 0)
        if before.any() and fs[before][-1, FS.index("nis_dof")] > 0:
            last = fs[before][-1]
            out["nis_mean"] = float(last[FS.index("nis_sum")] / last[FS.index("nis_dof")])
            out["nis_dof"] = int(last[FS.index("nis_dof")])
    out.update(_mean_nees(result.navigation_error, t_sep))
    check = nees_check(consistency_series(result))
    if check:
        out["nees_check"] = check
    aiding = aiding_summary(result)
    if aiding and "integration" in aiding:
        out["aiding"] = aiding["integration"]
    return out


def _gps_period_s(result: RunResult) -> float:
    r = result.scenario.rates
    return clock.period_s(r.onboard_clock_hz, r.gps_hz)


def _aiding(name: str, label: str, aided_s: float, span_s: float, min_fraction: float) -> dict:
    """One filter's aiding figures, with a warning (naming it ``label``) when it is below
    ``min_fraction``."""
    fraction = aided_s / span_s if span_s > 0.0 else 0.0
    out = {"filter": name, "aided_s": float(aided_s), "span_s": float(span_s),
           "aided_fraction": float(fraction), "warning": None}
    if aided_s <= 0.0:
        out["warning"] = (f"the {label} never accepted a GPS measurement in its "
                          f"{span_s:.0f} s: its solution is not GPS-aided")
    elif fraction < min_fraction:
        out["warning"] = (f"the {label} accepted GPS measurements in {aided_s:.0f} s "
                          f"of its {span_s:.0f} s ({100.0 * fraction:.0f} %, below "
                          f"filter.health.min_aided_fraction {min_fraction:g})")
    return out


def aiding_summary(result: RunResult) -> dict | None:
    """How long each onboard filter actually had GPS measurements, over the whole run: the
    integration filter (``integration``: the GPS periods of its epochs with at least one
    measurement accepted, the status's ``aided_s``) and the receiver's own (``receiver``: its
    epochs with a fix), each with ``aided_s``, the span it ran ``span_s`` (its first to last
    logged time plus one GPS period: each epoch stands for one period), ``aided_fraction``
    and ``warning`` (None, or why the solution should not be read as GPS-aided: never, or
    for less than ``filter.health.min_aided_fraction`` of the span). None without GPS."""
    period = _gps_period_s(result)
    min_fraction = result.scenario.filter.health.min_aided_fraction
    out = {}
    fs = result.filter_status
    if fs is not None and len(fs) and result.scenario.integration != "none":
        from lvnav.navigation.integrated import FILTER_STATUS as FS

        t = fs[:, FS.index("t")]
        span = float(t[-1] - t[0]) + period
        out["integration"] = _aiding(result.scenario.integration,
                                     f"{result.scenario.integration} integration filter",
                                     float(fs[-1, FS.index("aided_s")]), span, min_fraction)
    gs = result.gps_status
    if gs is not None and len(gs) and result.built is not None \
            and "GpsNavigator" in result.built.systems:
        from lvnav.navigation.gps_solution_L import GPS_STATUS as GS

        t = gs[:, GS.index("t")]
        span = float(t[-1] - t[0]) + period
        fixes = float(np.count_nonzero(gs[:, GS.index("valid")] > 0.5))
        out["receiver"] = _aiding("receiver", "receiver's own filter", fixes * period, span,
                                  min_fraction)
    return out or None


def health_summary(result: RunResult) -> dict | None:
    """The alarms the onboard filters raised about their own health
    (:mod:`lvnav.navigation.filter_health`): ``integration`` (the integration filter's, from
    its status) and ``receiver`` (the receiver's filter's, from its epochs), each a list of
    {"kind", "t_s"} (the time it was first raised), in time order, empty for a healthy
    filter. None without either filter."""
    from lvnav.navigation.filter_health import ALARMS, alarm_names

    out = {}
    fs = result.filter_status
    if fs is not None and len(fs) and result.scenario.integration != "none":
        from lvnav.navigation.integrated import FILTER_STATUS as FS

        last = fs[-1]
        raised = [(float(last[FS.index(f"t_alarm_{kind}")]), kind) for kind in ALARMS]
        out["integration"] = [{"kind": kind, "t_s": t} for t, kind in sorted(raised)
                              if math.isfinite(t)]
    gs = result.gps_status
    if gs is not None and len(gs) and result.scenario.gps.solution == "kf":
        from lvnav.navigation.gps_solution_L import GPS_STATUS as GS

        first = {}
        for row in gs:
            for kind in alarm_names(row[GS.index("alarms")]):
                first.setdefault(kind, float(row[GS.index("t")]))
        out["receiver"] = [{"kind": kind, "t_s": t}
                           for kind, t in sorted(first.items(), key=lambda kv: kv[1])]
    return out or None


def ins_alone_summary(result: RunResult) -> dict | None:
    """The error of the INS alone flown beside an integration scheme
    (``simulation.ins_alone_beside``), at the same terminal point: ``error_at``'s figures
    (``position_m`` |dr|, ``radius_m`` its radial component); None without it."""
    rows = result.ins_error
    if rows is None or len(rows) < 2:
        return None
    name, t_sep = terminal_point_s(result)
    at = error_at(rows[:, msg.NAVIGATION_ERROR.index("t")], rows, t_sep)
    if at is None:
        return None
    return {"event": name, "source": result.scenario.navigation, "scheme": "none", **at}


CONSISTENCY_STEP_S = 1.0
"""The spacing of the NEES samples a campaign keeps of each run (:func:`consistency_series`)."""


def consistency_series(result: RunResult, step_s: float = CONSISTENCY_STEP_S) -> dict:
    """What a campaign keeps of a run for its ensemble consistency tests
    (:mod:`lvnav.analysis.consistency`), plain lists for the run's JSON record:

    - ``nees``: the NEES of position and velocity (3 dof each) at the navigation error
      monitor's samples every ``step_s`` after lift-off up to the 3rd stage's terminal point
      (the Z9 separation) or the run's last sample (:func:`~lvnav.analysis.consistency.
      nees_series`); left out for a solution without covariance (an INS alone);
    - ``nis``: the filter's NIS per update with its degrees of freedom over the same span, from
      the running sums of its status (:func:`~lvnav.analysis.consistency.nis_series`); left out
      without an integration filter;
    - ``t_end_s`` (the terminal point) and ``step_s``.

    VV01's ascent (347 s): 347 NEES samples and as many GPS epochs, about 16 kB of compact
    JSON (25 kB as the run files indent it).
    """
    from lvnav.analysis.consistency import nees_series, nis_series

    _, t_sep = terminal_point_s(result)
    out: dict = {"t_end_s": t_sep, "step_s": float(step_s)}
    rows = result.navigation_error
    if rows is not None and len(rows):
        ne = msg.NAVIGATION_ERROR
        nees = nees_series(rows[:, ne.index("t")], rows[:, ne.index("nees_p")],
                           rows[:, ne.index("nees_v")], t_sep, step_s)
        if any(x is not None for x in nees["position"] + nees["velocity"]):
            out["nees"] = nees
    fs = result.filter_status
    if fs is not None and len(fs) >= 2:
        from lvnav.navigation.integrated import FILTER_STATUS as FS

        nis = nis_series(fs[:, FS.index("t")], fs[:, FS.index("nis_sum")],
                         fs[:, FS.index("nis_dof")], t_sep)
        if nis["t_s"]:
            out["nis"] = nis
    return out


def nees_check(series: dict) -> dict:
    """The run's own NEES check (:func:`lvnav.analysis.consistency.run_nees_check`) of
    position and velocity over the samples of :func:`consistency_series`: {} without them."""
    from lvnav.analysis.consistency import run_nees_check

    nees = series.get("nees")
    if not nees:
        return {}
    return {key: run_nees_check([math.nan if x is None else x for x in nees[key]])
            for key in ("position", "velocity")}


def _mean_nees(rows: np.ndarray, t_sep: float) -> dict:
    """The time-averaged NEES of position and velocity over the powered flight (lift-off to
    t_sep) of logged ``NAVIGATION_ERROR`` rows: {} for a solution without covariance."""
    ne = msg.NAVIGATION_ERROR
    t = rows[:, ne.index("t")]
    flight = rows[(t >= 0.0) & (t <= t_sep) & (rows[:, ne.index("valid")] > 0.5)]
    out = {}
    for key, col in (("nees_position_mean", "nees_p"), ("nees_velocity_mean", "nees_v")):
        v = flight[:, ne.index(col)]
        if np.isfinite(v).any():
            out[key] = float(np.nanmean(v))
    return out


def gps_visibility(result: RunResult, step_s: float = 1.0, t_max_s: float | None = None):
    """Visible and tracked satellites and the PDOP along the run's true trajectory, every
    ``step_s`` from lift-off (:func:`lvnav.sensors.gps.trajectory_visibility.
    visibility_along_trajectory` with the run's constellation and receiver rules); None without
    GPS."""
    from lvnav.frames import R_z, quat_to_rotmat
    from lvnav.sensors.gps.trajectory_visibility import visibility_along_trajectory

    constellation = result.built.systems.get("GpsConstellation")
    if constellation is None:
        return None
    ts = msg.TRUTH_STATE
    t = result.t_s
    keep = t >= 0.0
    if t_max_s is not None:
        keep &= t <= t_max_s
    t, truth = t[keep], result.truth[keep]
    every = max(1, int(round(step_s / float(np.median(np.diff(t))))))
    t, truth = t[::every], truth[::every]
    frame = result.built.frame
    p_E = np.array([frame.p_E_from_I(x[ts.p_IB_I], tk) for tk, x in zip(t, truth, strict=True)])
    R_EB = np.array([R_z(frame.S_rad(tk)) @ quat_to_rotmat(x[ts.q_IB] / np.linalg.norm(
        x[ts.q_IB])) for tk, x in zip(t, truth, strict=True)])
    return visibility_along_trajectory(t, p_E, R_EB, constellation.model.satellites_at,
                                       result.scenario.gps)


def gps_summary(result: RunResult) -> dict | None:
    """The receiver's own solution: its error at the 3rd stage's terminal point, the fewest
    satellites and the largest PDOP over the powered flight, and its time-averaged NEES over
    the powered flight with its own covariance (None without GPS)."""
    if result.gps_status is None or len(result.gps_status) == 0:
        return None
    name, t_sep = terminal_point_s(result)
    t, n_sat, pdop, valid = result.gps_status.T[:4]
    ascent = (t >= 0.0) & (t <= t_sep)
    out = {"solution": result.scenario.gps.solution,
           "epochs": int(len(t)), "epochs_without_solution": int(np.sum(valid < 0.5)),
           "min_satellites_ascent": int(n_sat[ascent].min()) if ascent.any() else 0,
           "max_pdop_ascent": float(np.nanmax(pdop[ascent])) if ascent.any() and np.isfinite(
               pdop[ascent]).any() else None}
    ge = result.gps_error
    if ge is not None and len(ge) >= 2:
        at = error_at(ge[:, msg.NAVIGATION_ERROR.index("t")], ge, t_sep)
        if at is not None:
            out["error"] = {"event": name, **at}
        out.update(_mean_nees(ge, t_sep))
    return out


def flight_events(result: RunResult) -> list[StageEvent]:
    """Mach 1 and maximum dynamic pressure, found in the flight log."""
    fq = msg.FLIGHT_QUANTITIES
    t = result.t_s
    mach = result.flight[:, fq.index("mach")]
    q = result.flight[:, fq.index("dynamic_pressure")]
    out = []
    above = np.nonzero((mach[1:] >= 1.0) & (mach[:-1] < 1.0))[0]
    if above.size:
        i = above[0]
        f = (1.0 - mach[i]) / (mach[i + 1] - mach[i])
        out.append(StageEvent("mach_1", float(t[i] + f * (t[i + 1] - t[i]))))
    if q.size and q.max() > 0.0:
        i = int(np.argmax(q))
        if 0 < i < len(q) - 1:  # the vertex of the parabola through the three samples
            y0, y1, y2 = q[i - 1], q[i], q[i + 1]
            den = y0 - 2.0 * y1 + y2
            shift = 0.5 * (y0 - y2) / den if den != 0.0 else 0.0
            out.append(StageEvent("max_dynamic_pressure",
                                  float(t[i] + shift * (t[i + 1] - t[i]))))
        else:
            out.append(StageEvent("max_dynamic_pressure", float(t[i])))
    return out


def state_summary(result: RunResult, truth: np.ndarray) -> dict:
    """A truth state as plain numbers: I and L position and velocity, altitude, speed, mass."""
    ts = msg.TRUTH_STATE
    frame = result.built.frame
    p_I, v_I = truth[ts.p_IB_I], truth[ts.v_IB_I]
    lat, _, h = geodetic_from_xyz(*map(float, p_I))
    return {
        "p_IB_I_m": [float(x) for x in p_I],
        "v_IB_I_m_s": [float(x) for x in v_I],
        "p_L_m": [float(x) for x in frame.p_L_from_I(p_I)],
        "v_L_m_s": [float(x) for x in frame.v_L_from_I(v_I)],
        "altitude_km": h / 1e3,
        "latitude_deg": math.degrees(lat),
        "inertial_speed_m_s": float(np.linalg.norm(v_I)),
        "mass_kg": float(truth[ts.index("mass")]),
        "stage": int(round(truth[ts.index("stage")])),
    }


def final_orbit(result: RunResult) -> dict | None:
    """Osculating elements of the truth right after the last upper-stage burn (or at the end of
    the run when no burn was planned); None while the vehicle is not yet in orbit."""
    ts = msg.TRUTH_STATE
    x = result.final_state
    plan = result.injection_plan
    if plan is not None:
        i = int(np.searchsorted(result.t_s, plan.burns[-1].end_s + 1e-6))
        if i < len(result.t_s):
            x = result.truth[i]
    try:
        return osculating_elements(x[ts.p_IB_I], x[ts.v_IB_I]).as_summary()
    except ValueError:
        return None


def flight_extremes(result: RunResult) -> dict:
    """Maximum dynamic pressure and its time, the largest angle of attack while the dynamic
    pressure exceeds 5 kPa, and the time the TVC spent at a rate or angle limit."""
    fq = msg.FLIGHT_QUANTITIES
    q = result.flight[:, fq.index("dynamic_pressure")]
    alpha = result.flight[:, fq.index("alpha_total")]
    out = {}
    if q.size:
        i = int(np.argmax(q))
        out["max_dynamic_pressure_kPa"] = float(q[i] / 1e3)
        out["max_dynamic_pressure_t_s"] = float(result.t_s[i])
        dense = q > 5e3
        out["max_angle_of_attack_deg"] = (float(np.degrees(alpha[dense].max()))
                                          if dense.any() else 0.0)
    if result.tvc_at_limit is not None and len(result.tvc_at_limit) > 1:
        t = result.tvc_at_limit[:, 0]
        limited = np.any(result.tvc_at_limit[:, 1:] > 0.5, axis=1)
        dt = float(np.median(np.diff(t)))
        out["time_at_actuator_limit_s"] = float(limited.sum() * dt)
        longest = run_length = 0
        for flag in limited:
            run_length = run_length + 1 if flag else 0
            longest = max(longest, run_length)
        out["longest_at_actuator_limit_s"] = float(longest * dt)
    return out


def summary(result: RunResult) -> dict:
    """The run's summary (what ``lvnav run`` writes to summary.json)."""
    fq = msg.FLIGHT_QUANTITIES
    events = sorted(result.events + flight_events(result), key=lambda e: e.t_s)
    last = None
    for ev in reversed(result.events):
        if ev.name in result.event_states:
            last = ev
            break
    q = result.flight[:, fq.index("dynamic_pressure")]
    out = {
        "scenario": result.scenario.name,
        "seed": result.scenario.seed,
        "plant_mode": result.scenario.simulation.plant_mode,
        "navigation": result.scenario.navigation,
        "launch_epoch_utc": result.scenario.launch.epoch_utc,
        "events": [{"name": e.name, "t_s": round(e.t_s, 3)} for e in events],
        "sim_time_s": result.sim_time_s,
        "wall_time_s": result.wall_time_s,
        "real_time_factor": result.sim_time_s / result.wall_time_s,
        "max_dynamic_pressure_kPa": float(q.max() / 1e3) if q.size else 0.0,
        "final_state": state_summary(result, result.final_state),
        "flight_extremes": flight_extremes(result),
    }
    orbit = final_orbit(result)
    if orbit is not None:
        out["final_orbit"] = orbit
    if result.injection_plan is not None:
        plan = result.injection_plan
        out["injection_plan"] = {
            "burns": [{"start_s": b.start_s, "duration_s": b.duration_s} for b in plan.burns],
            "converged": plan.converged,
            "feasible": plan.feasible,
            "propellant_needed_kg": plan.propellant_needed_kg,
            "propellant_available_kg": plan.propellant_available_kg,
            "predicted_perigee_altitude_km": (plan.predicted_perigee_radius_m - A_M) / 1e3,
            "predicted_apogee_altitude_km": (plan.predicted_apogee_radius_m - A_M) / 1e3,
        }
    for key, part in (("navigation_error", navigation_error_summary),
                      ("ins_alone_navigation_error", ins_alone_summary),
                      ("gps", gps_summary), ("gps_aiding", aiding_summary),
                      ("filter_health", health_summary)):
        value = part(result)
        if value is not None:
            out[key] = value
    if last is not None:
        out["last_event"] = {"name": last.name, "t_s": last.t_s,
                             **state_summary(result, result.event_states[last.name])}
    return out


def figure_logs(result: RunResult) -> dict[str, np.ndarray]:
    """What the figures of a run are drawn from, as plain arrays (``lvnav run`` writes them to
    ``logs.npz``; ``lvnav figures`` and :func:`lvnav.analysis.plots.run_figures` read them):

    - ``scenario``, ``seed``, ``navigation``, ``integration``: the run's names (0-d arrays);
    - ``t_s``, ``truth``, ``flight``: the logs (TRUTH_STATE and FLIGHT_QUANTITIES rows);
    - ``event_names``, ``event_t_s``: the staging events of the run (not the flight events);
    - ``solid_end_s``: the last solid stage's separation (the ascent figure's span);
    - with an INS, ``navigation_error`` (NAVIGATION_ERROR rows) and ``terminal_point_s``; with
      an integration scheme, ``filter_status`` and ``ins_error`` (the INS alone beside it);
      with GPS, ``gps_status`` and the visibility along the trajectory
      (:func:`gps_visibility`): ``gps_visibility_t_s``, ``gps_visibility_n_visible``,
      ``gps_visibility_n_tracked``, ``gps_visibility_pdop``.
    """
    scenario = result.scenario
    out = {
        "scenario": np.array(scenario.name), "seed": np.array(scenario.seed),
        "navigation": np.array(scenario.navigation),
        "integration": np.array(scenario.integration),
        "t_s": result.t_s, "truth": result.truth, "flight": result.flight,
        "event_names": np.array([e.name for e in result.events], dtype=str),
        "event_t_s": np.array([e.t_s for e in result.events], dtype=float),
        "solid_end_s": np.array(max(st.separation_s
                                    for st in result.built.params.timeline.solid_stages)),
    }
    if result.navigation_error is not None and len(result.navigation_error):
        out["navigation_error"] = result.navigation_error
        out["terminal_point_s"] = np.array(terminal_point_s(result)[1])
        if result.filter_status is not None and len(result.filter_status):
            out["filter_status"] = result.filter_status
        if result.ins_error is not None and len(result.ins_error):
            out["ins_error"] = result.ins_error
    if result.gps_status is not None:
        out["gps_status"] = result.gps_status
        visibility = gps_visibility(result)
        if visibility is not None:
            out["gps_visibility_t_s"] = visibility.t_s
            out["gps_visibility_n_visible"] = visibility.n_visible
            out["gps_visibility_n_tracked"] = visibility.n_tracked
            out["gps_visibility_pdop"] = visibility.pdop
    return out
