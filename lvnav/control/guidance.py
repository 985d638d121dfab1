"""Guidance of stages 1-3 and the 4th stage's injection (paper, Introduction and Conclusion 1.7).

Stage 1 flies a pitch programme in the atmosphere: vertical rise, pitch-over, and the attitude of
a nominal zero-angle-of-attack gravity turn (computed at build time from a nominal run of the
kinematic plant). Stages 2 and 3 are steered in closed loop to the 3rd stage's terminal point by
one of the two algorithms the paper names, chosen in the scenario:

- ``terminal``: the linear-tangent law re-solved by prediction (:mod:`lvnav.control.steering`);
- ``trajectory``: the traditional algorithm, which steers the centre of mass back onto the
  programmed trajectory of a nominal run (position and velocity deviations fed back across the
  nominal thrust direction).

At the 3rd stage's burnout (detected from the navigated acceleration) the software computes the
4th stage's injection plan from the navigation state of that moment
(:mod:`lvnav.control.upper_stage`) and then flies it with no further navigation data: attitude
commands in inertial space and engine on/off at the planned times.
"""

import enum
import math
from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from lvnav import messages as msg
from lvnav.control.steering import (
    SteeringFrame,
    TerminalTarget,
    gravitation_kernel,
    newton_step,
    params_from_direction,
    solve,
    thrust_direction_xyz,
)
from lvnav.control.upper_stage import InjectionPlan, UpperStage, plan_injection
from lvnav.control.vehicle_model import NominalVehicle
from lvnav.frames import (
    LaunchFrame,
    quat_multiply_xyz,
    quat_normalize,
    quat_to_rotmat,
    rotmat_to_quat,
)


class Phase(enum.IntEnum):
    """Guidance phases (the ``phase`` element of the guidance command)."""

    PROGRAMME = 1  # stage 1: vertical rise, pitch-over, programmed gravity turn
    STEERING = 2  # stages 2-3 closed loop (including the coast between them)
    TERMINAL_HOLD = 3  # last seconds before burnout: the steering is frozen
    INJECTION = 4  # 4th stage: plan made, flying it open-loop


@dataclass(frozen=True)
class Programme:
    """Stage 1's attitude against time (q_LB), from a nominal run; and, for the traditional
    algorithm, the nominal trajectory and thrust direction of stages 2-3 (in I)."""

    t_s: np.ndarray
    q_LB: np.ndarray  # (n, 4)
    traj_t_s: np.ndarray | None = None
    traj_p_I: np.ndarray | None = None
    traj_v_I: np.ndarray | None = None
    traj_u_I: np.ndarray | None = None

    def attitude(self, t: float) -> np.ndarray:
        i = int(np.clip(np.searchsorted(self.t_s, t) - 1, 0, len(self.t_s) - 2))
        f = min(max((t - self.t_s[i]) / (self.t_s[i + 1] - self.t_s[i]), 0.0), 1.0)
        q0, q1 = self.q_LB[i], self.q_LB[i + 1]
        if q0 @ q1 < 0.0:
            q1 = -q1
        q = (1.0 - f) * q0 + f * q1
        return q / np.linalg.norm(q)

    def nominal(self, t: float):
        """(p_I, v_I, u_I) of the nominal trajectory at ``t`` (linear interpolation)."""
        t_ = self.traj_t_s
        out = []
        for arr in (self.traj_p_I, self.traj_v_I, self.traj_u_I):
            out.append(np.array([np.interp(t, t_, arr[:, j]) for j in range(3)]))
        u = out[2] / np.linalg.norm(out[2])
        return out[0], out[1], u


