"""The launch vehicle truth plant: the only continuous system of the diagram.

6-DOF motion of the stack P80 -> Z23 -> Z9 -> AVUM (with fairing and payload) about a rotating,
oblate Earth, with thrust, aerodynamics, staging and the per-run thrust and assembly errors
(paper, Conclusion 1.1; DESIGN section 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from lvnav import messages as msg
from lvnav.earth import A_M, OMEGA_E_RAD_S, gravitation_xyz
from lvnav.environment import DensityDispersion, WindModel
from lvnav.frames import geodetic_from_xyz
from lvnav.models.standard_atmosphere import AtmosphereTable
from lvnav.models.vehicle.aerodynamics import AeroModel
from lvnav.models.vehicle.propulsion import SolidMotor
from lvnav.models.vehicle.stack import StackModel
from lvnav.models.vehicle.timeline import Timeline
from lvnav.vehicle.dynamics import (
    VACUUM,
    aerodynamic_loads,
    air_at,
    air_velocity_B,
    body_rotation,
    earth_rate_B,
    euler_rates_axisymmetric,
    liquid_thrust,
    pad_motion,
    quat_rate,
    solid_thrust,
    thrust_force_moment_B,
    translational_acceleration,
)
from lvnav.vehicle.errors import VehicleErrors

# Continuous state layout (the first 15 elements are the truth state without `stage`).
STATE = msg.VectorLayout(
    "PlantState",
    [
        ("p_IB_I", 3, "m"),
        ("v_IB_I", 3, "m/s"),
        ("q_IB", 4, "1"),
        ("w_IB_B", 3, "rad/s"),
        ("mass", 1, "kg"),
        ("int_specific_force_B", 3, "m/s"),
        ("int_w_IB_B", 3, "rad"),
        ("W_I", 3, "m/s"),
    ],
)
_N = STATE.size
_EVENT_PERIOD_S = 1.0e9  # a one-shot event is a periodic event that never comes back


@dataclass(frozen=True)
class PlantParameters:
    """Everything the plant needs for one run, drawn and precomputed before the simulation.

    Built by :func:`lvnav.diagram.plant_parameters` from the scenario and the seed.
    """

    mode: str  # "six_dof" or "kinematic"
    stack: StackModel
    motors: tuple[SolidMotor, ...]  # one per solid stage, bottom first
    liquid_thrust_N: float  # vacuum thrust of the liquid top stage (0 if none)
    liquid_isp_s: float
    timeline: Timeline
    aero: AeroModel
    atmosphere: AtmosphereTable
    density: DensityDispersion | None
    wind: WindModel
    errors: VehicleErrors
    n_zonal: int
    S0_rad: float  # sidereal angle at lift-off
    initial_state: tuple[float, ...]  # the continuous state at the start time
    start_time_s: float  # -pad_hold_s
    gravity_enabled: bool = True  # False only for closed-form checks (rocket equation)


class Commands(NamedTuple):
    """The plant's command inputs at one instant (zero where the model does not read them)."""

    tvc_deflection: tuple[float, float] = (0.0, 0.0)  # rad (pitch, yaw), ``TVC_DEFLECTION``
    throttle: float = 0.0  # the liquid upper stage's engine command
    racs_torque_B: tuple[float, float, float] = (0.0, 0.0, 0.0)  # N m
    roll_torque: float = 0.0  # N m about X_B


class PlantEvaluation(NamedTuple):
    """The model evaluated at one instant."""

    xdot: tuple[float, ...]  # the time derivative of ``STATE``
    geodetic: tuple[float, float, float] | None  # (lat, inertial lon, h) if computed, rad, m
    airspeed: float  # m/s
    mach: float
    dynamic_pressure: float  # Pa
    alpha_total: float  # rad
    alpha_pitch: float  # rad
    alpha_yaw: float  # rad
    thrust: float  # delivered, N
    density: float  # dispersed, kg/m^3 (0 above the aerodynamic ceiling)


