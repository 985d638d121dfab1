"""An open-loop attitude programme for the plant's kinematic mode (trajectory work).

Vertical rise, a pitch-over in the launch frame's X-Y plane, then zero angle of attack: the body
axis along the velocity relative to the rotating Earth in the atmosphere, blending to the
inertial velocity above it; the liquid upper stage burns on a fixed schedule.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import LeafSystem

from lvnav import messages as msg
from lvnav.earth import OMEGA_E_RAD_S
from lvnav.frames import (
    LaunchFrame,
    R_z,
    geodetic_from_xyz,
    quat_conjugate,
    quat_multiply,
    rotation_vector_from_quat,
    rotmat_from_pitch_yaw_roll,
    rotmat_to_quat,
)

_BLEND_LOW_M = 40e3  # below: Earth-relative velocity (zero angle of attack in still air)
_BLEND_HIGH_M = 80e3  # above: inertial velocity (prograde)


@dataclass
class OpenLoopProgram:
    """The open-loop attitude programme flown in the plant's kinematic mode (``open_loop`` in a
    scenario).

    Vertical rise, a pitch-over towards the launch azimuth, then zero angle of attack relative to
    the rotating Earth (a gravity turn); in vacuum the vehicle holds its Earth-relative velocity
    direction. The upper stage burns on the schedule given here.
    """

    vertical_rise_s: float = 5.0
    pitch_over_duration_s: float = 10.0
    pitch_over_angle_deg: float = 3.0  # tilt of the body axis from vertical at the end
    upper_stage_burns_s: list[list[float]] = field(default_factory=list)  # [start, duration]


class OpenLoopAttitudeProgram(LeafSystem):
    """Commands the attitude that the kinematic plant follows, and the upper stage's burns.

    .. pydrake_system::

        name: OpenLoopAttitudeProgram
        input_ports:
        - truth_state
        output_ports:
        - attitude_command
        - engine_command

    Ports:
        truth_state: ``TRUTH_STATE`` of the plant (position and velocity in I).
        attitude_command: ``ATTITUDE_COMMAND``: q_IB and the mean body rate over the last
            sample interval (the rotation vector between successive commands over the period).
        engine_command: ``ENGINE_COMMAND``: 1 inside a scheduled upper-stage burn, else 0.

    Discrete state at the guidance rate: the two outputs (no direct feedthrough, so the loop
    plant -> programme -> plant has no algebraic loop).

    Programme (:class:`OpenLoopProgram`):
        - before lift-off: vertical, fixed to the rotating Earth;
        - 0 <= t < vertical_rise_s: vertical, fixed in the launch frame L;
        - then for pitch_over_duration_s: pitch falls linearly from 90 deg by
          pitch_over_angle_deg in L's X-Y plane (towards the launch azimuth);
        - then: body X along the Earth-relative velocity below 40 km, along the inertial
          velocity above 80 km, blended linearly between; body Z kept in the plane of L's Z.

    Assumptions: this is a trajectory tool, not onboard guidance. It reads the truth state, and
    the wind is ignored (zero angle of attack is relative to the still atmosphere). It stands in
    for guidance until the closed-loop guidance of the later issue replaces it.
    """

    def __init__(self, program: OpenLoopProgram, frame: LaunchFrame, S0_rad: float,
                 period_s: float, start_time_s: float):
        super().__init__()
        self._program = program
        self._frame = frame
        self._S0 = S0_rad
        self._period = period_s
        self._R_LB_vertical = rotmat_from_pitch_yaw_roll(math.pi / 2, 0.0, 0.0)
        self._R_EB_vertical = frame.R_EL @ self._R_LB_vertical
        self._truth = self.DeclareVectorInputPort("truth_state", msg.TRUTH_STATE.size)
        q0 = self._command_attitude(start_time_s, None)
        att = self.DeclareDiscreteState(np.concatenate([q0, np.zeros(3)]))
        eng = self.DeclareDiscreteState(np.array([self._engine(start_time_s)]))
        self._att, self._eng = att, eng
        self.DeclareStateOutputPort("attitude_command", att)
        self.DeclareStateOutputPort("engine_command", eng)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, start_time_s, self._update)

    def _engine(self, t: float) -> float:
        for start, duration in self._program.upper_stage_burns_s:
            if start <= t < start + duration:
                return 1.0
        return 0.0

    def _command_attitude(self, t: float, truth) -> np.ndarray:
        prog = self._program
        f = self._frame
        if t < 0.0:
            S = self._S0 + OMEGA_E_RAD_S * t
            return rotmat_to_quat(R_z(S).T @ self._R_EB_vertical)
        t_rise = prog.vertical_rise_s
        t_kick = t_rise + prog.pitch_over_duration_s
        if t < t_kick or truth is None:
            s = min(max((t - t_rise) / prog.pitch_over_duration_s, 0.0), 1.0)
            pitch = math.pi / 2 - s * math.radians(prog.pitch_over_angle_deg)
            return rotmat_to_quat(f.R_IL @ rotmat_from_pitch_yaw_roll(pitch, 0.0, 0.0))
        p = truth[msg.TRUTH_STATE.p_IB_I]
        v = truth[msg.TRUTH_STATE.v_IB_I]
        v_rel = v - np.array([-OMEGA_E_RAD_S * p[1], OMEGA_E_RAD_S * p[0], 0.0])
        _, _, h = geodetic_from_xyz(float(p[0]), float(p[1]), float(p[2]))
        s = min(max((h - _BLEND_LOW_M) / (_BLEND_HIGH_M - _BLEND_LOW_M), 0.0), 1.0)
        x_axis = (1.0 - s) * v_rel / np.linalg.norm(v_rel) + s * v / np.linalg.norm(v)
        x_axis /= np.linalg.norm(x_axis)
        z_L = f.R_IL[:, 2]
        z_axis = z_L - (z_L @ x_axis) * x_axis
        z_axis /= np.linalg.norm(z_axis)
        y_axis = np.cross(z_axis, x_axis)
        return rotmat_to_quat(np.column_stack([x_axis, y_axis, z_axis]))

    def _update(self, context, discrete_state):
        t = context.get_time()
        truth = self._truth.Eval(context)
        q_old = context.get_discrete_state(self._att).get_value()[:4]
        q_new = self._command_attitude(t, truth)
        if q_new @ q_old < 0.0:
            q_new = -q_new
        w_B = rotation_vector_from_quat(quat_multiply(quat_conjugate(q_old), q_new)) / self._period
        discrete_state.get_mutable_vector(self._att).SetFromVector(np.concatenate([q_new, w_B]))
        discrete_state.get_mutable_vector(self._eng).SetFromVector(np.array([self._engine(t)]))

