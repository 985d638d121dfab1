"""The GPS receiver's own navigation: least-squares PVT of one epoch, and its Kalman filter.

The "first filter" of a loosely coupled system (seed paper, section II: "such systems usually
use two filters: the first one is a part of the satellite receiver, and the second one is used
for co-operative processing of information"). Plain functions and a plain class, and the
:class:`GpsNavigator` system around them.

Measurement model (the receiver software's, the same for both estimators). For satellite i,
with the broadcast position p_s and velocity v_s at the transmit time, in E at that time, and
the estimated state x = (p, v, b, d) (receiver position m and velocity m/s in E, c * clock bias
m, c * clock drift m/s):

    tau = |R_z(omega_e tau) p_s - p| / c                   (iterated: Sagnac, light time)
    P_i    = |R_z(omega_e tau) p_s - p| + b - c dt_s + I + T
    Pdot_i = k u . (V_s - omega_e x p) - k u . v + d - c ddt_s,   k = 1 / (1 + u . V_s / c)

with u the unit line of sight, V_s = R_z(omega_e tau)(v_s + omega_e x p_s) the satellite's
inertial velocity in E at reception, I the broadcast Klobuchar delay scaled by the Chapman
height factor and T the Saastamoinen delay at the estimated position (each optional). The
pseudorange-rate partials with respect to position (about 2e-4 (m/s)/m) are neglected.

Covariance and DOPs: the least squares' pseudorange weights are 1 / (sigma_thermal^2 + URE^2 +
(s_I I)^2 + (s_T T)^2), with the thermal sigma the receiver reports from C/N0, URE a budget for
the signal in space (broadcast orbits and clocks) and multipath, and s_I, s_T the relative
errors of the broadcast ionosphere and troposphere models times the delays they predict: right
for one epoch. The Kalman filter sees the same errors epoch after epoch, and carries them as
consider states (:class:`GpsPvtFilter`). The DOPs are the unit-weight ones of the geometry used,
position in the local ENU frame.

Imports: only the GPS user algorithms of :mod:`lvnav.models.gnss` (IS-GPS-200 constants, the
Klobuchar and Saastamoinen models, the Chapman height factor, the DOP of a geometry) and the
clock's process noise of :mod:`lvnav.models.processes`, never a sensor model (DESIGN section
4).
"""

from __future__ import annotations

import copy
import math
from typing import NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from lvnav import messages as msg
from lvnav.frames import geodetic_from_xyz, rotate_z
from lvnav.models.gnss.atmosphere_delays import ionospheric_delay_m, tropospheric_delay_m
from lvnav.models.gnss.constants import OMEGA_DOT_E, C
from lvnav.models.gnss.geometry import dilution_of_precision, elevation_sines, enu_axes_E
from lvnav.models.processes import TCXO, clock_process_noise
from lvnav.navigation.filter_health import DIVERGENCE, HealthMonitor

N_STATES = 8
"""x = (p_E (3) m, v_E (3) m/s, c * clock bias m, c * clock drift m/s)."""

SIS_SIGMA_M = 0.93
"""[m] the receiver's budget for a satellite's signal-in-space range error (its broadcast orbit
and clock): the SISRE of the default ``EphemerisErrorSigmas``, the sigmas a receiver's designer
takes from the published accuracy of the navigation message."""

_NEAR_EARTH_M = 6.0e6
"""[m] a position estimate closer than this to the Earth's centre has not converged yet."""

_P, _V, _B, _D = slice(0, 3), slice(3, 6), 6, 7
_KI, _KT, _SIS0 = 8, 9, 10
"""The augmented filter's states after the eight: k_I and k_T, the broadcast ionosphere's and
troposphere's relative errors, then one signal-in-space range bias (m) per channel."""
_NAN5 = (float("nan"),) * 5


class LineOfSight(NamedTuple):
    """The light-time geometry of the satellites seen from a receiver (:func:`line_of_sight`)."""

    rho: np.ndarray  # geometric range, m (n,)
    u: np.ndarray  # unit line of sight from the receiver to the satellite, E at reception (n, 3)
    V_s: np.ndarray  # satellite inertial velocity, E at reception, m/s (n, 3)
    k: np.ndarray  # the Doppler's light-time factor 1 / (1 + u . V_s / c) (n,)


def line_of_sight(sat_p_E, sat_v_E, p_E) -> LineOfSight:
    """The satellites' ranges and lines of sight from p_E (m, E at the reception time), with the
    light time: the one pseudorange geometry of the onboard software (the receiver's PVT and
    the tightly coupled filter, :func:`lvnav.navigation.ekf.predict_pseudoranges`).

    The satellites' states (m, m/s relative to E) are at their transmit time, in E of that
    time; the Earth turns by omega_E tau during the flight tau = rho / c (Sagnac), so they are
    rotated by R_z(omega_E tau) into E at reception, tau iterated twice from the unrotated
    range (its change over a third iteration is below a micrometre). V_s is the satellite's
    inertial velocity v + w x r in E at reception, k the light-time factor of the Doppler
    (d tau / dt, about 1e-5: up to 0.1 m/s at a launcher's speeds).
    """
    p_s = np.asarray(sat_p_E, dtype=float)
    v_s = np.asarray(sat_v_E, dtype=float)
    p = np.asarray(p_E, dtype=float)
    tau = np.linalg.norm(p_s - p, axis=1) / C
    for _ in range(2):
        d = rotate_z(OMEGA_DOT_E * tau, p_s) - p
        rho = np.sqrt(np.einsum("ij,ij->i", d, d))
        tau = rho / C
    u = d / rho[:, None]
    w = OMEGA_DOT_E
    v_in = v_s + np.stack([-w * p_s[:, 1], w * p_s[:, 0], np.zeros(len(p_s))], axis=1)
    V_s = rotate_z(w * tau, v_in)
    k = 1.0 / (1.0 + np.einsum("ij,ij->i", u, V_s) / C)
    return LineOfSight(rho, u, V_s, k)


def atmospheric_corrections(obs, p_E, ionosphere=True, troposphere=True):
    """The modelled ionospheric and tropospheric delays (m, each (n,)) at an estimated
    position: Klobuchar (the message's coefficients) times the Chapman height factor, and
    Saastamoinen with the standard atmosphere; zeros where switched off, without coefficients,
    or for a position far from the Earth's surface (|p| < 6000 km: not yet converged)."""
    n = len(obs)
    zero = np.zeros(n)
    p = np.asarray(p_E, dtype=float)
    if not (ionosphere or troposphere) or np.linalg.norm(p) < _NEAR_EARTH_M:
        return zero, zero
    lat, lon, h = geodetic_from_xyz(float(p[0]), float(p[1]), float(p[2]))
    east, north, up = enu_axes_E(lat, lon)
    d = np.asarray(obs.sat_p_E, dtype=float) - p
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    el = np.arcsin(np.clip(u @ up, -1.0, 1.0))
    iono = zero
    if ionosphere and obs.ion_alpha is not None and obs.ion_beta is not None:
        az = np.arctan2(u @ east, u @ north)
        iono = ionospheric_delay_m(obs.ion_alpha, obs.ion_beta, lat, lon, h, el, az,
                                   obs.gps_seconds)
    tropo = tropospheric_delay_m(el, h, lat) if troposphere else zero
    return iono, tropo


