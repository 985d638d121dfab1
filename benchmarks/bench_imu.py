"""Benchmark: the per-sample cost of the inertial sensors (StrapdownImu, GyroStabilizedPlatform).

    python benchmarks/bench_imu.py [--count N] [--repeat R] [--json FILE]

Each sensor (default grades: every error term on, Markov noise included) sits in a small
diagram with constant inputs (the sensed integrals; for the platform also an attitude), and a
Simulator advances it over ``count`` samples: the CPU time per sample is the sensor's periodic
unrestricted update as a flight runs it (the Simulator's event dispatch and state copy
included). The same diagram with an empty sampler (one discrete group of the sensor's total
state size, an unrestricted update at the same period that changes nothing) gives the
Simulator's own share, reported apart and subtracted (a sensor with several state groups pays
more than that share for its state copy: that extra is counted in its update). The inputs are
constant, so the increments are zero: the float arithmetic costs the same whatever the values.
Reports medians over R repeats, microseconds per sample (the machine is noisy: quote medians
and ratios).
"""

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from lvnav import messages as msg  # noqa: E402
from lvnav.frames import LaunchFrame  # noqa: E402
from lvnav.models.grades import AccelerometerGrade, GyroGrade, PlatformGrade  # noqa: E402
from lvnav.sensors.platform import GyroStabilizedPlatform  # noqa: E402
from lvnav.sensors.strapdown_imu import StrapdownImu  # noqa: E402

IMU_PERIOD_S = 0.01  # 100 Hz
PLATFORM_PERIOD_S = 0.02  # 50 Hz


class EmptySampler(LeafSystem):
    """A periodic unrestricted update that changes nothing: the Simulator's share of a sample."""

    def __init__(self, state_size: int, period_s: float, n_inputs: int):
        super().__init__()
        for i in range(n_inputs):
            self.DeclareVectorInputPort(f"u{i}", 1)
        self.DeclareDiscreteState(state_size)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, lambda context, state: None)


def _integrals() -> np.ndarray:
    return np.array([100.0, -20.0, 3.0, 0.5, -0.2, 0.1, 7.0, 8.0, 9.0])


def _imu():
    return StrapdownImu(AccelerometerGrade(), GyroGrade(), IMU_PERIOD_S,
                        np.random.default_rng(1)), IMU_PERIOD_S


def _platform():
    frame = LaunchFrame.from_site(math.radians(5.236), math.radians(-52.775), 20.0,
                                  math.radians(18.58), 0.3)
    return GyroStabilizedPlatform(PlatformGrade(), frame, PLATFORM_PERIOD_S,
                                  np.random.default_rng(1)), PLATFORM_PERIOD_S


def _simulator(system, period_s: float):
    """The system fed by constant sources, in a Simulator at t = 0."""
    builder = DiagramBuilder()
    sensor = builder.AddSystem(system)
    for i in range(system.num_input_ports()):
        port = system.get_input_port(i)
        if port.get_name() == "sensed_integrals":
            value = _integrals()
        elif port.get_name() == "truth_state":
            value = np.zeros(msg.TRUTH_STATE.size)
            value[msg.TRUTH_STATE.q_IB] = [0.9, 0.1, -0.3, 0.2]
            value[msg.TRUTH_STATE.q_IB] /= np.linalg.norm(value[msg.TRUTH_STATE.q_IB])
        else:
            value = np.zeros(port.size())
        source = builder.AddSystem(ConstantVectorSource(value))
        builder.Connect(source.get_output_port(), port)
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    return simulator, sensor


def _us_per_sample(make, count: int) -> float:
    system, period_s = make()
    simulator, _ = _simulator(system, period_s)
    t0 = time.process_time()
    simulator.AdvanceTo(count * period_s + 0.5 * period_s)
    return (time.process_time() - t0) / count * 1e6


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--count", type=int, default=20000)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--json", help="write the figures to this file")
    args = p.parse_args()
    figures = {}
    for name, make in (("strapdown_imu", _imu), ("platform", _platform)):
        system, period_s = make()
        state_size = sum(system.CreateDefaultContext().get_discrete_state(i).size()
                         for i in range(system.num_discrete_state_groups()))

        n_inputs = system.num_input_ports()

        def empty(size=state_size, period=period_s, n=n_inputs):
            return EmptySampler(size, period, n), period

        sensor = [_us_per_sample(make, args.count) for _ in range(args.repeat)]
        base = [_us_per_sample(empty, args.count) for _ in range(args.repeat)]
        figures[name] = {
            "us_per_sample": statistics.median(sensor),
            "simulator_share_us": statistics.median(base),
            "update_us": statistics.median(sensor) - statistics.median(base),
            "runs_us": sensor,
            "discrete_groups": system.num_discrete_state_groups(),
        }
        f = figures[name]
        print(f"{name:14s} {f['us_per_sample']:7.1f} us/sample (median of {args.repeat} x "
              f"{args.count}), of which the Simulator's {f['simulator_share_us']:5.1f}: "
              f"update {f['update_us']:6.1f} us; {f['discrete_groups']} discrete group(s)")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
