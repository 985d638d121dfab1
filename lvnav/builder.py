"""The public builder: one ``add_<element>`` per element, and the Truth, Sensors, Onboard and
Analysis subdiagrams that a whole run's diagram composes (DESIGN sections 1 and 4).

Elements. ``add_<element>(builder, <its config>, ..., rng, <the ports it connects to>)`` adds
one element to a ``DiagramBuilder`` under its name (the name the scenario's diagrams give it),
connects each input port it is handed (an output port of a system in the same builder; a port
left as None stays open, for the caller to connect or export) and returns the system. None of
them takes the whole :class:`~lvnav.scenario.Scenario` or draws its own generator: a random
element takes ``lvnav.rng.element_rng(seed, name)`` from the caller, with the names the
scenario's runs use (``"strapdown_imu"``, ``"gyro_stabilized_platform"``,
``"gps_constellation"``, ``"gps_receiver"``), so that a diagram of one's own draws the same
errors as the scenario's run of that seed. Values derived from several sections of a scenario
(the launch frame, this run's plant parameters, guidance's targets, the actuator limits, the
pad alignment ...) have functions of their own here, which the subdiagrams call.

Subdiagrams. :func:`truth_diagram`, :func:`sensors_diagram`, :func:`onboard_diagram` and
:func:`analysis_diagram` build their elements with a DiagramBuilder of their own into a Drake
``Diagram`` whose ports are exported under these names:

==========  =====================================================  =============================
subdiagram  input ports                                            output ports
==========  =====================================================  =============================
Truth       tvc_command, roll_torque, racs_torque,                 truth_state, sensed_integrals,
            engine_command (six_dof)                               flight_quantities,
                                                                   tvc_at_limit (six_dof)
Sensors     sensed_integrals, truth_state                          imu_measurement (sins) or
                                                                   platform_measurement (gsp),
                                                                   gps_observables (GPS)
Onboard     imu_measurement or platform_measurement,               nav_solution, guidance_command,
            gps_observables, truth_state (perfect navigation)      engine_command, tvc_command,
                                                                   roll_torque, racs_torque,
                                                                   filter_status (integrated),
                                                                   ins_nav_solution (integrated,
                                                                   the INS alone beside it),
                                                                   gps_nav_solution, gps_status
Analysis    truth_state, nav_solution, gps_nav_solution,           navigation_error, gps_error,
            ins_nav_solution (INS alone beside)                    ins_error (INS alone beside)
==========  =====================================================  =============================

:func:`assemble` adds them to one builder, connects every input to the one output of the same
name (:func:`connect_by_name`) and logs the results. A subdiagram of one's own with the same
port names takes the place of lvnav's; :func:`onboard_diagram` also takes a navigator of one's
own in place of lvnav's navigation source (``navigator=``).

The Truth holds the plant (with the environment inside it) and the TVC actuator, the hardware
that moves the nozzle (or, in the kinematic mode, the open-loop programme the plant follows);
the Sensors the units that measure it; the Onboard computer what reads only those measurements
(and, for ``navigation: perfect``, the truth); the Analysis what compares the two.
"""

import copy
import dataclasses
import math
from dataclasses import asdict, dataclass, field
from datetime import datetime, timedelta
from pathlib import Path

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, InputPort, LeafSystem, OutputPort
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, VectorLogSink

from lvnav import clock
from lvnav import messages as msg
from lvnav.analysis.navigation_error import NavigationErrorMonitor
from lvnav.analysis.orbit import orbit_plane_normal, raan_through_point
from lvnav.control.autopilot import Autopilot, AutopilotConfig
from lvnav.control.guidance import Guidance, GuidanceConfig, GuidanceTargets, Programme
from lvnav.control.open_loop import OpenLoopAttitudeProgram, OpenLoopProgram
from lvnav.control.steering import TerminalTarget
from lvnav.control.tvc import ActuatorLimits, TvcActuator
from lvnav.control.vehicle_model import NominalVehicle
from lvnav.earth import A_M, G0_M_S2, OMEGA_E_RAD_S, gmst_rad, utc_to_gps_week_seconds
from lvnav.environment import (
    DensityDispersion,
    DiscreteGust,
    DrydenTurbulence,
    MeanWindProfile,
    WindModel,
)
from lvnav.frames import LaunchFrame, R_z, rotmat_from_pitch_yaw_roll, rotmat_to_quat
from lvnav.models.gnss import nominal_constellation, read_almanac, read_navigation_file
from lvnav.models.gnss.precise import PreciseEphemeris
from lvnav.models.grades import AccelerometerGrade, GyroGrade, PlatformGrade
from lvnav.models.processes import OSCILLATORS, ClockParameters
from lvnav.models.standard_atmosphere import default_table
from lvnav.models.vehicle.aerodynamics import AeroModel
from lvnav.models.vehicle.propulsion import SolidMotor
from lvnav.models.vehicle.stack import StackModel
from lvnav.models.vehicle.timeline import Timeline
from lvnav.models.vehicle.vehicle_config import Vehicle
from lvnav.navigation.alignment import (
    Alignment,
    align_by_vector_matching,
    mean_rates_from_increments,
)
from lvnav.navigation.filter_config import (
    FilterConfig,
    FilterHealthConfig,
    GpsReceiverFilterConfig,
    told_sigmas,
)
from lvnav.navigation.gps_pvt import GpsNavigator, GpsPvtFilter
from lvnav.navigation.gps_solution_L import GpsSolutionInL
from lvnav.navigation.integrated import IntegratedStrapdownNavigator
from lvnav.navigation.integrated_platform import IntegratedPlatformNavigator
from lvnav.navigation.onboard_model import OnboardModel
from lvnav.navigation.perfect import PerfectNavigation
from lvnav.navigation.platform import PlatformNavigator
from lvnav.navigation.strapdown import StrapdownNavigator
from lvnav.rng import element_rng
from lvnav.scenario import (
    GpsConfig,
    InsConfig,
    Launch,
    Scenario,
    ScenarioError,
    TargetOrbit,
    precise_products,
)
from lvnav.sensors.gps.errors import EphemerisErrorSigmas
from lvnav.sensors.gps.receiver_model import ReceiverConfig
from lvnav.sensors.gps_constellation import GpsConstellation
from lvnav.sensors.gps_faults import GpsFault, GpsFaultInjector
from lvnav.sensors.gps_receiver import GpsReceiver
from lvnav.sensors.platform import GyroStabilizedPlatform
from lvnav.sensors.strapdown_imu import StrapdownImu
from lvnav.vehicle.errors import VehicleErrors
from lvnav.vehicle.plant import STATE, LaunchVehiclePlant, PlantParameters
from lvnav.vehicle.plant_config import Dispersions, Environment, Wind

# ---------------------------------------------------------------------------------------------
# Values derived from the scenario's sections
# ---------------------------------------------------------------------------------------------


def launch_epoch(launch: Launch) -> datetime:
    """Lift-off (t = 0) as an aware UTC datetime."""
    return datetime.fromisoformat(launch.epoch_utc.replace("Z", "+00:00"))


LAUNCH_TIME_RNG = "launch_time"
"""The name of the random element that draws a run's lift-off inside the launch window."""


def flown_launch(launch: Launch, dispersions_enabled: bool, seed: int) -> Launch:
    """The lift-off a run flies: with dispersions on and a launch window (``launch.window_s``),
    ``epoch_utc`` plus a time drawn uniformly in the window (to the millisecond, so that the
    written scenario states it exactly), its window then 0; else ``launch`` itself.

    The trajectory in the launch frame does not depend on the lift-off time (the Earth, its
    gravity, atmosphere and winds are the same seen from the pad); the GPS sky does: each run
    of a campaign meets its own satellites' geometry and signal-in-space errors.
    """
    if not (dispersions_enabled and launch.window_s > 0.0):
        return launch
    offset_ms = int(element_rng(seed, LAUNCH_TIME_RNG).integers(0, round(launch.window_s * 1e3)
                                                                  + 1))
    epoch = launch_epoch(launch) + timedelta(milliseconds=offset_ms)
    stamp = epoch.strftime("%Y-%m-%dT%H:%M:%S") + (f".{offset_ms % 1000:03d}Z"
                                                   if offset_ms % 1000 else "Z")
    return dataclasses.replace(launch, epoch_utc=stamp, window_s=0.0)


