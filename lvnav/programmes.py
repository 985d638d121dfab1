"""Guidance programmes computed at build time by flying nominal runs.

- Stage 1's pitch programme: the attitude history of the kinematic plant flying the scenario's
  open-loop programme (vertical rise, pitch-over, zero angle of attack) without dispersions
  or winds.
- The traditional algorithm's programmed trajectory: position, velocity and thrust direction of
  stages 2-3 from a nominal closed-loop run with the terminal algorithm (on the navigation and
  integration the scenario names).

They belong to the assembly layer: each run is a diagram of :func:`lvnav.builder.assemble`
flown with Drake's ``Simulator`` (:func:`lvnav.flight.fly`), and :mod:`lvnav.diagram` hands the
programme to guidance. Both depend only on the nominal scenario, not on its seed, so they are
cached per process: a campaign's worker computes them once.
"""

import copy

import numpy as np

from lvnav import messages as msg
from lvnav.builder import assemble, launch_frame
from lvnav.control.guidance import Programme
from lvnav.control.vehicle_model import NominalVehicle
from lvnav.flight import fly
from lvnav.frames import quat_multiply, quat_to_rotmat, rotmat_to_quat
from lvnav.scenario import Scenario, to_yaml

_CACHE: dict[tuple[str, str], Programme] = {}


def _nominal(scenario: Scenario) -> Scenario:
    s = copy.deepcopy(scenario)
    s.seed = 0
    s.dispersions.enabled = False
    s.simulation.log_period_s = 0.5
    return s


def _key(scenario: Scenario, kind: str) -> tuple[str, str]:
    s = _nominal(scenario)
    s.name = ""
    s.simulation.end_time_s = 0.0
    s.guidance.algorithm = ""
    return kind, to_yaml(s)


def _truth_log(scenario: Scenario, programme: Programme | None):
    """(times, truth states) of the nominal run of ``scenario``, logged every 0.5 s."""
    built = assemble(scenario, programme)
    flight = fly(built)
    log = built.loggers["truth"].FindLog(flight.simulator.get_context())
    return log.sample_times().copy(), log.data().T.copy()


def stage1_programme(scenario: Scenario) -> Programme:
    """The attitude programme of stage 1 (q_LB against time) from the nominal kinematic run."""
    key = _key(scenario, "stage1")
    if key in _CACHE:
        return _CACHE[key]
    s = _nominal(scenario)
    s.simulation.plant_mode = "kinematic"
    s.environment.wind.altitude_m = []
    s.environment.wind.speed_m_s = []
    s.environment.wind.direction_from_deg = []
    s.environment.wind.gusts = []
    s.environment.wind.turbulence.enabled = False
    first = s.vehicle.stages[0]
    s.simulation.end_time_s = first.thrust_time_s[-1] + first.separation_delay_s + 5.0
    t_s, truth = _truth_log(s, None)
    frame, _ = launch_frame(s.launch)
    q_LI = rotmat_to_quat(np.array(frame.R_IL).T)
    q_IB = truth[:, msg.TRUTH_STATE.q_IB]
    q_LB = np.array([quat_multiply(q_LI, q / np.linalg.norm(q)) for q in q_IB])
    prog = Programme(t_s, q_LB)
    _CACHE[key] = prog
    return prog


def trajectory_programme(scenario: Scenario) -> Programme:
    """Stage 1's programme plus the nominal trajectory of stages 2-3 (for ``trajectory``)."""
    key = _key(scenario, "trajectory")
    if key in _CACHE:
        return _CACHE[key]
    s = _nominal(scenario)
    s.guidance.algorithm = "terminal"
    s.simulation.plant_mode = "six_dof"
    timeline = NominalVehicle.from_vehicle(s.vehicle).timeline.solid_stages
    s.simulation.end_time_s = timeline[-1].burnout_s
    base = stage1_programme(scenario)
    t_s, truth = _truth_log(s, base)
    ts = msg.TRUTH_STATE
    keep = t_s >= timeline[0].separation_s - 1.0
    truth = truth[keep]
    u = np.array([quat_to_rotmat(q / np.linalg.norm(q))[:, 0] for q in truth[:, ts.q_IB]])
    prog = Programme(base.t_s, base.q_LB, t_s[keep].copy(), truth[:, ts.p_IB_I].copy(),
                     truth[:, ts.v_IB_I].copy(), u)
    _CACHE[key] = prog
    return prog
