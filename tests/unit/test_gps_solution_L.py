"""The receiver's solution in the launch frame (lvnav.navigation.gps_solution_L): the conversion
that the loose schemes' fixes go through."""

import math

import numpy as np
import pytest

from lvnav import messages as msg
from lvnav.frames import LaunchFrame
from lvnav.navigation.gps_solution_L import gps_solution_in_L

FRAME = LaunchFrame.from_site(math.radians(5.236), math.radians(-52.775), 0.0,
                              math.radians(20.0), 1.3)


def test_a_solution_in_E_round_trips_to_L():
    """Reference: lvnav.frames.LaunchFrame (p_E = R_EI p_I, v_E = R_EI (v_I - w x p_I)): a
    solution made in E from a known p_L, v_L comes back to them; its covariance keeps the
    trace of the position block (rotations) and gains the Earth-rate coupling of position
    into velocity."""
    t = 120.0
    p_L, v_L = np.array([3e4, 8e4, -2e3]), np.array([1.2e3, 2.1e3, 50.0])
    p_I = FRAME.p_I_from_L(p_L)
    p_E = FRAME.p_E_from_I(p_I, t)
    v_E = FRAME.v_E_from_I(p_I, FRAME.v_I_from_L(v_L), t)
    cov_E = np.diag([4.0, 9.0, 16.0, 0.01, 0.04, 0.09, 1.0, 0.01])
    fix = gps_solution_in_L(msg.GpsSolution.make(t, 1700, 0.0, p_E, v_E, 0.0, 0.0, cov_E), FRAME)
    assert np.allclose(fix.p_L, p_L, atol=1e-6) and np.allclose(fix.v_L, v_L, atol=1e-9)
    R = np.asarray(fix.covariance)
    assert np.allclose(R, R.T) and np.linalg.eigvalsh(R).min() > 0
    assert np.trace(R[:3, :3]) == pytest.approx(29.0)
    assert R[3:, :3].any()