def atmospheric_rates(obs, p_E, v_E, ionosphere=True, troposphere=True, dt_s=1.0):
    """The rates (m/s, each (n,)) of the modelled delays of ``atmospheric_corrections`` for a
    receiver at p_E moving at v_E (m/s, in E): the central difference over dt_s along the
    motion. The satellites' motion and the model's change with the time of day are neglected
    (the delays change through the receiver's height and the elevations: a climbing launcher
    leaves the troposphere at up to a metre per second of slant delay on a low satellite).
    The pseudorange rate of the frequency loop sees -d(iono)/dt + d(tropo)/dt."""
    p = np.asarray(p_E, dtype=float)
    d = 0.5 * dt_s * np.asarray(v_E, dtype=float)
    i1, t1 = atmospheric_corrections(obs, p - d, ionosphere, troposphere)
    i2, t2 = atmospheric_corrections(obs, p + d, ionosphere, troposphere)
    return (i2 - i1) / dt_s, (t2 - t1) / dt_s


def predicted_measurements(obs, x, iono_m=0.0, tropo_m=0.0, iono_rate_m_s=0.0,
                           tropo_rate_m_s=0.0):
    """Predicted pseudoranges and rates at state x (module docstring), and their Jacobians;
    the modelled delays' rates (``atmospheric_rates``) enter the rates as -Idot + Tdot.

    Returns:
        (P_hat (n,) m, Pdot_hat (n,) m/s, H_P (n, 8), H_Pdot (n, 8), u_E (n, 3)).
    """
    x = np.asarray(x, dtype=float)
    p, v = x[_P], x[_V]
    g = line_of_sight(obs.sat_p_E, obs.sat_v_E, p)
    sat_clock = np.asarray(obs.sat_clock_s, dtype=float)
    sat_drift = np.asarray(obs.sat_clock_drift, dtype=float)
    P_hat = g.rho + x[_B] - C * sat_clock + iono_m + tropo_m
    w = OMEGA_DOT_E
    V_r = v + np.array([-w * p[1], w * p[0], 0.0])
    Pdot_hat = (g.k * np.einsum("ij,ij->i", g.u, g.V_s - V_r) + x[_D] - C * sat_drift
                - iono_rate_m_s + tropo_rate_m_s)
    n = len(obs)
    H_P = np.zeros((n, N_STATES))
    H_P[:, _P] = -g.u
    H_P[:, _B] = 1.0
    H_D = np.zeros((n, N_STATES))
    H_D[:, _V] = -g.k[:, None] * g.u
    H_D[:, _D] = 1.0
    return P_hat, Pdot_hat, H_P, H_D, g.u


def _sigmas(obs, ure_sigma_m, rate_sigma_floor_m_s, model_sigmas=(0.0, 0.0), iono=0.0,
            tropo=0.0, iono_rate=0.0, tropo_rate=0.0):
    """The pseudorange and rate sigmas (m, m/s, each (n,)): thermal, URE (rate floor) and the
    atmosphere models' residuals, model_sigmas = (sigma k_I, sigma k_T) times each modelled
    delay (and its rate), all in quadrature."""
    k_i, k_t = model_sigmas
    s_p = np.sqrt(np.asarray(obs.sigma_pseudorange_m, dtype=float) ** 2 + ure_sigma_m**2
                  + (k_i * np.asarray(iono)) ** 2 + (k_t * np.asarray(tropo)) ** 2)
    s_d = np.sqrt(np.asarray(obs.sigma_rate_m_s, dtype=float) ** 2 + rate_sigma_floor_m_s**2
                  + (k_i * np.asarray(iono_rate)) ** 2 + (k_t * np.asarray(tropo_rate)) ** 2)
    return s_p, s_d


def geometry_dops(obs, p_E):
    """Unit-weight (GDOP, PDOP, HDOP, VDOP, TDOP) of the satellites of ``obs`` seen from
    p_E (ENU at p_E)."""
    p = np.asarray(p_E, dtype=float)
    if len(obs) < 4 or np.linalg.norm(p) < 1.0:
        return _NAN5
    u = line_of_sight(obs.sat_p_E, obs.sat_v_E, p).u
    lat, lon, _ = geodetic_from_xyz(float(p[0]), float(p[1]), float(p[2]))
    return dilution_of_precision(u, lat, lon)


class PvtResult(NamedTuple):
    """A least-squares PVT.

    Attributes:
        solution: the ``GpsSolution`` (source "gps_ls"; invalid below four satellites or if
            the iteration did not converge).
        residuals_m: (n,) pseudorange residuals (measured - predicted) at the solution, m.
        rate_residuals_m_s: (n,) pseudorange-rate residuals, m/s.
        iterations: Gauss-Newton iterations of the position.
        converged: the position step fell below the tolerance.
    """

    solution: msg.GpsSolution
    residuals_m: np.ndarray
    rate_residuals_m_s: np.ndarray
    iterations: int
    converged: bool


def _invalid(obs, x=None, source="gps_ls"):
    x = np.zeros(N_STATES) if x is None else x
    return msg.GpsSolution.make(obs.t_s, obs.gps_week, obs.gps_seconds, x[_P], x[_V],
                                x[_B] / C, x[_D] / C, np.zeros((8, 8)), n_satellites=len(obs),
                                valid=False, source=source)


