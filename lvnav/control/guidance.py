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
from pydrake.systems.framework import LeafSystem

from lvnav import messages as msg
from lvnav.control.steering import (
    SteeringFrame,
    TerminalTarget,
    newton_step,
    params_from_direction,
    solve,
    thrust_direction,
)
from lvnav.control.upper_stage import InjectionPlan, UpperStage, plan_injection
from lvnav.control.vehicle_model import NominalVehicle
from lvnav.earth import gravitation
from lvnav.frames import (
    LaunchFrame,
    quat_conjugate,
    quat_from_rotation_vector,
    quat_multiply,
    quat_normalize,
    quat_to_rotmat,
    rotation_vector_from_quat,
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

    Timing: an unrestricted update at the guidance rate, offset by half an onboard tick from the
    autopilot's instants so that no two onboard events fall nearly but not exactly together
    (DESIGN section 10); the autopilot picks up each command at its next sample.

    Assumptions: the onboard sequencer knows the nominal staging times; the 3rd stage's burnout
    is detected when the navigated non-gravitational acceleration falls below 0.5 m/s^2 after
    the stage has burnt; the plan is solved within one guidance cycle.
    """

    def __init__(self, config: GuidanceConfig, targets: GuidanceTargets,
                 vehicle: NominalVehicle, programme: Programme, frame: LaunchFrame,
                 period_s: float, offset_s: float, *, upper_stage_ignition_delay_s: float,
                 max_slew_rate_rad_s: float):
        """
        Args:
            config: the guidance settings.
            targets: the terminal point and the target orbit.
            vehicle: the nominal vehicle (thrust, mass, staging times).
            programme: stage 1's attitude programme (and the nominal trajectory for
                ``trajectory``).
            frame: the launch frame L.
            period_s, offset_s: the guidance cycle and its first instant, s.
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
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, offset_s, self._update)

    # -- helpers -----------------------------------------------------------------------------

    def _thrust_acceleration(self, times: np.ndarray) -> np.ndarray:
        veh = self._veh
        i = np.clip((times / 0.1).astype(int), 0, len(veh.t_s) - 1)
        return veh.thrust_N[i] / veh.mass_kg[i]

    def _attitude_along(self, u_I: np.ndarray, q_prev: np.ndarray) -> np.ndarray:
        """q_LB with body X along u_I and body Z as close as possible to the previous command's
        (no roll manoeuvre)."""
        R_LI = self._R_IL.T
        x = R_LI @ u_I
        z_ref = quat_to_rotmat(quat_normalize(q_prev))[:, 2]
        z = z_ref - (z_ref @ x) * x
        if np.linalg.norm(z) < 1e-6:
            z = np.array([0.0, 0.0, 1.0]) - x[2] * x
        z /= np.linalg.norm(z)
        y = np.cross(z, x)
        return rotmat_to_quat(np.column_stack([x, y, z]))

    def _calc_plan(self, context, output):
        output.set_value(context.get_abstract_state(int(self._mem)).get_value().plan)

    # -- the cycle ---------------------------------------------------------------------------

    def _update(self, context, state):
        t = context.get_time()
        nav = self._nav.Eval(context)
        mem: _Memory = context.get_abstract_state(int(self._mem)).get_value()
        q_old = context.get_discrete_state(self._cmd).get_value()[0:4]
        throttle = 0.0
        if not nav.valid:
            return
        p_I = self._p_IL + self._R_IL @ nav.p_L
        v_I = self._R_IL @ nav.v_L
        # navigated non-gravitational acceleration (for burnout detection)
        accel = 0.0
        if mem.last_v_I is not None and t > mem.last_t_s:
            dv = (v_I - mem.last_v_I) / (t - mem.last_t_s)
            accel = float(np.linalg.norm(dv - gravitation(p_I, self._n_zonal)))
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
        if q_cmd @ q_old < 0.0:
            q_cmd = -q_cmd
        # shape the command: turn at most max_command_rate per cycle
        turn = rotation_vector_from_quat(quat_multiply(quat_conjugate(q_old), q_cmd))
        limit = self._max_command_rate_rad_s * self._period
        if np.linalg.norm(turn) > limit:
            turn *= limit / np.linalg.norm(turn)
            q_cmd = quat_multiply(q_old, quat_from_rotation_vector(turn))
        w = turn / self._period
        if mem.phase == Phase.INJECTION:
            w = np.zeros(3)
        state.get_mutable_discrete_state(self._cmd).SetFromVector(
            np.concatenate([q_cmd, w, [throttle, float(mem.phase)]]))
        state.get_mutable_discrete_state(self._engine).SetFromVector(np.array([throttle]))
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
            u = thrust_direction(params, mem.frame, t)[0]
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
