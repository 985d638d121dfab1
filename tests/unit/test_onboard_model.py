"""The onboard model: gravity g(X) via INCS -> ICS -> EGCS, its J3/J4 share, the pad in L.

References: :func:`lvnav.earth.gravitation` (the truth's field, the same constants); the
textbook Cartesian J3 and J4 accelerations (Vallado, "Fundamentals of Astrodynamics and
Applications", 4th ed., section 8.7.1), written out here independently of lvnav.earth; the
definition of the pad at rest on the rotating Earth (p_I = R_IE(t) p_EL_E, v_I = w_IE x p_I).
"""

import math

import numpy as np
import pytest

from lvnav.earth import A_M, GM_M3_S2, J3, J4, OMEGA_E_RAD_S, gravitation
from lvnav.frames import R_IE, LaunchFrame
from lvnav.navigation.onboard_model import OnboardModel

KOUROU = (math.radians(5.236), math.radians(-52.775), 0.0, math.radians(20.0), 1.3)


@pytest.fixture(scope="module")
def frame():
    return LaunchFrame.from_site(*KOUROU)


def _points_I(n=20, seed=7):
    """Positions in I from the surface to 2000 km altitude, all latitudes (m)."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    r = A_M + rng.uniform(0.0, 2.0e6, size=n)
    return d * r[:, None]


def _j3_vallado(p):
    x, y, z = p
    r = np.linalg.norm(p)
    k = -5.0 * J3 * GM_M3_S2 * A_M**3 / (2.0 * r**7)
    return np.array([k * x * (3.0 * z - 7.0 * z**3 / r**2),
                     k * y * (3.0 * z - 7.0 * z**3 / r**2),
                     k * (6.0 * z**2 - 7.0 * z**4 / r**2 - 0.6 * r**2)])


def _j4_vallado(p):
    x, y, z = p
    r = np.linalg.norm(p)
    k = 15.0 * J4 * GM_M3_S2 * A_M**4 / (8.0 * r**7)
    s = 1.0 - 14.0 * z**2 / r**2 + 21.0 * z**4 / r**4
    return np.array([k * x * s, k * y * s,
                     k * z * (5.0 - 70.0 * z**2 / (3.0 * r**2) + 21.0 * z**4 / r**4)])


def test_rejects_unknown_degree(frame):
    with pytest.raises(ValueError):
        OnboardModel(frame, n_zonal=1)


@pytest.mark.parametrize("n_zonal", [0, 2, 3, 4])
def test_gravity_in_I_and_E_is_lvnav_earth_gravitation(frame, n_zonal):
    """Same formula, same constants as the truth's field: equal to the last bit."""
    model = OnboardModel(frame, n_zonal)
    p = _points_I()
    np.testing.assert_array_equal(model.gravity_I(p), gravitation(p, n_zonal))
    np.testing.assert_array_equal(model.gravity_E(p), gravitation(p, n_zonal))


@pytest.mark.parametrize("n_zonal", [0, 2, 4])
@pytest.mark.parametrize("through_egcs", [True, False])
def test_gravity_L_via_the_papers_transforms(frame, n_zonal, through_egcs):
    """g_INCS = A^T B^T g(B A X): equals R_LI gravitation(p_I) at any t (the zonal field is
    axisymmetric, so the EGCS step changes nothing but rounding)."""
    model = OnboardModel(frame, n_zonal, through_egcs=through_egcs)
    R_LI = frame.R_IL.T
    for p_I in _points_I(8):
        p_L = frame.p_L_from_I(p_I)
        g_ref = R_LI @ gravitation(p_I, n_zonal)
        for t in (-600.0, 0.0, 123.4, 7200.0):
            g = model.gravity_L(p_L, t)
            np.testing.assert_allclose(g, g_ref, rtol=0.0, atol=1e-14 * np.linalg.norm(g_ref))


def test_egcs_position(frame):
    """X_EGCS = R_z(S) (p_IL_I + R_IL X_INCS): the pad's origin is p_EL_E at lift-off and turns
    with the Earth afterwards."""
    model = OnboardModel(frame)
    np.testing.assert_allclose(model.p_E_from_L(np.zeros(3), 0.0), frame.p_EL_E, atol=1e-8)
    t = 100.0
    p_E = model.p_E_from_L(np.zeros(3), t)
    angle = math.atan2(p_E[1], p_E[0]) - math.atan2(frame.p_EL_E[1], frame.p_EL_E[0])
    assert angle == pytest.approx(-OMEGA_E_RAD_S * t, rel=1e-9)


