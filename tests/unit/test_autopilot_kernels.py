"""The autopilot's plain-float kernels against the numpy forms they replaced, bit for bit, on
100 000 random inputs each (the references are kept here)."""

import math

import numpy as np
import pytest

from lvnav.control.autopilot import attitude_error, desired_acceleration
from lvnav.frames import quat_conjugate, quat_from_rotation_vector, quat_multiply

N = 100_000


def _bits(values):
    return np.asarray(values, dtype=float).view(np.uint64)


# -- the numpy forms the kernels replaced -----------------------------------------------------


def attitude_error_numpy(q_LB_cmd, q_LB):
    q = quat_multiply(quat_conjugate(q_LB_cmd), q_LB)
    if q[0] < 0.0:
        q = -q
    s = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if s < 1e-12:
        return 2.0 * q[1:4]
    return (2.0 * math.atan2(s, q[0]) / s) * q[1:4]


def desired_acceleration_numpy(theta, w_err, wn, zeta, stiffness_extra=0.0, max_rate=math.inf):
    kd = 2.0 * zeta * wn
    w_des = -((wn * wn + stiffness_extra) / kd) * theta
    if max_rate < math.inf:
        n = np.linalg.norm(w_des)
        if n > max_rate:
            w_des *= max_rate / n
    return -kd * (w_err - w_des)


# -- random inputs --------------------------------------------------------------------------


def _attitude_pairs(rng, n):
    """(q_cmd, q) unit quaternions: errors from 1e-15 rad (the small-angle branch) to pi and
    beyond, both signs of each quaternion, and identical pairs."""
    q_cmd = rng.normal(size=(n, 4))
    q_cmd /= np.linalg.norm(q_cmd, axis=1, keepdims=True)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = 10.0 ** rng.uniform(-15.0, math.log10(2.0 * math.pi), size=n)
    q = quat_multiply(q_cmd, quat_from_rotation_vector(axis * angle[:, None]))
    q[rng.random(n) < 0.25] *= -1.0
    q_cmd[rng.random(n) < 0.25] *= -1.0
    same = rng.random(n) < 0.01
    q[same] = q_cmd[same]
    return q_cmd, q


def test_attitude_error_equals_the_numpy_form_bitwise():
    rng = np.random.default_rng(20160)
    q_cmd, q = _attitude_pairs(rng, N)
    new, old = [], []
    small = 0
    for a, b in zip(q_cmd.tolist(), q.tolist(), strict=True):
        new.append(attitude_error(a, b))
        ref = attitude_error_numpy(np.array(a), np.array(b))
        old.append(ref)
        small += bool(np.linalg.norm(ref) < 2e-12)
    assert small > 100  # the small-angle branch is exercised
    np.testing.assert_array_equal(_bits(new), _bits(old))


@pytest.mark.parametrize("limited", [False, True])
def test_desired_acceleration_equals_the_numpy_form_bitwise(limited):
    rng = np.random.default_rng(7 + limited)
    theta = rng.normal(size=(N, 3)) * 10.0 ** rng.uniform(-6, 0.5, size=(N, 1))
    w_err = rng.normal(size=(N, 3)) * 10.0 ** rng.uniform(-5, -0.5, size=(N, 1))
    wn = rng.uniform(0.2, 3.0, size=N)
    zeta = rng.uniform(0.3, 1.2, size=N)
    stiffness = np.where(rng.random(N) < 0.5, 0.0, rng.uniform(0.0, 10.0, size=N))
    max_rate = rng.uniform(0.005, 0.2, size=N) if limited else np.full(N, math.inf)
    new, old = [], []
    capped = 0
    for k in range(N):
        th, w = theta[k].tolist(), w_err[k].tolist()
        args = (float(wn[k]), float(zeta[k]), float(stiffness[k]), float(max_rate[k]))
        new.append(desired_acceleration(th, w, *args))
        old.append(desired_acceleration_numpy(np.array(th), np.array(w), *args))
        kd = 2.0 * args[1] * args[0]
        capped += bool((args[0] ** 2 + args[2]) / kd * np.linalg.norm(th) > args[3])
    if limited:
        assert N // 10 < capped < N - N // 10  # both sides of the rate cap
    np.testing.assert_array_equal(_bits(new), _bits(old))
