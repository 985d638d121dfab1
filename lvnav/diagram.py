"""The builder: scenario -> Drake Diagram with named systems and loggers (DESIGN sections 1, 4).

``build_diagram(scenario)`` draws the run's random parameters from the scenario's seed, builds
each element with an ``add_<thing>`` helper that returns its system, names every system so the
exported graph reads like the paper's functional diagrams, and logs the truth and the flight
quantities. Diagrams do not pickle: a campaign ships the scenario and builds here, per run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, VectorLogSink

from lvnav import clock
from lvnav import messages as msg
from lvnav.analysis.navigation_error import NavigationErrorMonitor
from lvnav.analysis.orbit import orbit_plane_normal, raan_through_point
from lvnav.control.autopilot import Autopilot, AutopilotGains
from lvnav.control.guidance import Guidance, GuidanceSettings
from lvnav.control.open_loop import OpenLoopAttitudeProgram
from lvnav.control.programme import stage1_programme, trajectory_programme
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
from lvnav.models.grades import AccelerometerGrade, GyroGrade, PlatformGrade
from lvnav.models.processes import OCXO, TCXO
from lvnav.models.standard_atmosphere import default_table
from lvnav.models.vehicle.aerodynamics import AeroModel
from lvnav.models.vehicle.propulsion import SolidMotor
from lvnav.models.vehicle.stack import StackModel
from lvnav.models.vehicle.timeline import Timeline
from lvnav.navigation.alignment import (
    Alignment,
    align_by_vector_matching,
    mean_rates_from_increments,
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
from lvnav.scenario import Scenario
from lvnav.sensors.gps.errors import EphemerisErrorSigmas
from lvnav.sensors.gps.receiver_model import ReceiverParameters
from lvnav.sensors.gps.visibility import VisibilityParameters
from lvnav.sensors.gps_constellation import GpsConstellation
from lvnav.sensors.gps_faults import GpsFaultInjector
from lvnav.sensors.gps_receiver import GpsReceiver
from lvnav.sensors.platform import GyroStabilizedPlatform
from lvnav.sensors.strapdown_imu import StrapdownImu
from lvnav.vehicle.errors import VehicleErrors
from lvnav.vehicle.plant import STATE, LaunchVehiclePlant, PlantParameters


def launch_epoch(scenario: Scenario) -> datetime:
    """Lift-off (t = 0) as an aware UTC datetime."""
    return datetime.fromisoformat(scenario.launch.epoch_utc.replace("Z", "+00:00"))


def launch_frame(scenario: Scenario) -> tuple[LaunchFrame, float]:
    """The launch frame L and the sidereal angle S0 (rad) at lift-off."""
    S0 = gmst_rad(launch_epoch(scenario))
    site = scenario.launch.site
    frame = LaunchFrame.from_site(math.radians(site.latitude_deg),
                                  math.radians(site.longitude_deg), site.height_m,
                                  math.radians(scenario.launch.azimuth_deg), S0)
    return frame, S0


def wind_model(scenario: Scenario) -> WindModel:
    """This run's wind: the design profile (speed dispersed), its gusts and turbulence."""
    w = scenario.environment.wind
    d = scenario.dispersions
    mean = None
    if w.altitude_m:
        scale = 1.0
        if d.enabled and d.wind_speed_sigma > 0.0:
            rng = element_rng(scenario.seed, "environment.wind")
            scale = max(0.0, 1.0 + float(rng.normal(0.0, d.wind_speed_sigma)))
        mean = MeanWindProfile(w.altitude_m, [s * scale for s in w.speed_m_s],
                               w.direction_from_deg)
    gusts = [DiscreteGust(g.start_altitude_m, g.length_m, g.amplitude_m_s,
                          g.direction_from_deg) for g in w.gusts]
    turbulence = None
    t = w.turbulence
    if t.enabled and t.sigma_m_s > 0.0:
        turbulence = DrydenTurbulence.draw(
            element_rng(scenario.seed, "environment.turbulence"), t.sigma_m_s, t.sigma_m_s,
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


def plant_parameters(scenario: Scenario) -> PlantParameters:
    """Draw this run's random parameters from the seed and precompute the plant's tables."""
    v = scenario.vehicle
    errors = VehicleErrors.draw(scenario)
    motors = tuple(
        SolidMotor.from_table(st.thrust_time_s, st.vacuum_thrust_N, st.propellant_mass_kg,
                              st.nozzle_exit_area_m2, errors.thrust_error[i],
                              errors.isp_error[i])
        for i, st in enumerate(v.stages) if st.kind == "solid"
    )
    top = v.stages[-1]
    liquid = top.kind == "liquid"
    timeline = Timeline.build(v, list(motors))
    d = scenario.dispersions
    density = None
    if d.enabled and d.density_sigma > 0.0:
        density = DensityDispersion.draw(element_rng(scenario.seed, "environment.density"),
                                         d.density_sigma, d.density_correlation_length_m)
    frame, S0 = launch_frame(scenario)
    stack = StackModel(v)
    start = -scenario.launch.pad_hold_s
    return PlantParameters(
        mode=scenario.simulation.plant_mode,
        stack=stack,
        motors=motors,
        liquid_thrust_N=top.vacuum_thrust_N[0] if liquid else 0.0,
        liquid_isp_s=top.vacuum_isp_s if liquid else 1.0,
        timeline=timeline,
        aero=AeroModel.from_scenario(v.aerodynamics),
        atmosphere=default_table(),
        density=density,
        wind=wind_model(scenario),
        errors=errors,
        n_zonal=scenario.environment.gravity_zonal_degree,
        S0_rad=S0,
        initial_state=tuple(initial_state(frame, S0, start, stack.full_mass(1, True))),
        start_time_s=start,
    )


@dataclass
class BuiltDiagram:
    """A built diagram with handles to its named systems and loggers."""

    diagram: Diagram
    scenario: Scenario
    params: PlantParameters
    frame: LaunchFrame
    S0_rad: float
    systems: dict[str, object] = field(default_factory=dict)
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)
    alignment: Alignment | None = None  # the SINS pad alignment, when the run flies the SINS

    @property
    def plant(self) -> LaunchVehiclePlant:
        return self.systems["LaunchVehiclePlant"]