@dataclass
class GuidanceConfig:
    """Guidance of stages 2-3 and the 4th stage's injection, the six_dof mode (``guidance`` in
    a scenario)."""

    algorithm: str = "terminal"  # "terminal" (re-solved linear tangent) or "trajectory"
    terminal_altitude_km: float = 400.0  # the 3rd stage's terminal point: burnout altitude ...
    terminal_flight_path_angle_deg: float = 0.0  # ... and flight-path angle
    major_cycle_s: float = 1.0  # re-solve period of the terminal steering
    freeze_before_burnout_s: float = 8.0  # steering frozen this long before burnout
    tracking_position_gain_per_s2: float = 0.004  # traditional algorithm's feedback gains
    tracking_velocity_gain_per_s: float = 0.1
    onboard_gravity_zonal_degree: int = 2  # the onboard model's gravity (2: J2)
    max_command_rate_deg_s: float = 5.0  # the commanded attitude turns no faster
    # the terminal steering's Jacobian: 1 computes it by finite differences at every major
    # cycle (five predictions); N > 1 reuses it for the N - 1 cycles after (chord steps of
    # one prediction each) and computes it afresh every N-th cycle
    jacobian_refresh_cycles: int = 1


@dataclass(frozen=True)
class GuidanceTargets:
    """What guidance steers to, in SI: derived from the scenario's ``guidance`` and
    ``target_orbit`` sections and the launch frame (:func:`lvnav.builder.guidance_targets`).

    Attributes:
        terminal: the 3rd stage's terminal point (burnout radius, flight-path angle) and the
            target orbit's plane.
        perigee_radius_m, apogee_radius_m, inclination_rad: the orbit the 4th stage injects
            into.
    """

    terminal: TerminalTarget
    perigee_radius_m: float
    apogee_radius_m: float
    inclination_rad: float


@dataclass(frozen=True)
class _Memory:
    """Guidance's internal state between cycles (immutable; replaced each cycle)."""

    phase: Phase = Phase.PROGRAMME
    frame: SteeringFrame | None = None
    params: np.ndarray | None = None
    last_solve_s: float = -math.inf
    last_v_I: np.ndarray | None = None
    last_t_s: float = -math.inf
    burning_seen: bool = False
    plan: InjectionPlan | None = None
    residual: float = math.inf
    jacobian: np.ndarray | None = None  # the terminal steering's last Jacobian ...
    jacobian_age: int = 0  # ... and the major cycles it has been reused since

    def __deepcopy__(self, memo):  # immutable: Drake's state copies may share it
        return self