def least_squares_pvt(observables, x0=None, *, ure_sigma_m=0.0, rate_sigma_floor_m_s=0.0,
                      iono_model_sigma=0.0, tropo_model_sigma=0.0, weighted=True,
                      correct_ionosphere=True, correct_troposphere=True, max_iterations=12,
                      tolerance_m=1e-4) -> PvtResult:
    """Position, velocity and clock from one epoch by iterative (Gauss-Newton) least squares.

    Position and clock bias: Gauss-Newton on the pseudoranges with the Sagnac and light-time
    geometry (module docstring), from ``x0`` (default the Earth's centre and zero clock: the
    iteration converges from there for any receiver below the GPS orbits). Velocity and
    clock drift: the linear least squares of the pseudorange rates at the solved position.
    The covariance is block diagonal, (H^T W H)^-1 of each problem (the position errors'
    effect on the rate geometry is neglected).

    Args:
        observables: ``GpsObservables`` (``GpsObservables.make`` builds one from arrays).
        x0: initial state (8,) or position (3,); default zeros.
        ure_sigma_m: user range error added (in quadrature) to each thermal sigma, m.
        rate_sigma_floor_m_s: added in quadrature to each rate sigma, m/s.
        iono_model_sigma, tropo_model_sigma: the broadcast models' relative errors (sigma of
            k_I and k_T): each modelled delay times its sigma is added in quadrature too.
        weighted: weight by 1 / sigma^2 (True) or use unit weights (False: the covariance is
            then the unit-weight (G^T G)^-1, i.e. the DOP matrix, not scaled by any sigma).
        correct_ionosphere, correct_troposphere: apply the broadcast models
            (``atmospheric_corrections``) once the estimate is near the Earth.
        max_iterations, tolerance_m: stop when the position-clock step is below tolerance.

    Returns:
        ``PvtResult``.
    """
    obs = observables
    n = len(obs)
    x = np.zeros(N_STATES)
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float)
        x[:x0.size] = x0
    if n < 4:
        return PvtResult(_invalid(obs, x), np.zeros(n), np.zeros(n), 0, False)
    rho = np.asarray(obs.pseudorange_m, dtype=float)
    rate = np.asarray(obs.pseudorange_rate_m_s, dtype=float)
    models = (iono_model_sigma, tropo_model_sigma)
    w_p = np.ones(n)
    cols_p = [0, 1, 2, _B]
    converged = False
    iono = tropo = np.zeros(n)
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        iono, tropo = atmospheric_corrections(obs, x[_P], correct_ionosphere,
                                              correct_troposphere)
        if weighted:  # the models' residuals grow with the delays at the current estimate
            w_p = 1.0 / _sigmas(obs, ure_sigma_m, rate_sigma_floor_m_s, models, iono, tropo)[0]
        P_hat, _, H_P, _, _ = predicted_measurements(obs, x, iono, tropo)
        A = H_P[:, cols_p] * w_p[:, None]
        dx, *_ = np.linalg.lstsq(A, (rho - P_hat) * w_p, rcond=None)
        x[cols_p] += dx
        if np.linalg.norm(dx) < tolerance_m:
            converged = True
            break
    P_hat, Pdot_hat, H_P, H_D, _ = predicted_measurements(obs, x, iono, tropo)
    cols_d = [3, 4, 5, _D]
    w_d = (1.0 / _sigmas(obs, ure_sigma_m, rate_sigma_floor_m_s, models, iono, tropo)[1]
           if weighted else np.ones(n))
    A_d = H_D[:, cols_d] * w_d[:, None]
    # Pdot_hat is linear in (v, d): solve for them from the prediction at the current ones;
    # then again with the modelled delays' rates, which need the velocity
    d_iono = d_tropo = 0.0
    for _ in range(2):
        _, Pdot_hat, _, _, _ = predicted_measurements(obs, x, iono, tropo, d_iono, d_tropo)
        dv, *_ = np.linalg.lstsq(A_d, (rate - Pdot_hat) * w_d, rcond=None)
        x[cols_d] += dv
        d_iono, d_tropo = atmospheric_rates(obs, x[_P], x[_V], correct_ionosphere,
                                            correct_troposphere)
    P_hat, Pdot_hat, _, _, _ = predicted_measurements(obs, x, iono, tropo, d_iono, d_tropo)
    if weighted:
        s_p, s_d = _sigmas(obs, ure_sigma_m, rate_sigma_floor_m_s, models, iono, tropo,
                           d_iono, d_tropo)
        w_p, w_d = 1.0 / s_p, 1.0 / s_d
        A_d = H_D[:, cols_d] * w_d[:, None]
    cov = np.zeros((N_STATES, N_STATES))
    try:
        A = H_P[:, cols_p] * w_p[:, None]
        cov[np.ix_(cols_p, cols_p)] = np.linalg.inv(A.T @ A)
        cov[np.ix_(cols_d, cols_d)] = np.linalg.inv(A_d.T @ A_d)
    except np.linalg.LinAlgError:
        converged = False
    dops = geometry_dops(obs, x[_P])
    solution = msg.GpsSolution.make(obs.t_s, obs.gps_week, obs.gps_seconds, x[_P], x[_V],
                                    x[_B] / C, x[_D] / C, cov, dops, n, valid=converged,
                                    source="gps_ls")
    return PvtResult(solution, rho - P_hat, rate - Pdot_hat, iterations, converged)


def raim_least_squares(observables, probability: float, **options):
    """:func:`least_squares_pvt` with snapshot RAIM fault detection and exclusion on the
    pseudoranges: the weighted residuals' chi-square (n - 4 dof) against its ``probability``
    quantile; when it fails with redundancy n - 4 >= 2, the satellite of the largest weighted
    residual is excluded and the fix solved again, while the test fails; a failure with
    redundancy 1 (detected, not excludable) gives an invalid fix. The rates are not tested.

    Returns (``PvtResult`` of the satellites kept, keep (n,) bool).
    """
    obs = observables
    keep = np.ones(len(obs), dtype=bool)
    models = (options.get("iono_model_sigma", 0.0), options.get("tropo_model_sigma", 0.0))
    while True:
        sub = obs if keep.all() else obs.subset(keep)
        result = least_squares_pvt(sub, **options)
        redundancy = len(sub) - 4
        if not result.solution.valid or redundancy < 1:
            return result, keep
        iono, tropo = atmospheric_corrections(sub, result.solution.p_E,
                                              options.get("correct_ionosphere", True),
                                              options.get("correct_troposphere", True))
        s_p = _sigmas(sub, options.get("ure_sigma_m", 0.0), 0.0, models, iono, tropo)[0]
        w = result.residuals_m / s_p
        if float(w @ w) <= chi2_quantile(probability, redundancy):
            return result, keep
        if redundancy < 2:
            return PvtResult(_invalid(sub, state_of(result.solution)), result.residuals_m,
                             result.rate_residuals_m_s, result.iterations, False), keep
        keep[np.flatnonzero(keep)[int(np.argmax(np.abs(w)))]] = False


def state_of(solution: msg.GpsSolution) -> np.ndarray:
    """The 8-state vector (p_E, v_E, c bias, c drift) of a solution."""
    return np.concatenate([solution.p_E, solution.v_E,
                           [C * solution.clock_bias_s, C * solution.clock_drift]])


def pv_clock_process_noise(dt_s, acceleration_psd_m2_s3, clock_h0, clock_h_minus2):
    """Discrete process noise (8, 8): white-noise acceleration of PSD q_a per axis
    (q_a [[dt^3/3, dt^2/2], [dt^2/2, dt]] on each position-velocity pair) and the two-state
    clock of Allan parameters h0, h-2, in m and m/s (c^2 times ``clock_process_noise``)."""
    q = acceleration_psd_m2_s3
    Q = np.zeros((N_STATES, N_STATES))
    for i in range(3):
        Q[i, i] = q * dt_s**3 / 3.0
        Q[i, i + 3] = Q[i + 3, i] = q * dt_s**2 / 2.0
        Q[i + 3, i + 3] = q * dt_s
    Q[6:8, 6:8] = C * C * clock_process_noise(clock_h0, clock_h_minus2, dt_s)
    return Q


def transition(dt_s):
    """State transition (8, 8): constant velocity, clock bias integrating the drift."""
    F = np.eye(N_STATES)
    F[0, 3] = F[1, 4] = F[2, 5] = dt_s
    F[_B, _D] = dt_s
    return F


def kf_predict(x, P, dt_s, acceleration_psd_m2_s3, clock_h0, clock_h_minus2, a_E=None):
    """Kalman prediction over dt: (x, P). ``a_E`` (m/s^2 in E, optional) is a known
    acceleration over the step (an INS's, for the paper's "aggressive" loose scheme). States
    after the eight (the augmented filter's) are random constants."""
    n = np.asarray(x).size
    F = np.eye(n)
    F[:N_STATES, :N_STATES] = transition(dt_s)
    x_new = F @ np.asarray(x, dtype=float)
    if a_E is not None:
        a = np.asarray(a_E, dtype=float)
        x_new[_P] += 0.5 * a * dt_s * dt_s
        x_new[_V] += a * dt_s
    P_new = F @ P @ F.T
    P_new[:N_STATES, :N_STATES] += pv_clock_process_noise(dt_s, acceleration_psd_m2_s3,
                                                          clock_h0, clock_h_minus2)
    return x_new, 0.5 * (P_new + P_new.T)