def add_plant(builder: DiagramBuilder, params: PlantParameters) -> LaunchVehiclePlant:
    """Add the truth plant."""
    return builder.AddNamedSystem("LaunchVehiclePlant", LaunchVehiclePlant(params))


def add_open_loop_program(builder: DiagramBuilder, scenario: Scenario, plant, frame, S0,
                          start_time_s: float) -> OpenLoopAttitudeProgram:
    """Add the open-loop attitude programme and close the kinematic loop through the plant."""
    r = scenario.rates
    program = builder.AddNamedSystem(
        "OpenLoopAttitudeProgram",
        OpenLoopAttitudeProgram(scenario.open_loop, frame, S0,
                                clock.period_s(r.onboard_clock_hz, r.guidance_hz),
                                start_time_s))
    builder.Connect(plant.GetOutputPort("truth_state"), program.GetInputPort("truth_state"))
    builder.Connect(program.GetOutputPort("attitude_command"),
                    plant.GetInputPort("attitude_command"))
    builder.Connect(program.GetOutputPort("engine_command"),
                    plant.GetInputPort("engine_command"))
    return program


def guidance_settings(scenario: Scenario, frame: LaunchFrame) -> GuidanceSettings:
    """Guidance's targets and settings: the terminal point and the target orbit's plane (the
    plane of the target inclination through the pad at lift-off, on a northward pass)."""
    g, t = scenario.guidance, scenario.target_orbit
    inc = math.radians(t.inclination_deg)
    normal = orbit_plane_normal(inc, raan_through_point(np.array(frame.p_IL_I), inc))
    target = TerminalTarget(A_M + 1e3 * g.terminal_altitude_km,
                            math.radians(g.terminal_flight_path_angle_deg), normal)
    top = scenario.vehicle.stages[-1]
    return GuidanceSettings(
        algorithm=g.algorithm, target=target,
        target_perigee_radius_m=A_M + 1e3 * t.perigee_altitude_km,
        target_apogee_radius_m=A_M + 1e3 * t.apogee_altitude_km,
        target_inclination_rad=inc, major_cycle_s=g.major_cycle_s,
        freeze_before_burnout_s=g.freeze_before_burnout_s,
        tracking_position_gain=g.tracking_position_gain_per_s2,
        tracking_velocity_gain=g.tracking_velocity_gain_per_s,
        upper_stage_ignition_delay_s=top.ignition_delay_s,
        max_slew_rate_rad_s=math.radians(scenario.autopilot.racs_max_rate_deg_s),
        max_command_rate_rad_s=math.radians(g.max_command_rate_deg_s),
        n_zonal=g.onboard_gravity_zonal_degree)