def test_j2_model_differs_from_the_truth_by_the_j3_j4_terms(frame):
    """onboard J2 vs truth J2..J4: the difference is Vallado's J3 + J4 accelerations; the J3 model
    differs from J2 by the J3 term alone; sizes as the module docstring states."""
    p = _points_I(30)
    d32 = gravitation(p, 3) - OnboardModel(frame, 2).gravity_I(p)
    d42 = gravitation(p, 4) - OnboardModel(frame, 2).gravity_I(p)
    for i, pi in enumerate(p):
        j3 = _j3_vallado(pi)
        j4 = _j4_vallado(pi)
        np.testing.assert_allclose(d32[i], j3, rtol=0.0, atol=1e-9 * np.linalg.norm(j3) + 1e-17)
        np.testing.assert_allclose(d42[i], j3 + j4, rtol=0.0,
                                   atol=1e-9 * np.linalg.norm(j3 + j4) + 1e-17)
    # sizes at the surface: 4.8e-5 (equator) to 1.8e-4 m/s^2 (pole)
    for lat_deg, lo, hi in ((0.0, 4.5e-5, 5.0e-5), (90.0, 1.7e-4, 1.9e-4)):
        phi = math.radians(lat_deg)
        pi = A_M * np.array([math.cos(phi), 0.0, math.sin(phi)])
        assert lo < np.linalg.norm(_j3_vallado(pi) + _j4_vallado(pi)) < hi


def test_pad_state(frame):
    """At lift-off the pad is L's origin moving at w_IE x p_IL_I (|v| = omega_E rho); later it is
    the Earth-rotated pad, and R_L_Lt carries the pad's axes."""
    model = OnboardModel(frame)
    p0, v0 = model.pad_state_L(0.0)
    np.testing.assert_allclose(p0, np.zeros(3), atol=1e-8)
    rho = math.hypot(frame.p_EL_E[0], frame.p_EL_E[1])
    assert np.linalg.norm(v0) == pytest.approx(OMEGA_E_RAD_S * rho, rel=1e-12)
    np.testing.assert_allclose(model.R_L_Lt(0.0), np.eye(3), atol=1e-15)
    for t in (-300.0, 200.0):
        p_I = R_IE(frame.S0_rad + OMEGA_E_RAD_S * t) @ frame.p_EL_E
        p, v = model.pad_state_L(t)
        np.testing.assert_allclose(p, frame.R_IL.T @ (p_I - frame.p_IL_I), atol=1e-7)
        np.testing.assert_allclose(v, frame.R_IL.T @ np.cross([0, 0, OMEGA_E_RAD_S], p_I),
                                   atol=1e-10)
        R_LI_R_IE = frame.R_IL.T @ R_IE(frame.S0_rad + OMEGA_E_RAD_S * t)
        np.testing.assert_allclose(model.R_L_Lt(t), R_LI_R_IE @ frame.R_EL, atol=1e-14)
        # the pad frame's up is L's up turned by the Earth's rotation: angle omega_E |t| cos lat
        up = model.R_L_Lt(t) @ np.array([0.0, 1.0, 0.0])
        assert math.acos(min(1.0, up[1])) == pytest.approx(
            OMEGA_E_RAD_S * abs(t) * math.cos(KOUROU[0]), rel=1e-6)


def test_reference_vectors(frame):
    """At rest on the pad: f is the plumb-line up (|f| = 9.7807 m/s^2 at Kourou, within 2e-6 rad
    of the geodetic normal Y_L for J2) and w_IE has the up component omega_E sin lat."""
    f, w = OnboardModel(frame).reference_vectors_Lt()
    assert np.linalg.norm(f) == pytest.approx(9.7807, abs=1e-3)
    assert math.atan2(math.hypot(f[0], f[2]), f[1]) < 2e-6
    assert np.linalg.norm(w) == pytest.approx(OMEGA_E_RAD_S, rel=1e-14)
    assert w[1] == pytest.approx(OMEGA_E_RAD_S * math.sin(KOUROU[0]), rel=1e-12)
    # its horizontal part points north: (cos Az, 0, -sin Az) in L
    az = KOUROU[3]
    np.testing.assert_allclose(w[[0, 2]] / math.hypot(w[0], w[2]),
                               [math.cos(az), -math.sin(az)], atol=1e-12)


def test_pad_vertical_aiding_replaces_only_the_vertical_components(frame):
    """Reference: the pad's own state (pad_state_L) and its up, Y of the Earth-carried pad
    frame Lt (R_L_Lt): the vertical parts of the position and velocity become the pad's, the
    horizontal parts are untouched."""
    model = OnboardModel(frame)
    t = -600.0
    p_pad, v_pad = model.pad_state_L(t)
    R = model.R_L_Lt(t)
    up, east_ish = R[:, 1], R[:, 0]
    p = p_pad + 7.0 * up + 30.0 * east_ish
    v = v_pad - 0.2 * up + 0.5 * east_ish
    p_aided, v_aided = model.pad_vertical_aiding(p, v, t)
    np.testing.assert_allclose(p_aided, p_pad + 30.0 * east_ish, atol=1e-7)
    np.testing.assert_allclose(v_aided, v_pad + 0.5 * east_ish, atol=1e-12)
