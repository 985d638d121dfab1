"""The TVC servo step (its per-sample constants now computed once by the actuator) against
its former form, bit for bit, on 100 000 random inputs (the reference is kept here)."""

import math

import numpy as np

from lvnav.control.tvc import servo_step

N = 100_000


def _bits(values):
    return np.asarray(values, dtype=float).view(np.uint64)


def servo_step_reference(delta, command, dt, time_constant_s, max_deflection, max_rate):
    target = delta + (command - delta) * (1.0 - math.exp(-dt / time_constant_s))
    step = target - delta
    limited = False
    if abs(step) > max_rate * dt:
        step = math.copysign(max_rate * dt, step)
        limited = True
    new = delta + step
    if abs(new) >= max_deflection:
        new = math.copysign(max_deflection, new)
        limited = True
    return new, limited


def test_servo_step_equals_the_reference_bitwise():
    rng = np.random.default_rng(11)
    max_deflection = np.radians(rng.uniform(0.0, 8.0, size=N))
    max_deflection[rng.random(N) < 0.05] = 0.0  # the upper stage's fixed nozzle
    delta = rng.uniform(-1.0, 1.0, size=N) * max_deflection
    command = rng.normal(size=N) * np.radians(5.0)
    max_rate = np.radians(rng.uniform(0.0, 40.0, size=N))
    tau = rng.uniform(0.01, 0.1, size=N)
    new_d, old_d, new_l, old_l = [], [], [], []
    for k in range(N):
        args = (float(delta[k]), float(command[k]), 0.02, float(tau[k]),
                float(max_deflection[k]), float(max_rate[k]))
        d, lim = servo_step(*args)
        new_d.append(d)
        new_l.append(lim)
        d, lim = servo_step_reference(*args)
        old_d.append(d)
        old_l.append(lim)
    assert 0 < sum(old_l) < N
    np.testing.assert_array_equal(_bits(new_d), _bits(old_d))
    assert new_l == old_l
