"""AeroModel: table lookup, bilinear interpolation, clamping, VV01 table properties.

References: the tabulated values (scenario file); hand bilinear interpolation; a bilinear
function a + b M + c alpha + d M alpha, which bilinear interpolation reproduces exactly.
"""

import math

import pytest

from lvnav.models.vehicle.aerodynamics import AeroModel
from lvnav.models.vehicle.vehicle_config import Aerodynamics


@pytest.fixture(scope="module")
def aero(vv01):
    return AeroModel.from_scenario(vv01.vehicle.aerodynamics)


def _synthetic():
    mach = [0.0, 1.0, 3.0]
    alpha = [0.0, 5.0, 10.0, 20.0]

    def f(m, a):  # bilinear in (Mach, alpha_deg)
        return 0.1 + 0.2 * m + 0.03 * a + 0.004 * m * a

    def g(m, a):
        return 0.5 - 0.05 * m + 0.01 * a - 0.002 * m * a

    a = Aerodynamics(reference_area_m2=1.0, reference_length_m=1.0, mach=mach, alpha_deg=alpha,
                     axial_force_coefficient=[[g(m, x) for x in alpha] for m in mach],
                     normal_force_coefficient=[[f(m, x) for x in alpha] for m in mach],
                     center_of_pressure_station_m=[5.0, 7.0, 4.0])
    return AeroModel.from_scenario(a), f, g


def test_from_scenario_converts_units(vv01, aero):
    """Reference: alpha in the file is in degrees, the model holds radians."""
    a = vv01.vehicle.aerodynamics
    assert aero.alpha_rad == pytest.approx([math.radians(x) for x in a.alpha_deg])
    assert aero.mach == tuple(a.mach)
    assert aero.reference_area_m2 == a.reference_area_m2
    assert aero.pitch_damping == a.pitch_damping_coefficient


def test_equals_table_at_nodes(vv01, aero):
    """Reference: the scenario's tables, read at every (Mach, alpha) node."""
    a = vv01.vehicle.aerodynamics
    for i, m in enumerate(a.mach):
        for j, al in enumerate(a.alpha_deg):
            ca, cn, xcp = aero.coefficients(m, math.radians(al))
            assert ca == pytest.approx(a.axial_force_coefficient[i][j], abs=1e-15)
            assert cn == pytest.approx(a.normal_force_coefficient[i][j], abs=1e-15)
            assert xcp == pytest.approx(a.center_of_pressure_station_m[i], abs=1e-15)


def test_bilinear_interior_point_by_hand(aero):
    """Reference: hand bilinear interpolation at Mach 0.825 (f_M = 0.25 between 0.8 and 0.9)
    and alpha 3.5 deg (f_a = 0.75 between 2 and 4 deg):
    C_N = 0.75 (0.25 * 0.080 + 0.75 * 0.174) + 0.25 (0.25 * 0.083 + 0.75 * 0.181) = 0.152,
    C_A = 0.75 (0.25 * 0.360 + 0.75 * 0.358) + 0.25 (0.25 * 0.449 + 0.75 * 0.448) = 0.3809375,
    x_cp = 0.75 * 6.2 + 0.25 * 6.5 = 6.275."""
    ca, cn, xcp = aero.coefficients(0.825, math.radians(3.5))
    assert cn == pytest.approx(0.152, rel=1e-12)
    assert ca == pytest.approx(0.3809375, rel=1e-12)
    assert xcp == pytest.approx(6.275, rel=1e-12)


def test_bilinear_function_reproduced_exactly():
    """Reference: bilinear interpolation is exact for a + b M + c alpha + d M alpha."""
    model, f, g = _synthetic()
    for m in (0.1, 0.5, 1.0, 1.7, 2.9):
        for a in (0.3, 4.0, 7.5, 12.0, 19.0):
            ca, cn, _ = model.coefficients(m, math.radians(a))
            assert cn == pytest.approx(f(m, a), rel=1e-12)
            assert ca == pytest.approx(g(m, a), rel=1e-12)


def test_clamps_outside_the_table():
    """Reference: documented clamping, values held at the table edges."""
    model, f, g = _synthetic()
    top = math.radians(20.0)
    assert model.coefficients(5.0, math.radians(12.0)) == pytest.approx(
        model.coefficients(3.0, math.radians(12.0)))
    assert model.coefficients(-1.0, math.radians(12.0)) == pytest.approx(
        model.coefficients(0.0, math.radians(12.0)))
    assert model.coefficients(1.5, math.radians(45.0)) == pytest.approx(
        model.coefficients(1.5, top))
    assert model.coefficients(1.5, -0.1) == pytest.approx(model.coefficients(1.5, 0.0))
    ca, cn, xcp = model.coefficients(10.0, 1.0)  # both beyond: the corner node
    assert (ca, cn, xcp) == pytest.approx((g(3.0, 20.0), f(3.0, 20.0), 4.0))


def test_vv01_clamps_outside_the_table(aero):
    """Reference: the VV01 table's last row (Mach 10) and column (20 deg)."""
    assert aero.coefficients(25.0, math.radians(30.0)) == pytest.approx((0.203, 1.422, 11.0))
    assert aero.coefficients(-0.5, math.radians(-3.0)) == pytest.approx((0.320, 0.0, 6.0))


def test_vv01_normal_force_zero_at_zero_alpha(aero):
    """Reference: an axisymmetric body has no normal force at zero angle of attack."""
    for m in (0.0, 0.3, 0.95, 1.05, 1.35, 2.5, 7.0, 10.0, 12.0):
        assert aero.coefficients(m, 0.0)[1] == 0.0


def test_vv01_normal_force_increases_with_alpha(aero):
    """Reference: slender-body theory (scenario comment), C_N grows with alpha."""
    alphas = [math.radians(x) for x in (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 17.0, 20.0)]
    for m in (0.0, 0.6, 0.85, 1.0, 1.15, 1.8, 3.5, 10.0):
        cn = [aero.coefficients(m, a)[1] for a in alphas]
        assert all(b > a for a, b in zip(cn, cn[1:], strict=False)), m


def test_vv01_centre_of_pressure_interpolates_in_mach(aero):
    """Reference: hand linear interpolation, Mach 1.05 midway 7.0 and 7.5 m gives 7.25 m;
    Mach 2.5 midway 8.8 and 9.5 m gives 9.15 m; independent of alpha."""
    for a in (0.0, math.radians(4.0), math.radians(13.0)):
        assert aero.coefficients(1.05, a)[2] == pytest.approx(7.25, rel=1e-12)
        assert aero.coefficients(2.5, a)[2] == pytest.approx(9.15, rel=1e-12)
