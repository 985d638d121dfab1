"""The receiver-satellite geometry of the user algorithms: local ENU axes and DOPs.

References: the ENU axes as the columns of ``lvnav.frames.R_EN_enu`` (built from the paper's
elementary rotations); the unit-weight DOPs of the zenith-plus-three-satellite geometry derived
in closed form in the test.
"""

import math

import numpy as np
import pytest

from lvnav.frames import R_EN_enu
from lvnav.models.gnss.geometry import dilution_of_precision, enu_axes_E


@pytest.mark.parametrize("lat, lon", [(0.0, 0.0), (0.4, -1.1), (-1.2, 2.5), (1.5, 3.1)])
def test_enu_axes_are_the_columns_of_R_EN(lat, lon):
    """Reference: R_EN_enu = (R_x(pi/2 - lat) R_z(pi/2 + lon)).T, whose columns are east,
    north and up in E."""
    east, north, up = enu_axes_E(lat, lon)
    assert np.allclose(np.column_stack([east, north, up]), R_EN_enu(lat, lon), atol=1e-15)


def test_dops_closed_form():
    """Reference: closed form derived for one satellite at the zenith and three at elevation e
    spaced 120 deg in azimuth: HDOP^2 = 4 / (3 cos^2 e), VDOP^2 = 4 / (3 (1 - sin e)^2),
    TDOP^2 = (1 + 3 sin^2 e) / (3 (1 - sin e)^2)."""
    lat, lon = 0.4, -1.1
    R_EN = R_EN_enu(lat, lon)
    e = math.radians(20.0)
    u_N = [[0.0, 0.0, 1.0]] + [[math.cos(e) * math.sin(a), math.cos(e) * math.cos(a),
                                 math.sin(e)] for a in np.deg2rad([10.0, 130.0, 250.0])]
    g, p, h, v, t = dilution_of_precision(np.array(u_N) @ R_EN.T, lat, lon)
    s = math.sin(e)
    assert h == pytest.approx(math.sqrt(4.0 / (3.0 * math.cos(e) ** 2)), rel=1e-12)
    assert v == pytest.approx(math.sqrt(4.0 / (3.0 * (1.0 - s) ** 2)), rel=1e-12)
    assert t == pytest.approx(math.sqrt((1 + 3 * s * s) / (3.0 * (1.0 - s) ** 2)), rel=1e-12)
    assert p == pytest.approx(math.hypot(h, v), rel=1e-12)
    assert g == pytest.approx(math.hypot(p, t), rel=1e-12)
    assert all(math.isnan(x) for x in dilution_of_precision(np.array(u_N[:3]), lat, lon))
