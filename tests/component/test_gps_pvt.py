"""The GPS receiver's navigation: least-squares PVT, its DOPs and covariance, the 8-state
Kalman filter, and the GpsNavigator system.

References: noise-free pseudoranges of the receiver model (their exact solution is the true
state, to the round-off of the light-time iteration); the linearized least-squares error
covariance (H^T W H)^-1 (any estimation textbook, e.g. Kaplan and Hegarty, "Understanding
GPS", 2nd ed., section 7.3.1) and the chi-square distribution of its normalized errors; the
real broadcast ephemeris brdc1820.10n (tests/data/gnss/README.md; PRN 1 excluded as the README
advises) for the geometry of a static receiver on the Kourou pad (lat 5.236 deg,
lon -52.775 deg, h 20 m).
"""

import dataclasses
import math

import numpy as np
import pytest
from conftest import gnss_path
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from scipy.stats import chi2

from lvnav import messages as msg
from lvnav.frames import R_EN_enu, geodetic_to_ecef
from lvnav.models.gnss import dilution_of_precision, read_navigation_file
from lvnav.navigation.filter_config import GpsReceiverFilterConfig
from lvnav.navigation.gps_pvt import (
    SIS_SIGMA_M,
    GpsNavigator,
    GpsPvtFilter,
    atmospheric_rates,
    fault_exclusion,
    geometry_dops,
    kf_update,
    least_squares_pvt,
    multipath_sigma_m,
    raim_least_squares,
    state_of,
)
from lvnav.sensors.gps.errors import EphemerisErrorSigmas
from lvnav.sensors.gps.receiver_model import ReceiverConfig, ReceiverModel
from lvnav.sensors.gps_constellation import GpsConstellationModel

