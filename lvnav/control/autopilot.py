"""Attitude stabilization: TVC for pitch and yaw of the solid stages, RACS for roll and for the
whole attitude during coasts and the 4th stage (paper, Conclusion 1.7)."""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from lvnav import messages as msg
from lvnav.control.vehicle_model import NominalVehicle
from lvnav.earth import A_M, OMEGA_E_RAD_S
from lvnav.frames import LaunchFrame, geodetic_from_xyz, quat_multiply_xyz
from lvnav.models.standard_atmosphere import default_table


@dataclass
class AutopilotConfig:
    """The autopilot's design (``autopilot`` in a scenario): natural frequency and damping of
    each channel's attitude loop, the RACS's limits, and the TVC servo's lag.

    ``tvc_time_constant_s`` is the actuator's (:class:`lvnav.control.tvc.TvcActuator`), kept in
    this section where the scenario files have always given it.
    """

    # per solid stage, bottom to top
    tvc_natural_frequency_rad_s: list[float] = field(default_factory=lambda: [2.0, 2.5, 2.5])
    tvc_damping: float = 0.7
    racs_natural_frequency_rad_s: float = 0.6
    racs_damping: float = 0.8
    racs_max_torque_N_m: float = 300.0
    racs_max_rate_deg_s: float = 3.0  # slew-rate limit of RACS manoeuvres
    tvc_time_constant_s: float = 0.03  # the nozzle servo's first-order lag


def attitude_error(q_LB_cmd, q_LB) -> tuple[float, float, float]:
    """Rotation vector (rad, in B) that takes the commanded body axes to the actual ones.

    On 4-sequences of floats (scalar first), in plain float arithmetic (the per-sample hot
    path, DESIGN section 11): ``2 atan2(s, e0) / s (e1, e2, e3)`` of the error quaternion
    ``e = conj(q_cmd) (x) q`` taken with e0 >= 0 (the short way), s = |(e1, e2, e3)|.
    """
    c0, c1, c2, c3 = q_LB_cmd
    e0, e1, e2, e3 = quat_multiply_xyz((c0, -c1, -c2, -c3), q_LB)
    if e0 < 0.0:
        e0, e1, e2, e3 = -e0, -e1, -e2, -e3
    s = math.sqrt(e1 * e1 + e2 * e2 + e3 * e3)
    if s < 1e-12:
        return 2.0 * e1, 2.0 * e2, 2.0 * e3
    k = 2.0 * math.atan2(s, e0) / s
    return k * e1, k * e2, k * e3


def desired_acceleration(theta, w_err, wn: float, zeta: float, stiffness_extra: float = 0.0,
                         max_rate: float = math.inf) -> tuple[float, float, float]:
    """Angular acceleration (rad/s^2) of a PD attitude loop, written as a rate loop around a
    rate command ``w_des = -(wn^2 + k) / (2 zeta wn) theta`` (limited to ``max_rate``), so that
    small errors give the second-order response (wn, zeta) and large ones a rate-limited slew.
    ``stiffness_extra`` adds stiffness that cancels an aerodynamic instability.

    ``theta`` (rad) and ``w_err`` (rad/s) are 3-sequences of floats; plain float arithmetic.
    """
    kd = 2.0 * zeta * wn
    c = -((wn * wn + stiffness_extra) / kd)
    w0, w1, w2 = c * theta[0], c * theta[1], c * theta[2]
    if max_rate < math.inf:
        n = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        if n > max_rate:
            f = max_rate / n
            w0, w1, w2 = w0 * f, w1 * f, w2 * f
    m = -kd
    return m * (w_err[0] - w0), m * (w_err[1] - w1), m * (w_err[2] - w2)


def _clip(x: float, limit: float) -> float:
    """``x`` limited to [-limit, limit]."""
    if x < -limit:
        return -limit
    if x > limit:
        return limit
    return x