def onboard_model(scenario: Scenario, frame: LaunchFrame) -> OnboardModel:
    """The navigators' onboard model: the simpler one (``ins.onboard_gravity_zonal_degree``), or
    the truth's field (``ins.onboard_model: truth``) to isolate the onboard model's share."""
    ins = scenario.ins
    n = (scenario.environment.gravity_zonal_degree if ins.onboard_model == "truth"
         else ins.onboard_gravity_zonal_degree)
    return OnboardModel(frame, n_zonal=n)


def pad_rest_measurands(scenario: Scenario, frame: LaunchFrame) -> tuple[np.ndarray, np.ndarray]:
    """What the IMU truly senses standing on the pad, in B: (specific force m/s^2, rate rad/s).

    The truth's gravity (``environment.gravity_zonal_degree``) plus the centrifugal term, and
    the Earth's rate, both constant in B while the vehicle stands still (its attitude is the
    plant's initial one: X_B up along Y_L, Y_B along -X_L).
    """
    truth = OnboardModel(frame, n_zonal=scenario.environment.gravity_zonal_degree)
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


def add_strapdown_navigation(builder: DiagramBuilder, scenario: Scenario, plant,
                             frame: LaunchFrame) -> dict[str, object]:
    """The StrapdownImu and the StrapdownNavigator, aligned on the pad by vector matching.

    The alignment averages ``ins.alignment_time_s`` of this IMU's own samples (its drawn errors,
    an alignment noise stream of its own) taken at rest before the run starts, and hands the
    attitude to the navigator at the run's start (section III: the SINS starts before lift-off).
    """
    r, ins = scenario.rates, scenario.ins
    start = -scenario.launch.pad_hold_s
    accel, gyro = ins.strapdown_accelerometer, ins.strapdown_gyro
    if not ins.errors_enabled:
        accel, gyro = AccelerometerGrade.errors_off(), GyroGrade.errors_off()
    period = clock.period_s(r.onboard_clock_hz, r.imu_hz)
    imu = builder.AddNamedSystem(
        "StrapdownImu", StrapdownImu(accel, gyro, period, element_rng(scenario.seed,
                                                                      "strapdown_imu"), start))
    onboard = onboard_model(scenario, frame)
    f_B, w_B = pad_rest_measurands(scenario, frame)
    n = max(1, round(ins.alignment_time_s / period))
    dv, dtheta = imu.samples_at_rest(f_B, w_B, n,
                                     element_rng(scenario.seed, "strapdown_imu.alignment"))
    f_mean, w_mean = mean_rates_from_increments(dv, dtheta, period)
    site = scenario.launch.site
    alignment = align_by_vector_matching(
        f_mean, w_mean, math.radians(site.latitude_deg), math.radians(site.longitude_deg),
        math.radians(scenario.launch.azimuth_deg), h_m=site.height_m, t_s=start,
        n_zonal=onboard.n_zonal)
    if scenario.integration != "none":
        p0, v0 = onboard.pad_state_L(start)
        nav = builder.AddNamedSystem(
            "IntegratedNavigator",
            IntegratedStrapdownNavigator(
                onboard, frame, scenario.integration, accel, gyro, p0, v0, alignment.q_LB, start,
                period_s=period, offset_s=start,
                gps_period_s=clock.period_s(r.onboard_clock_hz, r.gps_hz),
                sigma_phi0_rad=alignment_sigmas_L(accel, gyro, site.latitude_deg,
                                                  ins.alignment_time_s)))
        builder.Connect(plant.GetOutputPort("sensed_integrals"),
                        imu.GetInputPort("sensed_integrals"))
        builder.Connect(imu.GetOutputPort("measurement"), nav.GetInputPort("imu_measurement"))
        return {"StrapdownImu": imu, "IntegratedNavigator": nav, "alignment": alignment}
    nav = builder.AddNamedSystem(
        "StrapdownNavigator",
        StrapdownNavigator.on_pad(
            onboard, alignment.q_LB, start, period_s=period, offset_s=start,
            navigation_period_s=clock.period_s(r.onboard_clock_hz, r.strapdown_navigation_hz),
            vertical_aiding_until_s=0.0 if ins.pad_vertical_aiding else None))
    builder.Connect(plant.GetOutputPort("sensed_integrals"), imu.GetInputPort("sensed_integrals"))
    builder.Connect(imu.GetOutputPort("measurement"), nav.GetInputPort("imu_measurement"))
    return {"StrapdownImu": imu, "StrapdownNavigator": nav, "alignment": alignment}


