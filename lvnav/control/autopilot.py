"""Attitude stabilization: TVC for pitch and yaw of the solid stages, RACS for roll and for the
whole attitude during coasts and the 4th stage (paper, Conclusion 1.7)."""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from lvnav import messages as msg
from lvnav.control.vehicle_model import NominalVehicle
from lvnav.earth import OMEGA_E_RAD_S
from lvnav.frames import LaunchFrame, geodetic_from_xyz, quat_conjugate, quat_multiply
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


def attitude_error(q_LB_cmd: np.ndarray, q_LB: np.ndarray) -> np.ndarray:
    """Rotation vector (rad, in B) that takes the commanded body axes to the actual ones."""
    q = quat_multiply(quat_conjugate(q_LB_cmd), q_LB)
    if q[0] < 0.0:
        q = -q
    s = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if s < 1e-12:
        return 2.0 * q[1:4]
    return (2.0 * math.atan2(s, q[0]) / s) * q[1:4]


def desired_acceleration(theta: np.ndarray, w_err: np.ndarray, wn: float, zeta: float,
                         stiffness_extra: float = 0.0, max_rate: float = math.inf) -> np.ndarray:
    """Angular acceleration (rad/s^2) of a PD attitude loop, written as a rate loop around a
    rate command ``w_des = -(wn^2 + k) / (2 zeta wn) theta`` (limited to ``max_rate``), so that
    small errors give the second-order response (wn, zeta) and large ones a rate-limited slew.
    ``stiffness_extra`` adds stiffness that cancels an aerodynamic instability."""
    kd = 2.0 * zeta * wn
    w_des = -((wn * wn + stiffness_extra) / kd) * theta
    if max_rate < math.inf:
        n = np.linalg.norm(w_des)
        if n > max_rate:
            w_des *= max_rate / n
    return -kd * (w_err - w_des)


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

    Outputs are discrete states (no feedthrough), one sample of computation delay.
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

    def _dynamic_pressure_mach(self, nav) -> tuple[float, float]:
        p_I = self._p_IL + self._R_IL @ nav.p_L
        v_I = self._R_IL @ nav.v_L
        _, _, h = geodetic_from_xyz(float(p_I[0]), float(p_I[1]), float(p_I[2]))
        if h > self._veh.aero.ceiling_m:
            return 0.0, 0.0
        v_rel = v_I - OMEGA_E_RAD_S * np.array([-p_I[1], p_I[0], 0.0])
        _, _, rho, a = self._atm.at(h)
        speed = float(np.linalg.norm(v_rel))
        return 0.5 * rho * speed * speed, speed / a

    def _update(self, context, state):
        t = context.get_time()
        nav = self._nav.Eval(context)
        tvc, roll, racs = np.zeros(2), np.zeros(1), np.zeros(3)
        integral = context.get_discrete_state(self._integral).get_value().copy()
        if nav.valid:
            cmd = self._cmd.Eval(context)
            theta = attitude_error(cmd[0:4], nav.q_LB)
            w_err = nav.w_IB_B - cmd[4:7]
            g = self._g
            veh = self._veh
            thrust = veh.thrust_at(t) if t >= 0.0 else 0.0
            # the nozzle steers while its stage delivers at least a tenth of its peak thrust;
            # in the tail-off and the coasts the RACS holds the attitude
            if thrust > 0.1 * veh.peak_thrust(t) and t < veh.t_s[-1]:
                i = veh.index(t)
                k = int(veh.stage[i])
                wn = g.tvc_natural_frequency_rad_s[min(k, len(g.tvc_natural_frequency_rad_s)) - 1]
                qbar, mach = self._dynamic_pressure_mach(nav)
                unstable = max(qbar * veh.aero_instability(t, mach), 0.0) if qbar > 0 else 0.0
                alpha = desired_acceleration(theta, w_err, wn, g.tvc_damping, unstable)
                effectiveness = thrust * veh.arm_m[i] / veh.Iyy[i]
                tvc[0] = alpha[2] / effectiveness
                tvc[1] = alpha[1] / effectiveness
                a_roll = desired_acceleration(theta, w_err, g.racs_natural_frequency_rad_s,
                                              g.racs_damping)[0]
                roll[0] = np.clip(veh.Ixx[i] * a_roll, -g.racs_max_torque_N_m,
                                  g.racs_max_torque_N_m)
            elif t >= 0.0:
                if t < veh.t_s[-1]:
                    i = veh.index(t)
                    ixx, iyy = veh.Ixx[i], veh.Iyy[i]
                else:
                    ixx, iyy = self._ixx_top, self._iyy_top
                alpha = desired_acceleration(theta, w_err, g.racs_natural_frequency_rad_s,
                                             g.racs_damping, max_rate=self._racs_max_rate_rad_s)
                if cmd[msg.GUIDANCE_COMMAND.index("throttle")] > 0.5:
                    # the upper stage burns: integral action removes the steady pointing error
                    # that the thrust line's misalignment and offset torque would leave
                    integral = integral + theta * self._period
                    wn = g.racs_natural_frequency_rad_s
                    alpha = alpha - 0.3 * wn**3 * integral
                else:
                    integral = np.zeros(3)
                racs = np.clip(np.array([ixx, iyy, iyy]) * alpha, -g.racs_max_torque_N_m,
                               g.racs_max_torque_N_m)
        state.get_mutable_vector(self._integral).SetFromVector(integral)
        state.get_mutable_vector(self._tvc).SetFromVector(tvc)
        state.get_mutable_vector(self._roll).SetFromVector(roll)
        state.get_mutable_vector(self._racs).SetFromVector(racs)