def multipath_sigma_m(obs, p_E, zenith_sigma_m, horizon_sigma_m, elevation_scale_rad):
    """The airframe multipath's sigma (m, (n,)) of each satellite seen from p_E (m in E):
    zenith + horizon exp(-el / scale) (RTCA DO-229's airborne model, 0.13 + 0.53 exp(-el /
    10 deg) m), the horizon's for a ray below the horizon; zeros without both sigmas or far
    from the Earth's surface (no position yet)."""
    n = len(obs)
    p = np.asarray(p_E, dtype=float)
    if (zenith_sigma_m == 0.0 and horizon_sigma_m == 0.0) or n == 0:
        return np.zeros(n)
    if np.linalg.norm(p) < _NEAR_EARTH_M:
        return np.full(n, float(zenith_sigma_m + horizon_sigma_m))
    el = np.arcsin(elevation_sines(obs.sat_p_E, p)[0])
    return zenith_sigma_m + horizon_sigma_m * np.exp(-np.maximum(el, 0.0)
                                                     / elevation_scale_rad)


class EpochUpdate(NamedTuple):
    """What :func:`kf_epoch_update` did with one epoch.

    Attributes:
        x, P: the updated state and covariance (the inputs when nothing was used).
        n_used: satellites used (their range and rate).
        n_excluded: satellites the gates and the fault exclusion left out.
        nis: NIS y^T S^-1 y of the measurements used (0 when none), dof their number.
        fault: the epoch's chi-square test failed on the satellites left and no exclusion
            could clear it (the whole epoch was then left out).
        used: (n,) the satellites used.
    """

    x: np.ndarray
    P: np.ndarray
    n_used: int
    n_excluded: int
    nis: float
    dof: int
    fault: bool
    used: np.ndarray


def chi2_quantile(probability: float, dof: float) -> float:
    """The chi-square quantile of ``probability`` with ``dof`` degrees of freedom."""
    from scipy.special import chdtri  # deferred: importing lvnav loads no scipy

    return float(chdtri(dof, 1.0 - probability))


def _nis(y, S) -> float:
    return float(y @ np.linalg.solve(S, y)) if y.size else 0.0


def fault_exclusion(y, S, n: int, probability: float, keep=None):
    """Innovation-domain fault detection and exclusion (RAIM-style, one fault at a time) of
    one epoch of n satellites, whose innovations y (2n,: ranges then rates) have the a priori
    covariance S.

    1. Each measurement's own chi-square (1 dof): a satellite with a range or rate outside it
       is left out (the gate).
    2. The epoch's chi-square over the satellites left (2 dof each), when the geometry allows
       (redundancy, satellites beyond the four of a fix, >= 1). When it fails:
       - with redundancy >= 2, the one satellite whose removal lowers the NIS the most is
         excluded if that clears the test (a single fault, identified); if no single
         exclusion clears it, the misfit is spread over the sky (the filter's error models,
         not one satellite): nothing more is excluded and the epoch is used, ``fault`` set;
       - with redundancy 1 the fault is detected but cannot be identified: the whole epoch
         is left out (``fault``).
       Excluding satellites one after another until the test passes would, when the misfit
       is the models' (the ionosphere above the vehicle, say), strip the sky epoch after
       epoch down to a fix of five satellites, each chosen for agreeing with the others.

    Returns (keep (n,) bool, fault).
    """
    keep = np.ones(n, dtype=bool) if keep is None else keep.copy()
    gate1 = chi2_quantile(probability, 1)
    z = y * y / np.diag(S)
    keep &= ~((z[:n] > gate1) | (z[n:] > gate1) | ~np.isfinite(z[:n]) | ~np.isfinite(z[n:]))

    def epoch_nis(k):
        rows = np.concatenate([k, k])
        return _nis(y[rows], S[np.ix_(rows, rows)]), int(rows.sum())

    nis, dof = epoch_nis(keep)
    redundancy = int(keep.sum()) - 4
    if not dof or redundancy < 1 or nis <= chi2_quantile(probability, dof):
        return keep, False
    if redundancy < 2:
        return np.zeros(n, dtype=bool), True  # detected, not identifiable
    best, best_nis = -1, math.inf
    for i in np.flatnonzero(keep):
        trial = keep.copy()
        trial[i] = False
        t_nis = epoch_nis(trial)[0]
        if t_nis < best_nis:
            best, best_nis = i, t_nis
    if best_nis <= chi2_quantile(probability, dof - 2):
        keep[best] = False
        return keep, False
    return keep, True


def kf_update(x, P, obs, **options):
    """Extended Kalman update with one epoch (:func:`kf_epoch_update`): (x, P, n_used)."""
    res = kf_epoch_update(x, P, obs, **options)
    return res.x, res.P, res.n_used