def launch_frame(launch: Launch) -> tuple[LaunchFrame, float]:
    """The launch frame L and the sidereal angle S0 (rad) at lift-off."""
    S0 = gmst_rad(launch_epoch(launch))
    site = launch.site
    frame = LaunchFrame.from_site(math.radians(site.latitude_deg),
                                  math.radians(site.longitude_deg), site.height_m,
                                  math.radians(launch.azimuth_deg), S0)
    return frame, S0


def wind_model(wind: Wind, dispersions: Dispersions, seed: int) -> WindModel:
    """This run's wind: the design profile (speed dispersed), its gusts and turbulence, drawn
    from the generators ``environment.wind`` and ``environment.turbulence`` of ``seed``."""
    w = wind
    d = dispersions
    mean = None
    if w.altitude_m:
        scale = 1.0
        if d.enabled and d.wind_speed_sigma > 0.0:
            rng = element_rng(seed, "environment.wind")
            scale = max(0.0, 1.0 + float(rng.normal(0.0, d.wind_speed_sigma)))
        mean = MeanWindProfile(w.altitude_m, [s * scale for s in w.speed_m_s],
                               w.direction_from_deg)
    gusts = [DiscreteGust(g.start_altitude_m, g.length_m, g.amplitude_m_s,
                          g.direction_from_deg) for g in w.gusts]
    turbulence = None
    t = w.turbulence
    if t.enabled and t.sigma_m_s > 0.0:
        turbulence = DrydenTurbulence.draw(
            element_rng(seed, "environment.turbulence"), t.sigma_m_s, t.sigma_m_s,
            t.sigma_m_s, t.length_m, t.length_m, t.length_m, t.top_m)
    return WindModel(mean, gusts, turbulence)


def initial_state(frame: LaunchFrame, S0: float, start_time_s: float,
                  mass_kg: float) -> np.ndarray:
    """The vehicle standing on the pad at ``start_time_s`` (<= 0), rotating with the Earth."""
    S = S0 + OMEGA_E_RAD_S * start_time_s
    R_IE = R_z(S).T
    p_I = R_IE @ frame.p_EL_E
    w_IE_I = np.array([0.0, 0.0, OMEGA_E_RAD_S])
    v_I = np.cross(w_IE_I, p_I)
    R_IB = R_IE @ frame.R_EL @ rotmat_from_pitch_yaw_roll(math.pi / 2, 0.0, 0.0)
    x = STATE.zeros()
    x[STATE.p_IB_I] = p_I
    x[STATE.v_IB_I] = v_I
    x[STATE.q_IB] = rotmat_to_quat(R_IB)
    x[STATE.w_IB_B] = R_IB.T @ w_IE_I
    x[STATE.index("mass")] = mass_kg
    return x


def plant_parameters(vehicle: Vehicle, environment: Environment, dispersions: Dispersions,
                     launch: Launch, plant_mode: str, seed: int) -> PlantParameters:
    """This run's plant: its random parameters drawn from ``seed`` (the vehicle errors, the
    density and wind dispersions, each from its own named generator) and its tables."""
    errors = VehicleErrors.draw(len(vehicle.stages), dispersions, seed)
    v = errors.dispersed_vehicle(vehicle)  # the truth's masses (guidance keeps the nominal)
    motors = tuple(
        SolidMotor.from_table(st.thrust_time_s, st.vacuum_thrust_N, st.propellant_mass_kg,
                              st.nozzle_exit_area_m2, errors.thrust_error[i],
                              errors.isp_error[i])
        for i, st in enumerate(v.stages) if st.kind == "solid"
    )
    top = v.stages[-1]
    liquid = top.kind == "liquid"
    timeline = Timeline.build(v, list(motors))
    d = dispersions
    density = None
    if d.enabled and d.density_sigma > 0.0:
        density = DensityDispersion.draw(element_rng(seed, "environment.density"),
                                         d.density_sigma, d.density_correlation_length_m)
    frame, S0 = launch_frame(launch)
    stack = StackModel(v)
    start = -launch.pad_hold_s
    return PlantParameters(
        mode=plant_mode,
        stack=stack,
        motors=motors,
        # the truth's liquid engine: the data sheet's thrust and Isp with this run's errors
        # (guidance plans with the data sheet's: lvnav.control.vehicle_model)
        liquid_thrust_N=top.vacuum_thrust_N[0] * (1.0 + errors.liquid_thrust_error)
        if liquid else 0.0,
        liquid_isp_s=top.vacuum_isp_s * (1.0 + errors.liquid_isp_error) if liquid else 1.0,
        timeline=timeline,
        aero=AeroModel.from_scenario(v.aerodynamics),
        atmosphere=default_table(),
        density=density,
        wind=wind_model(environment.wind, dispersions, seed),
        errors=errors,
        n_zonal=environment.gravity_zonal_degree,
        S0_rad=S0,
        initial_state=tuple(initial_state(frame, S0, start, stack.full_mass(1, True))),
        start_time_s=start,
    )


def onboard_model(ins: InsConfig, truth_gravity_zonal_degree: int,
                  frame: LaunchFrame) -> OnboardModel:
    """The navigators' onboard model: the simpler one (``ins.onboard_gravity_zonal_degree``), or
    the truth's field (``ins.onboard_model: truth``) to isolate the onboard model's share."""
    n = (truth_gravity_zonal_degree if ins.onboard_model == "truth"
         else ins.onboard_gravity_zonal_degree)
    return OnboardModel(frame, n_zonal=n)


def pad_rest_measurands(truth_gravity_zonal_degree: int,
                        frame: LaunchFrame) -> tuple[np.ndarray, np.ndarray]:
    """What the IMU truly senses standing on the pad, in B: (specific force m/s^2, rate rad/s).

    The truth's gravity (``environment.gravity_zonal_degree``) plus the centrifugal term, and
    the Earth's rate, both constant in B while the vehicle stands still (its attitude is the
    plant's initial one: X_B up along Y_L, Y_B along -X_L).
    """
    truth = OnboardModel(frame, n_zonal=truth_gravity_zonal_degree)
    f_Lt, w_Lt = truth.reference_vectors_Lt()
    R_LtB = rotmat_from_pitch_yaw_roll(math.pi / 2, 0.0, 0.0)
    return R_LtB.T @ f_Lt, R_LtB.T @ w_Lt


def alignment_sigmas_L(accel: AccelerometerGrade, gyro: GyroGrade, latitude_deg: float,
                       alignment_time_s: float):
    """The attitude 1-sigma the pad alignment leaves, per axis of L (rad), from the error
    budget of vector matching over ``alignment_time_s`` (lvnav.navigation.alignment):

    - the level errors about X_L and Z_L: the accelerometer's constant and correlated biases
      and its velocity random walk over the averaging time, over g, with the triad's
      misalignment added in quadrature (it tilts the measured gravity directly);
    - the azimuth about Y_L: everything the east gyro reads on the pad over the east Earth
      rate's absence, over omega_E cos(lat): its constant and correlated drift, its drift
      from 1 g along the vertical X_B (g-sensitivity) and its angle random walk over the
      averaging time. The correlated terms' times (300 s) are as long as the averaging, so
      they count whole.
    """
    T = float(alignment_time_s)
    level = math.sqrt(accel.bias_si**2 + accel.markov_sigma_si**2 + accel.vrw_si**2 / T) / G0_M_S2
    level = math.hypot(level, math.radians(accel.misalignment_arcsec / 3600.0))
    drift = math.sqrt(gyro.bias_si**2 + gyro.markov_sigma_si**2
                      + (gyro.g_sensitivity_si * G0_M_S2) ** 2 + gyro.arw_si**2 / T)
    azimuth = drift / (OMEGA_E_RAD_S * math.cos(math.radians(latitude_deg)))
    floor = 1e-5  # an error-free grade still starts with some attitude uncertainty
    return [max(level, floor), max(azimuth, floor), max(level, floor)]


