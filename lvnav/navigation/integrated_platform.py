"""The integrated platform navigator: the GSP navigation algorithm with the GPS/INS filter in one
system (seed paper, section II, the integration schemes, for "an INS with a gyro-stabilized
platform" as well as a strapdown one).

:class:`IntegratedPlatformNavigator` runs the :class:`lvnav.navigation.platform.PlatformNavigator`
algorithm (the preprocessor at the platform's rate, the navigation equations once a cycle) on
accelerometer increments compensated by the filter's bias estimate, and closes the error-state
EKF of :mod:`lvnav.navigation.ekf` around it with the platform's error model (``platform=True``):
the attitude error is the platform's uncompensated drift angle, the gyro-bias states are its
drift *rate*, the accelerometer biases sit on the platform axes P (= L nominal). Everything else,
the schemes, the GPS inputs, the outputs and the state's bookkeeping, is the
:class:`lvnav.navigation.integrated.IntegratedNavigator`'s.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from lvnav import messages as msg
from lvnav.frames import (
    LaunchFrame,
    quat_conjugate,
    quat_from_rotation_vector,
    quat_multiply,
    quat_rotate,
    rotation_vector_from_quat,
)
from lvnav.models.grades import PlatformGrade
from lvnav.navigation import ekf
from lvnav.navigation.integrated import IntegratedNavigator
from lvnav.navigation.onboard_model import OnboardModel
from lvnav.navigation.platform import NAVIGATOR_STATE, PlatformNavigator

PlatformState = NAVIGATOR_STATE.typed()
_ZERO3 = (0.0, 0.0, 0.0)


class PlatformMechanization:
    """The GSP navigation algorithm (:class:`lvnav.navigation.platform.PlatformNavigator`) on one
    platform sample, on an integrated navigator's typed state.

    Its one state field ``gsp`` is the whole ``PlatformNavigator`` state (layout
    ``NAVIGATOR_STATE``). Per sample: dW_P - b_a h goes through the algorithm (preprocessor,
    Lambda, the navigation equations at its navigation period); the drift-rate estimate b_g
    turns the estimated drift angles on by b_g h (it joins the preprocessor's expected drift);
    the sample's dW_L (with Lambda at the sample's start) feeds the covariance step. A
    correction moves p, v (and the navigation cycle's start state, so the carried-forward
    solution moves by the same dp, dv) and turns Lambda = q(phi) (x) Lambda
    (R_LP_true = exp([phi x]) R_LP_est), from which the estimated drift angles and the
    attitude follow.
    """

    platform = True
    fields = (("gsp", NAVIGATOR_STATE.size, "mixed"),)

    def __init__(self, algorithm: PlatformNavigator):
        self.algorithm = algorithm  # the GSP algorithm only: never added to a diagram

    @staticmethod
    def mid_step_attitude(q0, q1):
        return None  # the accelerometers sit on the platform, P = L nominal

    def initialize(self, st, t0_s, p0_L, v0_L):
        st.gsp = self.algorithm.initial_state()

    def step(self, st, u, t, t_last, h):
        gsp = PlatformState(st.gsp.copy())
        b_g = st.b_g_B
        dW_P, _ = ekf.compensate_increments(u[:3], _ZERO3, st.b_a_B, _ZERO3, h)
        dW_L = quat_rotate(gsp.Lambda, dW_P)  # with Lambda at the sample's start
        gsp = PlatformState(self.algorithm.advance(gsp.vector, t,
                                                   np.concatenate([dW_P, u[3:6]])))
        if b_g.any():  # the estimated drift rate joins the preprocessor's expected drift
            lam = gsp.Lambda
            eps = gsp.eps_hat + b_g * h
            lam_new = quat_from_rotation_vector(eps)
            turn = quat_multiply(lam_new, quat_conjugate(lam))
            gsp.eps_hat = eps
            gsp.Lambda = lam_new
            gsp.q_LB = quat_multiply(turn, gsp.q_LB)
        self._publish(st, gsp)
        return (float(dW_L[0]), float(dW_L[1]), float(dW_L[2]))

    def correct(self, st, dp_L, dv_L, phi_L):
        gsp = PlatformState(st.gsp.copy())
        tau = gsp.t - gsp.t_cycle  # the cycle's start state moves so that p(t) moves by dp
        gsp.p_L += dp_L
        gsp.v_L += dv_L
        gsp.p_cycle_L += dp_L - dv_L * tau
        gsp.v_cycle_L += dv_L
        if np.any(phi_L):
            lam = ekf.correct_attitude(gsp.Lambda, phi_L)
            gsp.Lambda = lam
            gsp.eps_hat = rotation_vector_from_quat(lam)
            gsp.q_LB = ekf.correct_attitude(gsp.q_LB, phi_L)
        self._publish(st, gsp)

    @staticmethod
    def _publish(st, gsp):
        st.gsp = gsp.vector
        st.p_L = gsp.p_L
        st.v_L = gsp.v_L
        st.q_LB = gsp.q_LB
        st.w_IB_B = gsp.w_IB_B


def g_dependent_drift_psd(grade: PlatformGrade, acceleration_g: float = 3.0,
                          burn_s: float = 100.0) -> float:
    """A random-walk PSD ((rad/s)^2 / s) for the platform drift-rate states that covers the
    uncompensated g-dependent drift: the random parts of the acceleration and unbalance drift
    coefficients (rad/s per g) times a typical thrust acceleration (``acceleration_g``, in g),
    reached over one burn (``burn_s``): sigma^2 a^2 / T. The filter has no state for the
    coefficients themselves; this lets its drift-rate estimate follow the thrust."""
    sigma = math.hypot(grade.acceleration_drift_sigma_si, grade.unbalance_drift_sigma_si)
    return (sigma * acceleration_g) ** 2 / burn_s


class IntegratedPlatformNavigator(IntegratedNavigator):
    """GSP navigation with GPS/INS integration (uncoupled, loose, aggressive, tight).

    .. pydrake_system::

        name: IntegratedPlatformNavigator
        input_ports:
        - platform_measurement
        - gps_observables
        - gps_solution
        output_ports:
        - nav_solution
        - filter_status

    Ports (contracts in :mod:`lvnav.messages`):
        platform_measurement: ``PLATFORM_MEASUREMENT`` (6): the GyroStabilizedPlatform's last
            sample, dW_P (m/s, platform axes) and the gimbal angles (rad).
        gps_observables, gps_solution, nav_solution, filter_status: as for
            :class:`lvnav.navigation.integrated.IntegratedStrapdownNavigator`; nav_solution's
            ``source`` is the scheme's name and its attitude is Lambda (x) q_PB(gimbal angles).

    Per platform sample (the platform's period and offset, each sample once): dW_P - b_a h goes
    through the PlatformNavigator's algorithm (preprocessor, Lambda, the navigation equations
    at its ``navigation_period_s``); the drift-rate estimate b_g turns the estimated drift
    angles on by b_g h (it joins the preprocessor's expected drift); the sample's dW_L feeds the
    covariance step. At a GPS epoch the measurement update of the scheme, then the correction:
    p, v (and the navigation cycle's start state, so the carried-forward solution moves by the
    same dp, dv), and Lambda = q(phi) (x) Lambda (R_LP_true = exp([phi x]) R_LP_est), from which
    the estimated drift angles and the attitude follow.

    Error model (:mod:`lvnav.navigation.ekf`, ``platform=True``): the accelerometers' VRW; the
    accelerometer bias and the drift rate as random constants, the drift rate wandering with
    ``drift_rate_psd`` (default :func:`g_dependent_drift_psd`); the accelerometer block's gain
    and misalignment errors through the specific-force-dependent velocity noise; initial
    attitude sigmas from the grade's alignment errors R_HB (horizon about X, azimuth about Y,
    vertical about Z of L).

    Assumptions and limitations: those of the PlatformNavigator (no compensation of R_HB, R_a,
    gains, biases or dead band by the algorithm itself) and of the filter (no state for the
    g-dependent drift coefficients, the gimbal-angle errors or the dead band); the navigation
    equations' 1 Hz cycle and the GPS epochs are best aligned (the same start and period), so a
    correction meets the solution at a cycle's end; no lever arm.

    Paper: section II (the integration schemes) with the GSP algorithm of section III.
    """

    def __init__(self, onboard: OnboardModel, frame: LaunchFrame, scheme: str,
                 grade: PlatformGrade, p0_L, v0_L, t0_s: float, period_s: float = 0.02,
                 offset_s: float | None = None, gps_period_s: float = 1.0, *,
                 navigation_period_s: float = 1.0, sigma_p0_m: float = 10.0,
                 sigma_v0_m_s: float = 0.1, P0=None, drift_rate_psd: float | None = None,
                 clock_allan=ekf.TCXO_ALLAN, **options):
        """
        Args:
            onboard: the onboard model (gravity g(X) and frame transforms).
            frame: the launch frame L.
            scheme: one of ``lvnav.navigation.integrated.SCHEMES``.
            grade: the platform's grade: the algorithm's expected drift, the filter's noise
                and initial sigmas.
            p0_L, v0_L: position (m) and inertial velocity (m/s) in L at t0_s.
            t0_s: the start time, s from lift-off (the platform's first latch).
            period_s, offset_s: the platform's sample period and first instant, s.
            gps_period_s: the GPS epoch period, s.
            navigation_period_s: the navigation equations' step (1 s, the paper's).
            sigma_p0_m, sigma_v0_m_s: initial 1-sigma of the position (m) and velocity (m/s)
                errors per axis; ignored with P0.
            P0: an initial covariance of the 15 INS error states, or of the whole state.
            drift_rate_psd: the drift-rate random walk, (rad/s)^2 / s; default
                :func:`g_dependent_drift_psd`.
            clock_allan: (h0, h_-2) of the receiver's oscillator (tight).
            options: the filter's options (:class:`IntegratedNavigator`).
        """
        gsp = PlatformNavigator(onboard, grade, p0_L, v0_L, t0_s, period_s, offset_s,
                                navigation_period_s)
        self._grade = grade
        if P0 is None:
            sb_a, sb_d = ekf.platform_bias_sigmas(grade)
            phi0 = (grade.alignment_horizon_sigma_si, grade.alignment_azimuth_sigma_si,
                    grade.alignment_vertical_sigma_si)
            P0 = ekf.initial_covariance(sigma_p0_m, sigma_v0_m_s, phi0, sb_a, sb_d)
        psd = g_dependent_drift_psd(grade) if drift_rate_psd is None else drift_rate_psd
        noise = dataclasses.replace(
            ekf.ProcessNoise.from_platform_grade(grade, psd, clock=clock_allan),
            accel_gain_sigma=math.hypot(grade.accelerometer_scale_factor_si,
                                        math.sqrt(2.0) * grade.accelerometer_misalignment_si))
        x0 = PlatformState(gsp.initial_state())
        super().__init__(onboard, frame, scheme, PlatformMechanization(gsp), noise, P0, p0_L,
                         v0_L, x0.q_LB, t0_s, period_s, offset_s, gps_period_s,
                         ins_input=("platform_measurement", msg.PLATFORM_MEASUREMENT.size),
                         **options)

    @property
    def grade(self) -> PlatformGrade:
        return self._grade


__all__ = ["IntegratedPlatformNavigator", "PlatformMechanization", "g_dependent_drift_psd"]