def kf_epoch_update(x, P, obs, *, ure_sigma_m=1.0, rate_sigma_floor_m_s=0.02,
                    iono_model_sigma=0.5, tropo_model_sigma=0.05, gate_sigma=None,
                    gate_probability=None, correct_ionosphere=True, correct_troposphere=True,
                    channel=None, sis_sigma_m=0.0, consider=False, multipath=(0.0, 0.0, 1.0),
                    rate_model_sigmas=(0.0, 0.0)) -> EpochUpdate:
    """Extended Kalman update with the pseudoranges and rates of one epoch (Joseph form).

    The 8-state filter (x of 8): the measurement sigmas are ``_sigmas``'s, thermal, URE and
    the atmosphere models' residuals (the model sigmas times the modelled delays and their
    rates), white. The augmented filter (x of 10 + channels, ``_KI``...): k_I, k_T and the
    satellite's range bias (``channel[i]``, its slot, or -1 for none: then sis_sigma_m joins
    its white sigma) are states, h adds k_I I + k_T T + b_i to the range and -k_I Idot +
    k_T Tdot to the rate, and the white sigmas are thermal and URE only, with the relative
    errors of the modelled delays' rates ``rate_model_sigmas`` (the height profiles' slopes,
    less sure than the delays) on the rates. Both add the airframe multipath (``multipath``,
    the arguments of :func:`multipath_sigma_m`) to the URE. With ``consider``
    those states are consider states: their rows of the gain are zero (Schmidt-Kalman), the
    Joseph form keeps the covariance of that gain's errors.

    Gates: with ``gate_sigma``, a measurement whose innovation exceeds gate_sigma times its
    predicted sigma is rejected (its satellite's range and rate both); with
    ``gate_probability``, the chi-square gate of each measurement and of the epoch, with
    fault exclusion (:func:`fault_exclusion`). Returns an :class:`EpochUpdate`.
    """
    n = len(obs)
    if n == 0:
        return EpochUpdate(x, P, 0, 0, 0.0, 0, False, np.zeros(0, dtype=bool))
    x = np.asarray(x, dtype=float)
    m = x.size
    iono, tropo = atmospheric_corrections(obs, x[_P], correct_ionosphere, correct_troposphere)
    d_iono, d_tropo = atmospheric_rates(obs, x[_P], x[_V], correct_ionosphere,
                                        correct_troposphere)
    P_hat, Pdot_hat, H_P, H_D, _ = predicted_measurements(obs, x, iono, tropo, d_iono, d_tropo)
    H = np.zeros((2 * n, m))
    H[:n, :N_STATES] = H_P
    H[n:, :N_STATES] = H_D
    ure = np.hypot(ure_sigma_m, multipath_sigma_m(obs, x[_P], *multipath))
    if m > N_STATES:
        s_p, s_d = _sigmas(obs, ure, rate_sigma_floor_m_s)
        r_i, r_t = rate_model_sigmas
        s_d = np.sqrt(s_d**2 + (r_i * d_iono) ** 2 + (r_t * d_tropo) ** 2)
        ch = np.full(n, -1) if channel is None else np.asarray(channel, dtype=int)
        has = ch >= 0
        s_p = np.where(has, s_p, np.hypot(s_p, sis_sigma_m))
        H[:n, _KI], H[:n, _KT] = iono, tropo
        H[n:, _KI], H[n:, _KT] = -d_iono, d_tropo
        H[np.flatnonzero(has), _SIS0 + ch[has]] = 1.0
        P_hat = P_hat + x[_KI] * iono + x[_KT] * tropo + np.where(has, x[_SIS0 + ch], 0.0)
        Pdot_hat = Pdot_hat - x[_KI] * d_iono + x[_KT] * d_tropo
    else:
        s_p, s_d = _sigmas(obs, ure, rate_sigma_floor_m_s,
                           (iono_model_sigma, tropo_model_sigma), iono, tropo, d_iono, d_tropo)
    y = np.concatenate([np.asarray(obs.pseudorange_m) - P_hat,
                        np.asarray(obs.pseudorange_rate_m_s) - Pdot_hat])
    r = np.concatenate([s_p, s_d]) ** 2
    keep = np.ones(n, dtype=bool)
    S = H @ P @ H.T + np.diag(r)
    fault = False
    if gate_sigma is not None:
        bad = np.abs(y) > gate_sigma * np.sqrt(np.diag(S))
        keep = ~(bad[:n] | bad[n:])
    if gate_probability is not None:
        keep, fault = fault_exclusion(y, S, n, gate_probability, keep)
    if not np.any(keep):
        return EpochUpdate(x, P, 0, n, 0.0, 0, fault, keep)
    if not np.all(keep):
        rows = np.concatenate([keep, keep])
        y, H, r, S = y[rows], H[rows], r[rows], S[np.ix_(rows, rows)]
    nis = _nis(y, S)
    K = np.linalg.solve(S, H @ P).T
    if consider:
        K[N_STATES:] = 0.0
    x_new = x + K @ y
    I_KH = np.eye(m) - K @ H
    P_new = I_KH @ P @ I_KH.T + (K * r) @ K.T
    n_used = int(keep.sum())
    return EpochUpdate(x_new, 0.5 * (P_new + P_new.T), n_used, n - n_used, nis, int(y.size),
                       fault, keep)