def add_platform_navigation(builder: DiagramBuilder, scenario: Scenario, plant,
                            frame: LaunchFrame) -> dict[str, object]:
    """The GyroStabilizedPlatform and the PlatformNavigator (section III, Fig. 3 and 4)."""
    r, ins = scenario.rates, scenario.ins
    start = -scenario.launch.pad_hold_s
    grade = ins.platform if ins.errors_enabled else PlatformGrade.errors_off()
    period = clock.period_s(r.onboard_clock_hz, r.platform_hz)
    platform = builder.AddNamedSystem(
        "GyroStabilizedPlatform",
        GyroStabilizedPlatform(grade, frame, period,
                               element_rng(scenario.seed, "gyro_stabilized_platform"), start))
    onboard = onboard_model(scenario, frame)
    nav_period = clock.period_s(r.onboard_clock_hz, r.platform_navigation_hz)
    if scenario.integration != "none":
        p0, v0 = onboard.pad_state_L(start)
        name = "IntegratedNavigator"
        nav = IntegratedPlatformNavigator(
            onboard, frame, scenario.integration, grade, p0, v0, start, period, start,
            clock.period_s(r.onboard_clock_hz, r.gps_hz), navigation_period_s=nav_period)
    else:
        name = "PlatformNavigator"
        nav = PlatformNavigator.on_pad(onboard, grade, start, period_s=period, offset_s=start,
                                       navigation_period_s=nav_period)
    nav = builder.AddNamedSystem(name, nav)
    builder.Connect(plant.GetOutputPort("sensed_integrals"),
                    platform.GetInputPort("sensed_integrals"))
    builder.Connect(plant.GetOutputPort("truth_state"), platform.GetInputPort("truth_state"))
    builder.Connect(platform.GetOutputPort("measurement"),
                    nav.GetInputPort("platform_measurement"))
    return {"GyroStabilizedPlatform": platform, name: nav}


def add_navigation(builder: DiagramBuilder, scenario: Scenario, plant,
                   frame: LaunchFrame) -> tuple[dict[str, object], object]:
    """The navigation source the scenario names; returns (systems, its nav_solution port)."""
    if scenario.navigation in ("sins", "gsp"):
        if scenario.navigation == "sins":
            systems = add_strapdown_navigation(builder, scenario, plant, frame)
            ins = "StrapdownNavigator"
        else:
            systems = add_platform_navigation(builder, scenario, plant, frame)
            ins = "PlatformNavigator"
        name = "IntegratedNavigator" if "IntegratedNavigator" in systems else ins
        return systems, systems[name].GetOutputPort("nav_solution")
    nav = builder.AddNamedSystem("PerfectNavigation", PerfectNavigation(frame))
    builder.Connect(plant.GetOutputPort("truth_state"), nav.GetInputPort("truth_state"))
    return {"PerfectNavigation": nav}, nav.GetOutputPort("nav_solution")