class Autopilot(LeafSystem):
    """Attitude autopilot at the autopilot rate.

    .. pydrake_system::

        name: Autopilot
        input_ports:
        - guidance_command
        - nav_solution
        output_ports:
        - tvc_command
        - roll_torque
        - racs_torque

    Ports:
        guidance_command: ``GUIDANCE_COMMAND`` (q_LB to hold, feed-forward rate).
        nav_solution: ``NavSolution`` (attitude, body rate, position and velocity).
        tvc_command: ``TVC_DEFLECTION`` commanded to the actuator, rad.
        roll_torque: ``ROLL_TORQUE`` of the RACS while a solid stage burns, N m.
        racs_torque: ``ATTITUDE_TORQUE`` of the RACS on three axes when no solid burns, N m.

    Control law (each channel a PD loop, gains scheduled):
        while a solid stage burns, pitch (about Z_B) and yaw (about Y_B) by the nozzle:
        ``delta = I_yy alpha_des / (F l)`` with the nominal thrust F, moment arm l and inertia
        at this time, and ``alpha_des`` of :func:`desired_acceleration` with the stage's natural
        frequency; the stiffness is raised by the estimated aerodynamic instability
        ``q S C_N_alpha (s_cg - s_cp) / I_yy`` (dynamic pressure and Mach from the navigated
        state and the nominal atmosphere, no wind), the gain schedule on dynamic pressure;
        roll by the RACS torque ``I_xx alpha_des``, limited; otherwise all three axes by the
        RACS, rate-limited slews, torque limited per axis, with integral action (gain
        ``0.3 wn^3``) while the upper stage burns, so that the thrust line's misalignment torque
        leaves no steady pointing error.

    Outputs are discrete states (no feedthrough), one sample of computation delay. The
    per-sample arithmetic is plain floats (DESIGN section 11), in the order of the numpy form
    it replaced (the same bits); the four state groups stay apart, so that the outputs remain
    state output ports (a calc that copies a slice of one merged group costs more per sample
    than the three writes it saves).
    """

    def __init__(self, config: AutopilotConfig, vehicle: NominalVehicle, frame: LaunchFrame,
                 period_s: float, start_time_s: float):
        super().__init__()
        self._g = config
        self._racs_max_rate_rad_s = math.radians(config.racs_max_rate_deg_s)
        self._veh = vehicle
        self._R_IL = np.array(frame.R_IL)
        self._p_IL = np.array(frame.p_IL_I)
        self._atm = default_table()
        stack = vehicle.stack
        top = stack.n_stages
        _, _, self._ixx_top, self._iyy_top = stack.properties(
            top, False, stack.full_mass(top, False))
        self._throttle = msg.GUIDANCE_COMMAND.index("throttle")
        # the schedules as floats, read per sample; each solid burn with its peak thrust
        self._t_end = float(vehicle.t_s[-1])
        self._stage = vehicle.stage.tolist()
        self._arm = vehicle.arm_m.tolist()
        self._ixx = vehicle.Ixx.tolist()
        self._iyy = vehicle.Iyy.tolist()
        self._burns = [(st.ignition_s, st.burnout_s, motor, max(motor.vacuum_thrust_N))
                       for st, motor in zip(vehicle.timeline.solid_stages, vehicle.motors,
                                            strict=True)]
        self._ceiling_m = vehicle.aero.ceiling_m
        self._cmd = self.DeclareVectorInputPort("guidance_command", msg.GUIDANCE_COMMAND.size)
        self._nav = self.DeclareAbstractInputPort("nav_solution",
                                                  AbstractValue.Make(msg.NAV_INVALID))
        self._tvc = self.DeclareDiscreteState(2)
        self._roll = self.DeclareDiscreteState(1)
        self._racs = self.DeclareDiscreteState(3)
        self._integral = self.DeclareDiscreteState(3)  # attitude error integral (rad s)
        self._period = period_s
        self.DeclareStateOutputPort("tvc_command", self._tvc)
        self.DeclareStateOutputPort("roll_torque", self._roll)
        self.DeclareStateOutputPort("racs_torque", self._racs)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, start_time_s, self._update)

    def _thrust_and_peak(self, t: float) -> tuple[float, float]:
        """The nominal vacuum thrust (N) at ``t`` and the peak of the solid stage burning
        (``NominalVehicle.thrust_at`` and ``peak_thrust`` in one pass; 0, 0 if none)."""
        for ignition, burnout, motor, peak in self._burns:
            if ignition <= t <= burnout:
                return motor.vacuum_thrust(t - ignition), peak
        return 0.0, 0.0

    def _dynamic_pressure_mach(self, nav) -> tuple[float, float]:
        # the two matrix products stay numpy's: its 3x3 product rounds in an order (fused
        # multiply-adds) that plain float sums do not reproduce
        x, y, z = (self._p_IL + self._R_IL @ nav.p_L).tolist()
        # the geodetic height is at least r - a: well above the ceiling, skip the geodetic
        if math.sqrt(x * x + y * y + z * z) - A_M > self._ceiling_m + 1.0:
            return 0.0, 0.0
        _, _, h = geodetic_from_xyz(x, y, z)
        if h > self._ceiling_m:
            return 0.0, 0.0
        v0, v1, v2 = (self._R_IL @ nav.v_L).tolist()
        v0 = v0 - OMEGA_E_RAD_S * -y
        v1 = v1 - OMEGA_E_RAD_S * x
        v2 = v2 - OMEGA_E_RAD_S * 0.0
        _, _, rho, a = self._atm.at(h)
        speed = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        return 0.5 * rho * speed * speed, speed / a

    def _update(self, context, state):
        t = context.get_time()
        nav = self._nav.Eval(context)
        tvc, roll, racs = (0.0, 0.0), 0.0, (0.0, 0.0, 0.0)
        integral = None  # unchanged: Drake hands the update the current values to start from
        if nav.valid:
            cmd = self._cmd.Eval(context).tolist()
            theta = attitude_error(cmd[0:4], nav.q_LB.tolist())
            w0, w1, w2 = nav.w_IB_B.tolist()
            w_err = (w0 - cmd[4], w1 - cmd[5], w2 - cmd[6])
            g = self._g
            veh = self._veh
            thrust, peak = self._thrust_and_peak(t)
            if t < 0.0:
                thrust = 0.0
            # the nozzle steers while its stage delivers at least a tenth of its peak thrust;
            # in the tail-off and the coasts the RACS holds the attitude
            if thrust > 0.1 * peak and t < self._t_end:
                i = veh.index(t)
                k = self._stage[i]
                wn = g.tvc_natural_frequency_rad_s[min(k, len(g.tvc_natural_frequency_rad_s)) - 1]
                qbar, mach = self._dynamic_pressure_mach(nav)
                unstable = max(qbar * veh.aero_instability(t, mach), 0.0) if qbar > 0 else 0.0
                _, alpha_y, alpha_z = desired_acceleration(theta, w_err, wn, g.tvc_damping,
                                                           unstable)
                effectiveness = thrust * self._arm[i] / self._iyy[i]
                tvc = (alpha_z / effectiveness, alpha_y / effectiveness)
                a_roll = desired_acceleration(theta, w_err, g.racs_natural_frequency_rad_s,
                                              g.racs_damping)[0]
                roll = _clip(self._ixx[i] * a_roll, g.racs_max_torque_N_m)
            elif t >= 0.0:
                if t < self._t_end:
                    i = veh.index(t)
                    ixx, iyy = self._ixx[i], self._iyy[i]
                else:
                    ixx, iyy = float(self._ixx_top), float(self._iyy_top)
                a0, a1, a2 = desired_acceleration(theta, w_err, g.racs_natural_frequency_rad_s,
                                                  g.racs_damping,
                                                  max_rate=self._racs_max_rate_rad_s)
                if cmd[self._throttle] > 0.5:
                    # the upper stage burns: integral action removes the steady pointing error
                    # that the thrust line's misalignment and offset torque would leave
                    i0, i1, i2 = context.get_discrete_state(self._integral).get_value().tolist()
                    dt = self._period
                    integral = (i0 + theta[0] * dt, i1 + theta[1] * dt, i2 + theta[2] * dt)
                    wn = g.racs_natural_frequency_rad_s
                    ki = 0.3 * wn**3
                    a0 = a0 - ki * integral[0]
                    a1 = a1 - ki * integral[1]
                    a2 = a2 - ki * integral[2]
                else:
                    integral = (0.0, 0.0, 0.0)
                limit = g.racs_max_torque_N_m
                racs = (_clip(ixx * a0, limit), _clip(iyy * a1, limit), _clip(iyy * a2, limit))
        if integral is not None:
            state.set_value(self._integral, integral)
        state.set_value(self._tvc, tvc)
        state.set_value(self._roll, (roll,))
        state.set_value(self._racs, racs)