class GpsPvtFilter:
    """The receiver's position-velocity-clock Kalman filter (in E), with the slowly varying
    range errors as states.

    Dynamics: constant velocity in E driven by white acceleration of PSD q_a per axis (a
    launcher needs a large q_a, 100 m^2/s^3 by default: thrust, gravity and the Coriolis and
    centrifugal terms of E are all "unknown" acceleration to it), and the two-state clock of
    the receiver's oscillator (its Allan parameters). Measurements: the epoch's pseudoranges
    and rates (``kf_update``).

    The range errors that stay the same epoch after epoch are states, random constants (the
    augmented filter, ``range_bias_channels`` > 0): k_I and k_T, the broadcast ionosphere's and
    troposphere's relative errors (common to all satellites), and one signal-in-space bias per
    channel (the broadcast orbit and clock of the satellite it tracks, ``sis_sigma_m``; a
    channel that takes a new satellite starts again from that prior). As white noise they
    would be averaged over the epochs, mostly through the slow clock states, and the fix's
    covariance would shrink well below its error (VV01 ascent, seed 14: 1.6 m of sigma for 9 m
    of error). With ``range_bias_channels`` 0 the filter has its eight states and takes them
    as white (``ure_sigma_m`` then covers the signal in space as well).

    By default these states are *considered*, not estimated (a Schmidt-Kalman filter,
    ``consider_range_errors``): the gain's rows for them are zero, so their estimates stay
    at zero, and the Joseph update keeps the covariance of the actual errors, their
    correlations with the fix included. A receiver cannot tell one satellite's bias from its
    position in an epoch, and learns it only as the geometry turns, over minutes; estimated,
    the biases would shrink the fix's covariance through the ascent below the error the fix
    keeps, and the loosely coupled filter, whose fix-error states take their level from the
    fix's covariance, would overrate that error (position NEES 1.2 on VV01 seeds 1-11 when it
    was tried). Considered, the fix's covariance stays at the level of one epoch's geometry,
    as a receiver reports it.

    The white part of the range error, ``ure_sigma_m``, is the multipath of the pad and its
    tower: with ``pad_height_m`` it fades as exp(-dh / ``ure_fade_height_m``) with the
    estimated height dh above the pad, as the reflections do; in flight the white error is
    the thermal noise the receiver reports.

    Initialization: at the first epoch with at least four satellites, the least-squares PVT
    is the linearization point and the filter's first update starts from a wide prior about
    it, so that the first covariance holds the correlations of the fix with the range-error
    states. The filter keeps running on fewer satellites (its prediction, and the lines of
    sight it still has), but reports a *fix* (``valid``) only at an epoch that used four or
    more: below that a receiver reports dead reckoning, which a loosely coupled INS must not
    take as a measurement.
    """

    # the first update's prior about the least-squares point (1-sigma, m and m/s)
    _WIDE_POSITION_M = 1.0e3
    _WIDE_VELOCITY_M_S = 1.0e2

    def __init__(self, acceleration_psd_m2_s3: float = 100.0, clock_h0: float = TCXO.h0,
                 clock_h_minus2: float = TCXO.h_minus2, ure_sigma_m: float = 0.5,
                 rate_sigma_floor_m_s: float = 0.02, gate_sigma: float | None = None,
                 correct_ionosphere: bool = True, correct_troposphere: bool = True,
                 iono_model_sigma: float = 0.5, tropo_model_sigma: float = 0.05,
                 range_bias_channels: int = 12, sis_sigma_m: float = SIS_SIGMA_M,
                 consider_range_errors: bool = True, pad_height_m: float | None = None,
                 ure_fade_height_m: float = 300.0, multipath_zenith_sigma_m: float = 0.13,
                 multipath_horizon_sigma_m: float = 0.53,
                 multipath_elevation_scale_deg: float = 10.0, iono_rate_sigma: float = 1.0,
                 tropo_rate_sigma: float = 0.2, gate_probability: float | None = None,
                 health=None):
        """
        Args:
            acceleration_psd_m2_s3: q_a, the white acceleration's PSD per axis, m^2/s^3.
            clock_h0, clock_h_minus2: the receiver oscillator's Allan parameters (s, 1/s).
            ure_sigma_m: the white part of the range error added to the thermal sigmas, m
                (the pad's multipath, 0.5).
            rate_sigma_floor_m_s: added to the rate sigmas, m/s.
            iono_model_sigma, tropo_model_sigma: the relative errors of the broadcast
                ionosphere (Klobuchar corrects about half of the delay: 0.5) and of the
                troposphere model (0.05): the prior sigmas of k_I and k_T (the 8-state
                filter: each modelled delay times its sigma joins the white sigma).
            gate_sigma: innovation gate, in sigmas of each measurement (None: none).
            gate_probability: the chi-square gates of each measurement and of each epoch,
                with fault exclusion (:func:`fault_exclusion`), and the snapshot RAIM of
                the least squares that (re)starts the filter (:func:`raim_least_squares`);
                None: none.
            health: the health monitor's thresholds (a ``FilterHealthConfig``; None: the
                defaults): the filter restarts from least squares on a divergence alarm.
            correct_ionosphere, correct_troposphere: apply the broadcast delay models.
            range_bias_channels: signal-in-space bias states, one per receiver channel (12;
                0: the 8-state filter).
            sis_sigma_m: the signal-in-space range error per satellite, m (``SIS_SIGMA_M``):
                the range biases' prior sigma (unused by the 8-state filter: give it a
                ure_sigma_m that covers the signal in space, 1 m).
            consider_range_errors: the range-error states are consider states (True) or
                estimated (False).
            pad_height_m: the pad's ellipsoidal height, m, above which ure_sigma_m fades
                (None: it does not fade).
            ure_fade_height_m: the fade's scale height, m (300).
            multipath_zenith_sigma_m, multipath_horizon_sigma_m, multipath_elevation_scale_deg:
                the airframe's multipath, which does not fade (:func:`multipath_sigma_m`:
                DO-229's 0.13, 0.53 m, 10 deg; 0, 0: none), beside ure_sigma_m.
            iono_rate_sigma, tropo_rate_sigma: the augmented filter's white rate error, these
                fractions of the modelled delays' rates (:func:`kf_update`; 1 and 0.2: the
                slopes of the models' height profiles; 0: none).
        """
        if range_bias_channels < 0:
            raise ValueError(f"range_bias_channels must be >= 0, got {range_bias_channels}")
        self.acceleration_psd_m2_s3 = float(acceleration_psd_m2_s3)
        self.clock_h0 = float(clock_h0)
        self.clock_h_minus2 = float(clock_h_minus2)
        self.ure_sigma_m = float(ure_sigma_m)
        self.rate_sigma_floor_m_s = float(rate_sigma_floor_m_s)
        self.gate_sigma = gate_sigma
        self.correct_ionosphere = bool(correct_ionosphere)
        self.correct_troposphere = bool(correct_troposphere)
        self.iono_model_sigma = float(iono_model_sigma)
        self.tropo_model_sigma = float(tropo_model_sigma)
        self.range_bias_channels = int(range_bias_channels)
        self.sis_sigma_m = float(sis_sigma_m)
        self.consider_range_errors = bool(consider_range_errors)
        self.pad_height_m = None if pad_height_m is None else float(pad_height_m)
        self.ure_fade_height_m = float(ure_fade_height_m)
        self.multipath = (float(multipath_zenith_sigma_m), float(multipath_horizon_sigma_m),
                          math.radians(float(multipath_elevation_scale_deg)))
        self.rate_model_sigmas = (float(iono_rate_sigma), float(tropo_rate_sigma))
        self.gate_probability = None if gate_probability is None else float(gate_probability)
        self.monitor = HealthMonitor.from_config(health)
        self.health = self.monitor.initial()
        self.reset()

    @property
    def n_states(self) -> int:
        """8, or 10 plus the channels for the augmented filter."""
        c = self.range_bias_channels
        return N_STATES if c == 0 else _SIS0 + c

    def like(self) -> GpsPvtFilter:
        """A new filter with this one's parameters, no estimate and a healthy monitor."""
        kf = copy.copy(self)  # the parameters are scalars; reset() gives it its own arrays
        kf.reset()
        kf.health = kf.monitor.initial()
        return kf

    def reset(self):
        """Forget the estimate (the next step initializes from least squares)."""
        n = self.n_states
        self.x = np.zeros(n)
        self.P = np.zeros((n, n))
        self.slot_prn = np.zeros(self.range_bias_channels, dtype=int)
        self.t_s = float("nan")
        self.initialized = False
        self.n_used = 0
        self.n_excluded = 0
        self.dops = _NAN5

    def initialize(self, t_s: float, x, P, slot_prn=None):
        """Set the estimate at t_s: the whole state (x (n,), P (n, n), the channels' PRNs, 0
        for a free one), or x (8,), P (8, 8) with the range-error states at their priors."""
        x = np.asarray(x, dtype=float)
        P = np.asarray(P, dtype=float)
        n = self.n_states
        if x.size == n:
            self.x, self.P = x.copy(), P.copy()
        elif x.size == N_STATES:
            self.x = np.zeros(n)
            self.P = np.diag(self._prior_variances())
            self.x[:N_STATES] = x
            self.P[:N_STATES, :N_STATES] = P
        else:
            raise ValueError(f"x must have {N_STATES} or {n} states, got {x.size}")
        self.slot_prn = (np.zeros(self.range_bias_channels, dtype=int) if slot_prn is None
                         else np.asarray(slot_prn, dtype=int).copy())
        self.t_s = float(t_s)
        self.initialized = True

    def _prior_variances(self) -> np.ndarray:
        """The priors of the states after the eight (k_I, k_T, the range biases)."""
        c = self.range_bias_channels
        return np.array([0.0] * N_STATES + [self.iono_model_sigma**2, self.tropo_model_sigma**2]
                        + [self.sis_sigma_m**2] * c)[:self.n_states]

    def predict(self, t_s: float, a_E=None):
        """Propagate the estimate to t_s (``kf_predict``)."""
        dt = t_s - self.t_s
        if dt > 0.0:
            self.x, self.P = kf_predict(self.x, self.P, dt, self.acceleration_psd_m2_s3,
                                        self.clock_h0, self.clock_h_minus2, a_E)
            self.t_s = float(t_s)

    def _channels(self, observables) -> np.ndarray | None:
        """Each tracked satellite's range-bias slot (-1: none free); a slot that takes a new
        satellite restarts from its prior, uncorrelated with the rest."""
        c = self.range_bias_channels
        if c == 0:
            return None
        prns = np.asarray(observables.prn, dtype=int)
        channel = np.full(prns.size, -1)
        for i, prn in enumerate(prns):
            hit = np.flatnonzero(self.slot_prn == prn)
            if hit.size:
                channel[i] = hit[0]
        tracked = set(prns.tolist())
        for i in np.flatnonzero(channel < 0):
            free = [j for j in range(c)
                    if self.slot_prn[j] == 0 or self.slot_prn[j] not in tracked]
            if not free:
                break
            j = free[0]
            self.slot_prn[j] = prns[i]
            channel[i] = j
            k = _SIS0 + j
            self.x[k] = 0.0
            self.P[k, :] = 0.0
            self.P[:, k] = 0.0
            self.P[k, k] = self.sis_sigma_m**2
        return channel

    def white_sigma_m(self, p_E) -> float:
        """The white range error beyond the thermal noise at p_E (m in E), m: ``ure_sigma_m``,
        faded with the height above the pad when the pad's height is given."""
        if self.pad_height_m is None or self.ure_sigma_m == 0.0:
            return self.ure_sigma_m
        p = np.asarray(p_E, dtype=float)
        if np.linalg.norm(p) < _NEAR_EARTH_M:  # not a position yet: the pad's value
            return self.ure_sigma_m
        h = geodetic_from_xyz(float(p[0]), float(p[1]), float(p[2]))[2]
        return self.ure_sigma_m * math.exp(-max(h - self.pad_height_m, 0.0)
                                           / self.ure_fade_height_m)

    def update(self, observables) -> int:
        """Update with one epoch (at the filter's time), gated (``gate_probability``), and
        show it to the health monitor (an epoch whose gate left fewer than four of five or
        more satellites counts as rejected: five in a row restart the filter); returns the
        satellites used."""
        channel = self._channels(observables)
        res = kf_epoch_update(
            self.x, self.P, observables, ure_sigma_m=self.white_sigma_m(self.x[_P]),
            rate_sigma_floor_m_s=self.rate_sigma_floor_m_s,
            iono_model_sigma=self.iono_model_sigma, tropo_model_sigma=self.tropo_model_sigma,
            gate_sigma=self.gate_sigma, gate_probability=self.gate_probability,
            correct_ionosphere=self.correct_ionosphere,
            correct_troposphere=self.correct_troposphere, channel=channel,
            sis_sigma_m=self.sis_sigma_m, consider=self.consider_range_errors,
            multipath=self.multipath, rate_model_sigmas=self.rate_model_sigmas)
        self.x, self.P, self.n_used, self.n_excluded = res.x, res.P, res.n_used, res.n_excluded
        # a gate that leaves fewer satellites than a fix needs, of a sky that offers enough,
        # has parted the estimate from the sky (an outage under thrust, which the constant-
        # velocity prediction cannot bridge): to the monitor, a rejected epoch
        parted = len(observables) > 4 and res.n_used < 4 and self.gate_probability is not None
        self.monitor.epoch(self.health, observables.t_s, res.nis, res.dof, len(observables),
                           0 if parted else res.n_used)
        self.monitor.covariance(self.health, observables.t_s, self.P, self.P[:6, :6])
        used = observables if res.n_excluded == 0 else observables.subset(res.used)
        self.dops = geometry_dops(used, self.x[_P])
        return self.n_used

    def _first_fix(self, obs) -> PvtResult:
        """The least squares that (re)starts the filter, with RAIM when gated."""
        options = dict(ure_sigma_m=self.ure_sigma_m,
                       rate_sigma_floor_m_s=self.rate_sigma_floor_m_s,
                       iono_model_sigma=self.iono_model_sigma,
                       tropo_model_sigma=self.tropo_model_sigma,
                       correct_ionosphere=self.correct_ionosphere,
                       correct_troposphere=self.correct_troposphere)
        if self.gate_probability is None:
            return least_squares_pvt(obs, **options), obs
        result, keep = raim_least_squares(obs, self.gate_probability, **options)
        return result, obs if keep.all() else obs.subset(keep)

    def step(self, observables, a_E=None) -> msg.GpsSolution:
        """Process one epoch: initialize from least squares, or predict to it and update. A
        filter whose monitor raised ``divergence`` (every measurement rejected for epochs on
        end: its estimate has left the sky's) restarts from this epoch's least squares."""
        obs = observables
        if self.initialized and int(self.monitor.active(self.health)) & DIVERGENCE:
            self.reset()
            self.monitor.reset_window(self.health)
        if not self.initialized:
            result, obs_used = self._first_fix(obs)
            self.n_excluded = len(obs) - len(obs_used)
            if not result.solution.valid:
                return _invalid(obs, source="gps_kf")
            obs = obs_used
            if self.range_bias_channels == 0:
                self.initialize(obs.t_s, state_of(result.solution), result.solution.covariance)
                self.n_used = len(obs)
                self.n_excluded = len(observables) - len(obs)
            else:  # the first update from a wide prior about the least-squares point
                wp, wv = self._WIDE_POSITION_M**2, self._WIDE_VELOCITY_M_S**2
                P0 = np.diag([wp] * 3 + [wv] * 3 + [wp, wv])
                self.initialize(obs.t_s, state_of(result.solution), P0)
                self.update(obs)
                self.n_excluded += len(observables) - len(obs)
            self.dops = geometry_dops(obs, self.x[_P])
        else:
            self.predict(obs.t_s, a_E)
            self.update(obs)
        return self.solution(observables)

    def solution(self, observables=None) -> msg.GpsSolution:
        """The estimate as a ``GpsSolution`` (its time and GPS time from ``observables``),
        with the 8-state marginal of the covariance."""
        week = 0 if observables is None else observables.gps_week
        seconds = 0.0 if observables is None else observables.gps_seconds
        return msg.GpsSolution.make(self.t_s, week, seconds, self.x[_P], self.x[_V],
                                    self.x[_B] / C, self.x[_D] / C,
                                    self.P[:N_STATES, :N_STATES], self.dops,
                                    self.n_used, valid=self.initialized and self.n_used >= 4,
                                    source="gps_kf", n_excluded=self.n_excluded,
                                    alarms=int(self.monitor.active(self.health)))


