"""The TVC actuator: the sampled first-order servo with rate and angle limits, and the Drake
system that applies each stage's limits."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from lvnav.control.tvc import ActuatorLimits, TvcActuator, servo_step

DT = 0.02
TAU = 0.03
MAX = math.radians(6.5)
RATE = math.radians(20.0)


# -- servo_step ----------------------------------------------------------------------------


def test_unlimited_step_is_the_exact_first_order_response():
    """Closed form of d(delta)/dt = (cmd - delta)/tau over dt:
    delta + (cmd - delta)(1 - exp(-dt/tau))."""
    delta, cmd = 0.010, 0.012  # a 2 mrad step: 1.0 mrad per sample, well below 20 deg/s * dt
    new, limited = servo_step(delta, cmd, DT, TAU, MAX, RATE)
    assert new == pytest.approx(delta + (cmd - delta) * (1.0 - math.exp(-DT / TAU)), abs=1e-15)
    assert not limited


def test_repeated_unlimited_steps_follow_the_continuous_exponential():
    """n exact steps of the lag give cmd + (delta0 - cmd) exp(-n dt / tau) (closed form)."""
    delta, cmd = 0.0, 0.003
    for _ in range(10):
        delta, limited = servo_step(delta, cmd, DT, TAU, MAX, RATE)
        assert not limited
    assert delta == pytest.approx(cmd * (1.0 - math.exp(-10 * DT / TAU)), rel=1e-12)


def test_rate_limit_clips_the_step_to_max_rate_times_dt():
    """A 5 deg step asks for ~2.4 deg in one sample; 20 deg/s allows 0.4 deg (hand computation)."""
    delta = math.radians(1.0)
    new, limited = servo_step(delta, math.radians(6.0), DT, TAU, MAX, RATE)
    assert new - delta == pytest.approx(RATE * DT, abs=1e-15)
    assert limited


def test_angle_limit_clips_to_the_maximum_deflection():
    """From 6.4 deg towards 10 deg the rate allows 6.8 deg; the angle limit holds 6.5 deg."""
    new, limited = servo_step(math.radians(6.4), math.radians(10.0), DT, TAU, MAX, RATE)
    assert new == MAX
    assert limited
    new, limited = servo_step(MAX, math.radians(30.0), DT, TAU, MAX, RATE)
    assert new == MAX
    assert limited


@pytest.mark.parametrize("delta, cmd", [(0.010, 0.012), (0.02, 0.1), (0.11, 0.2), (0.0, 0.0)])
def test_servo_is_odd_in_sign(delta, cmd):
    """servo(-delta, -cmd) = -servo(delta, cmd), with the same limit flag (symmetric limits)."""
    pos, lim_pos = servo_step(delta, cmd, DT, TAU, MAX, RATE)
    neg, lim_neg = servo_step(-delta, -cmd, DT, TAU, MAX, RATE)
    assert neg == pytest.approx(-pos, abs=1e-15)
    assert lim_neg == lim_pos


# -- TvcActuator as a Drake system -----------------------------------------------------------


def _simulate(actuator, command, times):
    """Outputs (deflection, at-limit) of ``actuator`` under a constant command, read midway
    between samples so that each reading holds the updates at k*DT <= t."""
    sim = Simulator(actuator)
    ctx = sim.get_mutable_context()
    actuator.GetInputPort("tvc_command").FixValue(ctx, np.asarray(command, float))
    sim.Initialize()
    defl, flags = [], []
    for t in times:
        sim.AdvanceTo(t)
        defl.append(actuator.GetOutputPort("tvc_deflection").Eval(ctx).copy())
        flags.append(actuator.GetOutputPort("tvc_at_limit").Eval(ctx).copy())
    return np.array(defl), np.array(flags)


def _replay(limits, command, n):
    """Reference: servo_step by hand, sample k at k*DT, nozzle centred at each stage change."""
    delta = np.zeros(2)
    flags = np.zeros(2)
    stage = 0
    out, out_flags = [], []
    for k in range(n):
        t = k * DT
        active = max(i for i, lim in enumerate(limits) if t >= lim.start_s)
        if active != stage:
            delta[:] = 0.0
            stage = active
        lim = limits[active]
        for axis in range(2):
            delta[axis], limited = servo_step(delta[axis], command[axis], DT, TAU,
                                              lim.max_deflection_rad, lim.max_rate_rad_s)
            flags[axis] = float(limited and lim.max_deflection_rad > 0.0)
        out.append(delta.copy())
        out_flags.append(flags.copy())
    return np.array(out), np.array(out_flags)


def test_ports_are_named_as_documented():
    act = TvcActuator([ActuatorLimits(-math.inf, MAX, RATE)], DT, TAU)
    assert act.num_input_ports() == 1
    assert act.get_input_port(0).get_name() == "tvc_command"
    assert act.get_input_port(0).size() == 2
    assert [act.get_output_port(i).get_name() for i in range(act.num_output_ports())] == [
        "tvc_deflection", "tvc_at_limit"]
    assert act.GetOutputPort("tvc_deflection").size() == 2
    assert act.GetOutputPort("tvc_at_limit").size() == 2


def test_step_command_converges_within_limits_and_matches_servo_step():
    """A held (3 deg, -8 deg) step for 1 s: pitch slews at 20 deg/s and settles on 3 deg; yaw
    saturates at -6.5 deg. The history equals repeated servo_step (hand replay)."""
    limits = [ActuatorLimits(-math.inf, MAX, RATE)]
    cmd = np.radians([3.0, -8.0])
    n = 50
    times = (np.arange(n) + 0.5) * DT
    defl, flags = _simulate(TvcActuator(limits, DT, TAU), cmd, times)
    ref, ref_flags = _replay(limits, cmd, n)
    np.testing.assert_allclose(defl, ref, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(flags, ref_flags)
    # every sample obeys the rate and angle limits
    steps = np.diff(np.vstack([np.zeros(2), defl]), axis=0)
    assert np.all(np.abs(steps) <= RATE * DT + 1e-15)
    assert np.all(np.abs(defl) <= MAX)
    # the first samples are rate limited: 0.4 deg per sample
    np.testing.assert_allclose(defl[0], [RATE * DT, -RATE * DT], rtol=1e-12)
    assert np.all(flags[0] == 1.0)
    # after 1 s: pitch on its command and no longer limited, yaw held at the angle limit
    assert defl[-1, 0] == pytest.approx(cmd[0], abs=1e-9)
    assert flags[-1, 0] == 0.0
    assert defl[-1, 1] == -MAX
    assert flags[-1, 1] == 1.0


def test_stage_switch_recentres_the_nozzle_and_applies_the_new_limits():
    """At the switch (0.51 s, the sample at 0.52 s) the new nozzle starts from 0 and moves by
    at most its own 10 deg/s * dt; it then saturates at its own 3 deg."""
    new_max, new_rate = math.radians(3.0), math.radians(10.0)
    limits = [ActuatorLimits(-math.inf, MAX, RATE), ActuatorLimits(0.51, new_max, new_rate)]
    cmd = np.radians([10.0, -10.0])
    n = 60
    times = (np.arange(n) + 0.5) * DT
    defl, flags = _simulate(TvcActuator(limits, DT, TAU), cmd, times)
    ref, ref_flags = _replay(limits, cmd, n)
    np.testing.assert_allclose(defl, ref, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(flags, ref_flags)
    k_switch = 26  # the first sample at or after 0.51 s
    np.testing.assert_array_equal(defl[k_switch - 1], [MAX, -MAX])
    np.testing.assert_allclose(defl[k_switch], [new_rate * DT, -new_rate * DT], rtol=1e-12)
    np.testing.assert_array_equal(defl[-1], [new_max, -new_max])
    assert np.all(np.abs(defl[k_switch:]) <= new_max)


def test_zero_limit_stage_holds_the_nozzle_centred_without_limit_flags():
    """The AVUM entry (0 deg, 0 deg/s): after the switch the output is 0 whatever the
    command, and the at-limit flags stay 0."""
    limits = [ActuatorLimits(-math.inf, MAX, RATE), ActuatorLimits(0.31, 0.0, 0.0)]
    cmd = np.radians([4.0, -4.0])
    times = (np.arange(30) + 0.5) * DT
    defl, flags = _simulate(TvcActuator(limits, DT, TAU), cmd, times)
    before = times < 0.32  # readings that hold only samples before the switch (<= 0.30 s)
    assert np.all(np.abs(defl[before, 0]) > 0.0)  # the first nozzle moved
    np.testing.assert_array_equal(defl[~before], 0.0)
    np.testing.assert_array_equal(flags[~before], 0.0)