def pad_alignment(imu: StrapdownImu, launch: Launch, alignment_time_s: float,
                  truth_gravity_zonal_degree: int, onboard: OnboardModel, frame: LaunchFrame,
                  period_s: float, rng: np.random.Generator) -> Alignment:
    """The SINS pad alignment: vector matching over ``alignment_time_s`` of this IMU's own
    samples at rest (its drawn errors, the noise of ``rng``, the generator
    ``strapdown_imu.alignment`` of the scenario's runs), taken before the run starts; the
    attitude is handed to the navigator at the run's start (section III: the SINS starts
    before lift-off)."""
    start = -launch.pad_hold_s
    f_B, w_B = pad_rest_measurands(truth_gravity_zonal_degree, frame)
    n = max(1, round(alignment_time_s / period_s))
    dv, dtheta = imu.samples_at_rest(f_B, w_B, n, rng)
    f_mean, w_mean = mean_rates_from_increments(dv, dtheta, period_s)
    site = launch.site
    return align_by_vector_matching(
        f_mean, w_mean, math.radians(site.latitude_deg), math.radians(site.longitude_deg),
        math.radians(launch.azimuth_deg), h_m=site.height_m, t_s=start,
        n_zonal=onboard.n_zonal)


def guidance_targets(config: GuidanceConfig, target_orbit: TargetOrbit,
                     frame: LaunchFrame) -> GuidanceTargets:
    """Guidance's targets: the terminal point and the target orbit's plane (the plane of the
    target inclination through the pad at lift-off, on a northward pass)."""
    g, t = config, target_orbit
    inc = math.radians(t.inclination_deg)
    normal = orbit_plane_normal(inc, raan_through_point(np.array(frame.p_IL_I), inc))
    target = TerminalTarget(A_M + 1e3 * g.terminal_altitude_km,
                            math.radians(g.terminal_flight_path_angle_deg), normal)
    return GuidanceTargets(target, A_M + 1e3 * t.perigee_altitude_km,
                           A_M + 1e3 * t.apogee_altitude_km, inc)


def actuator_limits(vehicle: Vehicle, timeline: Timeline) -> list[ActuatorLimits]:
    """Each solid stage's nozzle limits, active from its stage's nominal separation below (the
    first from the start), then none once the last solid stage has separated."""
    stages = timeline.solid_stages
    limits = [ActuatorLimits(-math.inf if st.stage == 1 else stages[st.stage - 2].separation_s,
                             math.radians(vehicle.stages[st.stage - 1].max_deflection_deg),
                             math.radians(vehicle.stages[st.stage - 1].max_deflection_rate_deg_s))
              for st in stages]
    limits.append(ActuatorLimits(stages[-1].separation_s, 0.0, 0.0))
    return limits


def gps_ephemeris(ephemeris_file: str, launch: Launch, source: str = "<scenario>"):
    """The ephemeris the constellation flies: the file (RINEX navigation, YUMA or SEM
    almanac), or for "" the nominal 24-slot constellation referenced to the launch epoch.

    Raises:
        ScenarioError: naming ``source`` and ``gps.ephemeris_file``, with the file, the line
            and the problem, if the file cannot be read (truncated, corrupt, a number that
            is not finite, an orbit that Kepler's equation cannot solve).
    """
    week, seconds = utc_to_gps_week_seconds(launch_epoch(launch))
    if not ephemeris_file:
        return nominal_constellation(week, seconds)
    try:
        head = Path(ephemeris_file).read_text(encoding="ascii", errors="replace")[:4096]
        if "RINEX VERSION" in head:
            return read_navigation_file(ephemeris_file)
        return read_almanac(ephemeris_file, reference_gps_week=week)
    except OSError as e:
        raise ScenarioError(source, "gps.ephemeris_file",
                            f"{ephemeris_file}: {e.strerror or e}") from None
    except ValueError as e:
        problem = str(e) if str(e).startswith(ephemeris_file) else f"{ephemeris_file}: {e}"
        raise ScenarioError(source, "gps.ephemeris_file", problem) from None


def _ephemeris_span(ephemeris) -> str:
    """', the file's records: <first> to <last> toe (GPST)' of a navigation file, for the
    message of an ephemeris that does not cover the launch; '' for an almanac."""
    records = getattr(ephemeris, "ephemerides", None)
    if records is None or not len(records):
        return ""
    gps_epoch = datetime(1980, 1, 6)
    t = sorted(gps_epoch + timedelta(weeks=int(w), seconds=float(s))
               for w, s in zip(records.week, records.toe, strict=True))
    return f" (its records' toe: {t[0]:%Y-%m-%d %H:%M} to {t[-1]:%Y-%m-%d %H:%M} GPST)"


def _add_gps_truth(builder: DiagramBuilder, config: GpsConfig, launch: Launch, end_time_s: float,
                  rng: np.random.Generator, source: str = "<scenario>") -> GpsConstellation:
    """The ``GpsConstellation`` of ``config`` (its ephemeris file, precise products, excluded
    PRNs) from lift-off at the launch epoch.

    Raises:
        ScenarioError: naming ``source`` and the field, if a file cannot be read or does not
            cover the launch (an ephemeris of another day).
    """
    week, seconds = utc_to_gps_week_seconds(launch_epoch(launch))
    sigmas = (EphemerisErrorSigmas() if config.ephemeris_errors_enabled
              else EphemerisErrorSigmas.none())
    precise = gps_precise(config, launch, end_time_s, source)
    ephemeris = gps_ephemeris(config.ephemeris_file, launch, source)
    try:
        return add_gps_constellation(builder, ephemeris, week, seconds, rng, sigmas,
                                     tuple(config.exclude_prns), precise)
    except ValueError as e:
        name = config.ephemeris_file or "the nominal constellation"
        raise ScenarioError(source, "gps.ephemeris_file", f"{name}: {e} (the launch: "
                            f"{launch.epoch_utc}){_ephemeris_span(ephemeris)}") from None




def gps_precise(config: GpsConfig, launch: Launch, end_time_s: float,
                source: str = "<scenario>") -> PreciseEphemeris | None:
    """The precise products the truth's satellites come from, checked to cover the run and
    the launch window (:func:`lvnav.scenario.precise_products`, which the scenario's
    validation calls too); None without an orbit file. Relative paths are relative to the
    working directory, as ``gps.ephemeris_file`` is.

    Raises:
        ScenarioError: naming ``source`` and the field, if a file cannot be read or the
            products do not cover the run.
    """
    return precise_products(config, launch, end_time_s, source)


def filter_oscillator(config: FilterConfig, receiver_clock: str) -> ClockParameters:
    """The oscillator the onboard filters assume: ``filter.oscillator``, or for "" the data
    sheet of the one the receiver carries (``gps.receiver_clock``)."""
    return OSCILLATORS[config.oscillator or receiver_clock]


def filter_grades(config: FilterConfig,
                  ins: InsConfig) -> tuple[AccelerometerGrade, GyroGrade, PlatformGrade]:
    """The IMU and platform grades the integration filter assumes: ``filter``'s own, or copies
    of the data sheets named in ``ins`` (never the truth's objects, and never its error-free
    grades of ``ins.errors_enabled: false``)."""
    return tuple(copy.deepcopy(ins_grade if own is None else own) for own, ins_grade in (
        (config.strapdown_accelerometer, ins.strapdown_accelerometer),
        (config.strapdown_gyro, ins.strapdown_gyro), (config.platform, ins.platform)))