def add_navigation_error_monitor(builder: DiagramBuilder, scenario: Scenario, plant,
                                 nav_solution, frame: LaunchFrame) -> NavigationErrorMonitor:
    """The error monitor of an inertial navigator, at the log period, lagging half a sample."""
    r = scenario.rates
    nav_hz = r.imu_hz if scenario.navigation == "sins" else r.platform_hz
    lag = 0.5 * clock.period_s(r.onboard_clock_hz, nav_hz)
    monitor = builder.AddNamedSystem(
        "NavigationErrorMonitor",
        NavigationErrorMonitor(frame, scenario.simulation.log_period_s,
                               -scenario.launch.pad_hold_s, lag))
    builder.Connect(plant.GetOutputPort("truth_state"), monitor.GetInputPort("truth_state"))
    builder.Connect(nav_solution, monitor.GetInputPort("nav_solution"))
    return monitor


def gps_ephemeris(scenario: Scenario):
    """The ephemeris the constellation flies: the scenario's file (RINEX navigation, YUMA or
    SEM almanac), or the nominal 24-slot constellation referenced to the launch epoch."""
    path = scenario.gps.ephemeris_file
    week, seconds = utc_to_gps_week_seconds(launch_epoch(scenario))
    if not path:
        return nominal_constellation(week, seconds)
    head = Path(path).read_text(encoding="ascii", errors="replace")[:4096]
    if "RINEX VERSION" in head:
        return read_navigation_file(path)
    return read_almanac(path, reference_gps_week=week)


def receiver_parameters(scenario: Scenario) -> ReceiverParameters:
    """The receiver's parameters from the scenario's ``gps`` section (the rest at defaults)."""
    g = scenario.gps
    visibility = VisibilityParameters(
        antenna_boresight_B=tuple(float(x) for x in g.antenna_boresight_B),
        antenna_mask_rad=math.radians(g.antenna_mask_deg),
        elevation_mask_rad=math.radians(g.elevation_mask_deg),
        elevation_mask_max_height_m=g.elevation_mask_max_height_m,
        grazing_height_m=g.grazing_height_m, n_channels=g.channels)
    return ReceiverParameters(clock=TCXO if g.receiver_clock == "tcxo" else OCXO,
                              visibility=visibility)


def add_gps(builder: DiagramBuilder, scenario: Scenario, plant,
            frame: LaunchFrame) -> dict[str, object]:
    """The GpsConstellation, the GpsReceiver and its own GpsNavigator, with the solution in L
    and a monitor of its error against the truth (every receiver epoch, half an epoch late)."""
    g, r = scenario.gps, scenario.rates
    start = -scenario.launch.pad_hold_s
    week, seconds = utc_to_gps_week_seconds(launch_epoch(scenario))
    sigmas = EphemerisErrorSigmas() if g.ephemeris_errors_enabled else EphemerisErrorSigmas.none()
    constellation = builder.AddNamedSystem(
        "GpsConstellation",
        GpsConstellation(gps_ephemeris(scenario), week, seconds,
                         element_rng(scenario.seed, "gps_constellation"), sigmas,
                         exclude_prns=tuple(g.exclude_prns)))
    period = clock.period_s(r.onboard_clock_hz, r.gps_hz)
    receiver = builder.AddNamedSystem(
        "GpsReceiver", GpsReceiver(receiver_parameters(scenario), frame,
                                   element_rng(scenario.seed, "gps_receiver"), period, start))
    # the receiver's filter knows the pad's height, above which its multipath allowance fades
    navigator = builder.AddNamedSystem(
        "GpsNavigator", GpsNavigator(g.solution, period, start,
                                     pvt_filter=GpsPvtFilter(pad_height_m=frame.h_m)))
    in_L = builder.AddNamedSystem("GpsSolutionInL", GpsSolutionInL(frame))
    monitor = builder.AddNamedSystem("GpsErrorMonitor",
                                     NavigationErrorMonitor(frame, period, start, 0.5 * period))
    builder.Connect(plant.GetOutputPort("truth_state"), receiver.GetInputPort("truth_state"))
    builder.Connect(constellation.GetOutputPort("satellites"),
                    receiver.GetInputPort("satellites"))
    systems = {"GpsConstellation": constellation, "GpsReceiver": receiver,
               "GpsNavigator": navigator, "GpsSolutionInL": in_L, "GpsErrorMonitor": monitor}
    observables = receiver.GetOutputPort("observables")
    if g.faults:  # scripted faults between the receiver and every user of its epochs
        faults = builder.AddNamedSystem("GpsFaultInjector", GpsFaultInjector(g.faults))
        builder.Connect(observables, faults.GetInputPort("observables"))
        observables = faults.GetOutputPort("observables")
        systems["GpsFaultInjector"] = faults
    builder.Connect(observables, navigator.GetInputPort("observables"))
    builder.Connect(navigator.GetOutputPort("gps_solution"), in_L.GetInputPort("gps_solution"))
    builder.Connect(plant.GetOutputPort("truth_state"), monitor.GetInputPort("truth_state"))
    builder.Connect(in_L.GetOutputPort("nav_solution"), monitor.GetInputPort("nav_solution"))
    return systems