KOUROU = (math.radians(5.236), math.radians(-52.775), 20.0)
EPOCH = (1590, 388800.0)  # 2010-07-01 12:00 GPST
R_EN = R_EN_enu(*KOUROU[:2])
R_EB_NOSE_UP = R_EN @ np.column_stack([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
NO_ERRORS = ReceiverConfig(ionosphere=False, troposphere=False, multipath_enabled=False,
                               noise=False)
NOISE_ONLY = dataclasses.replace(NO_ERRORS, noise=True)


@pytest.fixture(scope="module")
def constellation():
    nav = read_navigation_file(gnss_path("brdc1820.10n"))
    return GpsConstellationModel(nav, *EPOCH, exclude_prns=(1,))


def _epochs(constellation, params, t, p_E, v_E, seed=0, R_EB=R_EB_NOSE_UP):
    """Observables of the receiver model at times t along positions p_E(t), velocities v_E."""
    model = ReceiverModel(params, np.random.default_rng(seed), KOUROU[2])
    x = model.initial_state()
    out = []
    for k, tk in enumerate(t):
        obs, x, ep = model.epoch(x, float(tk), p_E[k], v_E[k], R_EB,
                                 constellation.satellites_at(float(tk)))
        out.append((obs, ep))
    return out


def test_least_squares_recovers_the_exact_state(constellation):
    """Reference: noise-free pseudoranges and rates of a receiver at 50 km moving at 2.3 km/s
    with a 0.1 ms clock bias: the solution is the true position (1 mm), velocity (1e-5 m/s)
    and clock; from the Earth's centre in a few iterations."""
    p = geodetic_to_ecef(KOUROU[0], KOUROU[1], 50e3)
    v = np.array([1000.0, -2000.0, 500.0])
    (obs, ep), = _epochs(constellation, NO_ERRORS, [10.0], [p], [v], seed=5)
    assert len(obs) >= 8
    r = least_squares_pvt(obs, correct_ionosphere=False, correct_troposphere=False)
    s = r.solution
    assert r.converged and s.valid and s.source == "gps_ls" and r.iterations <= 8
    assert np.linalg.norm(s.p_E - p) < 1e-3
    assert np.linalg.norm(s.v_E - v) < 1e-5
    assert s.clock_bias_s == pytest.approx(ep.clock[0], abs=1e-12)
    assert s.clock_drift == pytest.approx(ep.clock[1], abs=1e-13)
    assert np.max(np.abs(r.residuals_m)) < 1e-3
    # the same from bare arrays
    arrays = msg.GpsObservables.make(obs.t_s, obs.gps_week, obs.gps_seconds, obs.prn,
                                     obs.pseudorange_m, obs.pseudorange_rate_m_s, obs.sat_p_E,
                                     obs.sat_v_E, obs.sat_clock_s, obs.sat_clock_drift)
    r2 = least_squares_pvt(arrays, correct_ionosphere=False, correct_troposphere=False)
    assert np.linalg.norm(r2.solution.p_E - p) < 1e-3


def test_dops_and_covariance_of_the_solution(constellation):
    """Reference: definitions, the solution's DOPs are the unit-weight DOPs of its lines of
    sight; with equal sigmas the position covariance is sigma^2 times the unit-weight one, so
    sqrt(trace) = PDOP sigma; below four satellites there is no solution."""
    p = geodetic_to_ecef(*KOUROU)
    (obs, _), = _epochs(constellation, NO_ERRORS, [0.0], [p], [np.zeros(3)])
    r = least_squares_pvt(obs, weighted=False, correct_ionosphere=False,
                          correct_troposphere=False)
    u = (np.asarray(obs.sat_p_E) - p) / np.linalg.norm(np.asarray(obs.sat_p_E) - p, axis=1,
                                                         keepdims=True)
    ref = dilution_of_precision(u, *KOUROU[:2])
    got = (r.solution.gdop, r.solution.pdop, r.solution.hdop, r.solution.vdop,
           r.solution.tdop)
    assert got == pytest.approx(ref, rel=1e-5)
    assert math.sqrt(np.trace(r.solution.covariance[:3, :3])) == pytest.approx(
        r.solution.pdop, rel=1e-6)
    assert geometry_dops(obs, p) == pytest.approx(ref, rel=1e-5)
    few = msg.GpsObservables.make(obs.t_s, obs.gps_week, obs.gps_seconds, obs.prn[:3],
                                  obs.pseudorange_m[:3], obs.pseudorange_rate_m_s[:3],
                                  obs.sat_p_E[:3], obs.sat_v_E[:3], obs.sat_clock_s[:3],
                                  obs.sat_clock_drift[:3])
    assert not least_squares_pvt(few).solution.valid


def test_atmospheric_corrections_match_the_receiver_models(constellation):
    """Reference: the same broadcast models on both sides (Klobuchar with the Chapman factor,
    Saastamoinen; the truth set to those models, ``klobuchar_scaled`` and
    ``saastamoinen_scaled``): with zero model errors the corrected solution is within 5 cm;
    uncorrected, the delays bias it by metres."""
    params = dataclasses.replace(NO_ERRORS, ionosphere=True, troposphere=True,
                                 ionosphere_truth="klobuchar_scaled",
                                 troposphere_truth="saastamoinen_scaled",
                                 ionosphere_model_error_sigma=0.0,
                                 troposphere_model_error_sigma=0.0)
    p = geodetic_to_ecef(KOUROU[0], KOUROU[1], 3000.0)
    (obs, ep), = _epochs(constellation, params, [0.0], [p], [np.zeros(3)])
    assert np.min(ep.troposphere_m) > 1.0 and np.min(ep.ionosphere_m) > 0.5
    good = least_squares_pvt(obs).solution
    bad = least_squares_pvt(obs, correct_ionosphere=False, correct_troposphere=False).solution
    assert np.linalg.norm(good.p_E - p) < 0.05
    assert np.linalg.norm(bad.p_E - p) > 1.0


def test_static_receiver_error_consistent_with_dop(constellation):
    """Acceptance (issue 5): a static receiver on the Kourou pad, 1000 epochs at 1 s on the
    real brdc1820.10n geometry. The range errors are made independent between epochs: only the
    tracking loops' thermal noise is on (white by construction; multipath, ionosphere,
    troposphere and the ephemeris errors off; the clock is estimated). The empirical 95th
    percentile of the horizontal error is within 20 % of the one predicted by each epoch's
    covariance (H^T W H)^-1 (its ENU horizontal block, a mixture over the epochs), and the
    normalized 3D errors e^T P^-1 e average 3 (chi-square, 3 degrees of freedom) within 10 %.
    """
    p = geodetic_to_ecef(*KOUROU)
    n = 1000
    t = np.arange(n, dtype=float)
    epochs = _epochs(constellation, NOISE_ONLY, t, np.tile(p, (n, 1)), np.zeros((n, 3)),
                     seed=2024)
    R_NE = R_EN.T
    err_h, nees, predicted = [], [], []
    rng = np.random.default_rng(99)
    pdop, sigma, err_3d, trace = [], [], [], []
    for obs, _ in epochs:
        s = least_squares_pvt(obs, correct_ionosphere=False, correct_troposphere=False).solution
        assert s.valid
        e = R_NE @ (s.p_E - p)
        P = R_NE @ s.covariance[:3, :3] @ R_NE.T
        err_h.append(math.hypot(e[0], e[1]))
        nees.append(e @ np.linalg.solve(P, e))
        draws = rng.multivariate_normal(np.zeros(2), P[:2, :2], size=200)
        predicted.append(np.hypot(draws[:, 0], draws[:, 1]))
        err_3d.append(e @ e)
        trace.append(np.trace(P))
        pdop.append(s.pdop)
        sigma.append(np.sqrt(np.mean(np.asarray(obs.sigma_pseudorange_m) ** 2)))
    empirical_95 = np.percentile(err_h, 95)
    predicted_95 = np.percentile(np.concatenate(predicted), 95)
    assert empirical_95 == pytest.approx(predicted_95, rel=0.20)
    assert np.mean(nees) == pytest.approx(3.0, rel=0.10)
    # the RMS 3D error is the RMS of sqrt(trace P), and PDOP times the RMS thermal sigma has
    # its scale (the weights are unequal, so only roughly)
    assert math.sqrt(np.mean(err_3d)) == pytest.approx(math.sqrt(np.mean(trace)), rel=0.10)
    assert 0.7 < math.sqrt(np.mean(trace)) / np.mean(np.array(pdop) * np.array(sigma)) < 1.1


@pytest.mark.parametrize("model_sigma", [0.5, 0.0])
def test_fix_covariance_covers_the_atmosphere_models_errors(constellation, model_sigma):
    """Reference: the chi-square bound of the average NEES over 200 independent receivers
    (Bar-Shalom, Li and Kirubarajan 2001, section 5.4.2: 200 times it is chi-square with 600
    dof). Each receiver on the pad draws its own errors of the broadcast ionosphere and
    troposphere models (k_I of sigma 0.5, k_T of 0.05, the receiver model's defaults) and its
    thermal noise. With the models' sigmas in the weights the fix's covariance covers the
    errors: the average is below the upper bound (below 3, too: k_I is common to all
    satellites, and most of it goes into the clock, which the per-satellite sigmas do not
    know). Without them (0) the same check fails."""
    params = dataclasses.replace(NO_ERRORS, ionosphere=True, troposphere=True, noise=True)
    p = geodetic_to_ecef(*KOUROU)
    nees = []
    for seed in range(200):
        (obs, _), = _epochs(constellation, params, [0.0], [p], [np.zeros(3)], seed=seed)
        s = least_squares_pvt(obs, iono_model_sigma=model_sigma,
                              tropo_model_sigma=0.1 * model_sigma).solution
        e = s.p_E - p
        nees.append(e @ np.linalg.solve(s.covariance[:3, :3], e))
    upper = chi2.ppf(0.975, 600) / 200
    if model_sigma > 0.0:
        assert np.mean(nees) < upper
    else:
        assert np.mean(nees) > upper


def _constant_velocity(constellation, n, v, params=NOISE_ONLY, seed=11):
    p0 = geodetic_to_ecef(KOUROU[0], KOUROU[1], 10e3)
    t = np.arange(n, dtype=float)
    p = p0 + t[:, None] * v
    epochs = _epochs(constellation, params, t, p, np.tile(v, (n, 1)), seed=seed)
    return t, p, epochs


def test_filter_converges_on_a_constant_velocity_track(constellation):
    """Reference: the filter's own model (a constant-velocity track, white acceleration of
    small PSD): after 300 s the velocity error is a few cm/s, the errors are within
    3 sigma of its covariance, and the position is steadier than the epoch-by-epoch least
    squares."""
    v = np.array([120.0, -80.0, 40.0])
    t, p, epochs = _constant_velocity(constellation, 300, v)
    kf = GpsPvtFilter(acceleration_psd_m2_s3=1e-4, ure_sigma_m=0.0, rate_sigma_floor_m_s=0.0,
                      correct_ionosphere=False, correct_troposphere=False)
    kf_err, ls_err = [], []
    for k, (obs, _) in enumerate(epochs):
        sol = kf.step(obs)
        ls = least_squares_pvt(obs, correct_ionosphere=False, correct_troposphere=False)
        kf_err.append(sol.p_E - p[k])
        ls_err.append(ls.solution.p_E - p[k])
    assert sol.valid and sol.source == "gps_kf" and sol.n_satellites >= 6
    sig = np.sqrt(np.diag(sol.covariance))
    assert np.all(np.abs(sol.p_E - p[-1]) < 3 * sig[:3])
    assert np.all(np.abs(sol.v_E - v) < 3 * sig[3:6])
    assert np.linalg.norm(sol.v_E - v) < 0.05
    kf_rms = np.sqrt(np.mean(np.sum(np.array(kf_err[-100:]) ** 2, axis=1)))
    ls_rms = np.sqrt(np.mean(np.sum(np.array(ls_err[-100:]) ** 2, axis=1)))
    assert kf_rms < 0.5 * ls_rms


def test_filter_uses_fewer_than_four_satellites(constellation):
    """Reference: the Kalman update needs no minimum number of measurements: with three
    satellites after initialization it still updates (and least squares cannot); but it
    reports no fix below four (a receiver's dead reckoning, which a loosely coupled INS must
    not take as a measurement)."""
    v = np.array([10.0, 0.0, 0.0])
    _, _, epochs = _constant_velocity(constellation, 3, v)
    kf = GpsPvtFilter(correct_ionosphere=False, correct_troposphere=False)
    kf.step(epochs[0][0])
    obs = epochs[1][0]
    few = msg.GpsObservables.make(obs.t_s, obs.gps_week, obs.gps_seconds, obs.prn[:3],
                                  obs.pseudorange_m[:3], obs.pseudorange_rate_m_s[:3],
                                  obs.sat_p_E[:3], obs.sat_v_E[:3], obs.sat_clock_s[:3],
                                  obs.sat_clock_drift[:3], obs.cn0_dbhz[:3],
                                  obs.sigma_pseudorange_m[:3], obs.sigma_rate_m_s[:3])
    kf.predict(few.t_s)
    predicted = np.trace(kf.P)
    assert kf.update(few) == 3
    sol = kf.solution(few)
    assert not sol.valid and sol.n_satellites == 3 and math.isnan(sol.pdop)
    assert np.trace(kf.P) < predicted


class ObservablesSource(LeafSystem):
    """Replays a list of GpsObservables, epoch k at t = k (a stand-in for the receiver)."""

    def __init__(self, observables):
        super().__init__()
        self._obs = observables
        self._x = self.DeclareAbstractState(AbstractValue.Make(msg.GPS_OBSERVABLES_NONE))
        self.DeclareStateOutputPort("observables", self._x)
        self.DeclarePeriodicUnrestrictedUpdateEvent(1.0, 0.0, self._update)

    def _update(self, context, state):
        k = int(round(context.get_time()))
        if k < len(self._obs):
            state.get_mutable_abstract_state(self._x).set_value(self._obs[k])


@pytest.mark.parametrize("mode", ["ls", "kf"])
def test_navigator_system_equals_the_functions(constellation, mode):
    """Reference: the plain functions (the system is a thin shell): the GpsNavigator's
    solution at each epoch equals least_squares_pvt (from the previous solution) or the
    GpsPvtFilter stepped by hand; each epoch is read at its own instant."""
    v = np.array([30.0, 20.0, -10.0])
    _, _, epochs = _constant_velocity(constellation, 6, v, seed=4)
    observables = [o for o, _ in epochs]
    b = DiagramBuilder()
    src = b.AddNamedSystem("receiver", ObservablesSource(observables))
    nav = b.AddNamedSystem("gps_navigator", GpsNavigator(mode))
    b.Connect(src.get_output_port(), nav.get_input_port())
    sim = Simulator(b.Build())
    sim.Initialize()
    kf = GpsPvtFilter()
    x0 = None
    for k, obs in enumerate(observables):
        sim.AdvanceTo(k + 0.5)
        got = nav.get_output_port().Eval(nav.GetMyContextFromRoot(sim.get_context()))
        if mode == "ls":
            ref = least_squares_pvt(obs, x0, ure_sigma_m=1.0,
                                    iono_model_sigma=kf.iono_model_sigma,
                                    tropo_model_sigma=kf.tropo_model_sigma).solution
            x0 = state_of(ref)
        else:
            ref = kf.step(obs)
        assert got.t_s == k and got.valid and got.source == "gps_" + mode
        assert got.p_E == pytest.approx(ref.p_E, abs=1e-6)
        assert got.v_E == pytest.approx(ref.v_E, abs=1e-8)
        assert got.clock_bias_s == pytest.approx(ref.clock_bias_s, abs=1e-15)
        assert got.covariance == pytest.approx(ref.covariance, rel=1e-9, abs=1e-12)
        assert got.pdop == pytest.approx(ref.pdop, rel=1e-9)


def test_invalid_before_the_first_epoch():
    """Reference: the documented model value of gps_solution (no fix yet)."""
    nav = GpsNavigator()
    ctx = nav.CreateDefaultContext()
    nav.get_input_port().FixValue(ctx, AbstractValue.Make(msg.GPS_OBSERVABLES_NONE))
    sol = nav.get_output_port().Eval(ctx)
    assert not sol.valid and sol.source == "none"


@pytest.fixture(scope="module")
def climbing_receivers():
    """40 receivers, each with its own errors of the broadcast orbits and clocks (a
    constellation drawn per receiver, the default ``EphemerisErrorSigmas``), of the broadcast
    ionosphere and troposphere models and its thermal noise, on the same track: a climb at
    constant velocity from 10 km, 120 epochs at 1 s. Returns (truth p_E per epoch, the list
    of each receiver's observables)."""
    nav = read_navigation_file(gnss_path("brdc1820.10n"))
    n = 120
    t = np.arange(n, dtype=float)
    v = R_EN @ np.array([300.0, 200.0, 400.0])
    p = geodetic_to_ecef(KOUROU[0], KOUROU[1], 10e3) + t[:, None] * v
    # the atmosphere truths of the onboard models' own form (Klobuchar and Saastamoinen times
    # one constant error each): the constant range errors this test is about
    params = dataclasses.replace(ReceiverConfig(), multipath_enabled=False,
                                 ionosphere_truth="klobuchar_scaled",
                                 troposphere_truth="saastamoinen_scaled")
    runs = []
    for seed in range(40):
        sky = GpsConstellationModel(nav, *EPOCH, exclude_prns=(1,),
                                    rng=np.random.default_rng([7, seed]))
        runs.append([o for o, _ in _epochs(sky, params, t, p, np.tile(v, (n, 1)), seed=seed)])
    return p, runs


@pytest.mark.parametrize("mode", ["consider", "estimate", "white"])
@pytest.mark.slow
def test_filter_covariance_stays_honest_with_constant_range_errors(climbing_receivers, mode):
    """Reference: the chi-square bounds of the average NEES over 40 independent receivers
    (Bar-Shalom, Li and Kirubarajan 2001, section 5.4.2: 40 times it is chi-square with 120
    dof). The broadcast orbits' and clocks' errors and the atmosphere models' errors stay
    the same from epoch to epoch. The filter with them as consider states (the default) or
    as estimated states ends its 120 epochs with a covariance that covers its error (the
    receivers have no multipath: no white allowance beyond the thermal noise). The 8-state
    filter takes them as white noise (URE 1 m: the same budget) and averages them away: its
    average NEES is far above the upper bound."""
    p, runs = climbing_receivers
    options = {"consider": dict(ure_sigma_m=0.0),
               "estimate": dict(ure_sigma_m=0.0, consider_range_errors=False),
               "white": dict(range_bias_channels=0, ure_sigma_m=1.0)}[mode]
    nees = []
    for observables in runs:
        kf = GpsPvtFilter(**options)
        for obs in observables:
            sol = kf.step(obs)
        assert sol.valid
        if mode == "consider":  # considered, never estimated
            assert np.all(kf.x[8:] == 0.0)
        e = sol.p_E - p[-1]
        nees.append(e @ np.linalg.solve(sol.covariance[:3, :3], e))
    lower, upper = chi2.ppf([0.025, 0.975], 120) / 40
    if mode == "white":
        assert np.mean(nees) > upper
    else:
        assert lower < np.mean(nees) < upper


def test_the_receivers_signal_in_space_budget_is_the_constellations_sisre():
    """Reference: the SISRE of the broadcast orbit and clock sigmas, closed form (GPS's
    global-average weights 0.98 radial, 1/7 along and across track): one metre radial gives
    0.98 m, seven metres along track 1 m, 1 ns of clock c x 1 ns; the receiver's default
    budget is that of the constellation's default sigmas, to the centimetre."""
    one = EphemerisErrorSigmas.none()
    assert dataclasses.replace(one, radial_m=1.0).range_error_sigma_m() == pytest.approx(0.98)
    assert dataclasses.replace(one, along_track_m=7.0).range_error_sigma_m() == pytest.approx(1.0)
    assert dataclasses.replace(one, cross_track_m=7.0).range_error_sigma_m() == pytest.approx(1.0)
    assert dataclasses.replace(one, clock_s=1e-9).range_error_sigma_m() == pytest.approx(
        0.299792458)
    assert SIS_SIGMA_M == pytest.approx(EphemerisErrorSigmas().range_error_sigma_m(), abs=0.01)
    assert GpsPvtFilter().sis_sigma_m == SIS_SIGMA_M


def test_the_multipath_allowance_fades_above_the_pad():
    """Reference: exp(-dh / 300 m) of the pad's 0.5 m: on the pad 0.5 m, 300 m up 0.5 / e,
    3 km up under 3e-5 m; without a pad height it does not fade."""
    lat, lon, h0 = KOUROU
    kf = GpsPvtFilter(pad_height_m=h0)
    assert kf.white_sigma_m(geodetic_to_ecef(lat, lon, h0)) == pytest.approx(0.5)
    assert kf.white_sigma_m(geodetic_to_ecef(lat, lon, h0 + 300.0)) == pytest.approx(
        0.5 / math.e)
    assert kf.white_sigma_m(geodetic_to_ecef(lat, lon, h0 + 3000.0)) < 3e-5
    assert GpsPvtFilter().white_sigma_m(geodetic_to_ecef(lat, lon, h0 + 3000.0)) == 0.5


def test_airframe_multipath_follows_do229_and_enters_as_a_white_range_error(constellation):
    """Reference: RTCA DO-229's airborne multipath sigma 0.13 + 0.53 exp(-el / 10 deg) m at
    each satellite's elevation (0.66 m at the horizon), and the option's definition: the
    update with it equals the update whose white range error is hypot(URE, that sigma) per
    satellite; the rates' model errors (iono_rate_sigma, tropo_rate_sigma times the modelled
    rates) equal thermal rate sigmas raised by them."""
    lat, lon, _ = KOUROU
    p = geodetic_to_ecef(lat, lon, 30.0e3)
    v = np.array([300.0, -200.0, 900.0])
    obs = _epochs(constellation, NOISE_ONLY, [0.0], [p], [v])[0][0]
    up = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    d = np.asarray(obs.sat_p_E) - p
    el = np.arcsin((d @ up) / np.linalg.norm(d, axis=1))
    mp = multipath_sigma_m(obs, p, 0.13, 0.53, math.radians(10.0))
    np.testing.assert_allclose(mp, 0.13 + 0.53 * np.exp(-np.maximum(el, 0.0)
                                                        / math.radians(10.0)), rtol=1e-6)
    assert multipath_sigma_m(obs, p, 0.13, 0.53, 1.0)[0] <= 0.66
    kf = GpsPvtFilter(ure_sigma_m=0.0)
    x = np.zeros(kf.n_states)
    x[:3], x[3:6] = p + 5.0, v + 0.1
    P = np.diag(np.r_[[100.0] * 3, [1.0] * 3, 100.0, 1.0, 0.25, 0.0025,
                      [1.0] * (kf.n_states - 10)])
    ch = np.arange(len(obs))
    with_mp = kf_update(x, P, obs, ure_sigma_m=0.4, channel=ch, multipath=(0.13, 0.53,
                        math.radians(10.0)), rate_model_sigmas=(1.0, 0.2))
    d_iono, d_tropo = atmospheric_rates(obs, x[:3], x[3:6])
    assert np.max(np.abs(d_tropo)) > 1e-3
    s_rate = np.sqrt(np.asarray(obs.sigma_rate_m_s) ** 2 + d_iono**2 + (0.2 * d_tropo) ** 2)
    raised = dataclasses.replace(obs, sigma_rate_m_s=s_rate)
    mp_x = multipath_sigma_m(obs, x[:3], 0.13, 0.53, math.radians(10.0))  # at the estimate
    white = kf_update(x, P, raised, ure_sigma_m=np.hypot(0.4, mp_x), channel=ch)
    np.testing.assert_allclose(with_mp[0], white[0], rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(with_mp[1], white[1], rtol=1e-10, atol=1e-12)
    plain = kf_update(x, P, obs, ure_sigma_m=0.4, channel=ch)
    assert np.trace(plain[1][:6, :6]) < np.trace(with_mp[1][:6, :6])


# --- the receiver's gate: chi-square per measurement and per epoch, fault exclusion ----------


def _stepped(obs, prn, step_m):
    """The epoch with step_m added to satellite prn's pseudorange."""
    return obs.subset(np.ones(len(obs), dtype=bool),
                      np.asarray(obs.pseudorange_m) + step_m * (np.asarray(obs.prn) == prn))


def _fly_receiver(kf, epochs, p, fault=range(5, 10), step_m=1.0e6):
    """Step the filter through the epochs with a pseudorange step on the lowest PRN over the
    fault's epochs: (position NEES, satellites excluded) per epoch."""
    prn = int(np.min(epochs[0][0].prn))
    nees, excluded = [], []
    for k, (obs, _) in enumerate(epochs):
        sol = kf.step(_stepped(obs, prn, step_m) if k in fault else obs)
        e = sol.p_E - p[k]
        nees.append(float(e @ np.linalg.solve(sol.covariance[:3, :3], e)))
        excluded.append(sol.n_excluded)
    return np.array(nees), excluded


def test_the_configured_receiver_excludes_a_1e6_m_pseudorange_step(constellation):
    """Issue 18 (7): a 1e6 m step on one satellite's pseudorange passed the receiver's filter
    (no gate: NEES about 1e11, and 1e5 m of error long after the step). Reference: the
    chi-square of the satellite's own innovation (0.9999, 1 dof: 3.9 sigma; the step is 1e5
    sigma): with the scenario's receiver filter the satellite is left out at each faulted
    epoch and the fix's position NEES stays under the 0.9999 quantile of 3 dof (21.1) before,
    during and after; the same filter ungated takes the step."""
    v = np.array([120.0, -80.0, 40.0])
    _, p, epochs = _constant_velocity(constellation, 15, v)
    gated = GpsPvtFilter(**dataclasses.asdict(GpsReceiverFilterConfig()))
    nees, excluded = _fly_receiver(gated, epochs, p)
    assert np.all(nees < chi2.ppf(0.9999, 3)), nees
    assert excluded == [0] * 5 + [1] * 5 + [0] * 5
    assert gated.monitor.active(gated.health) == 0.0  # no alarm: the fault was excluded
    ungated = GpsPvtFilter(**{**dataclasses.asdict(GpsReceiverFilterConfig()),
                              "gate_probability": None})
    assert np.max(_fly_receiver(ungated, epochs, p)[0]) > 1e6


def _innovations(n, big, others=1.5):
    """Innovations of n satellites (ranges, then rates) of unit covariance: satellite 0's
    range and rate at ``big`` sigma, the others at ``others``."""
    y = np.full(2 * n, others)
    y[[0, n]] = big
    return y, np.eye(2 * n)


def test_fault_exclusion_follows_the_redundancy():
    """Reference: the chi-square quantiles. Satellite 0's range and rate each just inside the
    single-measurement gate (0.98 of its 3.9 sigma), the others at 1.5 sigma: the epoch's
    NIS fails its test with 7, 5 or 4 satellites; with redundancy 3 (7 satellites) satellite
    0 alone is excluded (the rest, 27 for 12 dof, pass); with redundancy 1 (5) the fault is
    detected but not excludable (the whole epoch out); with none (4) nothing can be tested
    beyond the single gate. A step beyond the single gate is left out at any redundancy."""
    big = 0.98 * math.sqrt(chi2.ppf(0.9999, 1))
    keep, fault = fault_exclusion(*_innovations(7, big), 7, 0.9999)
    assert keep.tolist() == [False] + [True] * 6 and not fault
    keep, fault = fault_exclusion(*_innovations(5, big), 5, 0.9999)
    assert not keep.any() and fault
    keep, fault = fault_exclusion(*_innovations(4, big), 4, 0.9999)
    assert keep.all() and not fault
    keep, fault = fault_exclusion(*_innovations(4, 1e5), 4, 0.9999)
    assert keep.tolist() == [False, True, True, True] and not fault
    keep, fault = fault_exclusion(*_innovations(7, 1.0, others=1.0), 7, 0.9999)
    assert keep.all() and not fault  # a consistent epoch keeps every satellite


def test_raim_least_squares_excludes_a_stepped_satellite(constellation):
    """Reference: the true position of a noise-only epoch. A 300 m step on one of 8 or more
    satellites moves the plain least squares by tens of metres; the snapshot RAIM of the
    filter's start excludes that satellite and the fix is back within a few metres."""
    v = np.array([120.0, -80.0, 40.0])
    _, p, epochs = _constant_velocity(constellation, 1, v)
    obs = epochs[0][0]
    assert len(obs) >= 8
    prn = int(np.min(obs.prn))
    bad = _stepped(obs, prn, 300.0)
    options = dict(ure_sigma_m=0.5, correct_ionosphere=False, correct_troposphere=False)
    plain = least_squares_pvt(bad, **options).solution
    assert np.linalg.norm(plain.p_E - p[0]) > 20.0
    result, keep = raim_least_squares(bad, 0.9999, **options)
    assert keep.tolist() == list(np.asarray(obs.prn) != prn)
    assert np.linalg.norm(result.solution.p_E - p[0]) < 5.0
