"""Error-state extended Kalman filter for GPS/INS integration in the launch frame L (seed paper,
section II: the uncoupled, loosely and tightly coupled schemes).

Plain numpy functions, no Drake: the error-state maths. The filter the diagram flies,
:class:`lvnav.navigation.integration_filter.IntegrationFilter`, is built from them.

State (the *error state*, every component defined as truth minus estimate):

    index   symbol      unit    frame   meaning
    0:3     dp_L        m       L       p_true - p_ins
    3:6     dv_L        m/s     L       v_true - v_ins (inertial velocity)
    6:9     phi_L       rad     L       attitude error: R_LB_true = exp([phi x]) R_LB_ins
                                        ~ (I + [phi x]) R_LB_ins
    9:12    db_a        m/s^2   B (P)   b_a_true - b_a_est: accelerometer bias, sensor axes
    12:15   db_g        rad/s   B (P)   b_g_true - b_g_est: gyro bias (platform: drift rate)
    15      c dt_r      m       -       receiver clock bias (receiver time - GPS time), times c
    16      c ddt_r     m/s     -       its rate, times c

The two clock states exist only with ``clock_states=True`` (17 states, needed by the tight
scheme). The clock states are whole states, not errors: nothing in the INS carries a clock, so
they are never fed back; the filter propagates them with its own transition matrix.

Sensor model behind the signs: an accelerometer reads f_meas = f_true + b_a + w_a, a gyro
w_meas = w_true + b_g + w_g (:mod:`lvnav.sensors.inertial_errors`, eq. (1), (2) of the paper);
the INS integrates the compensated values f_meas - b_a_est, w_meas - b_g_est. With the errors
above, the continuous error dynamics of the inertial-frame mechanization (dv_L = R_LB dv_B,
dV = dW + g dt, dX = V dt; :mod:`lvnav.navigation.strapdown`) are

    d(dp)/dt  = dv
    d(dv)/dt  = G(r) dp - [f_L x] phi - R_LB db_a - R_LB w_a
    d(phi)/dt = -R_LB db_g - R_LB w_g
    d(db)/dt  = -db / T + w_b       (T = inf: random constant plus random walk)
    d(c dt)/dt = c ddt + w_f,   d(c ddt)/dt = w_g,clock

with f_L = R_LB f_B the specific force in L and G(r) = GM / r^3 (3 r r^T / r^2 - I) the gradient
of the central field at the geocentric position r (expressed in L; J2 is 1e-3 of it and is
neglected). L is inertial: no transport-rate or Coriolis term.

The gyro-stabilized platform (``platform=True``, :mod:`lvnav.navigation.platform`): phi is the
uncompensated platform drift angle (R_LP_true = exp([phi x]) R_LP_est, the drift angles eps of
the platform model minus the preprocessor's eps_hat), db_g is the uncompensated platform drift
*rate* (the platform turns at +db_g, so d(phi)/dt = +db_g) and db_a the accelerometer bias in
the platform axes; the accelerometers sit on P = L nominal, so both maps are the identity:
d(dv)/dt = ... - db_a, d(phi)/dt = +db_g. (A platform gyro bias b turns the platform by -b
through its servo loop: the drift rate is the negative of the gyro bias, hence the sign change
against the strapdown's -R_LB.)

Not modelled as core states: the scale-factor, misalignment and g-sensitivity errors of the
grades (the accelerometers' gain errors add to the velocity noise through the specific force:
``ProcessNoise.accel_gain_sigma``; the strapdown navigator adds the gyros' g-sensitivity to the
thrust axis as three augmented states, :func:`propagate_augmented`'s ``coupling``), the lever
arm of the antenna, J2 in G.

Discretization over a step dt (:func:`discretize`): Phi = I + F dt + F^2 dt^2 / 2 (error
O(dt^3)) and the Taylor expansion of the Van Loan integral Q = int_0^dt Phi(s) Qc Phi(s)^T ds to
third order, Q = Qc dt + (F Qc + Qc F^T) dt^2 / 2 + (F^2 Qc + 2 F Qc F^T + Qc F^T^2) dt^3 / 6
(the dt^3 term is the leading term of the position block; ``order=1`` gives the first-order
Q = G Qc G^T dt; :func:`van_loan` the exact pair, by expm, for reference). Qc is diagonal in
the error state because the grades' noises are alike on every axis: R_LB (s^2 I) R_LB^T = s^2 I.

Measurement updates (Joseph form, chi-square gating):

- loose: the GPS position and velocity in L against the INS's; one 6-dof block gate (a fix is
  accepted or rejected whole);
- tight: pseudoranges and pseudorange rates per satellite, each gated as a scalar against its
  *a priori* innovation variance (so the order of the satellites does not matter and one bad
  range does not reject its satellite's rate), then the accepted ones processed as one block;
- uncoupled: :func:`reset_uncoupled` replaces the INS position and velocity by the GPS's.

Closed loop (:func:`feedback`): the estimated errors correct the INS solution and the error
state returns to zero (the covariance is kept: the reset Jacobian I - [phi/2 x] of the attitude
is neglected, phi being small). The bias estimates accumulate; the caller compensates the IMU
increments with them (:func:`compensate_increments`) before the navigator integrates them.
With ``feed_biases=False`` the INS runs on raw increments and the bias states estimate the whole
biases, never reset.

Rate: one :func:`propagate` costs about 20 us (15 or 17 states, numpy). Propagating at the IMU's
100 Hz is affordable; to lighten it, propagate every N samples over dt = N h with the step's
mean specific force f_L = (sum of dv_L) / dt and the attitude at the step's midpoint: F varies
slowly against 1 s (except at staging, where a step should end), and Phi's second order keeps
the error small up to dt of the order of 1 s.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from lvnav.earth import GM_M3_S2
from lvnav.frames import LaunchFrame, quat_from_rotation_vector, quat_multiply
from lvnav.models.gnss.constants import OMEGA_DOT_E
from lvnav.models.grades import AccelerometerGrade, GyroGrade, PlatformGrade
from lvnav.navigation.gps_pvt import line_of_sight

SPEED_OF_LIGHT_M_S = 2.99792458e8
"""The speed of light, m/s (IS-GPS-200)."""

DP = slice(0, 3)
DV = slice(3, 6)
PHI = slice(6, 9)
BA = slice(9, 12)
BG = slice(12, 15)
CLOCK = 15
CLOCK_DRIFT = 16
N_INS = 15
"""Error states of the INS alone: dp, dv, phi, db_a, db_g."""
N_TIGHT = 17
"""With the receiver clock bias and drift (the tight scheme)."""

_I3 = np.eye(3)
_DIAG = {name: (np.arange(s.start, s.stop), np.arange(s.start, s.stop))
         for name, s in (("ba", BA), ("bg", BG))}

# --- process noise ----------------------------------------------------------------------


@dataclass(frozen=True)
class ProcessNoise:
    """Spectral densities of the filter's process noise, SI, and the bias model.

    Attributes:
        accel_white: accelerometer white noise (VRW), m/s/sqrt(s); PSD accel_white^2,
            (m/s^2)^2 s, on each axis of dv.
        gyro_white: gyro white noise (ARW), rad/sqrt(s); PSD on each axis of phi.
        accel_bias_psd: PSD of the noise driving db_a, (m/s^2)^2 / s.
        gyro_bias_psd: PSD of the noise driving db_g, (rad/s)^2 / s.
        accel_bias_time_s, gyro_bias_time_s: correlation times T of the first-order
            Gauss-Markov bias states, s; ``math.inf`` (default): random constant plus random walk.
        clock_bias_psd: PSD of the white frequency noise w_f of c dt_r, m^2 / s (c^2 h0 / 2).
        clock_drift_psd: PSD of the random-walk frequency noise of c ddt_r, m^2 / s^3
            (c^2 2 pi^2 h_-2).
        accel_gain_sigma: the accelerometers' scale-factor and misalignment errors, which the
            state does not carry, as one relative 1-sigma (sqrt(sf^2 + 2 mis^2)): they add
            (accel_gain_sigma |f|)^2 accel_gain_time_s to the PSD of dv, a constant error
            of that size over accel_gain_time_s (the GPS period: the time it goes unseen).
        accel_gain_time_s: see accel_gain_sigma, s.
    """

    accel_white: float
    gyro_white: float
    accel_bias_psd: float = 0.0
    gyro_bias_psd: float = 0.0
    accel_bias_time_s: float = math.inf
    gyro_bias_time_s: float = math.inf
    clock_bias_psd: float = 0.0
    clock_drift_psd: float = 0.0
    accel_gain_sigma: float = 0.0
    accel_gain_time_s: float = 1.0

    @classmethod
    def from_grades(cls, accel: AccelerometerGrade, gyro: GyroGrade,
                    bias_model: str = "random_constant", clock=None) -> ProcessNoise:
        """The process noise of a strapdown IMU of these grades.

        White noises: the VRW and ARW. Correlated term (sigma, T of the grade):

        - ``bias_model="random_constant"``: the bias states are random constants driven by a
          random walk of PSD 2 sigma^2 / T, the Markov process's own growth for times short
          against T (its variance 2 sigma^2 (1 - exp(-t / T)) <= 2 sigma^2 t / T, so the model
          is conservative over longer times);
        - ``bias_model="gauss_markov"``: first-order Gauss-Markov states with the grade's T and
          the driving PSD 2 sigma^2 / T (stationary variance sigma^2). The constant per-run bias
          of the grade is then not modelled as constant: give P0 its variance, and expect the
          filter to forget it over T.

        A grade with ``white_noise_only`` has its Markov term folded into the white noise
        (PSD + 2 sigma^2 T), as the IMU model does, and no bias-state noise.

        Args:
            accel, gyro: the grades.
            bias_model: "random_constant" or "gauss_markov".
            clock: None (no clock states' noise) or ``(h0, h_m2)``, the Allan-variance
                coefficients of the receiver's oscillator (:meth:`clock_psd`).
        """
        if bias_model not in ("random_constant", "gauss_markov"):
            raise ValueError(f"bias_model must be 'random_constant' or 'gauss_markov', "
                             f"got {bias_model!r}")
        va, qa = _white_and_bias(accel.vrw_si, accel.markov_sigma_si, accel.markov_time_s,
                                 accel.white_noise_only)
        vg, qg = _white_and_bias(gyro.arw_si, gyro.markov_sigma_si, gyro.markov_time_s,
                                 gyro.white_noise_only)
        markov = bias_model == "gauss_markov"
        sb, sd = (0.0, 0.0) if clock is None else cls.clock_psd(*clock)
        gain = math.hypot(accel.scale_factor_si, math.sqrt(2.0) * accel.misalignment_si)
        return cls(va, vg, qa, qg,
                   accel.markov_time_s if markov and qa > 0.0 else math.inf,
                   gyro.markov_time_s if markov and qg > 0.0 else math.inf, sb, sd, gain)

    @classmethod
    def from_platform_grade(cls, grade: PlatformGrade, drift_rate_psd: float = 0.0,
                            clock=None) -> ProcessNoise:
        """The process noise of a gyro-stabilized platform of this grade (``platform=True``).

        The accelerometers' VRW drives dv; the platform drift rate and the accelerometer bias
        are random constants; ``drift_rate_psd`` ((rad/s)^2 / s) lets the drift rate wander, to
        cover the g-dependent drift that changes with the thrust.
        """
        sb, sd = (0.0, 0.0) if clock is None else cls.clock_psd(*clock)
        return cls(grade.accelerometer_vrw_si, 0.0, 0.0, float(drift_rate_psd),
                   clock_bias_psd=sb, clock_drift_psd=sd)

    @staticmethod
    def clock_psd(h0: float, h_m2: float) -> tuple[float, float]:
        """(PSD of c dt_r in m^2/s, PSD of c ddt_r in m^2/s^3) of the Allan coefficients.

        The two-state clock model of Brown and Hwang ("Introduction to Random Signals and
        Applied Kalman Filtering", the GPS receiver clock model): S_f = h0 / 2, S_g = 2 pi^2
        h_-2 (flicker h_-1 neglected), in range units times c^2.
        """
        c2 = SPEED_OF_LIGHT_M_S**2
        return c2 * 0.5 * h0, c2 * 2.0 * math.pi**2 * h_m2


TCXO_ALLAN = (2e-19, 2e-20)
"""(h0, h_-2) of a temperature-compensated crystal oscillator: the typical values tabulated by
Brown and Hwang (receiver clock model); [EST] for a launcher's GPS receiver."""


def _white_and_bias(white, markov_sigma, markov_time_s, white_only):
    if white_only:
        return math.sqrt(white**2 + 2.0 * markov_sigma**2 * markov_time_s), 0.0
    return white, 2.0 * markov_sigma**2 / markov_time_s


def bias_sigmas(accel: AccelerometerGrade, gyro: GyroGrade) -> tuple[float, float]:
    """Initial 1-sigma of b_a (m/s^2) and b_g (rad/s) of a strapdown IMU of these grades.

    The per-run constant and the correlated term (stationary at switch-on) together:
    sqrt(bias^2 + markov_sigma^2).
    """
    return (math.hypot(accel.bias_si, accel.markov_sigma_si),
            math.hypot(gyro.bias_si, gyro.markov_sigma_si))


def platform_bias_sigmas(grade: PlatformGrade) -> tuple[float, float]:
    """Initial 1-sigma of b_a (m/s^2) and of the drift rate (rad/s) of a platform of this grade.

    The free drift's random part only: the g-dependent drift is zero on the pad.
    """
    return grade.accelerometer_bias_si, grade.free_drift_sigma_si


def initial_covariance(sigma_p_m, sigma_v_m_s, sigma_phi_rad, sigma_ba, sigma_bg,
                       sigma_clock_m=None, sigma_clock_drift_m_s=None) -> np.ndarray:
    """A diagonal initial covariance (15, 15), or (17, 17) with the two clock sigmas.

    Each sigma is a scalar or 3 per-axis values: position m and velocity m/s in L, attitude
    rad in L, accelerometer bias m/s^2 and gyro bias rad/s in B; the clock in m and m/s.
    """
    parts = [np.broadcast_to(np.asarray(s, dtype=float), 3)
             for s in (sigma_p_m, sigma_v_m_s, sigma_phi_rad, sigma_ba, sigma_bg)]
    if sigma_clock_m is not None:
        parts.append(np.array([sigma_clock_m, sigma_clock_drift_m_s], dtype=float))
    return np.diag(np.concatenate(parts) ** 2)


def noise_psd(noise: ProcessNoise, n_states: int = N_INS) -> np.ndarray:
    """The diagonal of Qc (n_states,): the process noise's PSD on each error state (SI)."""
    return _noise_psd(noise, n_states).copy()


@functools.lru_cache(maxsize=16)
def _noise_psd(noise: ProcessNoise, n_states: int) -> np.ndarray:
    q = np.zeros(n_states)
    q[DV] = noise.accel_white**2
    q[PHI] = noise.gyro_white**2
    q[BA] = noise.accel_bias_psd
    q[BG] = noise.gyro_bias_psd
    if n_states == N_TIGHT:
        q[CLOCK] = noise.clock_bias_psd
        q[CLOCK_DRIFT] = noise.clock_drift_psd
    q.setflags(write=False)
    return q


def _psd_at(noise: ProcessNoise, n_states: int, f_L) -> np.ndarray:
    """Qc's diagonal with the specific-force-dependent term of ``accel_gain_sigma``."""
    q = _noise_psd(noise, n_states)
    if noise.accel_gain_sigma == 0.0:
        return q
    f2 = float(f_L[0]) ** 2 + float(f_L[1]) ** 2 + float(f_L[2]) ** 2
    q = q.copy()
    q[DV] += noise.accel_gain_sigma**2 * f2 * noise.accel_gain_time_s
    return q


# --- propagation ----------------------------------------------------------------------------


def skew(v) -> np.ndarray:
    """The cross-product matrix [v x] (3, 3): skew(a) @ b = a x b."""
    x, y, z = float(v[0]), float(v[1]), float(v[2])
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def gravity_gradient(r) -> np.ndarray:
    """The gradient dg/dr (3, 3), 1/s^2, of the central field at the geocentric position r (m).

    G = GM / r^3 (3 r r^T / r^2 - I), expressed in the frame r is expressed in (I, or L with
    :func:`geocentric_L`).
    """
    x, y, z = float(r[0]), float(r[1]), float(r[2])
    r2 = x * x + y * y + z * z
    k = GM_M3_S2 / (r2 * math.sqrt(r2))
    c = 3.0 * k / r2
    xy, xz, yz = c * x * y, c * x * z, c * y * z
    return np.array([[c * x * x - k, xy, xz], [xy, c * y * y - k, yz], [xz, yz, c * z * z - k]])


def geocentric_L(frame: LaunchFrame, p_L) -> np.ndarray:
    """The geocentric position vector (m) of the point p_L (m, from the pad), expressed in L.

    r_L = R_LI p_I = p_L + R_LI p_IL_I.
    """
    return np.asarray(p_L, dtype=float) + frame.p_IL_I @ frame.R_IL


@functools.lru_cache(maxsize=16)
def _constant_dynamics(n_states: int, platform: bool, accel_time_s: float,
                       gyro_time_s: float) -> np.ndarray:
    """The entries of F that do not depend on the trajectory (read-only template)."""
    F = np.zeros((n_states, n_states))
    F[DP, DV] = _I3
    if platform:
        F[DV, BA] = -_I3
        F[PHI, BG] = _I3
    if accel_time_s < math.inf:
        F[_DIAG["ba"]] = -1.0 / accel_time_s
    if gyro_time_s < math.inf:
        F[_DIAG["bg"]] = -1.0 / gyro_time_s
    if n_states == N_TIGHT:
        F[CLOCK, CLOCK_DRIFT] = 1.0
    F.setflags(write=False)
    return F


def error_dynamics(f_L, R_LB, r_L, noise: ProcessNoise, n_states: int = N_INS,
                   platform: bool = False) -> np.ndarray:
    """The continuous-time error-state matrix F (n_states, n_states) (module docstring).

    Args:
        f_L: specific force in L, m/s^2 (3,): R_LB times the compensated accelerometer output.
        R_LB: the INS attitude (3, 3), B to L; unused (None is fine) with ``platform``.
        r_L: the geocentric position expressed in L, m (3,) (:func:`geocentric_L`).
        noise: gives the bias correlation times.
        n_states: 15, or 17 with the clock states.
        platform: the gyro-stabilized platform's blocks (identity maps, drift rate +db_g).
    """
    F = _constant_dynamics(n_states, bool(platform), noise.accel_bias_time_s,
                           noise.gyro_bias_time_s).copy()
    F[DV, DP] = gravity_gradient(r_L)
    fx, fy, fz = float(f_L[0]), float(f_L[1]), float(f_L[2])
    F[DV, PHI] = ((0.0, fz, -fy), (-fz, 0.0, fx), (fy, -fx, 0.0))  # -[f x]
    if not platform:
        R = np.asarray(R_LB, dtype=float)
        F[DV, BA] = -R
        F[PHI, BG] = -R
    return F


def discretize(F, Qc, dt_s: float, order: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Q) of a continuous system (F, Qc) over dt_s seconds, by Taylor series.

    Phi = I + F dt + F^2 dt^2 / 2 (error O(dt^3)). Q is the Taylor expansion of the Van Loan
    integral Q = int_0^dt Phi(s) Qc Phi(s)^T ds to ``order``:

        Q = Qc dt                                              (1: G Qc G^T dt, error O(dt^2))
          + (F Qc + Qc F^T) dt^2 / 2                           (2: error O(dt^3))
          + (F^2 Qc + 2 F Qc F^T + Qc F^T^2) dt^3 / 6          (3: error O(dt^4))

    The third-order term is the default because it is the leading term of the position block
    (the accelerometer noise reaches the position only through the velocity: q dt^3 / 3),
    which the lower orders leave at zero; it costs two small products more.

    Args:
        F: (n, n). Qc: (n,) its diagonal (the usual case, :func:`noise_psd`) or (n, n).
    """
    if order not in (1, 2, 3):
        raise ValueError(f"order must be 1, 2 or 3, got {order}")
    n = F.shape[0]
    Fdt = F * dt_s
    F2 = Fdt.dot(Fdt)
    Phi = F2 * 0.5
    Phi += Fdt
    Phi.ravel()[::n + 1] += 1.0
    Qc = np.asarray(Qc, dtype=float)
    diagonal = Qc.ndim == 1
    if order == 1:
        M = None
    else:
        A = Fdt * Qc if diagonal else Fdt.dot(Qc)  # F Qc dt
        M = A * (0.5 * dt_s)
        if order == 3:
            B = F2 * Qc if diagonal else F2.dot(Qc)  # F^2 Qc dt^2
            B *= dt_s / 6.0
            M += B
    if M is None:
        Q = np.zeros((n, n))
    else:
        Q = M + M.T
        if order == 3:
            C = A.dot(Fdt.T)
            C *= dt_s / 3.0
            Q += C
    if diagonal:
        Q.ravel()[::n + 1] += Qc * dt_s
    else:
        Q += Qc * dt_s
    return Phi, Q


def van_loan(F, Qc, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The exact (Phi, Q) of (F, Qc) over dt_s by Van Loan's matrix exponential.

    Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC 23(3), 1978:
    expm([[-F, Qc], [0, F^T]] dt) = [[., Phi^-1 Q], [0, Phi^T]]. Qc (n,) or (n, n). For reference
    and for a covariance propagated at a low rate; it costs 0.3 to 8 ms, against about 11 us
    for :func:`discretize`.
    """
    from scipy.linalg import expm  # deferred: scipy costs about a second to import

    F = np.asarray(F, dtype=float)
    n = F.shape[0]
    Qc = np.asarray(Qc, dtype=float)
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -F
    M[:n, n:] = np.diag(Qc) if Qc.ndim == 1 else Qc
    M[n:, n:] = F.T
    E = expm(M * dt_s)
    Phi = E[n:, n:].T
    Q = Phi @ E[:n, n:]
    return Phi, 0.5 * (Q + Q.T)


def propagate(x, P, f_L, R_LB, r_L, dt_s: float, noise: ProcessNoise, platform: bool = False,
              order: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """One time update of the error state over dt_s seconds: x = Phi x, P = Phi P Phi^T + Q.

    Args:
        x: error state (15,) or (17,) (zero between closed-loop updates, but any value works).
        P: its covariance.
        f_L: specific force in L over the step, m/s^2 (3,): the step's dv_L / dt.
        R_LB: INS attitude over the step (3, 3) (None with ``platform``).
        r_L: geocentric position expressed in L, m (3,) (:func:`geocentric_L`).
        dt_s: the step, s.
        noise: the process noise; platform, order: see :func:`error_dynamics`, :func:`discretize`.

    Returns:
        (x, P) at the step's end; P symmetrized.
    """
    n = P.shape[0]
    F = error_dynamics(f_L, R_LB, r_L, noise, n, platform)
    Phi, Q = discretize(F, _psd_at(noise, n, f_L), dt_s, order)
    P = Phi.dot(P).dot(Phi.T)
    P += Q
    P += P.T
    P *= 0.5
    return Phi.dot(x), P


def propagate_augmented(x, P, n_core: int, decay, q_aug, f_L, R_LB, r_L, dt_s: float,
                        noise: ProcessNoise, platform: bool = False, coupling=None):
    """The time update of a state made of the core error state (the first ``n_core``: 15, or
    17 with the clock) and k augmented states: first-order Gauss-Markov states that evolve alone
    (:func:`lvnav.models.processes.gauss_markov_step`: x_a = decay x_a + w, Q_a = diag(q_aug)),
    some of which may drive the core.

    The core goes through :func:`error_dynamics` and :func:`discretize`. ``coupling`` is None or
    (j, F_ca): augmented states j .. j + m - 1 (random constants: decay 1, no noise) enter the
    core's dynamics as d(x_c)/dt = F x_c + F_ca x_a,j (F_ca (n_core, m), held over the step),
    as the gyros' g-sensitivity enters the attitude error. Their transition block is
    Gamma = F_ca dt + F F_ca dt^2 / 2 (the same order as Phi). With T = [Phi, Gamma] the rows of
    the core: P_cc = T P T^T + Q, P_ca = (T P_a) diag(decay), and P_aa = diag(decay) P_aa
    diag(decay) + diag(q_aug).

    Returns:
        (x, P) at the step's end, P symmetrized.
    """
    x = np.asarray(x, dtype=float)
    P = np.asarray(P, dtype=float)
    c = n_core
    F = error_dynamics(f_L, R_LB, r_L, noise, c, platform)
    Phi, Q = discretize(F, _psd_at(noise, c, f_L), dt_s)
    a = np.asarray(decay, dtype=float)
    T = np.zeros((c, P.shape[0]))
    T[:, :c] = Phi
    if coupling is not None:
        j, F_ca = coupling
        F_ca = np.asarray(F_ca, dtype=float)
        m = F_ca.shape[1]
        T[:, c + j:c + j + m] = F_ca * dt_s + F.dot(F_ca) * (0.5 * dt_s * dt_s)
    out = np.empty_like(P)
    TP = T.dot(P)
    out[:c, :c] = TP.dot(T.T) + Q
    out[:c, c:] = TP[:, c:] * a
    out[c:, :c] = out[:c, c:].T
    out[c:, c:] = P[c:, c:] * np.outer(a, a)
    d = np.arange(c, P.shape[0])
    out[d, d] += q_aug  # (a strided view's ravel() would be a copy: index the diagonal)
    out += out.T
    out *= 0.5
    return np.concatenate([T.dot(x), a * x[c:]]), out


def propagate_bias_estimates(b_a, b_g, dt_s: float, noise: ProcessNoise):
    """The accumulated bias estimates over dt_s (Gauss-Markov states decay as exp(-dt / T)).

    With Gauss-Markov bias states the whole bias decays, so the part already fed back to the
    INS must decay with it; random constants are returned unchanged. Returns (b_a, b_g).
    """
    b_a = np.asarray(b_a, dtype=float) * math.exp(-dt_s / noise.accel_bias_time_s)
    b_g = np.asarray(b_g, dtype=float) * math.exp(-dt_s / noise.gyro_bias_time_s)
    return b_a, b_g


# --- measurement updates --------------------------------------------------------------------


@functools.lru_cache(maxsize=128)
def chi2_threshold(probability: float, dof: int) -> float:
    """The gate: the chi-square quantile of ``probability`` with ``dof`` degrees of freedom."""
    from scipy.stats import chi2  # deferred: scipy.stats costs about a second to import

    return float(chi2.ppf(probability, dof))


@dataclass(frozen=True, eq=False)
class UpdateResult:
    """What one measurement update did.

    Attributes:
        x, P: the updated error state and covariance (the inputs where all were rejected).
        innovation: y = z - h(nominal) - H x, every measurement (m,), accepted or not.
        S: its a priori covariance H P H^T + R (m, m).
        nis: the normalized innovation squared of each gate (g,): the 6-dof block of a loose
            fix (g = 1), or each scalar of a tight update (g = m).
        dof: degrees of freedom of each gate (g,).
        threshold: the chi-square gate of each (g,).
        rejected: True where the gate rejected (g,).
    """

    x: np.ndarray
    P: np.ndarray
    innovation: np.ndarray
    S: np.ndarray
    nis: np.ndarray
    dof: np.ndarray
    threshold: np.ndarray
    rejected: np.ndarray

    @property
    def n_rejected(self) -> int:
        return int(np.count_nonzero(self.rejected))

    @property
    def n_accepted(self) -> int:
        return int(self.rejected.size - np.count_nonzero(self.rejected))


def joseph_update(x, P, y, H, R) -> tuple[np.ndarray, np.ndarray]:
    """The Kalman update of (x, P) by the innovation y = z - h - H x, in Joseph form.

    K = P H^T S^-1, x+ = x + K y, P+ = (I - K H) P (I - K H)^T + K R K^T (symmetrized): symmetric
    and positive definite for any gain, so rounding in K cannot break P (Bucy and Joseph, 1968).

    Args:
        x (n,), P (n, n), y (m,), H (m, n), R (m, m) or its diagonal (m,).
    """
    R = np.diag(R) if np.ndim(R) == 1 else np.asarray(R, dtype=float)
    PHt = P @ H.T
    S = H @ PHt + R
    K = np.linalg.solve(S, PHt.T).T
    A = -K.dot(H)
    A.ravel()[::A.shape[0] + 1] += 1.0
    P = A.dot(P).dot(A.T) + K.dot(R).dot(K.T)
    P += P.T
    P *= 0.5
    return x + K @ y, P


def update_loose(x, P, p_L, v_L, z_pv_L, R, gate_probability: float = 0.9999,
                 fix_bias_index: int | None = None, uses: float = 1.0) -> UpdateResult:
    """The loose update: a GPS position and velocity in L against the INS's.

    The antenna is at the INS's reference point (no lever arm). h = (p_L + dp, v_L + dv),
    H = [I6 0]. The 6-vector is gated as one block (6 dof): a rejected fix changes nothing.

    Args:
        x, P: error state and covariance (15 or 17 states).
        p_L, v_L: the INS position (m) and inertial velocity (m/s) in L at the fix's time.
        z_pv_L: the GPS fix (6,): position m and inertial velocity m/s in L (:func:`gps_fix_L`).
        R: its covariance (6, 6): the fix's white error.
        gate_probability: the gate's chi-square probability.
        fix_bias_index: None, or the index of three whole states b_L (m, in L) that model the
            fix's time-correlated position error: z_p = p_true + b_L + n (H gains I3 there).
        uses: the number of updates that share this fix's white error n (the "aggressive"
            scheme's extrapolations repeat it): each takes 1/uses of its information, with
            R times uses, so that together they count it once. The gate and the NIS test the
            fix against the state with R itself.
    """
    n = P.shape[0]
    H = np.zeros((6, n))
    H[:, :6] = np.eye(6)
    if fix_bias_index is not None:
        H[:3, fix_bias_index:fix_bias_index + 3] = _I3
    y = np.asarray(z_pv_L, dtype=float) - np.concatenate([p_L, v_L]) - H @ x
    R = np.asarray(R, dtype=float)
    S = H @ P @ H.T + R
    nis = float(y @ np.linalg.solve(S, y))
    gate = chi2_threshold(gate_probability, 6)
    rejected = not nis <= gate  # a NaN fix is rejected too
    if not rejected:
        x, P = joseph_update(x, P, y, H, R * float(uses))
    return UpdateResult(x, P, y, S, np.array([nis]), np.array([6]), np.array([gate]),
                        np.array([rejected]))


def predict_pseudoranges(frame: LaunchFrame, t_s: float, p_L, v_L, sat_p_E, sat_v_E,
                         sat_clock_s, sat_clock_drift, clock_m: float = 0.0,
                         clock_drift_m_s: float = 0.0, range_corrections_m=None):
    """Pseudoranges and pseudorange rates of the satellites seen from (p_L, v_L) at t_s.

    The receiver's state goes to E at the reception time t_s: p_E = R_EI(t) p_I,
    v_E = R_EI (v_I - w_IE x p_I); the light-time geometry is the receiver's own
    (:func:`lvnav.navigation.gps_pvt.line_of_sight`: Sagnac rotation, two light-time
    iterations, the satellites' inertial velocity V_s in E at reception). Then

        rho     = |r_sat - r_rx| + c dt_r - c dt_sat + corrections
        rho_dot = k u . (V_s - V_rx) + c ddt_r - c ddt_sat,   k = 1 / (1 + u . V_s / c)

    with u the unit line of sight from the receiver to the satellite, V_rx = v_E + w x p_E the
    receiver's inertial velocity in E, positive rates when the range grows, and k the
    light-time factor of the Doppler. The same model as the receiver's own PVT
    (:func:`lvnav.navigation.gps_pvt.predicted_measurements`).

    Args:
        frame: the launch frame; t_s: reception time, s from lift-off.
        p_L, v_L: receiver (INS) position m and inertial velocity m/s in L (3,).
        sat_p_E (n, 3) m, sat_v_E (n, 3) m/s (relative to E): satellites at transmit time.
        sat_clock_s (n,) s, sat_clock_drift (n,) s/s: satellite clock offsets and rates.
        clock_m, clock_drift_m_s: receiver clock bias times c (m) and its rate (m/s).
        range_corrections_m: None or (n,) m added to the predicted pseudoranges: the
            ionospheric and tropospheric delays the caller models.

    Returns:
        (rho (n,) m, rho_dot (n,) m/s, u_L (n, 3) the line of sight expressed in L).
    """
    p_I = frame.p_I_from_L(p_L)
    v_I = frame.v_I_from_L(v_L)
    p_E = frame.p_E_from_I(p_I, t_s)
    v_E = frame.v_E_from_I(p_I, v_I, t_s)
    g = line_of_sight(np.asarray(sat_p_E, dtype=float).reshape(-1, 3),
                      np.asarray(sat_v_E, dtype=float).reshape(-1, 3), p_E)
    rho = g.rho + clock_m - SPEED_OF_LIGHT_M_S * np.asarray(sat_clock_s, dtype=float)
    if range_corrections_m is not None:
        rho = rho + np.asarray(range_corrections_m, dtype=float)
    V_rx = v_E + np.array([-OMEGA_DOT_E * p_E[1], OMEGA_DOT_E * p_E[0], 0.0])
    rho_dot = (g.k * np.einsum("ij,ij->i", g.u, g.V_s - V_rx) + clock_drift_m_s
               - SPEED_OF_LIGHT_M_S * np.asarray(sat_clock_drift, dtype=float))
    u_L = (g.u @ frame.R_EI(t_s)) @ frame.R_IL
    return rho, rho_dot, u_L


def tight_jacobian(u_L, n_states: int = N_TIGHT, rates: bool = True) -> np.ndarray:
    """H (m, n_states) of the pseudoranges (then the rates) for lines of sight u_L (n, 3).

    The error state is truth minus estimate and u points from the receiver to the satellite, so
    a true receiver further along u has a shorter range: d rho = -u . dp + d(c dt_r), and
    d rho_dot = -u . dv + d(c ddt_r) (neglected: the rate's dependence on dp through u, about
    2e-4 (m/s)/m, and the light-time factor k - 1, about 1e-5).
    Rows: [-u_L, 0, 0, 0, 0, 1, 0] per pseudorange, [0, -u_L, 0, 0, 0, 0, 1] per rate.
    """
    u_L = np.asarray(u_L, dtype=float).reshape(-1, 3)
    k = u_L.shape[0]
    H = np.zeros((2 * k if rates else k, n_states))
    H[:k, DP] = -u_L
    H[:k, CLOCK] = 1.0
    if rates:
        H[k:, DV] = -u_L
        H[k:, CLOCK_DRIFT] = 1.0
    return H


def update_tight(x, P, frame: LaunchFrame, t_s: float, p_L, v_L, pseudorange_m,
                 pseudorange_rate_m_s, sat_p_E, sat_v_E, sat_clock_s, sat_clock_drift,
                 sigma_pseudorange_m, sigma_rate_m_s=None,
                 gate_probability: float = 0.9999, range_corrections_m=None,
                 rate_corrections_m_s=None, H_extra=None) -> UpdateResult:
    """The tight update: pseudoranges (and pseudorange rates) of any number of satellites.

    Measurements are ordered [rho_1 .. rho_k, rho_dot_1 .. rho_dot_k]. Each is gated as a
    scalar against its a priori variance S_ii = H_i P H_i^T + R_ii (1 dof); the accepted ones
    update the state together (Joseph form). One satellite, or two, still help: each range
    constrains the position along its line of sight (with the clock).

    Args:
        x, P: the 17-state error state and covariance (the clock states hold the whole clock).
        frame, t_s: the launch frame and the reception time, s from lift-off.
        p_L, v_L: the INS solution at t_s (m, m/s, in L).
        pseudorange_m (k,): measured pseudoranges, m; pseudorange_rate_m_s (k,) or None.
        sat_p_E, sat_v_E, sat_clock_s, sat_clock_drift: the satellites, as for
            :func:`predict_pseudoranges`.
        sigma_pseudorange_m, sigma_rate_m_s: 1-sigma noise, scalars or (k,).
        gate_probability: the gate's chi-square probability.
        range_corrections_m: None or (k,) m: modelled atmospheric delays added to the
            predicted pseudoranges (:func:`predict_pseudoranges`).
        rate_corrections_m_s: None or (k,) m/s: their modelled rates (the FLL sees
            -d(iono)/dt + d(tropo)/dt), added to the predicted rates.
        H_extra: None, or (m, n - 17) the columns of the measurement-error states that follow
            the clock (whole states, like the clock: y = z - h - H x).
    """
    n = P.shape[0]
    if n < N_TIGHT:
        raise ValueError(f"the tight update needs the clock states (17), got {n} states")
    rho, rho_dot, u_L = predict_pseudoranges(frame, t_s, p_L, v_L, sat_p_E, sat_v_E,
                                             sat_clock_s, sat_clock_drift,
                                             range_corrections_m=range_corrections_m)
    k = rho.size
    rates = pseudorange_rate_m_s is not None
    if rates and rate_corrections_m_s is not None:
        rho_dot = rho_dot + np.asarray(rate_corrections_m_s, dtype=float)
    H = tight_jacobian(u_L, n, rates)
    if H_extra is not None:
        H[:, N_TIGHT:] = H_extra
    z = np.asarray(pseudorange_m, dtype=float).reshape(k) - rho
    var = np.broadcast_to(np.asarray(sigma_pseudorange_m, dtype=float) ** 2, (k,))
    if rates:
        z = np.concatenate([z, np.asarray(pseudorange_rate_m_s, dtype=float).reshape(k)
                            - rho_dot])
        var = np.concatenate([var, np.broadcast_to(
            np.asarray(sigma_rate_m_s, dtype=float) ** 2, (k,))])
    y = z - H @ x
    S = H @ P @ H.T + np.diag(var)
    nis = y * y / np.diag(S)
    gate = chi2_threshold(gate_probability, 1)
    rejected = ~(nis <= gate)
    keep = ~rejected
    if np.any(keep):
        x, P = joseph_update(x, P, y[keep], H[keep], var[keep])
    m = y.size
    return UpdateResult(x, P, y, S, nis, np.ones(m, dtype=int), np.full(m, gate), rejected)


def clock_from_pseudoranges(frame: LaunchFrame, t_s: float, p_L, v_L, pseudorange_m,
                            pseudorange_rate_m_s, sat_p_E, sat_v_E, sat_clock_s,
                            sat_clock_drift) -> tuple[float, float]:
    """A first receiver-clock estimate (c dt_r m, c ddt_r m/s): the median residuals.

    For the first tight epoch, when the clock is unknown (a large prior clock variance would
    open every scalar gate): the medians of measured minus predicted (clock-free) pseudoranges
    and rates at the INS position, robust to one faulty satellite. Rate None gives drift 0.
    """
    rho, rho_dot, _ = predict_pseudoranges(frame, t_s, p_L, v_L, sat_p_E, sat_v_E,
                                           sat_clock_s, sat_clock_drift)
    bias = float(np.median(np.asarray(pseudorange_m, dtype=float) - rho))
    if pseudorange_rate_m_s is None:
        return bias, 0.0
    return bias, float(np.median(np.asarray(pseudorange_rate_m_s, dtype=float) - rho_dot))


def reset_uncoupled(p_gps_L, v_gps_L, P=None, R=None):
    """The uncoupled scheme's correction: the INS position and velocity replaced by the GPS's.

    No filter: the INS takes the GPS solution (m, m/s in L). Given P and R, the returned
    covariance has the position-velocity block R and no correlation of it with the other
    states (the INS's own p, v are discarded); otherwise None.

    Returns:
        (p_L, v_L, P or None).
    """
    p = np.array(p_gps_L, dtype=float)
    v = np.array(v_gps_L, dtype=float)
    if P is None:
        return p, v, None
    P = np.array(P, dtype=float)
    P[:6, :] = 0.0
    P[:, :6] = 0.0
    P[:6, :6] = R
    return p, v, P


def second_order_attitude_moment(P_phi, dS_L, dW_L) -> np.ndarray:
    """The second moment of the attitude error's second-order term in position and velocity.

    An attitude error phi rotates the specific-force increments the INS integrates: the
    velocity error they leave is (exp([phi x]) - I) dW = phi x dW + 1/2 phi x (phi x dW) + ...
    The error-state model keeps the first term. The second grows with phi^2: for an
    attitude the filter never corrects (the uncoupled scheme flies on the alignment's
    degrees of heading error) it is up to a tenth of the first, and always of one sign.
    With phi ~ N(0, P_phi) (held constant over dW's interval), e = 1/2 [phi x (phi x dS);
    phi x (phi x dW)] has zero correlation with the first-order (odd) terms, and by Isserlis'
    theorem
        E[e e^T] = m m^T + 2 sum M_ijk P_jm P_kn M_lmn,   m_i = sum M_ijk P_jk,
    where e_i = sum M_ijk phi_j phi_k, M symmetric in (j, k). m m^T is the mean's share: the
    returned moment bounds the mean square error, mean included.

    Args:
        P_phi: the attitude error's covariance (3, 3), rad^2.
        dS_L, dW_L: the specific force's position and velocity increments in L over the
            interval the attitude error acts on (m, m/s).

    Returns:
        (6, 6): E[e e^T] for e = (position, velocity) error, m and m/s.
    """
    P_phi = np.asarray(P_phi, dtype=float)
    a = np.array([dS_L, dW_L], dtype=float).reshape(6)
    eye = np.eye(3)
    # phi x (phi x a) = phi (phi . a) - a |phi|^2, coefficient of phi_j phi_k symmetrized
    M = np.empty((6, 3, 3))
    for block in range(2):
        v = a[3 * block:3 * block + 3]
        for i in range(3):
            M[3 * block + i] = 0.25 * (np.outer(eye[i], v) + np.outer(v, eye[i])) \
                - 0.5 * v[i] * eye
    # with A_i = M_i P: m_i = tr(A_i), and sum M_ijk P_jm P_kn M_lmn = tr(A_i A_l)
    A = M @ P_phi
    m = np.trace(A, axis1=1, axis2=2)
    T = A.reshape(6, 9) @ A.transpose(0, 2, 1).reshape(6, 9).T
    return np.outer(m, m) + 2.0 * T


# --- closed loop ----------------------------------------------------------------------------


def feedback(x, b_a_B, b_g_B, feed_biases: bool = True, k_g_B=None, k_g_index=None):
    """The closed loop's reset: the estimated errors to apply to the INS, the whole bias
    estimates, and the error state with the fed-back states returned to zero.

    The INS applies (dp, dv, phi) to its solution (p_L += dp, v_L += dv, q = q(phi) (x) q with
    :func:`correct_attitude`, R_LB_true = exp([phi x]) R_LB_ins; the platform corrects its
    Lambda the same way). With ``feed_biases`` the bias errors join the accumulated estimates
    b_a_B, b_g_B (which the caller subtracts from the IMU increments,
    :func:`compensate_increments`) and are zeroed; otherwise they stay in x. The gyros'
    g-sensitivity states (``k_g_index``, three) are fed back into k_g_B the same way. The clock
    and measurement-error states are whole states and are never zeroed. The covariance is not
    touched (the reset Jacobian I - [phi/2 x] of the attitude is neglected, phi being small).

    Args:
        x: the error state (15,) or more.
        b_a_B (m/s^2), b_g_B (rad/s): the bias estimates already fed back.
        k_g_B ((rad/s)/(m/s^2)), k_g_index: the fed-back g-sensitivity and its states' index.

    Returns:
        (dp_L, dv_L, phi_L, b_a_B, b_g_B, k_g_B, x): the corrections, the whole estimates, and
        the error state after the reset.
    """
    x = np.array(x, dtype=float)
    dp, dv, phi = x[DP].copy(), x[DV].copy(), x[PHI].copy()
    b_a = np.asarray(b_a_B, dtype=float) + x[BA]
    b_g = np.asarray(b_g_B, dtype=float) + x[BG]
    x[:9] = 0.0
    if feed_biases:
        x[9:15] = 0.0
    k_g = k_g_B
    if k_g_index is not None:
        kg = slice(k_g_index, k_g_index + 3)
        k_g = np.asarray(k_g_B, dtype=float) + x[kg]
        x[kg] = 0.0
    return dp, dv, phi, b_a, b_g, k_g, x


def correct_attitude(q_AB, phi_A):
    """q(phi) (x) q_AB, normalized: an attitude corrected by the estimated error phi (rad, in A;
    R_AB_true = exp([phi x]) R_AB_est), the feedback of :func:`feedback` into the INS."""
    q = quat_multiply(quat_from_rotation_vector(phi_A), q_AB)
    return q / np.linalg.norm(q)


def compensate_increments(dv_B, dtheta_B, b_a_B, b_g_B, dt_s: float, k_g_B=None):
    """IMU increments corrected by the bias estimates: (dv - b_a dt, dtheta - b_g dt - k_g dv_x),
    tuples of three floats (the per-sample hot path: plain arithmetic, DESIGN section 11), with
    k_g the gyros' drift per X_B specific force ((rad/s) / (m/s^2)) times the compensated dv_x
    (None: no such term).

    For the platform: dW_P - b_a dt, and the drift-rate estimate b_g joins the preprocessor's
    expected drift (dOmega += b_g dt).
    """
    dv = (float(dv_B[0]) - float(b_a_B[0]) * dt_s, float(dv_B[1]) - float(b_a_B[1]) * dt_s,
          float(dv_B[2]) - float(b_a_B[2]) * dt_s)
    th = (float(dtheta_B[0]) - float(b_g_B[0]) * dt_s, float(dtheta_B[1]) - float(b_g_B[1]) * dt_s,
          float(dtheta_B[2]) - float(b_g_B[2]) * dt_s)
    if k_g_B is not None:
        th = (th[0] - float(k_g_B[0]) * dv[0], th[1] - float(k_g_B[1]) * dv[0],
              th[2] - float(k_g_B[2]) * dv[0])
    return dv, th