def truth_grades(ins: InsConfig) -> tuple[AccelerometerGrade, GyroGrade, PlatformGrade]:
    """The grades the truth's sensors fly: those of ``ins``, or error-free ones."""
    if ins.errors_enabled:
        return ins.strapdown_accelerometer, ins.strapdown_gyro, ins.platform
    return AccelerometerGrade.errors_off(), GyroGrade.errors_off(), PlatformGrade.errors_off()


# ---------------------------------------------------------------------------------------------
# Elements
# ---------------------------------------------------------------------------------------------


def _connect(builder: DiagramBuilder, system, **ports: OutputPort | None) -> None:
    """Connect each given output port to the input port of ``system`` named by its keyword."""
    for name, source in ports.items():
        if source is not None:
            builder.Connect(source, system.GetInputPort(name))


def add_zero_input(builder: DiagramBuilder, name: str, layout: msg.VectorLayout,
                   port=None) -> ConstantVectorSource:
    """A named zero source of ``layout`` for an input that this configuration does not use,
    connected to the input port ``port`` when given."""
    source = builder.AddNamedSystem(name, ConstantVectorSource(layout.zeros()))
    if port is not None:
        builder.Connect(source.get_output_port(), port)
    return source


def add_plant(builder: DiagramBuilder, params: PlantParameters, *,
              tvc_deflection: OutputPort | None = None, roll_torque: OutputPort | None = None,
              racs_torque: OutputPort | None = None, engine_command: OutputPort | None = None,
              attitude_command: OutputPort | None = None) -> LaunchVehiclePlant:
    """The truth plant ``LaunchVehiclePlant`` of this run's parameters
    (:func:`plant_parameters`)."""
    plant = builder.AddNamedSystem("LaunchVehiclePlant", LaunchVehiclePlant(params))
    _connect(builder, plant, tvc_deflection=tvc_deflection, roll_torque=roll_torque,
             racs_torque=racs_torque, engine_command=engine_command,
             attitude_command=attitude_command)
    return plant


def add_open_loop_program(builder: DiagramBuilder, config: OpenLoopProgram, frame: LaunchFrame,
                          S0_rad: float, period_s: float, start_time_s: float, *,
                          truth_state: OutputPort | None = None) -> OpenLoopAttitudeProgram:
    """The ``OpenLoopAttitudeProgram`` that the kinematic plant follows."""
    program = builder.AddNamedSystem(
        "OpenLoopAttitudeProgram",
        OpenLoopAttitudeProgram(config, frame, S0_rad, period_s, start_time_s))
    _connect(builder, program, truth_state=truth_state)
    return program


def add_tvc_actuator(builder: DiagramBuilder, limits: list[ActuatorLimits], period_s: float,
                     time_constant_s: float, start_time_s: float, *,
                     tvc_command: OutputPort | None = None) -> TvcActuator:
    """The nozzle actuators ``TvcActuator`` (limits per stage: :func:`actuator_limits`)."""
    tvc = builder.AddNamedSystem(
        "TvcActuator", TvcActuator(limits, period_s, time_constant_s, start_time_s))
    _connect(builder, tvc, tvc_command=tvc_command)
    return tvc


def add_strapdown_imu(builder: DiagramBuilder, accelerometer: AccelerometerGrade,
                      gyro: GyroGrade, period_s: float, rng: np.random.Generator,
                      start_time_s: float, *,
                      sensed_integrals: OutputPort | None = None) -> StrapdownImu:
    """The ``StrapdownImu`` of these grades (the scenario's runs pass the generator
    ``element_rng(seed, "strapdown_imu")``)."""
    imu = builder.AddNamedSystem(
        "StrapdownImu", StrapdownImu(accelerometer, gyro, period_s, rng, start_time_s))
    _connect(builder, imu, sensed_integrals=sensed_integrals)
    return imu


def add_platform(builder: DiagramBuilder, grade: PlatformGrade, frame: LaunchFrame,
                 period_s: float, rng: np.random.Generator, start_time_s: float, *,
                 sensed_integrals: OutputPort | None = None,
                 truth_state: OutputPort | None = None) -> GyroStabilizedPlatform:
    """The ``GyroStabilizedPlatform`` of this grade (generator
    ``element_rng(seed, "gyro_stabilized_platform")``)."""
    platform = builder.AddNamedSystem(
        "GyroStabilizedPlatform", GyroStabilizedPlatform(grade, frame, period_s, rng,
                                                         start_time_s))
    _connect(builder, platform, sensed_integrals=sensed_integrals, truth_state=truth_state)
    return platform


def add_gps_constellation(builder: DiagramBuilder, ephemeris, gps_week: int,
                          gps_seconds: float, rng: np.random.Generator,
                          sigmas: EphemerisErrorSigmas,
                          exclude_prns: tuple[int, ...] = (),
                          precise: PreciseEphemeris | None = None) -> GpsConstellation:
    """The ``GpsConstellation`` flying ``ephemeris`` (:func:`gps_ephemeris`) from lift-off at
    (gps_week, gps_seconds), with this run's ephemeris errors of ``sigmas`` (generator
    ``element_rng(seed, "gps_constellation")``), or, given ``precise`` (:func:`gps_precise`),
    the true satellites of the products (``sigmas`` and ``rng`` then unused)."""
    return builder.AddNamedSystem(
        "GpsConstellation", GpsConstellation(ephemeris, gps_week, gps_seconds, rng, sigmas,
                                             exclude_prns=tuple(exclude_prns),
                                             precise=precise))


def add_gps_receiver(builder: DiagramBuilder, config: ReceiverConfig, frame: LaunchFrame,
                     rng: np.random.Generator, period_s: float, start_time_s: float, *,
                     truth_state: OutputPort | None = None,
                     satellites: OutputPort | None = None) -> GpsReceiver:
    """The ``GpsReceiver`` of this config (generator ``element_rng(seed, "gps_receiver")``)."""
    receiver = builder.AddNamedSystem(
        "GpsReceiver", GpsReceiver(config, frame, rng, period_s, start_time_s))
    _connect(builder, receiver, truth_state=truth_state, satellites=satellites)
    return receiver


def add_gps_fault_injector(builder: DiagramBuilder, faults: list[GpsFault], *,
                           observables: OutputPort | None = None) -> GpsFaultInjector:
    """The ``GpsFaultInjector`` of these scripted faults, after the receiver."""
    injector = builder.AddNamedSystem("GpsFaultInjector", GpsFaultInjector(faults))
    _connect(builder, injector, observables=observables)
    return injector


def add_gps_navigator(builder: DiagramBuilder, solution: str,
                      config: GpsReceiverFilterConfig, oscillator: ClockParameters,
                      pad_height_m: float, period_s: float, start_time_s: float, *,
                      observables: OutputPort | None = None,
                      health: FilterHealthConfig | None = None) -> GpsNavigator:
    """The receiver's own ``GpsNavigator`` (``solution`` "kf": its filter of this config,
    assuming ``oscillator``; "ls": a fix per epoch). The filter knows the pad's height, above
    which its multipath allowance fades."""
    pvt = GpsPvtFilter(**asdict(config), clock_h0=oscillator.h0,
                       clock_h_minus2=oscillator.h_minus2, pad_height_m=pad_height_m,
                       health=health)
    navigator = builder.AddNamedSystem(
        "GpsNavigator", GpsNavigator(solution, period_s, start_time_s, pvt_filter=pvt))
    _connect(builder, navigator, observables=observables)
    return navigator


