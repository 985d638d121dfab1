"""lvnav: functional simulation of a launch vehicle's integrated onboard navigation system.

Conventions (stated once, pinned by tests in ``tests/unit/test_frames.py``):

Frames, one capital letter each:
    I  ICS, Earth-centred inertial: Z to the pole, X to the vernal equinox of the launch epoch
       (precession and nutation neglected).
    E  EGCS, Earth-centred Earth-fixed (Greenwich): R_EI = R_z(S), S = S0 + omega_E (t - t0).
    L  INCS, launch inertial navigation frame: origin at the pad, frozen in inertial space at
       lift-off; X horizontal along the launch azimuth, Y up along the geodetic normal, Z
       completing a right-handed triad.
    N  local ENU or NED where a plot needs it (the name says which).
    B  stage body: X along the vehicle axis towards the nose.
    P  gimbaled platform (the paper's NCS1 / ONCS).
    S  IMU case / sensor axes.
    A  GPS antenna.

Monogram notation (Drake): ``p_IB_I`` is the position of B from I's origin expressed in I;
``v_IB_I`` its velocity in I; ``w_IB_B`` the angular velocity of B in I expressed in B.
``R_LB`` takes a vector expressed in B to L (``v_L = R_LB @ v_B``); adjacent letters cancel:
``R_IB = R_IL @ R_LB``. ``q_LB`` is the same rotation as a unit quaternion, scalar first,
Hamilton convention. The paper's elementary matrices R_x, R_y, R_z are coordinate (passive)
rotations: ``R_z(S)`` maps I coordinates to E coordinates, so ``R_EI = R_z(S)``.

Units are SI (m, s, kg, rad) throughout; degrees appear only at the scenario-file and plot
boundary, with ``_deg`` in the field name. Time ``t`` is seconds from lift-off.

The public API (importable from ``lvnav`` itself, loaded on first use):

- scenarios: :func:`load_scenario`, :class:`Scenario`, :class:`ScenarioError`, and the
  element configs it composes (:class:`FilterConfig`, :class:`GuidanceConfig`,
  :class:`AutopilotConfig`, :class:`ReceiverConfig`, :class:`OpenLoopProgram`, the sensor
  grades ...);
- building: :func:`build_diagram` (a scenario's whole diagram), the subdiagram builders
  :func:`truth_diagram`, :func:`sensors_diagram`, :func:`onboard_diagram`,
  :func:`analysis_diagram` and :func:`assemble`, one ``add_<element>`` per element and the
  derived values they take (:mod:`lvnav.builder`), :func:`element_rng`;
- running: :func:`simulate` (any built diagram), :func:`run` (a scenario), :func:`summary`
  (what ``lvnav run`` writes).
"""

import importlib

__version__ = "0.1.0"

_PUBLIC = {
    "lvnav.scenario": ("Scenario", "ScenarioError", "load_scenario", "load_scenario_text",
                       "to_yaml", "InsConfig", "GpsConfig"),
    "lvnav.navigation.filter_config": ("FilterConfig", "FilterHealthConfig",
                                       "GpsReceiverFilterConfig"),
    "lvnav.control.guidance": ("GuidanceConfig", "GuidanceTargets"),
    "lvnav.control.autopilot": ("AutopilotConfig",),
    "lvnav.control.open_loop": ("OpenLoopProgram",),
    "lvnav.sensors.gps.receiver_model": ("ReceiverConfig",),
    "lvnav.models.grades": ("AccelerometerGrade", "GyroGrade", "PlatformGrade"),
    "lvnav.models.vehicle.vehicle_config": ("Vehicle",),
    "lvnav.vehicle.plant_config": ("Environment", "Dispersions"),
    "lvnav.rng": ("element_rng",),
    "lvnav.builder": (
        "BuiltDiagram", "Subdiagram", "assemble", "truth_diagram", "sensors_diagram",
        "onboard_diagram", "analysis_diagram", "connect_by_name",
        "launch_frame", "plant_parameters", "onboard_model", "pad_alignment",
        "alignment_sigmas_L", "guidance_targets", "actuator_limits", "gps_ephemeris",
        "gps_precise",
        "filter_grades", "filter_oscillator", "truth_grades",
        "add_plant", "add_open_loop_program", "add_tvc_actuator", "add_strapdown_imu",
        "add_platform", "add_gps_constellation", "add_gps_receiver", "add_gps_fault_injector",
        "add_gps_navigator", "add_gps_solution_in_L", "add_strapdown_navigator",
        "add_platform_navigator", "add_integrated_strapdown_navigator",
        "add_integrated_platform_navigator", "add_perfect_navigation", "add_guidance",
        "add_autopilot", "add_navigation_error_monitor", "add_zero_input"),
    "lvnav.diagram": ("build_diagram", "guidance_programme"),
    "lvnav.simulation": ("RunResult", "simulate", "run", "summary"),
}
_WHERE = {name: module for module, names in _PUBLIC.items() for name in names}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    """The public names, imported from their modules on first use: ``import lvnav`` (which
    every ``import lvnav.<module>`` runs first) loads none of them."""
    if name not in _WHERE:
        raise AttributeError(f"module 'lvnav' has no attribute {name!r}")
    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
