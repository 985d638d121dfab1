"""Guidance's per-cycle float kernels against the numpy forms they replaced, bit for bit, on
20 000 random inputs each (the references are kept here)."""

import math

import numpy as np
import pytest

from lvnav.control.guidance import attitude_along, shape_command
from lvnav.control.steering import (
    SteeringFrame,
    gravitation_kernel,
    thrust_direction,
    thrust_direction_xyz,
)
from lvnav.earth import A_M, gravitation
from lvnav.frames import (
    quat_conjugate,
    quat_from_rotation_vector,
    quat_multiply,
    quat_normalize,
    quat_to_rotmat,
    rotation_vector_from_quat,
    rotmat_to_quat,
)

N = 20_000


def _bits(values):
    return np.asarray(values, dtype=float).view(np.uint64)


def _unit(rng, n, dim):
    v = rng.normal(size=(n, dim))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


# -- the numpy forms the kernels replaced -----------------------------------------------------


def attitude_along_numpy(x, q_prev):
    z_ref = quat_to_rotmat(quat_normalize(q_prev))[:, 2]
    z = z_ref - (z_ref @ x) * x
    if np.linalg.norm(z) < 1e-6:
        z = np.array([0.0, 0.0, 1.0]) - x[2] * x
    z /= np.linalg.norm(z)
    y = np.cross(z, x)
    return rotmat_to_quat(np.column_stack([x, y, z]))


def shape_command_numpy(q_cmd, q_old, limit, period):
    if q_cmd @ q_old < 0.0:
        q_cmd = -q_cmd
    turn = rotation_vector_from_quat(quat_multiply(quat_conjugate(q_old), q_cmd))
    if np.linalg.norm(turn) > limit:
        turn *= limit / np.linalg.norm(turn)
        q_cmd = quat_multiply(q_old, quat_from_rotation_vector(turn))
    return q_cmd, turn / period


# -- the kernels ------------------------------------------------------------------------------


def test_attitude_along_equals_the_numpy_form_bitwise():
    """Random directions and previous commands (not normalised), including directions along
    the previous body Z (the fallback) and near it; every Shepperd pivot is exercised."""
    rng = np.random.default_rng(31)
    x = _unit(rng, N, 3)
    q_prev = rng.normal(size=(N, 4)) * rng.uniform(0.5, 2.0, size=(N, 1))
    along_z = rng.random(N) < 0.02  # x on the previous body Z, or within 1e-7 rad of it
    z_prev = quat_to_rotmat(quat_normalize(q_prev[along_z]))[:, :, 2]
    x[along_z] = z_prev + rng.normal(size=z_prev.shape) * rng.choice([0.0, 1e-7], (len(z_prev), 1))
    x[along_z] /= np.linalg.norm(x[along_z], axis=1, keepdims=True)
    new, old = [], []
    for a, b in zip(x.tolist(), q_prev.tolist(), strict=True):
        new.append(attitude_along(a, b))
        old.append(attitude_along_numpy(np.array(a), np.array(b)))
    np.testing.assert_array_equal(_bits(new), _bits(old))
    R = quat_to_rotmat(np.array(old))
    pivot = np.argmax(np.stack([np.trace(R, axis1=1, axis2=2), R[:, 0, 0], R[:, 1, 1],
                                R[:, 2, 2]], axis=1), axis=1)
    assert set(pivot.tolist()) == {0, 1, 2, 3}


def test_shape_command_equals_the_numpy_form_bitwise():
    """Turns from 1e-12 rad to pi (the small-angle branches of both conversions), on both
    sides of the limit, commands of either sign."""
    rng = np.random.default_rng(32)
    q_old = _unit(rng, N, 4)
    turn = _unit(rng, N, 3) * 10.0 ** rng.uniform(-12.0, math.log10(math.pi), size=(N, 1))
    q_cmd = quat_multiply(q_old, quat_from_rotation_vector(turn))
    q_cmd[rng.random(N) < 0.5] *= -1.0
    limit = 10.0 ** rng.uniform(-9.0, 0.0, size=N)
    new_q, new_w, old_q, old_w = [], [], [], []
    for a, b, lim in zip(q_cmd.tolist(), q_old.tolist(), limit.tolist(), strict=True):
        q, w = shape_command(a, b, lim, 0.1)
        new_q.append(q)
        new_w.append(w)
        q, w = shape_command_numpy(np.array(a), np.array(b), lim, 0.1)
        old_q.append(q)
        old_w.append(w)
    np.testing.assert_array_equal(_bits(new_q), _bits(old_q))
    np.testing.assert_array_equal(_bits(new_w), _bits(old_w))
    limited = np.linalg.norm(turn, axis=1) > limit
    assert N // 5 < limited.sum() < N - N // 5


@pytest.mark.parametrize("n_zonal", [0, 2, 3, 4])
def test_gravitation_of_one_point_equals_the_numpy_form_bitwise(n_zonal):
    """One (3,) point, as guidance's burnout detection takes it (numpy's scalar power)."""
    rng = np.random.default_rng(33 + n_zonal)
    p = _unit(rng, N // 4, 3) * rng.uniform(A_M - 1e4, A_M + 2e6, size=(N // 4, 1))
    gravity = gravitation_kernel(n_zonal, array_power=False)
    new = [gravity(*row) for row in p.tolist()]
    old = [gravitation(row, n_zonal) for row in p]
    np.testing.assert_array_equal(_bits(new), _bits(old))


def test_thrust_direction_of_one_row_equals_the_numpy_form_bitwise():
    rng = np.random.default_rng(34)
    frame = SteeringFrame.at(np.array([A_M + 2e5, 1e5, 3e5]), np.array([0.1, -0.4, 0.9]), 130.0)
    params = rng.normal(size=(N, 4)) * [1.0, 0.02, 0.2, 0.002]
    t = rng.uniform(100.0, 400.0, size=N)
    new = [thrust_direction_xyz(row, frame, ti) for row, ti in zip(params.tolist(), t.tolist(),
                                                                   strict=True)]
    old = [thrust_direction(row, frame, ti)[0] for row, ti in zip(params, t.tolist(),
                                                                  strict=True)]
    np.testing.assert_array_equal(_bits(new), _bits(old))