def add_gps_solution_in_L(builder: DiagramBuilder, frame: LaunchFrame, *,
                          gps_solution: OutputPort | None = None) -> GpsSolutionInL:
    """``GpsSolutionInL``: the receiver's solution in the launch frame, as a nav_solution."""
    in_L = builder.AddNamedSystem("GpsSolutionInL", GpsSolutionInL(frame))
    _connect(builder, in_L, gps_solution=gps_solution)
    return in_L


def add_strapdown_navigator(builder: DiagramBuilder, onboard: OnboardModel, q0_LB,
                            start_time_s: float, period_s: float, navigation_period_s: float,
                            vertical_aiding: bool, *,
                            imu_measurement: OutputPort | None = None) -> StrapdownNavigator:
    """The ``StrapdownNavigator`` started on the pad at the aligned attitude ``q0_LB``
    (:func:`pad_alignment`); with ``vertical_aiding`` the pad's altitude holds its vertical
    channel until lift-off."""
    nav = builder.AddNamedSystem(
        "StrapdownNavigator",
        StrapdownNavigator.on_pad(
            onboard, q0_LB, start_time_s, period_s=period_s, offset_s=start_time_s,
            navigation_period_s=navigation_period_s,
            vertical_aiding_until_s=0.0 if vertical_aiding else None))
    _connect(builder, nav, imu_measurement=imu_measurement)
    return nav


def add_platform_navigator(builder: DiagramBuilder, onboard: OnboardModel, grade: PlatformGrade,
                           start_time_s: float, period_s: float, navigation_period_s: float, *,
                           platform_measurement: OutputPort | None = None) -> PlatformNavigator:
    """The ``PlatformNavigator`` started on the pad; ``grade`` gives the drift it expects."""
    nav = builder.AddNamedSystem(
        "PlatformNavigator",
        PlatformNavigator.on_pad(onboard, grade, start_time_s, period_s=period_s,
                                 offset_s=start_time_s, navigation_period_s=navigation_period_s))
    _connect(builder, nav, platform_measurement=platform_measurement)
    return nav


def add_integrated_strapdown_navigator(
        builder: DiagramBuilder, config: FilterConfig, scheme: str, onboard: OnboardModel,
        frame: LaunchFrame, accelerometer: AccelerometerGrade, gyro: GyroGrade, q0_LB,
        start_time_s: float, period_s: float, gps_period_s: float, sigma_phi0_rad,
        oscillator: ClockParameters, *, imu_measurement: OutputPort | None = None,
        gps_observables: OutputPort | None = None,
        gps_solution: OutputPort | None = None) -> IntegratedStrapdownNavigator:
    """The strapdown INS under the integration filter of ``scheme``, "IntegratedNavigator".

    Args:
        config: the filter's assumptions.
        accelerometer, gyro: the grades the filter assumes (:func:`filter_grades`).
        q0_LB: the aligned attitude at the start; sigma_phi0_rad: its 1-sigma per axis of L
            (:func:`alignment_sigmas_L`).
        oscillator: the receiver oscillator the filter assumes (:func:`filter_oscillator`).
    """
    p0, v0 = onboard.pad_state_L(start_time_s)
    options = config.options()
    if config.g_sensitivity_sigma is not None:
        options["g_sensitivity_sigma"] = config.g_sensitivity_sigma
    nav = builder.AddNamedSystem(
        "IntegratedNavigator",
        IntegratedStrapdownNavigator(
            onboard, frame, scheme, accelerometer, gyro, p0, v0, q0_LB, start_time_s,
            period_s=period_s, offset_s=start_time_s, gps_period_s=gps_period_s,
            sigma_p0_m=config.sigma_p0_m, sigma_v0_m_s=config.sigma_v0_m_s,
            sigma_phi0_rad=sigma_phi0_rad, bias_model=config.bias_model,
            clock_allan=(oscillator.h0, oscillator.h_minus2), **options))
    _connect(builder, nav, imu_measurement=imu_measurement, gps_observables=gps_observables,
             gps_solution=gps_solution)
    return nav


def add_integrated_platform_navigator(
        builder: DiagramBuilder, config: FilterConfig, scheme: str, onboard: OnboardModel,
        frame: LaunchFrame, grade: PlatformGrade, start_time_s: float, period_s: float,
        gps_period_s: float, navigation_period_s: float, oscillator: ClockParameters, *,
        platform_measurement: OutputPort | None = None,
        gps_observables: OutputPort | None = None,
        gps_solution: OutputPort | None = None) -> IntegratedPlatformNavigator:
    """The platform INS under the integration filter of ``scheme``, "IntegratedNavigator";
    ``grade`` is the platform the filter and the GSP algorithm assume (:func:`filter_grades`),
    ``oscillator`` the receiver's (:func:`filter_oscillator`)."""
    p0, v0 = onboard.pad_state_L(start_time_s)
    nav = builder.AddNamedSystem(
        "IntegratedNavigator",
        IntegratedPlatformNavigator(
            onboard, frame, scheme, grade, p0, v0, start_time_s, period_s, start_time_s,
            gps_period_s, navigation_period_s=navigation_period_s,
            sigma_p0_m=config.sigma_p0_m, sigma_v0_m_s=config.sigma_v0_m_s,
            drift_rate_psd=config.drift_rate_psd,
            clock_allan=(oscillator.h0, oscillator.h_minus2), **config.options()))
    _connect(builder, nav, platform_measurement=platform_measurement,
             gps_observables=gps_observables, gps_solution=gps_solution)
    return nav


def add_perfect_navigation(builder: DiagramBuilder, frame: LaunchFrame, *,
                           truth_state: OutputPort | None = None) -> PerfectNavigation:
    """``PerfectNavigation``: the truth as a nav_solution, to check guidance alone."""
    nav = builder.AddNamedSystem("PerfectNavigation", PerfectNavigation(frame))
    _connect(builder, nav, truth_state=truth_state)
    return nav


def add_guidance(builder: DiagramBuilder, config: GuidanceConfig, targets: GuidanceTargets,
                 vehicle: NominalVehicle, programme: Programme, frame: LaunchFrame,
                 period_s: float, offset_s: float, upper_stage_ignition_delay_s: float,
                 max_slew_rate_rad_s: float, *, tick_s: float | None = None,
                 nav_solution: OutputPort | None = None) -> Guidance:
    """``Guidance`` to ``targets`` (:func:`guidance_targets`) with stage 1's ``programme``,
    its cycle counted in onboard ticks of ``tick_s`` (default: one event per cycle)."""
    guidance = builder.AddNamedSystem(
        "Guidance", Guidance(config, targets, vehicle, programme, frame, period_s, offset_s,
                             upper_stage_ignition_delay_s=upper_stage_ignition_delay_s,
                             max_slew_rate_rad_s=max_slew_rate_rad_s, tick_s=tick_s))
    _connect(builder, guidance, nav_solution=nav_solution)
    return guidance


def add_autopilot(builder: DiagramBuilder, config: AutopilotConfig, vehicle: NominalVehicle,
                  frame: LaunchFrame, period_s: float, start_time_s: float, *,
                  guidance_command: OutputPort | None = None,
                  nav_solution: OutputPort | None = None) -> Autopilot:
    """The ``Autopilot`` of this design."""
    autopilot = builder.AddNamedSystem(
        "Autopilot", Autopilot(config, vehicle, frame, period_s, start_time_s))
    _connect(builder, autopilot, guidance_command=guidance_command, nav_solution=nav_solution)
    return autopilot


def add_navigation_error_monitor(builder: DiagramBuilder, frame: LaunchFrame, period_s: float,
                                 start_time_s: float, lag_s: float, *,
                                 name: str = "NavigationErrorMonitor",
                                 truth_state: OutputPort | None = None,
                                 nav_solution: OutputPort | None = None
                                 ) -> NavigationErrorMonitor:
    """A ``NavigationErrorMonitor`` comparing a nav_solution with the truth every
    ``period_s``, ``lag_s`` after the truth it stores."""
    monitor = builder.AddNamedSystem(
        name, NavigationErrorMonitor(frame, period_s, start_time_s, lag_s))
    _connect(builder, monitor, truth_state=truth_state, nav_solution=nav_solution)
    return monitor