class LaunchVehiclePlant(LeafSystem):
    """Continuous 6-DOF truth model of the launch vehicle, with staging.

    .. pydrake_system::

        name: LaunchVehiclePlant
        input_ports:
        - tvc_deflection
        - roll_torque
        - racs_torque
        - engine_command
        - attitude_command
        output_ports:
        - truth_state
        - sensed_integrals
        - flight_quantities

    Ports (layouts in :mod:`lvnav.messages`):
        tvc_deflection: nozzle deflection (pitch, yaw) of the burning solid stage, rad
            (six_dof mode). Positive pitch gives a moment about +Z_B, positive yaw about +Y_B.
        roll_torque: RACS roll torque about X_B, N m (six_dof mode).
        racs_torque: RACS attitude-control torque in B, N m (six_dof mode; the RACS rides on
            the upper stage, so it acts in every configuration).
        engine_command: the liquid upper stage's throttle, 0 or 1 (both modes).
        attitude_command: q_IB and w_IB_B that the attitude follows exactly (kinematic mode).
        truth_state: ``TRUTH_STATE``: position and velocity in I, q_IB, w_IB_B, mass, stage.
        sensed_integrals: ``SENSED_INTEGRALS``: running integrals of specific force and rate in
            the moving body axes, and the apparent velocity W_I; differenced by the sensors.
        flight_quantities: ``FLIGHT_QUANTITIES``: altitude, Mach, dynamic pressure, alpha ...

    State: continuous ``STATE`` (23: p, v, q, w, mass and the 9 sensed integrals); discrete
    (stage index 1..n, fairing attached 1/0) and (the last solid stage lit, 0 on the pad),
    changed only by the timeline's events.

    Evaluation: the model (:func:`evaluate`, composed of the terms in
    :mod:`lvnav.vehicle.dynamics`) runs for each derivative the integrator asks for (each stage
    of a step is a new state, so a cache entry shared with the outputs would never be reused;
    Drake caches the derivatives themselves) and for ``flight_quantities`` when it is read (at
    the log instants). What changes only at events, the configuration and the commands read
    from the inputs, is one cache entry. ``truth_state`` and ``sensed_integrals`` read the
    state alone, so they have no direct feedthrough (in kinematic mode ``truth_state`` reads
    ``attitude_command``).

    Model:
        - translation in I: ``dv/dt = g(p) + R_IB (F_thrust + F_aero) / m``, with the zonal
          gravitation of the truth environment (``n_zonal``, J2..J4);
        - rotation: ``J dw/dt = M - w x J w`` (diagonal, axisymmetric J about the current centre
          of mass; the jet-damping and dJ/dt terms of variable-mass bodies are neglected),
          ``dq/dt = 1/2 q (x) (0, w)``, normalised when read;
        - thrust along the deflected and misaligned nozzle axis at the pivot (laterally offset by
          the thrust-line error), the centre of mass offset by the assembly error;
        - aerodynamics on the velocity relative to the rotating air plus wind, with the
          dispersed density; none above the aerodynamic ceiling;
        - staging at the run's timeline: at separation the mass becomes that of the loaded stack
          above (the dry stage and any unburnt residue leave with the vehicle's velocity, so
          momentum is conserved); the fairing leaves at its jettison time;
        - before lift-off (t < 0, pad hold) the vehicle is clamped to the rotating Earth;
        - kinematic mode: attitude and rate are the ``attitude_command`` input, the attitude
          states are frozen; translation, mass and sensing are as in six_dof.

    Assumptions and limitations: rigid body (no bending, no slosh), no separation impulses or
    transients, no gravity-gradient torque, no aerodynamic interference between stages.
    """

    def __init__(self, params: PlantParameters):
        super().__init__()
        self._p = params
        self._kinematic = params.mode == "kinematic"
        self._tvc = self.DeclareVectorInputPort("tvc_deflection", msg.TVC_DEFLECTION.size)
        self._roll = self.DeclareVectorInputPort("roll_torque", msg.ROLL_TORQUE.size)
        self._racs = self.DeclareVectorInputPort("racs_torque", msg.ATTITUDE_TORQUE.size)
        self._engine = self.DeclareVectorInputPort("engine_command", msg.ENGINE_COMMAND.size)
        self._attitude = self.DeclareVectorInputPort("attitude_command",
                                                     msg.ATTITUDE_COMMAND.size)
        # the run's initial state is the default state, so a default context starts on the pad
        self.DeclareContinuousState(BasicVector(np.array(params.initial_state)), 0, 0, _N)
        self._disc = self.DeclareDiscreteState(np.array([1.0, 1.0]))
        self._lit = self.DeclareDiscreteState(np.array([self._lit_at_start()]))
        # The derivatives and flight_quantities evaluate the model; flight_quantities depends
        # on the inputs that the mode reads; truth_state and sensed_integrals read only the
        # state (and truth_state the attitude command in kinematic mode), so the closed loop has
        # no algebraic loop through the plant.
        commands = ((self._attitude, self._engine) if self._kinematic else
                    (self._tvc, self._roll, self._racs, self._engine))
        now = {self.time_ticket(), self.xc_ticket(), self.xd_ticket()}
        # The configuration and the commands change only at events (discrete state, the
        # discrete outputs upstream): one cache entry, read by every stage of every step
        # between two events, instead of four input ports and two state groups per derivative.
        self._mode_cache = self.DeclareCacheEntry(
            "configuration and commands",
            ValueProducer(allocate=AbstractValue.Make((1, True, 1, Commands())).Clone,
                          calc=self._calc_mode),
            {self.xd_ticket()} | {self.input_port_ticket(port.get_index())
                                  for port in commands})
        truth = now | ({self.input_port_ticket(self._attitude.get_index())}
                       if self._kinematic else set())
        self.DeclareVectorOutputPort("truth_state", BasicVector(msg.TRUTH_STATE.size),
                                     self._calc_truth, prerequisites_of_calc=truth)
        self.DeclareVectorOutputPort("sensed_integrals",
                                     BasicVector(msg.SENSED_INTEGRALS.size),
                                     self._calc_integrals,
                                     prerequisites_of_calc={self.xc_ticket()})
        self.DeclareVectorOutputPort("flight_quantities",
                                     BasicVector(msg.FLIGHT_QUANTITIES.size),
                                     self._calc_flight,
                                     prerequisites_of_calc=now | {
                                         self.input_port_ticket(port.get_index())
                                         for port in commands})
        for st in params.timeline.solid_stages:
            # Ignition is a mode switch of the state (the motor lit), so that the thrust's
            # jump is on the step boundary for every stage of the step that ends there;
            # burnout is declared too, so that the integrator steps exactly onto the thrust
            # table's end.
            if st.ignition_s > params.start_time_s:
                self.DeclarePeriodicUnrestrictedUpdateEvent(_EVENT_PERIOD_S, st.ignition_s,
                                                            self._make_ignition(st.stage))
            if st.burnout_s > params.start_time_s:
                self.DeclarePeriodicUnrestrictedUpdateEvent(_EVENT_PERIOD_S, st.burnout_s,
                                                            self._no_change)
            if st.stage < params.stack.n_stages:
                self.DeclarePeriodicUnrestrictedUpdateEvent(
                    _EVENT_PERIOD_S, st.separation_s, self._make_separation(st.stage))
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            _EVENT_PERIOD_S, params.timeline.fairing_jettison_s, self._jettison_fairing)

    # -- state access --------------------------------------------------------------------

    def set_initial_state(self, context) -> None:
        """Put the run's initial state (the pad at the start time) into ``context``."""
        context.SetContinuousState(np.array(self._p.initial_state))
        context.SetDiscreteState(0, np.array([1.0, 1.0]))
        context.SetDiscreteState(1, np.array([self._lit_at_start()]))

    def _lit_at_start(self) -> float:
        """The last solid stage whose motor has ignited at the start time (0: on the pad)."""
        lit = [st.stage for st in self._p.timeline.solid_stages
               if st.ignition_s <= self._p.start_time_s]
        return float(max(lit, default=0))

    def _configuration(self, context) -> tuple[int, bool]:
        stage, fairing = context.get_discrete_state(0).get_value().tolist()
        return int(stage), fairing > 0.5

    def _lit_stage(self, context) -> int:
        return int(context.get_discrete_state(1).get_value()[0])

    # -- events --------------------------------------------------------------------------

    def _no_change(self, context, state):
        return None

    def _make_ignition(self, stage: int):
        def ignite(context, state):
            state.get_mutable_discrete_state(1).SetFromVector(np.array([float(stage)]))
            return None

        return ignite

    def _make_separation(self, stage: int):
        def separate(context, state):
            k, fairing_on = self._configuration(context)
            if k != stage:
                return None
            x = context.get_continuous_state_vector().CopyToVector()
            x[STATE.index("mass")] = self._p.stack.mass_above(stage, fairing_on)
            state.get_mutable_continuous_state().SetFromVector(x)
            state.get_mutable_discrete_state(0).SetFromVector(
                np.array([float(stage + 1), 1.0 if fairing_on else 0.0]))
            return None

        return separate

    def _jettison_fairing(self, context, state):
        k, fairing_on = self._configuration(context)
        if not fairing_on:
            return None
        x = context.get_continuous_state_vector().CopyToVector()
        x[STATE.index("mass")] -= self._p.stack.full_mass(k, True) - self._p.stack.full_mass(
            k, False)
        state.get_mutable_continuous_state().SetFromVector(x)
        state.get_mutable_discrete_state(0).SetFromVector(np.array([float(k), 0.0]))
        return None

    # -- the model -----------------------------------------------------------------------

    def _commands(self, context, k: int, lit_stage: int) -> Commands:
        """Read the command inputs that the model reads flying stage ``k`` (none on the pad,
        before stage 1's ignition)."""
        if lit_stage == 0:  # clamped to the pad: no command acts
            return Commands()
        solid = k <= len(self._p.motors)
        throttle = 0.0 if solid else float(self._engine.Eval(context)[0])
        if self._kinematic:
            return Commands(throttle=throttle)
        return Commands(tuple(self._tvc.Eval(context).tolist()) if solid else (0.0, 0.0),
                        throttle, tuple(self._racs.Eval(context).tolist()),
                        float(self._roll.Eval(context)[0]))

    def _calc_mode(self, context, value) -> None:
        k, fairing_on = self._configuration(context)
        lit = self._lit_stage(context)
        value.set_value((k, fairing_on, lit, self._commands(context, k, lit)))

    def evaluation(self, context) -> PlantEvaluation:
        """The model (:func:`evaluate`) at ``context``: the derivatives and air data."""
        x = context.get_continuous_state_vector().CopyToVector().tolist()
        k, fairing_on, lit, commands = self._mode_cache.Eval(context)
        attitude = self._attitude.Eval(context).tolist() if self._kinematic else x[6:13]
        return evaluate(self._p, context.get_time(), x, k, fairing_on, attitude, commands, lit)

    def DoCalcTimeDerivatives(self, context, derivatives):  # noqa: N802 (Drake's name)
        derivatives.get_mutable_vector().SetFromVector(np.array(self.evaluation(context).xdot))

    # -- outputs -------------------------------------------------------------------------

    def _calc_truth(self, context, output):
        x = context.get_continuous_state_vector().CopyToVector()
        k, _ = self._configuration(context)
        y = np.empty(msg.TRUTH_STATE.size)
        y[:13] = x[:13]
        y[13] = x[13]
        y[14] = k
        if self._kinematic:
            a = self._attitude.Eval(context)
            y[6:10] = a[0:4] / np.linalg.norm(a[0:4])
            y[10:13] = a[4:7]
        elif context.get_time() < 0.0:
            _, R_IB = body_rotation(*x[6:10].tolist())
            y[10:13] = earth_rate_B(R_IB)
        output.SetFromVector(y)

    def _calc_integrals(self, context, output):
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector()[14:23])

    def _calc_flight(self, context, output):
        x = context.get_continuous_state_vector().CopyToVector().tolist()
        output.SetFromVector(np.array(flight_quantities(
            self._p, context.get_time(), x, self.evaluation(context))))