def add_closed_loop(builder: DiagramBuilder, scenario: Scenario, plant,
                    frame: LaunchFrame) -> dict[str, object]:
    """Navigation, guidance, autopilot and TVC actuator around the 6-DOF plant."""
    r = scenario.rates
    clock_hz = r.onboard_clock_hz
    tick = 1.0 / clock_hz
    start = -scenario.launch.pad_hold_s
    vehicle = NominalVehicle.from_scenario(scenario)
    if scenario.guidance.algorithm == "trajectory":
        programme = trajectory_programme(scenario)
    else:
        programme = stage1_programme(scenario)
    systems, nav_solution = add_navigation(builder, scenario, plant, frame)
    guidance = builder.AddNamedSystem(
        "Guidance", Guidance(guidance_settings(scenario, frame), vehicle, programme, frame,
                             clock.period_s(clock_hz, r.guidance_hz), start + 0.5 * tick))
    a = scenario.autopilot
    gains = AutopilotGains(tuple(a.tvc_natural_frequency_rad_s), a.tvc_damping,
                           a.racs_natural_frequency_rad_s, a.racs_damping, a.racs_max_torque_N_m,
                           math.radians(a.racs_max_rate_deg_s))
    autopilot = builder.AddNamedSystem(
        "Autopilot", Autopilot(gains, vehicle, frame, clock.period_s(clock_hz, r.autopilot_hz),
                               start))
    limits = [ActuatorLimits(-math.inf if st.stage == 1 else
                             vehicle.timeline.solid_stages[st.stage - 2].separation_s,
                             math.radians(scenario.vehicle.stages[st.stage - 1].max_deflection_deg),
                             math.radians(
                                 scenario.vehicle.stages[st.stage - 1].max_deflection_rate_deg_s))
              for st in vehicle.timeline.solid_stages]
    limits.append(ActuatorLimits(vehicle.timeline.solid_stages[-1].separation_s, 0.0, 0.0))
    tvc = builder.AddNamedSystem(
        "TvcActuator", TvcActuator(limits, clock.period_s(clock_hz, r.autopilot_hz),
                                   a.tvc_time_constant_s, start))
    builder.Connect(nav_solution, guidance.GetInputPort("nav_solution"))
    builder.Connect(nav_solution, autopilot.GetInputPort("nav_solution"))
    builder.Connect(guidance.GetOutputPort("guidance_command"),
                    autopilot.GetInputPort("guidance_command"))
    builder.Connect(guidance.GetOutputPort("engine_command"),
                    plant.GetInputPort("engine_command"))
    builder.Connect(autopilot.GetOutputPort("tvc_command"), tvc.GetInputPort("tvc_command"))
    builder.Connect(tvc.GetOutputPort("tvc_deflection"), plant.GetInputPort("tvc_deflection"))
    builder.Connect(autopilot.GetOutputPort("roll_torque"), plant.GetInputPort("roll_torque"))
    builder.Connect(autopilot.GetOutputPort("racs_torque"), plant.GetInputPort("racs_torque"))
    _hold(builder, "no_attitude_command", msg.ATTITUDE_COMMAND,
          plant.GetInputPort("attitude_command"))
    if scenario.navigation != "perfect":
        systems["NavigationErrorMonitor"] = add_navigation_error_monitor(
            builder, scenario, plant, nav_solution, frame)
    systems.update({"Guidance": guidance, "Autopilot": autopilot, "TvcActuator": tvc})
    return systems