# the navigator's discrete state: [t_s, valid (the estimator holds a state), n_satellites,
# gps_week, gps_seconds, DOPs (5), fix (the last epoch gave a fix), satellites excluded, x (n),
# P (n x n, row major), the range-bias channels' PRNs (c), the health monitor's vector (h)]
_S_T, _S_VALID, _S_N, _S_WEEK, _S_SECONDS = 0, 1, 2, 3, 4
_S_DOPS = slice(5, 10)
_S_FIX = 10
_S_EXCLUDED = 11
_S_X0 = 12


def navigator_state_size(n_states: int = N_STATES, channels: int = 0,
                         health_size: int = 0) -> int:
    """The size of a :class:`GpsNavigator`'s discrete state for an n-state estimator."""
    return _S_X0 + n_states + n_states * n_states + channels + health_size


class GpsNavigator(LeafSystem):
    """The GPS receiver's navigation: least-squares PVT or its Kalman filter, in E.

    .. pydrake_system::

        name: GpsNavigator
        input_ports:
        - observables
        output_ports:
        - gps_solution

    Ports (contracts in :mod:`lvnav.messages`):
        observables: ``GpsObservables`` of the ``GpsReceiver``.
        gps_solution: abstract ``GpsSolution`` of the last processed epoch: antenna position
            (m) and velocity relative to E (m/s) in E, clock bias (s) and drift (s/s), the
            8-state covariance (m, m/s), DOPs, satellites used, ``source`` "gps_ls" or
            "gps_kf"; invalid before the first fix and at an epoch with fewer than four
            satellites used. Computed from the discrete state only (no direct feedthrough).

    Modes: "kf" (default), :class:`GpsPvtFilter`, the receiver's own filter, the first filter
    of the paper's loosely coupled scheme; "ls", :func:`least_squares_pvt` at every epoch
    (from the previous solution), invalid below four satellites.

    Timing: a periodic *discrete* update with the receiver's period and offset; the receiver's
    update is unrestricted, so this navigator reads the epoch of the same instant (DESIGN
    section 10), each epoch once (the state keeps the last one's time).

    Assumptions and limitations: single-epoch outlier handling only by the filter's optional
    gate (no RAIM); the filter's dynamics are constant velocity in E (the "aggressive" loose
    scheme's INS acceleration goes through :meth:`GpsPvtFilter.predict`, not this system);
    clock steering and the receiver's time tag are not modelled (the epoch is true GPS time).

    Paper: section II, the loosely coupled systems' first Kalman filter, "a part of the
    satellite receiver"; Introduction, problem 6.
    """

    def __init__(self, mode: str = "kf", period_s: float = 1.0, offset_s: float = 0.0,
                 pvt_filter: GpsPvtFilter | None = None, ure_sigma_m: float = 1.0,
                 correct_ionosphere: bool = True, correct_troposphere: bool = True):
        """
        Args:
            mode: "kf" or "ls".
            period_s, offset_s: the receiver's epoch period and offset, s.
            pvt_filter: the filter's parameters for "kf" (a ``GpsPvtFilter``, as a template:
                its estimate lives in this system's state); default ``GpsPvtFilter()``.
            ure_sigma_m, correct_ionosphere, correct_troposphere: the least squares' settings
                for "ls" (the filter has its own).
        """
        super().__init__()
        if mode not in ("kf", "ls"):
            raise ValueError(f"mode must be 'kf' or 'ls', got {mode!r}")
        if not period_s > 0.0:
            raise ValueError(f"period_s must be > 0, got {period_s}")
        self._mode = mode
        self._template = GpsPvtFilter() if pvt_filter is None else pvt_filter
        self._ls = dict(ure_sigma_m=ure_sigma_m, iono_model_sigma=self._template.iono_model_sigma,
                        tropo_model_sigma=self._template.tropo_model_sigma,
                        correct_ionosphere=correct_ionosphere,
                        correct_troposphere=correct_troposphere)
        kf = mode == "kf"
        self._n = self._template.n_states if kf else N_STATES
        self._c = self._template.range_bias_channels if kf else 0
        monitor = self._template.monitor
        x0 = np.zeros(navigator_state_size(self._n, self._c, monitor.size))
        x0[_S_T] = np.nan
        x0[_S_DOPS] = np.nan
        x0[-monitor.size:] = monitor.initial()
        self._obs = self.DeclareAbstractInputPort(
            "observables", AbstractValue.Make(msg.GPS_OBSERVABLES_NONE))
        self._state = self.DeclareDiscreteState(x0)
        self.DeclareAbstractOutputPort(
            "gps_solution", lambda: AbstractValue.Make(msg.GPS_SOLUTION_INVALID), self._calc,
            prerequisites_of_calc={self.discrete_state_ticket(self._state)})
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, offset_s, self._update)

    @property
    def mode(self) -> str:
        return self._mode

    def _filter_from(self, s) -> GpsPvtFilter:
        kf = self._template.like()
        if s[_S_VALID] > 0.5:
            x, P, slots = self._unpack(s)
            kf.initialize(s[_S_T], x, P, slots)
        kf.health = s[self._health].copy()
        return kf

    @property
    def _health(self) -> slice:
        n = self._n
        start = _S_X0 + n + n * n + self._c
        return slice(start, start + self._template.monitor.size)

    def _unpack(self, s):
        n = self._n
        x = s[_S_X0:_S_X0 + n]
        P = s[_S_X0 + n:_S_X0 + n + n * n].reshape(n, n)
        return x, P, s[_S_X0 + n + n * n:self._health.start].astype(int)

    def _pack(self, s, x, P, slots=()):
        n = self._n
        s[_S_X0:_S_X0 + n] = x
        s[_S_X0 + n:_S_X0 + n + n * n] = np.asarray(P).reshape(-1)
        s[_S_X0 + n + n * n:self._health.start] = slots

    def _update(self, context, discrete_state):
        obs = self._obs.Eval(context)
        s = np.array(context.get_discrete_state(self._state).get_value())
        if not obs.valid or (np.isfinite(s[_S_T]) and obs.t_s <= s[_S_T]):
            return EventStatus.DidNothing()
        if self._mode == "kf":
            kf = self._filter_from(s)
            sol = kf.step(obs)
            held = kf.initialized  # the filter runs on below four satellites, without a fix
        else:
            x0 = self._unpack(s)[0] if s[_S_VALID] > 0.5 else None
            sol = least_squares_pvt(obs, x0, **self._ls).solution
            held = sol.valid
        s[_S_T] = obs.t_s
        s[_S_WEEK] = obs.gps_week
        s[_S_SECONDS] = obs.gps_seconds
        s[_S_N] = sol.n_satellites
        s[_S_DOPS] = (sol.gdop, sol.pdop, sol.hdop, sol.vdop, sol.tdop)
        s[_S_FIX] = 1.0 if sol.valid else 0.0
        s[_S_EXCLUDED] = sol.n_excluded
        if self._mode == "kf":
            s[self._health] = kf.health
        if held:
            s[_S_VALID] = 1.0
            if self._mode == "kf":
                self._pack(s, kf.x, kf.P, kf.slot_prn)
            else:
                self._pack(s, state_of(sol), sol.covariance)
        else:  # no fix (ls), or a filter that restarted and has no fix to start from yet
            s[_S_VALID] = 0.0
        discrete_state.get_mutable_vector(self._state).SetFromVector(s)
        return EventStatus.Succeeded()

    def _calc(self, context, output):
        s = context.get_discrete_state(self._state).get_value()
        if not np.isfinite(s[_S_T]):
            output.set_value(msg.GPS_SOLUTION_INVALID)
            return
        x, P, _ = self._unpack(s)
        output.set_value(msg.GpsSolution.make(
            s[_S_T], int(s[_S_WEEK]), s[_S_SECONDS], x[_P], x[_V], x[_B] / C, x[_D] / C,
            P[:N_STATES, :N_STATES], s[_S_DOPS], int(s[_S_N]), valid=bool(s[_S_FIX] > 0.5),
            source="gps_" + self._mode, n_excluded=int(s[_S_EXCLUDED]),
            alarms=int(self._template.monitor.active(s[self._health]))))


__all__ = [
    "N_STATES",
    "GpsNavigator",
    "GpsPvtFilter",
    "PvtResult",
    "atmospheric_corrections",
    "atmospheric_rates",
    "geometry_dops",
    "kf_predict",
    "kf_update",
    "least_squares_pvt",
    "navigator_state_size",
    "predicted_measurements",
    "pv_clock_process_noise",
    "state_of",
    "transition",
]