def evaluate(p: PlantParameters, t: float, x: list[float], k: int, fairing_on: bool,
             attitude: list[float], commands: Commands, lit_stage: int) -> PlantEvaluation:
    """The model at one instant: the state derivative and the air data of the flight.

    Args:
        p: the run's parameters.
        t: time from lift-off, s.
        x: the continuous state (``STATE``), as floats.
        k, fairing_on: the configuration (stage flying, fairing attached).
        attitude: ``q_IB`` (normalised here) and ``w_IB_B``, 7 floats: the state's in six_dof
            mode, the ``attitude_command``'s in kinematic mode.
        commands: the command inputs (read only where the model uses them).
        lit_stage: the last solid stage whose motor has ignited (0: still on the pad). A
            solid motor thrusts only once lit, a mode of the state switched at the ignition
            event, not a test of ``t``: the thrust's jump at ignition then falls between
            integration steps, and the step that ends at the ignition instant sees the motor
            off at each of its stages (so fixed-step integration keeps its order).
    """
    kinematic = p.mode == "kinematic"
    p_I, v_I = (x[0], x[1], x[2]), (x[3], x[4], x[5])
    m = x[13]
    (q0, q1, q2, q3), R_IB = body_rotation(attitude[0], attitude[1], attitude[2], attitude[3])
    wx, wy, wz = attitude[4], attitude[5], attitude[6]
    g_I = gravitation_xyz(x[0], x[1], x[2], p.n_zonal) if p.gravity_enabled else (0.0, 0.0, 0.0)

    if lit_stage == 0:  # clamped to the rotating Earth on the pad, before lift-off
        (wx, wy, wz), a_I, fI, f_B = pad_motion(R_IB, v_I, g_I)
        xdot = [*v_I, *a_I]
        xdot += quat_rate(q0, q1, q2, q3, wx, wy, wz) if not kinematic else [0.0] * 4
        xdot += [0.0, 0.0, 0.0, 0.0, *f_B, wx, wy, wz, *fI]
        return PlantEvaluation(tuple(xdot), None, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    mp, s_cg, ixx, iyy = p.stack.properties(k, fairing_on, m)
    cg_offset = p.errors.cg_offset_m

    # Air data (the geodetic height is at least r - a: far above the ceiling, none needed)
    px, py, pz = p_I
    r_now = math.sqrt(px * px + py * py + pz * pz)
    geodetic = None
    if r_now < A_M + p.aero.ceiling_m + 1000.0:
        geodetic = geodetic_from_xyz(px, py, pz)
        lat, lon_I, h = geodetic
    else:
        lat, lon_I, h = 0.0, 0.0, r_now - A_M
    air = air_at(h, t, p.atmosphere, p.density, p.wind, p.aero.ceiling_m)
    u_B, airspeed = air_velocity_B(p_I, v_I, R_IB, (air or VACUUM).wind_enu_m_s, lat, lon_I)

    # Thrust
    thrust = mdot = 0.0
    n_solid = len(p.motors)
    pressure = (air or VACUUM).pressure_Pa
    if k <= n_solid:
        if lit_stage == k:
            burn_time = t - p.timeline.solid_stages[k - 1].ignition_s
            thrust, mdot = solid_thrust(p.motors[k - 1], burn_time, pressure)
    elif mp > 0.0:
        thrust, mdot = liquid_thrust(commands.throttle, p.liquid_thrust_N, p.liquid_isp_s)
    fbx = fby = fbz = 0.0
    mx = my = mz = 0.0
    if thrust > 0.0:
        i = k - 1
        deflection = (0.0, 0.0) if kinematic or k > n_solid else commands.tvc_deflection
        (fbx, fby, fbz), (mx, my, mz) = thrust_force_moment_B(
            thrust, deflection, p.errors.misalignment_rad[i], s_cg, cg_offset,
            p.stack.configuration(k, fairing_on).nozzle_pivot_station_m, p.errors.offset_m[i])

    # Aerodynamics
    loads = None
    if air is not None:
        loads = aerodynamic_loads(u_B, airspeed, air, p.aero, s_cg, cg_offset, (wx, wy, wz))
    if loads is not None:
        mx += loads.moment_B[0]
        my += loads.moment_B[1]
        mz += loads.moment_B[2]
        if loads.damping_moment_B is not None:
            my += loads.damping_moment_B[1]
            mz += loads.damping_moment_B[2]
        fbx += loads.force_B[0]
        fby += loads.force_B[1]
        fbz += loads.force_B[2]

    if not kinematic:
        mx += commands.racs_torque_B[0]
        my += commands.racs_torque_B[1]
        mz += commands.racs_torque_B[2]
        mx += commands.roll_torque

    f_B, fI, a_I = translational_acceleration(g_I, R_IB, (fbx, fby, fbz), m)
    xdot = [*v_I, *a_I]
    if kinematic:
        xdot += [0.0] * 7
    else:
        xdot += quat_rate(q0, q1, q2, q3, wx, wy, wz)
        xdot += euler_rates_axisymmetric((mx, my, mz), (wx, wy, wz), ixx, iyy)
    xdot += [-mdot, *f_B, wx, wy, wz, *fI]
    if loads is None:
        return PlantEvaluation(tuple(xdot), geodetic, airspeed, 0.0, 0.0, 0.0, 0.0, 0.0, thrust,
                               0.0 if air is None else air.density_kg_m3)
    return PlantEvaluation(tuple(xdot), geodetic, airspeed, loads.mach,
                           loads.dynamic_pressure_Pa, loads.alpha_total_rad,
                           loads.alpha_pitch_rad, loads.alpha_yaw_rad, thrust,
                           air.density_kg_m3)


def flight_quantities(p: PlantParameters, t: float, x: list[float],
                      evaluation: PlantEvaluation) -> tuple[float, ...]:
    """``FLIGHT_QUANTITIES`` from the state ``x`` and the model's evaluation at ``t``.

    On the pad (t < 0) the vehicle is at rest in the undispersed air.
    """
    px, py, pz, vx, vy, vz = x[0], x[1], x[2], x[3], x[4], x[5]
    wE = OMEGA_E_RAD_S
    if evaluation.geodetic is None:
        lat, lon_I, h = geodetic_from_xyz(px, py, pz)
    else:
        lat, lon_I, h = evaluation.geodetic
    lon_E = math.remainder(lon_I - (p.S0_rad + wE * t), 2.0 * math.pi)
    if t < 0.0:
        rho = p.atmosphere.at(h)[2]
        return (h, lat, lon_E, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, rho, 0.0)
    e = evaluation
    ve = (vx + wE * py, vy - wE * px, vz)
    return (h, lat, lon_E, e.airspeed, e.mach, e.dynamic_pressure, e.alpha_total, e.alpha_pitch,
            e.alpha_yaw, e.thrust, e.density, math.sqrt(ve[0] ** 2 + ve[1] ** 2 + ve[2] ** 2))