def _quat_from_axes(x, y, z) -> tuple[float, float, float, float]:
    """``frames.rotmat_to_quat`` of the matrix with columns x, y, z (3 floats each), on floats:
    Shepperd's pivot on the largest of the trace and the diagonal, q0 >= 0, unit norm."""
    trace = x[0] + y[1] + z[2]
    pivots = (trace, x[0], y[1], z[2])
    k = max(range(4), key=pivots.__getitem__)  # the first largest, as numpy's argmax
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = (0.25 * s, (y[2] - z[1]) / s, (z[0] - x[2]) / s, (x[1] - y[0]) / s)
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + 2.0 * x[0] - trace)
        q = ((y[2] - z[1]) / s, 0.25 * s, (y[0] + x[1]) / s, (z[0] + x[2]) / s)
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + 2.0 * y[1] - trace)
        q = ((z[0] - x[2]) / s, (y[0] + x[1]) / s, 0.25 * s, (z[1] + y[2]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + 2.0 * z[2] - trace)
        q = ((x[1] - y[0]) / s, (z[0] + x[2]) / s, (z[1] + y[2]) / s, 0.25 * s)
    q0, q1, q2, q3 = q
    if q0 < 0.0:
        q0, q1, q2, q3 = -q0, -q1, -q2, -q3
    n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    return q0 / n, q1 / n, q2 / n, q3 / n


def attitude_along(x_L, q_prev) -> tuple[float, float, float, float]:
    """q_LB with body X along the unit vector ``x_L`` (in L) and body Z as close as possible
    to that of ``q_prev`` (any norm): no roll manoeuvre. On floats (3 and 4 of them), in the
    order of the numpy form (``quat_to_rotmat``, ``np.cross``, ``rotmat_to_quat``)."""
    x0, x1, x2 = x_L
    a, b, c, d = q_prev
    n = math.sqrt(a * a + b * b + c * c + d * d)
    q0, q1, q2, q3 = a / n, b / n, c / n, d / n
    r0 = 2.0 * (q1 * q3 + q0 * q2)  # the previous body Z in L
    r1 = 2.0 * (q2 * q3 - q0 * q1)
    r2 = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    dot = r0 * x0 + r1 * x1 + r2 * x2
    z0, z1, z2 = r0 - dot * x0, r1 - dot * x1, r2 - dot * x2
    if math.sqrt(z0 * z0 + z1 * z1 + z2 * z2) < 1e-6:
        z0, z1, z2 = 0.0 - x2 * x0, 0.0 - x2 * x1, 1.0 - x2 * x2
    n = math.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
    z0, z1, z2 = z0 / n, z1 / n, z2 / n
    y = (z1 * x2 - z2 * x1, z2 * x0 - z0 * x2, z0 * x1 - z1 * x0)
    return _quat_from_axes((x0, x1, x2), y, (z0, z1, z2))


def shape_command(q_cmd, q_old, max_turn_rad: float, period_s: float):
    """The commanded attitude turned at most ``max_turn_rad`` from the previous command, and
    the rate of the turn: ``(q_cmd, w)``, 4 and 3 floats.

    ``q_cmd`` is first taken on ``q_old``'s side (q and -q are the same attitude); the turn is
    the rotation vector of ``conj(q_old) (x) q_cmd`` (angle in [0, pi]), scaled down to the
    limit and applied to ``q_old`` when larger; ``w = turn / period``. On floats, in the order
    of the numpy form (``rotation_vector_from_quat``, ``quat_from_rotation_vector``).
    """
    c0, c1, c2, c3 = q_cmd
    o0, o1, o2, o3 = q_old
    if c0 * o0 + c1 * o1 + c2 * o2 + c3 * o3 < 0.0:
        c0, c1, c2, c3 = -c0, -c1, -c2, -c3
    e0, e1, e2, e3 = quat_multiply_xyz((o0, -o1, -o2, -o3), (c0, c1, c2, c3))
    if e0 < 0.0:
        e0, e1, e2, e3 = -e0, -e1, -e2, -e3
    s = math.sqrt(e1 * e1 + e2 * e2 + e3 * e3)
    f = 2.0 / e0 if s < 1e-8 else 2.0 * math.atan2(s, e0) / s
    t0, t1, t2 = f * e1, f * e2, f * e3
    angle = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    if angle > max_turn_rad:
        f = max_turn_rad / angle
        t0, t1, t2 = t0 * f, t1 * f, t2 * f
        a2 = t0 * t0 + t1 * t1 + t2 * t2
        a = math.sqrt(a2)
        if a < 1e-4:
            k = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0
        else:
            k = math.sin(0.5 * a) / a
        c0, c1, c2, c3 = quat_multiply_xyz((o0, o1, o2, o3),
                                           (math.cos(0.5 * a), k * t0, k * t1, k * t2))
    return (c0, c1, c2, c3), (t0 / period_s, t1 / period_s, t2 / period_s)


class Guidance(LeafSystem):
    """Guidance of the whole flight; commands attitude and the upper stage's engine.

    .. pydrake_system::

        name: Guidance
        input_ports:
        - nav_solution
        output_ports:
        - guidance_command
        - engine_command
        - injection_plan

    Ports:
        nav_solution: ``NavSolution`` (p, v in L; q_LB). Guidance never reads the truth.
        guidance_command: ``GUIDANCE_COMMAND``: q_LB to hold, its rate, the upper-stage
            throttle and the phase.
        engine_command: ``ENGINE_COMMAND``: the upper stage's throttle (to the plant).
        injection_plan: the ``InjectionPlan`` once computed (None before), for the summary.

    Timing: the cycle runs on the onboard clock's grid: an unrestricted update at every onboard
    tick (``tick_s``) that counts ticks from ``offset_s`` and runs the cycle on every
    ``period_s / tick_s``-th, doing nothing on the others. (A 10 Hz periodic event of its own
    would fall at ``k * 0.1``, which differs from the 100 Hz instants ``10 k * 0.01`` in the last
    bit: tiny extra integration steps and a consumer order that depends on k; DESIGN section 10.)
    Being unrestricted, the cycle runs before the navigator's discrete update of the same tick,
    so it flies the solution of the previous tick; the autopilot, discrete, picks up the fresh
    command at the same tick.

    Assumptions: the onboard sequencer knows the nominal staging times; the 3rd stage's burnout
    is detected when the navigated non-gravitational acceleration falls below 0.5 m/s^2 after
    the stage has burnt; the plan is solved within one guidance cycle.

    Cost: the per-cycle arithmetic (burnout detection, attitude along the thrust direction,
    command shaping) runs on floats (DESIGN section 11), in the order of the numpy forms it
    replaced; the terminal steering's Newton step predicts five trajectories once per major
    cycle (one between refreshes with ``jacobian_refresh_cycles`` > 1).
    """

    def __init__(self, config: GuidanceConfig, targets: GuidanceTargets,
                 vehicle: NominalVehicle, programme: Programme, frame: LaunchFrame,
                 period_s: float, offset_s: float, *, upper_stage_ignition_delay_s: float,
                 max_slew_rate_rad_s: float, tick_s: float | None = None):
        """
        Args:
            config: the guidance settings.
            targets: the terminal point and the target orbit.
            vehicle: the nominal vehicle (thrust, mass, staging times).
            programme: stage 1's attitude programme (and the nominal trajectory for
                ``trajectory``).
            frame: the launch frame L.
            period_s, offset_s: the guidance cycle and its first instant, s.
            tick_s: the onboard clock's tick, s, of which the cycle is a whole number
                (default: ``period_s``, one event per cycle).
            upper_stage_ignition_delay_s: burn 1 at the earliest this long after the detected
                burnout of the 3rd stage, s.
            max_slew_rate_rad_s: the RACS slew rate, for the turn before burn 1.
        """
        super().__init__()
        if int(config.jacobian_refresh_cycles) != config.jacobian_refresh_cycles or \
                config.jacobian_refresh_cycles < 1:
            raise ValueError("guidance.jacobian_refresh_cycles must be a whole number >= 1, "
                             f"got {config.jacobian_refresh_cycles!r}")
        self._config = config
        self._targets = targets
        self._n_zonal = config.onboard_gravity_zonal_degree
        self._gravity = gravitation_kernel(self._n_zonal, array_power=False)  # of one point
        self._max_command_rate_rad_s = math.radians(config.max_command_rate_deg_s)
        self._ignition_delay_s = upper_stage_ignition_delay_s
        self._max_slew_rate_rad_s = max_slew_rate_rad_s
        self._veh = vehicle
        self._prog = programme
        self._frame = frame
        self._period = period_s
        self._R_IL = np.array(frame.R_IL)
        self._p_IL = np.array(frame.p_IL_I)
        self._q_IL = rotmat_to_quat(self._R_IL)
        tl = vehicle.timeline.solid_stages
        self._closed_loop_start = tl[0].separation_s
        self._burnout_s = tl[-1].burnout_s
        self._upper = UpperStage(vehicle.upper_stage_thrust_N, vehicle.upper_stage_mass_flow_kg_s,
                                 vehicle.upper_stage_mass_kg,
                                 vehicle.stack.configuration(vehicle.stack.n_stages,
                                                             False).full_propellant_kg)
        self._nav = self.DeclareAbstractInputPort("nav_solution",
                                                  AbstractValue.Make(msg.NAV_INVALID))
        q0 = programme.q_LB[0]
        self._cmd = self.DeclareDiscreteState(np.concatenate([q0, np.zeros(3), [0.0, 1.0]]))
        self._engine = self.DeclareDiscreteState(1)
        self._mem = self.DeclareAbstractState(AbstractValue.Make(_Memory()))
        self.DeclareStateOutputPort("guidance_command", self._cmd)
        self.DeclareStateOutputPort("engine_command", self._engine)
        self.DeclareAbstractOutputPort(
            "injection_plan", lambda: AbstractValue.Make(None), self._calc_plan,
            prerequisites_of_calc={self.abstract_state_ticket(self._mem)})
        tick_s = period_s if tick_s is None else tick_s
        self._ticks_per_cycle = round(period_s / tick_s)
        if self._ticks_per_cycle < 1 or abs(self._ticks_per_cycle * tick_s - period_s) > (
                1e-9 * period_s):
            raise ValueError(f"the guidance cycle {period_s} s is not a whole number of "
                             f"onboard ticks of {tick_s} s")
        self._tick_s, self._offset_s = tick_s, offset_s
        self.DeclarePeriodicUnrestrictedUpdateEvent(tick_s, offset_s, self._update)

    # -- helpers -----------------------------------------------------------------------------

    def _thrust_acceleration(self, times: np.ndarray) -> np.ndarray:
        veh = self._veh
        i = np.clip((times / 0.1).astype(int), 0, len(veh.t_s) - 1)
        return veh.thrust_N[i] / veh.mass_kg[i]

    def _attitude_along(self, u_I: np.ndarray, q_prev) -> tuple[float, float, float, float]:
        """q_LB with body X along u_I (in I) and body Z as close as possible to the previous
        command's (no roll manoeuvre): :func:`attitude_along`."""
        # the product stays numpy's (OpenBLAS rounds it with fused multiply-adds)
        return attitude_along((self._R_IL.T @ u_I).tolist(), q_prev)

    def _calc_plan(self, context, output):
        output.set_value(context.get_abstract_state(int(self._mem)).get_value().plan)

    # -- the cycle ---------------------------------------------------------------------------

    def _update(self, context, state):
        t = context.get_time()
        if round((t - self._offset_s) / self._tick_s) % self._ticks_per_cycle:
            return EventStatus.DidNothing()  # a tick between two cycles
        nav = self._nav.Eval(context)
        mem: _Memory = context.get_abstract_state(int(self._mem)).get_value()
        q_old = context.get_discrete_state(self._cmd).get_value()[0:4].tolist()
        throttle = 0.0
        if not nav.valid:
            return
        # the products stay numpy's (OpenBLAS rounds them with fused multiply-adds)
        p_I = self._p_IL + self._R_IL @ nav.p_L
        v_I = self._R_IL @ nav.v_L
        # navigated non-gravitational acceleration (for burnout detection)
        accel = 0.0
        if mem.last_v_I is not None and t > mem.last_t_s:
            dt = t - mem.last_t_s
            (v0, v1, v2), (u0, u1, u2) = v_I.tolist(), mem.last_v_I.tolist()
            g0, g1, g2 = self._gravity(*p_I.tolist())
            a0 = (v0 - u0) / dt - g0
            a1 = (v1 - u1) / dt - g1
            a2 = (v2 - u2) / dt - g2
            accel = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        mem = replace(mem, last_v_I=v_I, last_t_s=t)

        if mem.phase == Phase.PROGRAMME:
            q_cmd = self._prog.attitude(t)
            if t >= self._closed_loop_start:
                frame = SteeringFrame.at(p_I, self._targets.terminal.plane_normal_I, t)
                R_IB = self._R_IL @ quat_to_rotmat(quat_normalize(nav.q_LB))
                params = params_from_direction(R_IB[:, 0], frame)
                mem = replace(mem, phase=Phase.STEERING, frame=frame, params=params)
        if mem.phase in (Phase.STEERING, Phase.TERMINAL_HOLD):
            mem, q_cmd = self._steer(t, p_I, v_I, mem, q_old)
            burning = self._veh.thrust_at(t) > 0.0
            if t > self._veh.timeline.solid_stages[-1].ignition_s + 5.0 and burning:
                mem = replace(mem, burning_seen=True)
            if mem.burning_seen and accel < 0.5 and t > self._burnout_s - 10.0:
                # burn 1 after the ignition delay, or later if the stack needs longer to turn
                # to the burn's attitude at the RACS slew rate (with 10 s to settle)
                R_IB = self._R_IL @ quat_to_rotmat(quat_normalize(nav.q_LB))
                t_burn1 = t + self._ignition_delay_s
                for _ in range(2):
                    plan = plan_injection(p_I, v_I, t, t_burn1, self._upper,
                                          self._targets.perigee_radius_m,
                                          self._targets.apogee_radius_m,
                                          self._targets.inclination_rad, self._n_zonal)
                    d1 = plan.burns[0].direction_I
                    turn = math.acos(float(np.clip(R_IB[:, 0] @ d1, -1.0, 1.0)))
                    ready = t + turn / self._max_slew_rate_rad_s + 10.0
                    if ready <= t_burn1:
                        break
                    t_burn1 = ready
                mem = replace(mem, phase=Phase.INJECTION, plan=plan)
        if mem.phase == Phase.INJECTION:
            q_cmd, throttle = self._inject(t, mem.plan, q_old)
        # shape the command: turn at most max_command_rate per cycle
        if not isinstance(q_cmd, tuple):
            q_cmd = q_cmd.tolist()
        q_cmd, w = shape_command(q_cmd, q_old, self._max_command_rate_rad_s * self._period,
                                 self._period)
        if mem.phase == Phase.INJECTION:
            w = (0.0, 0.0, 0.0)
        discrete = state.get_mutable_discrete_state()
        discrete.set_value(self._cmd, (*q_cmd, *w, throttle, float(mem.phase)))
        discrete.set_value(self._engine, (throttle,))
        state.get_mutable_abstract_state(int(self._mem)).set_value(mem)

    def _steer(self, t, p_I, v_I, mem: _Memory, q_old):
        c = self._config
        target = self._targets.terminal
        tf = self._burnout_s
        if c.algorithm == "terminal":
            params = mem.params
            if mem.phase == Phase.STEERING and t - mem.last_solve_s >= c.major_cycle_s - 1e-9:
                if tf - t > c.freeze_before_burnout_s:
                    jacobian, age = None, 0
                    if not np.isfinite(mem.residual):
                        params, norm = solve(p_I, v_I, t, tf, params, mem.frame, target,
                                             self._thrust_acceleration)
                    else:
                        reuse = (mem.jacobian is not None
                                 and mem.jacobian_age + 1 < c.jacobian_refresh_cycles)
                        params, norm, jacobian = newton_step(
                            p_I, v_I, t, tf, params, mem.frame, target,
                            self._thrust_acceleration,
                            jacobian=mem.jacobian if reuse else None)
                        age = mem.jacobian_age + 1 if reuse else 0
                    mem = replace(mem, params=params, last_solve_s=t, residual=norm,
                                  jacobian=jacobian, jacobian_age=age)
                else:
                    mem = replace(mem, phase=Phase.TERMINAL_HOLD)
            u = np.array(thrust_direction_xyz(params.tolist(), mem.frame, t))
        else:
            p_n, v_n, u_n = self._prog.nominal(t)
            dp, dv = p_I - p_n, v_I - v_n
            corr = -(c.tracking_position_gain_per_s2 * dp + c.tracking_velocity_gain_per_s * dv)
            corr -= (corr @ u_n) * u_n  # steer across the thrust direction only
            a_T = max(self._veh.thrust_at(t) / self._veh.mass_at(t), 1.0)
            tilt = corr / a_T
            n = np.linalg.norm(tilt)
            if n > math.radians(10.0):
                tilt *= math.radians(10.0) / n
            u = u_n + tilt
            u /= np.linalg.norm(u)
        return mem, self._attitude_along(u, q_old)

    def _inject(self, t, plan: InjectionPlan, q_old):
        """Attitude and throttle of the open-loop injection plan at ``t``."""
        throttle = 0.0
        burns = plan.burns
        direction = burns[0].direction_I
        for burn in burns:
            if t >= burn.start_s - 120.0:
                direction = burn.direction_I  # slew to the next burn's attitude in advance
            if burn.start_s <= t < burn.end_s:
                throttle = 1.0
        if t >= burns[-1].end_s:
            direction = burns[-1].direction_I
        return self._attitude_along(direction, q_old), throttle