def _hold(builder: DiagramBuilder, name: str, layout: msg.VectorLayout, port) -> None:
    """Feed an input that this configuration does not use with a named zero source."""
    source = builder.AddNamedSystem(name, ConstantVectorSource(layout.zeros()))
    builder.Connect(source.get_output_port(), port)


def build_diagram(scenario: Scenario) -> BuiltDiagram:
    """The diagram of ``scenario``: the plant and what flies it, with loggers."""
    builder = DiagramBuilder()
    params = plant_parameters(scenario)
    frame, S0 = launch_frame(scenario)
    plant = add_plant(builder, params)
    systems: dict[str, object] = {"LaunchVehiclePlant": plant}
    mode = scenario.simulation.plant_mode
    if mode == "kinematic":
        systems["OpenLoopAttitudeProgram"] = add_open_loop_program(
            builder, scenario, plant, frame, S0, params.start_time_s)
        _hold(builder, "no_tvc", msg.TVC_DEFLECTION, plant.GetInputPort("tvc_deflection"))
        _hold(builder, "no_roll_torque", msg.ROLL_TORQUE, plant.GetInputPort("roll_torque"))
        _hold(builder, "no_racs_torque", msg.ATTITUDE_TORQUE, plant.GetInputPort("racs_torque"))
    else:
        systems.update(add_closed_loop(builder, scenario, plant, frame))
    period = scenario.simulation.log_period_s
    loggers = {
        "truth": LogVectorOutput(plant.GetOutputPort("truth_state"), builder, period),
        "flight": LogVectorOutput(plant.GetOutputPort("flight_quantities"), builder, period),
    }
    if "TvcActuator" in systems:
        loggers["tvc"] = LogVectorOutput(systems["TvcActuator"].GetOutputPort("tvc_at_limit"),
                                         builder, clock.period_s(scenario.rates.onboard_clock_hz,
                                                                 scenario.rates.autopilot_hz))
        loggers["guidance"] = LogVectorOutput(
            systems["Guidance"].GetOutputPort("guidance_command"), builder, period)
    if scenario.gps.enabled:
        systems.update(add_gps(builder, scenario, plant, frame))
        if "IntegratedNavigator" in systems:  # the GPS side of the integration scheme
            nav = systems["IntegratedNavigator"]
            source = systems.get("GpsFaultInjector", systems["GpsReceiver"])
            builder.Connect(source.GetOutputPort("observables"),
                            nav.GetInputPort("gps_observables"))
            builder.Connect(systems["GpsSolutionInL"].GetOutputPort("nav_solution"),
                            nav.GetInputPort("gps_solution"))
            loggers["filter_status"] = LogVectorOutput(nav.GetOutputPort("filter_status"),
                                                       builder, scenario.simulation.log_period_s)
        gps_period = clock.period_s(scenario.rates.onboard_clock_hz, scenario.rates.gps_hz)
        loggers["gps_error"] = LogVectorOutput(
            systems["GpsErrorMonitor"].GetOutputPort("navigation_error"), builder, gps_period)
        loggers["gps_status"] = LogVectorOutput(
            systems["GpsSolutionInL"].GetOutputPort("gps_status"), builder, gps_period)
    if "NavigationErrorMonitor" in systems:
        loggers["navigation_error"] = LogVectorOutput(
            systems["NavigationErrorMonitor"].GetOutputPort("navigation_error"), builder,
            period)
    for key, logger in loggers.items():
        logger.set_name(f"{key}_log")
    diagram = builder.Build()
    diagram.set_name(f"lvnav_{scenario.name}" if scenario.name else "lvnav")
    alignment = systems.pop("alignment", None)
    return BuiltDiagram(diagram, scenario, params, frame, S0, systems, loggers, alignment)