# ---------------------------------------------------------------------------------------------
# Subdiagrams
# ---------------------------------------------------------------------------------------------


@dataclass
class Subdiagram:
    """A built subdiagram and the named systems inside it (``alignment``: the SINS's pad
    alignment, made with the Sensors' IMU)."""

    diagram: Diagram
    systems: dict[str, object] = field(default_factory=dict)
    alignment: Alignment | None = None


def _export(builder: DiagramBuilder, exports: dict[str, list]) -> None:
    """Export each named input (one or more internal input ports) or output port."""
    for name, ports in exports.items():
        if not ports:
            continue
        if not isinstance(ports[0], InputPort):
            builder.ExportOutput(ports[0], name)
            continue
        builder.ExportInput(ports[0], name)
        for port in ports[1:]:
            builder.ConnectInput(name, port)


def _build(builder: DiagramBuilder, name: str, systems: dict[str, object],
           exports: dict[str, list], alignment: Alignment | None = None) -> Subdiagram:
    _export(builder, exports)
    diagram = builder.Build()
    diagram.set_name(name)
    return Subdiagram(diagram, systems, alignment)


def truth_diagram(scenario: Scenario, params: PlantParameters, frame: LaunchFrame,
                  S0_rad: float, vehicle: NominalVehicle | None = None) -> Subdiagram:
    """The Truth: the plant and, in the six_dof mode, the TVC actuator (the nominal
    ``vehicle``'s staging times switch its nozzle limits); in the kinematic mode, the open-loop
    programme the plant follows."""
    builder = DiagramBuilder()
    r = scenario.rates
    start = params.start_time_s
    plant = add_plant(builder, params)
    systems: dict[str, object] = {"LaunchVehiclePlant": plant}
    exports: dict[str, list] = {
        "truth_state": [plant.GetOutputPort("truth_state")],
        "sensed_integrals": [plant.GetOutputPort("sensed_integrals")],
        "flight_quantities": [plant.GetOutputPort("flight_quantities")],
    }
    if params.mode == "kinematic":
        program = add_open_loop_program(
            builder, scenario.open_loop, frame, S0_rad,
            clock.period_s(r.onboard_clock_hz, r.guidance_hz), start,
            truth_state=plant.GetOutputPort("truth_state"))
        builder.Connect(program.GetOutputPort("attitude_command"),
                        plant.GetInputPort("attitude_command"))
        builder.Connect(program.GetOutputPort("engine_command"),
                        plant.GetInputPort("engine_command"))
        add_zero_input(builder, "no_tvc", msg.TVC_DEFLECTION, plant.GetInputPort("tvc_deflection"))
        add_zero_input(builder, "no_roll_torque", msg.ROLL_TORQUE,
                       plant.GetInputPort("roll_torque"))
        add_zero_input(builder, "no_racs_torque", msg.ATTITUDE_TORQUE,
                       plant.GetInputPort("racs_torque"))
        systems["OpenLoopAttitudeProgram"] = program
        return _build(builder, "Truth", systems, exports)
    vehicle = vehicle or NominalVehicle.from_vehicle(scenario.vehicle)
    tvc = add_tvc_actuator(builder, actuator_limits(scenario.vehicle, vehicle.timeline),
                           clock.period_s(r.onboard_clock_hz, r.autopilot_hz),
                           scenario.autopilot.tvc_time_constant_s, start)
    builder.Connect(tvc.GetOutputPort("tvc_deflection"), plant.GetInputPort("tvc_deflection"))
    add_zero_input(builder, "no_attitude_command", msg.ATTITUDE_COMMAND,
                   plant.GetInputPort("attitude_command"))
    systems["TvcActuator"] = tvc
    exports.update({
        "tvc_command": [tvc.GetInputPort("tvc_command")],
        "roll_torque": [plant.GetInputPort("roll_torque")],
        "racs_torque": [plant.GetInputPort("racs_torque")],
        "engine_command": [plant.GetInputPort("engine_command")],
        "tvc_at_limit": [tvc.GetOutputPort("tvc_at_limit")],
    })
    return _build(builder, "Truth", systems, exports)


def sensors_diagram(scenario: Scenario, frame: LaunchFrame) -> Subdiagram | None:
    """The Sensors: the inertial unit that ``navigation`` names (six_dof mode), with the SINS's
    pad alignment made with it (:func:`pad_alignment`, with the navigators' onboard model), and
    the GPS constellation, receiver and scripted faults (``gps.enabled``). None when the
    scenario flies no sensor."""
    builder = DiagramBuilder()
    r, ins, g = scenario.rates, scenario.ins, scenario.gps
    start = -scenario.launch.pad_hold_s
    seed = scenario.seed
    systems: dict[str, object] = {}
    exports: dict[str, list] = {}
    alignment = None
    accel, gyro, platform_grade = truth_grades(ins)
    n_zonal = scenario.environment.gravity_zonal_degree
    if scenario.simulation.plant_mode != "kinematic" and scenario.navigation == "sins":
        period = clock.period_s(r.onboard_clock_hz, r.imu_hz)
        imu = add_strapdown_imu(builder, accel, gyro, period,
                                element_rng(seed, "strapdown_imu"), start)
        onboard = onboard_model(ins, n_zonal, frame)
        alignment = pad_alignment(imu, scenario.launch, ins.alignment_time_s, n_zonal, onboard,
                                  frame, period, element_rng(seed, "strapdown_imu.alignment"))
        systems["StrapdownImu"] = imu
        exports["sensed_integrals"] = [imu.GetInputPort("sensed_integrals")]
        exports["imu_measurement"] = [imu.GetOutputPort("measurement")]
    elif scenario.simulation.plant_mode != "kinematic" and scenario.navigation == "gsp":
        platform = add_platform(builder, platform_grade, frame,
                                clock.period_s(r.onboard_clock_hz, r.platform_hz),
                                element_rng(seed, "gyro_stabilized_platform"), start)
        systems["GyroStabilizedPlatform"] = platform
        exports["sensed_integrals"] = [platform.GetInputPort("sensed_integrals")]
        exports["truth_state"] = [platform.GetInputPort("truth_state")]
        exports["platform_measurement"] = [platform.GetOutputPort("measurement")]
    if g.enabled:
        constellation = _add_gps_truth(builder, g, scenario.launch,
                                      scenario.simulation.end_time_s,
                                      element_rng(seed, "gps_constellation"),
                                      scenario.name or "<scenario>")
        receiver = add_gps_receiver(
            builder, g, frame, element_rng(seed, "gps_receiver"),
            clock.period_s(r.onboard_clock_hz, r.gps_hz), start,
            satellites=constellation.GetOutputPort("satellites"))
        systems.update({"GpsConstellation": constellation, "GpsReceiver": receiver})
        exports.setdefault("truth_state", []).append(receiver.GetInputPort("truth_state"))
        observables = receiver.GetOutputPort("observables")
        if g.faults:  # scripted faults between the receiver and every user of its epochs
            faults = add_gps_fault_injector(builder, g.faults, observables=observables)
            observables = faults.GetOutputPort("observables")
            systems["GpsFaultInjector"] = faults
        exports["gps_observables"] = [observables]
    if not systems:
        return None
    return _build(builder, "Sensors", systems, exports, alignment)


