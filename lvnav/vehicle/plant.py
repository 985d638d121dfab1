"""The launch vehicle truth plant: the only continuous system of the diagram.

6-DOF motion of the stack P80 -> Z23 -> Z9 -> AVUM (with fairing and payload) about a rotating,
oblate Earth, with thrust, aerodynamics, staging and the per-run thrust and assembly errors
(paper, Conclusion 1.1; DESIGN section 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from lvnav import messages as msg
from lvnav.earth import A_M, OMEGA_E_RAD_S, gravitation_xyz
from lvnav.environment import DensityDispersion, WindModel
from lvnav.frames import geodetic_from_xyz
from lvnav.models.standard_atmosphere import AtmosphereTable
from lvnav.models.vehicle.aerodynamics import AeroModel
from lvnav.models.vehicle.propulsion import SolidMotor, delivered_thrust, liquid_mass_flow
from lvnav.models.vehicle.stack import StackModel
from lvnav.models.vehicle.timeline import Timeline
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
        - inertial_truth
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
        inertial_truth: ``INERTIAL_TRUTH``: specific force and body rate (an ideal IMU).
        sensed_integrals: ``SENSED_INTEGRALS``: running integrals of specific force and rate in
            the moving body axes, and the apparent velocity W_I; differenced by the sensors.
        flight_quantities: ``FLIGHT_QUANTITIES``: altitude, Mach, dynamic pressure, alpha ...

    State: continuous ``STATE`` (23: p, v, q, w, mass and the 9 sensed integrals); discrete
    (stage index 1..n, fairing attached 1/0), changed only by the timeline's events.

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
        state_only = {self.all_state_ticket()}
        everything = {self.time_ticket(), self.all_state_ticket(), self.all_input_ports_ticket()}
        self.DeclareVectorOutputPort(
            "truth_state", BasicVector(msg.TRUTH_STATE.size), self._calc_truth,
            prerequisites_of_calc=everything if self._kinematic else state_only)
        self.DeclareVectorOutputPort("inertial_truth", BasicVector(msg.INERTIAL_TRUTH.size),
                                     self._calc_inertial, prerequisites_of_calc=everything)
        self.DeclareVectorOutputPort("sensed_integrals",
                                     BasicVector(msg.SENSED_INTEGRALS.size),
                                     self._calc_integrals, prerequisites_of_calc=state_only)
        self.DeclareVectorOutputPort("flight_quantities",
                                     BasicVector(msg.FLIGHT_QUANTITIES.size),
                                     self._calc_flight, prerequisites_of_calc=everything)
        for st in params.timeline.solid_stages:
            # Ignition and burnout are declared too, so that the integrator steps exactly
            # onto the thrust table's ends.
            for t in (st.ignition_s, st.burnout_s):
                if t > params.start_time_s:
                    self.DeclarePeriodicUnrestrictedUpdateEvent(_EVENT_PERIOD_S, t,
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

    def _configuration(self, context) -> tuple[int, bool]:
        d = context.get_discrete_state(0).get_value()
        return int(d[0]), d[1] > 0.5

    # -- events --------------------------------------------------------------------------

    def _no_change(self, context, state):
        return None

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

    def _evaluate(self, context, full: bool):
        """The model at this instant.

        Returns ``(xdot, f_B, w_B, q_IB, extras)``: the state derivative as a list, specific
        force and body rate in B, the attitude used, and (when ``full``) the flight quantities.
        """
        p = self._p
        t = context.get_time()
        x = context.get_continuous_state_vector().CopyToVector().tolist()
        k, fairing_on = self._configuration(context)
        px, py, pz, vx, vy, vz = x[0], x[1], x[2], x[3], x[4], x[5]
        m = x[13]
        wE = OMEGA_E_RAD_S

        if self._kinematic:
            a = self._attitude.Eval(context)
            q0, q1, q2, q3 = float(a[0]), float(a[1]), float(a[2]), float(a[3])
            wx, wy, wz = float(a[4]), float(a[5]), float(a[6])
        else:
            q0, q1, q2, q3 = x[6], x[7], x[8], x[9]
            wx, wy, wz = x[10], x[11], x[12]
        n = 1.0 / math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
        q0, q1, q2, q3 = q0 * n, q1 * n, q2 * n, q3 * n
        # R_IB (B -> I), row-major
        r00 = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
        r01 = 2.0 * (q1 * q2 - q0 * q3)
        r02 = 2.0 * (q1 * q3 + q0 * q2)
        r10 = 2.0 * (q1 * q2 + q0 * q3)
        r11 = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
        r12 = 2.0 * (q2 * q3 - q0 * q1)
        r20 = 2.0 * (q1 * q3 - q0 * q2)
        r21 = 2.0 * (q2 * q3 + q0 * q1)
        r22 = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3

        if p.gravity_enabled:
            gx, gy, gz = gravitation_xyz(px, py, pz, p.n_zonal)
        else:
            gx = gy = gz = 0.0

        if t < 0.0:  # clamped to the rotating Earth on the pad
            # w_IB = w_IE: the body rate is Earth's rate, in B
            wx, wy, wz = r20 * wE, r21 * wE, r22 * wE
            ax, ay, az = -wE * vy, wE * vx, 0.0  # a = w_IE x v, v = w_IE x p
            fI = (ax - gx, ay - gy, az - gz)
            fx = r00 * fI[0] + r10 * fI[1] + r20 * fI[2]
            fy = r01 * fI[0] + r11 * fI[1] + r21 * fI[2]
            fz = r02 * fI[0] + r12 * fI[1] + r22 * fI[2]
            xdot = [vx, vy, vz, ax, ay, az]
            xdot += _quat_rate(q0, q1, q2, q3, wx, wy, wz) if not self._kinematic else [0.0] * 4
            xdot += [0.0, 0.0, 0.0, 0.0, fx, fy, fz, wx, wy, wz, fI[0], fI[1], fI[2]]
            extras = self._flight_at_rest(px, py, pz, t) if full else None
            return xdot, (fx, fy, fz), (wx, wy, wz), (q0, q1, q2, q3), extras

        mp, s_cg, ixx, iyy = p.stack.properties(k, fairing_on, m)
        cg_y, cg_z = p.errors.cg_offset_m

        # Air data (the geodetic height is at least r - a: far above the ceiling, none needed)
        r_now = math.sqrt(px * px + py * py + pz * pz)
        if full or r_now < A_M + p.aero.ceiling_m + 1000.0:
            lat, lon_I, h = geodetic_from_xyz(px, py, pz)
        else:
            lat, lon_I, h = 0.0, 0.0, r_now - A_M
        # velocity relative to the air, in I: v - w_IE x p - wind
        ux, uy, uz = vx + wE * py, vy - wE * px, vz
        pressure = 0.0
        rho = 0.0
        sound = 0.0
        aero_on = h < p.aero.ceiling_m
        if aero_on:
            _, pressure, rho, sound = p.atmosphere.at(h)
            if p.density is not None:
                rho *= p.density.factor(h)
            we, wn, wu = p.wind.wind_enu(h, t)
            if we != 0.0 or wn != 0.0 or wu != 0.0:
                sl, cl = math.sin(lat), math.cos(lat)
                so, co = math.sin(lon_I), math.cos(lon_I)
                ux -= -so * we - sl * co * wn + cl * co * wu
                uy -= co * we - sl * so * wn + cl * so * wu
                uz -= cl * wn + sl * wu
        # air velocity in B = R_BI u
        ub = r00 * ux + r10 * uy + r20 * uz
        vb = r01 * ux + r11 * uy + r21 * uz
        wb = r02 * ux + r12 * uy + r22 * uz
        airspeed = math.sqrt(ub * ub + vb * vb + wb * wb)

        # Thrust
        thrust = 0.0
        mdot = 0.0
        n_solid = len(p.motors)
        if k <= n_solid:
            st = p.timeline.solid_stages[k - 1]
            motor = p.motors[k - 1]
            f_vac = motor.vacuum_thrust(t - st.ignition_s)
            if f_vac > 0.0:
                mdot = f_vac / motor.exhaust_velocity_m_s
                thrust = delivered_thrust(f_vac, pressure, motor.exit_area_m2)
        elif mp > 0.0:
            throttle = float(self._engine.Eval(context)[0])
            if throttle > 0.0:
                throttle = min(throttle, 1.0)
                f_vac = throttle * p.liquid_thrust_N
                mdot = liquid_mass_flow(f_vac, p.liquid_isp_s)
                thrust = f_vac
        fbx = fby = fbz = 0.0
        mx = my = mz = 0.0
        if thrust > 0.0:
            cfg = p.stack.configuration(k, fairing_on)
            i = k - 1
            ep, ey = p.errors.misalignment_rad[i]
            oy, oz = p.errors.offset_m[i]
            if self._kinematic or k > n_solid:
                dp = dy = 0.0
            else:
                d = self._tvc.Eval(context)
                dp, dy = float(d[0]), float(d[1])
            ap, ay_ = dp + ep, dy + ey
            cb = math.cos(ay_)
            fbx = thrust * math.cos(ap) * cb
            fby = -thrust * math.sin(ap) * cb
            fbz = thrust * math.sin(ay_)
            rx, ry, rz = s_cg - cfg.nozzle_pivot_station_m, oy - cg_y, oz - cg_z
            mx = ry * fbz - rz * fby
            my = rz * fbx - rx * fbz
            mz = rx * fby - ry * fbx

        # Aerodynamics
        qbar = mach = alpha = alpha_p = alpha_y = 0.0
        if aero_on and airspeed > 1e-3:
            qbar = 0.5 * rho * airspeed * airspeed
            mach = airspeed / sound
            lateral = math.sqrt(vb * vb + wb * wb)
            alpha = math.atan2(lateral, ub)
            alpha_p = math.atan2(-vb, ub)
            alpha_y = math.atan2(wb, ub)
            ca, cn, s_cp = p.aero.coefficients(mach, alpha)
            qs = qbar * p.aero.reference_area_m2
            fax = -ca * qs
            fay = faz = 0.0
            if lateral > 0.0:
                fay = -cn * qs * vb / lateral
                faz = -cn * qs * wb / lateral
            rx, ry, rz = s_cg - s_cp, -cg_y, -cg_z
            mx += ry * faz - rz * fay
            my += rz * fax - rx * faz
            mz += rx * fay - ry * fax
            if p.aero.pitch_damping != 0.0:
                ell = p.aero.reference_length_m
                c = p.aero.pitch_damping * qs * ell * ell / (2.0 * airspeed)
                my += c * wy
                mz += c * wz
            fbx += fax
            fby += fay
            fbz += faz

        if not self._kinematic:
            rc = self._racs.Eval(context)
            mx += float(rc[0])
            my += float(rc[1])
            mz += float(rc[2])
        if not self._kinematic:
            mx += float(self._roll.Eval(context)[0])

        inv_m = 1.0 / m
        fx, fy, fz = fbx * inv_m, fby * inv_m, fbz * inv_m
        fIx = r00 * fx + r01 * fy + r02 * fz
        fIy = r10 * fx + r11 * fy + r12 * fz
        fIz = r20 * fx + r21 * fy + r22 * fz
        xdot = [vx, vy, vz, gx + fIx, gy + fIy, gz + fIz]
        if self._kinematic:
            xdot += [0.0] * 7
        else:
            izz = iyy
            xdot += _quat_rate(q0, q1, q2, q3, wx, wy, wz)
            xdot += [
                (mx - (wy * izz * wz - wz * iyy * wy)) / ixx,
                (my - (wz * ixx * wx - wx * izz * wz)) / iyy,
                (mz - (wx * iyy * wy - wy * ixx * wx)) / izz,
            ]
        xdot += [-mdot, fx, fy, fz, wx, wy, wz, fIx, fIy, fIz]
        extras = None
        if full:
            lon_E = math.remainder(lon_I - (p.S0_rad + wE * t), 2.0 * math.pi)
            ve = (vx + wE * py, vy - wE * px, vz)
            extras = (h, lat, lon_E, airspeed, mach, qbar, alpha, alpha_p, alpha_y, thrust,
                      rho, math.sqrt(ve[0] ** 2 + ve[1] ** 2 + ve[2] ** 2))
        return xdot, (fx, fy, fz), (wx, wy, wz), (q0, q1, q2, q3), extras

    def _flight_at_rest(self, px, py, pz, t):
        lat, lon_I, h = geodetic_from_xyz(px, py, pz)
        T, pressure, rho, sound = self._p.atmosphere.at(h)
        lon_E = math.remainder(lon_I - (self._p.S0_rad + OMEGA_E_RAD_S * t), 2.0 * math.pi)
        return (h, lat, lon_E, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, rho, 0.0)

    def DoCalcTimeDerivatives(self, context, derivatives):  # noqa: N802 (Drake's name)
        xdot = self._evaluate(context, full=False)[0]
        derivatives.get_mutable_vector().SetFromVector(np.array(xdot))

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
            _, _, w, _, _ = self._evaluate(context, full=False)
            y[10:13] = w
        output.SetFromVector(y)

    def _calc_inertial(self, context, output):
        _, f, w, _, _ = self._evaluate(context, full=False)
        output.SetFromVector(np.array([f[0], f[1], f[2], w[0], w[1], w[2]]))

    def _calc_integrals(self, context, output):
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector()[14:23])

    def _calc_flight(self, context, output):
        extras = self._evaluate(context, full=True)[4]
        output.SetFromVector(np.array(extras))


def _quat_rate(q0, q1, q2, q3, wx, wy, wz) -> list[float]:
    """dq/dt = 1/2 q (x) (0, w_B) for q = q_IB (the paper's [E'] / E* kinematics, DESIGN §5)."""
    return [
        0.5 * (-q1 * wx - q2 * wy - q3 * wz),
        0.5 * (q0 * wx + q2 * wz - q3 * wy),
        0.5 * (q0 * wy + q3 * wx - q1 * wz),
        0.5 * (q0 * wz + q1 * wy - q2 * wx),
    ]