def _navigation(builder: DiagramBuilder, scenario: Scenario, frame: LaunchFrame,
                onboard: OnboardModel, alignment: Alignment | None,
                exports: dict[str, list]) -> tuple[dict[str, object], OutputPort]:
    """lvnav's navigation source that the scenario names; returns (systems, nav_solution)."""
    r, ins = scenario.rates, scenario.ins
    start = -scenario.launch.pad_hold_s
    gps_period = clock.period_s(r.onboard_clock_hz, r.gps_hz)
    scheme = scenario.integration
    f = scenario.filter
    if scenario.navigation == "perfect":
        nav = add_perfect_navigation(builder, frame)
        exports["truth_state"] = [nav.GetInputPort("truth_state")]
        return {"PerfectNavigation": nav}, nav.GetOutputPort("nav_solution")
    f, accel, gyro, platform_grade, oscillator = told_sigmas(
        f, *filter_grades(f, ins), filter_oscillator(f, scenario.gps.receiver_clock))
    if scheme == "none":
        nav = _inertial_navigator(builder, scenario, onboard, alignment)
    elif scenario.navigation == "sins":
        sigma_phi0 = alignment_sigmas_L(accel, gyro, scenario.launch.site.latitude_deg,
                                        ins.alignment_time_s)
        nav = add_integrated_strapdown_navigator(
            builder, f, scheme, onboard, frame, accel, gyro, alignment.q_LB, start,
            clock.period_s(r.onboard_clock_hz, r.imu_hz), gps_period, sigma_phi0, oscillator)
    else:
        nav = add_integrated_platform_navigator(
            builder, f, scheme, onboard, frame, platform_grade, start,
            clock.period_s(r.onboard_clock_hz, r.platform_hz), gps_period,
            clock.period_s(r.onboard_clock_hz, r.platform_navigation_hz), oscillator)
    measurement = "imu_measurement" if scenario.navigation == "sins" else "platform_measurement"
    exports[measurement] = [nav.GetInputPort(measurement)]
    systems = {nav.get_name(): nav}
    if scheme != "none" and scenario.simulation.ins_alone_beside:
        alone = _inertial_navigator(builder, scenario, onboard, alignment)
        exports[measurement].append(alone.GetInputPort(measurement))
        exports["ins_nav_solution"] = [alone.GetOutputPort("nav_solution")]
        systems[alone.get_name()] = alone
    return systems, nav.GetOutputPort("nav_solution")


def _inertial_navigator(builder: DiagramBuilder, scenario: Scenario, onboard: OnboardModel,
                        alignment: Alignment | None):
    """The INS alone of ``navigation`` (sins: the strapdown navigator from the pad alignment;
    gsp: the platform navigator, which compensates the drift of the platform it flies)."""
    r, ins = scenario.rates, scenario.ins
    start = -scenario.launch.pad_hold_s
    if scenario.navigation == "sins":
        return add_strapdown_navigator(
            builder, onboard, alignment.q_LB, start, clock.period_s(r.onboard_clock_hz, r.imu_hz),
            clock.period_s(r.onboard_clock_hz, r.strapdown_navigation_hz),
            ins.pad_vertical_aiding)
    return add_platform_navigator(builder, onboard, copy.deepcopy(truth_grades(ins)[2]), start,
                                  clock.period_s(r.onboard_clock_hz, r.platform_hz),
                                  clock.period_s(r.onboard_clock_hz, r.platform_navigation_hz))


def _custom_navigation(builder: DiagramBuilder, navigator: LeafSystem | Diagram,
                       exports: dict[str, list]) -> tuple[dict[str, object], OutputPort]:
    """A navigator of one's own: its inputs exported under their names, its nav_solution."""
    nav = builder.AddSystem(navigator)
    for i in range(nav.num_input_ports()):
        port = nav.get_input_port(i)
        exports.setdefault(port.get_name(), []).append(port)
    return {nav.get_name(): nav}, nav.GetOutputPort("nav_solution")


def onboard_diagram(scenario: Scenario, frame: LaunchFrame, programme: Programme | None,
                    alignment: Alignment | None = None, *,
                    vehicle: NominalVehicle | None = None,
                    navigator: LeafSystem | Diagram | None = None) -> Subdiagram | None:
    """The Onboard computer: the navigation source, guidance and the autopilot (six_dof
    mode), and the receiver's own solution in L (``gps.enabled``); None when it has none.

    Args:
        programme: stage 1's attitude programme (:mod:`lvnav.programmes`); None in the
            kinematic mode.
        alignment: the SINS's pad alignment (``sensors_diagram(...).alignment``).
        vehicle: the nominal vehicle model (default: built from ``scenario.vehicle``).
        navigator: a navigator of one's own in place of lvnav's navigation source: a named
            system whose inputs take the names of the Onboard's inputs (``imu_measurement``,
            ``platform_measurement``, ``gps_observables`` ...) and whose ``nav_solution``
            output carries a ``lvnav.messages.NavSolution``.
    """
    builder = DiagramBuilder()
    r, g = scenario.rates, scenario.gps
    start = -scenario.launch.pad_hold_s
    systems: dict[str, object] = {}
    exports: dict[str, list] = {}
    if scenario.simulation.plant_mode != "kinematic":
        vehicle = vehicle or NominalVehicle.from_vehicle(scenario.vehicle)
        onboard = onboard_model(scenario.ins, scenario.environment.gravity_zonal_degree, frame)
        if navigator is None:
            nav_systems, nav_solution = _navigation(builder, scenario, frame, onboard,
                                                    alignment, exports)
        else:
            nav_systems, nav_solution = _custom_navigation(builder, navigator, exports)
        systems.update(nav_systems)
        tick = 1.0 / r.onboard_clock_hz
        guidance = add_guidance(
            builder, scenario.guidance, guidance_targets(scenario.guidance,
                                                         scenario.target_orbit, frame),
            vehicle, programme, frame, clock.period_s(r.onboard_clock_hz, r.guidance_hz),
            start, scenario.vehicle.stages[-1].ignition_delay_s,
            math.radians(scenario.autopilot.racs_max_rate_deg_s), tick_s=tick,
            nav_solution=nav_solution)
        autopilot = add_autopilot(
            builder, scenario.autopilot, vehicle, frame,
            clock.period_s(r.onboard_clock_hz, r.autopilot_hz), start,
            guidance_command=guidance.GetOutputPort("guidance_command"),
            nav_solution=nav_solution)
        systems.update({"Guidance": guidance, "Autopilot": autopilot})
        exports.update({
            "nav_solution": [nav_solution],
            "guidance_command": [guidance.GetOutputPort("guidance_command")],
            "engine_command": [guidance.GetOutputPort("engine_command")],
            "tvc_command": [autopilot.GetOutputPort("tvc_command")],
            "roll_torque": [autopilot.GetOutputPort("roll_torque")],
            "racs_torque": [autopilot.GetOutputPort("racs_torque")],
        })
        if "IntegratedNavigator" in systems:
            exports["filter_status"] = [systems["IntegratedNavigator"].GetOutputPort(
                "filter_status")]
    if g.enabled:
        navigator_gps = add_gps_navigator(
            builder, g.solution, scenario.filter.receiver,
            filter_oscillator(scenario.filter, g.receiver_clock), frame.h_m,
            clock.period_s(r.onboard_clock_hz, r.gps_hz), start,
            health=scenario.filter.health)
        in_L = add_gps_solution_in_L(builder, frame,
                                     gps_solution=navigator_gps.GetOutputPort("gps_solution"))
        systems.update({"GpsNavigator": navigator_gps, "GpsSolutionInL": in_L})
        exports.setdefault("gps_observables", []).append(
            navigator_gps.GetInputPort("observables"))
        if "IntegratedNavigator" in systems:  # the GPS side of the integration scheme
            nav = systems["IntegratedNavigator"]
            builder.Connect(in_L.GetOutputPort("nav_solution"), nav.GetInputPort("gps_solution"))
            exports["gps_observables"].append(nav.GetInputPort("gps_observables"))
        exports["gps_nav_solution"] = [in_L.GetOutputPort("nav_solution")]
        exports["gps_status"] = [in_L.GetOutputPort("gps_status")]
    if not systems:
        return None
    return _build(builder, "Onboard", systems, exports)


def analysis_diagram(scenario: Scenario, frame: LaunchFrame, *,
                     ins_alone: bool | None = None) -> Subdiagram | None:
    """The Analysis: the navigation error monitor of an inertial navigator (at the log period,
    half an INS sample late), that of the INS alone flown beside an integration scheme
    (``ins_alone``: default ``simulation.ins_alone_beside`` with a scheme) and that of the
    receiver's own solution (every epoch, half an epoch late). None when there is nothing to
    compare."""
    builder = DiagramBuilder()
    r = scenario.rates
    start = -scenario.launch.pad_hold_s
    systems: dict[str, object] = {}
    exports: dict[str, list] = {}
    truth_inputs = []
    if scenario.simulation.plant_mode != "kinematic" and scenario.navigation != "perfect":
        nav_hz = r.imu_hz if scenario.navigation == "sins" else r.platform_hz
        lag = 0.5 * clock.period_s(r.onboard_clock_hz, nav_hz)
        monitor = add_navigation_error_monitor(builder, frame, scenario.simulation.log_period_s,
                                               start, lag)
        systems["NavigationErrorMonitor"] = monitor
        truth_inputs.append(monitor.GetInputPort("truth_state"))
        exports["nav_solution"] = [monitor.GetInputPort("nav_solution")]
        exports["navigation_error"] = [monitor.GetOutputPort("navigation_error")]
        if ins_alone is None:
            ins_alone = scenario.integration != "none" and scenario.simulation.ins_alone_beside
        if ins_alone:
            alone = add_navigation_error_monitor(builder, frame,
                                                 scenario.simulation.log_period_s, start, lag,
                                                 name="InsAloneErrorMonitor")
            systems["InsAloneErrorMonitor"] = alone
            truth_inputs.append(alone.GetInputPort("truth_state"))
            exports["ins_nav_solution"] = [alone.GetInputPort("nav_solution")]
            exports["ins_error"] = [alone.GetOutputPort("navigation_error")]
    if scenario.gps.enabled:
        period = clock.period_s(r.onboard_clock_hz, r.gps_hz)
        monitor = add_navigation_error_monitor(builder, frame, period, start, 0.5 * period,
                                               name="GpsErrorMonitor")
        systems["GpsErrorMonitor"] = monitor
        truth_inputs.append(monitor.GetInputPort("truth_state"))
        exports["gps_nav_solution"] = [monitor.GetInputPort("nav_solution")]
        exports["gps_error"] = [monitor.GetOutputPort("navigation_error")]
    if not systems:
        return None
    exports["truth_state"] = truth_inputs
    return _build(builder, "Analysis", systems, exports)


# ---------------------------------------------------------------------------------------------
# The whole diagram
# ---------------------------------------------------------------------------------------------


def connect_by_name(builder: DiagramBuilder, subsystems: list) -> None:
    """Connect every input port of each of ``subsystems`` (systems in ``builder``) to the one
    output port of the same name among the others; ValueError if there is none or several."""
    outputs: dict[str, list] = {}
    for system in subsystems:
        for i in range(system.num_output_ports()):
            port = system.get_output_port(i)
            outputs.setdefault(port.get_name(), []).append(port)
    for system in subsystems:
        for i in range(system.num_input_ports()):
            port = system.get_input_port(i)
            sources = [p for p in outputs.get(port.get_name(), [])
                       if p.get_system() is not system]
            if len(sources) != 1:
                raise ValueError(f"{system.get_name()}.{port.get_name()}: {len(sources)} "
                                 f"output ports of that name to connect it to, not one")
            builder.Connect(sources[0], port)


@dataclass
class BuiltDiagram:
    """A built diagram with handles to its named systems (inside its subdiagrams) and loggers."""

    diagram: Diagram
    scenario: Scenario
    params: PlantParameters
    frame: LaunchFrame
    S0_rad: float
    systems: dict[str, object] = field(default_factory=dict)
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)
    alignment: Alignment | None = None  # the SINS pad alignment, when the run flies the SINS
    subdiagrams: dict[str, Diagram] = field(default_factory=dict)  # Truth, Sensors, Onboard ...
    build_wall_time_s: float = 0.0  # what building it took (programmes included), s

    @property
    def plant(self) -> LaunchVehiclePlant:
        return self.systems["LaunchVehiclePlant"]


def assemble(scenario: Scenario, programme: Programme | None, *,
             navigator: LeafSystem | Diagram | None = None) -> BuiltDiagram:
    """The diagram of ``scenario``: its Truth, Sensors, Onboard and Analysis subdiagrams,
    connected by port name, and the loggers of its results.

    Args:
        programme: stage 1's attitude programme (six_dof mode; :mod:`lvnav.programmes`).
        navigator: a navigator of one's own in place of lvnav's (:func:`onboard_diagram`).

    With a launch window and dispersions on, the diagram flies the run's own lift-off time
    (:func:`flown_launch`): the built diagram's ``scenario`` is then the flown one, its
    ``launch.epoch_utc`` the drawn time. The precise products are checked to cover the whole
    window.
    """
    if scenario.gps.enabled and scenario.launch.window_s > 0.0:
        gps_precise(scenario.gps, scenario.launch, scenario.simulation.end_time_s,
                    scenario.name or "<scenario>")
    scenario = dataclasses.replace(scenario, launch=flown_launch(
        scenario.launch, scenario.dispersions.enabled, scenario.seed))
    params = plant_parameters(scenario.vehicle, scenario.environment, scenario.dispersions,
                              scenario.launch, scenario.simulation.plant_mode, scenario.seed)
    frame, S0 = launch_frame(scenario.launch)
    vehicle = None
    if scenario.simulation.plant_mode != "kinematic":
        vehicle = NominalVehicle.from_vehicle(scenario.vehicle)
    truth = truth_diagram(scenario, params, frame, S0, vehicle)
    sensors = sensors_diagram(scenario, frame)
    onboard = onboard_diagram(scenario, frame, programme,
                              sensors.alignment if sensors is not None else None,
                              vehicle=vehicle, navigator=navigator)
    analysis = analysis_diagram(scenario, frame, ins_alone=onboard is not None
                                and onboard.diagram.HasOutputPort("ins_nav_solution"))
    builder = DiagramBuilder()
    parts = {}
    systems: dict[str, object] = {}
    for part in (truth, sensors, onboard, analysis):
        if part is not None:
            parts[part.diagram.get_name()] = builder.AddSystem(part.diagram)
            systems.update(part.systems)
    connect_by_name(builder, list(parts.values()))
    period = scenario.simulation.log_period_s
    r = scenario.rates
    gps_period = clock.period_s(r.onboard_clock_hz, r.gps_hz)
    logged = [("truth", "Truth", "truth_state", period),
              ("flight", "Truth", "flight_quantities", period),
              ("tvc", "Truth", "tvc_at_limit", clock.period_s(r.onboard_clock_hz,
                                                               r.autopilot_hz)),
              ("guidance", "Onboard", "guidance_command", period),
              ("filter_status", "Onboard", "filter_status", period),
              ("gps_error", "Analysis", "gps_error", gps_period),
              ("gps_status", "Onboard", "gps_status", gps_period),
              ("navigation_error", "Analysis", "navigation_error", period),
              ("ins_error", "Analysis", "ins_error", period)]
    loggers = {}
    for key, part, port, log_period in logged:
        if part in parts and parts[part].HasOutputPort(port):
            loggers[key] = LogVectorOutput(parts[part].GetOutputPort(port), builder, log_period)
            loggers[key].set_name(f"{key}_log")
    diagram = builder.Build()
    diagram.set_name(f"lvnav_{scenario.name}" if scenario.name else "lvnav")
    return BuiltDiagram(diagram, scenario, params, frame, S0, systems, loggers,
                        sensors.alignment if sensors is not None else None, parts)
