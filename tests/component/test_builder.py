"""The public builder: the add_* elements, the subdiagrams and their ports, the navigator swap,
and the filter section's wiring (what the onboard filters are handed)."""

import copy
import inspect
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

import lvnav
from lvnav import builder as B
from lvnav import clock
from lvnav import messages as msg
from lvnav.diagram import build_diagram
from lvnav.models.grades import AccelerometerGrade, GyroGrade
from lvnav.models.processes import OCXO, TCXO
from lvnav.navigation import ekf
from lvnav.navigation.filter_config import FilterConfig
from lvnav.navigation.integrated import IntegratedStrapdownNavigator
from lvnav.navigation.integration_filter import IntegrationFilter
from lvnav.navigation.strapdown import StrapdownNavigator
from lvnav.rng import element_rng
from lvnav.sensors.strapdown_imu import StrapdownImu
from lvnav.simulation import run, simulate


def _scenario(vv01, **fields):
    s = copy.deepcopy(vv01)
    for name, value in fields.items():
        setattr(s, name, value)
    return s


def _ports(diagram):
    return ([diagram.get_input_port(i).get_name() for i in range(diagram.num_input_ports())],
            [diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())])


# -- the subdiagrams' ports (the table of lvnav.builder's docstring) ---------------------------


@pytest.mark.parametrize("navigation, integration, sensor_out, filter_status", [
    ("sins", "none", "imu_measurement", False),
    ("sins", "tight", "imu_measurement", True),
    ("gsp", "loose", "platform_measurement", True),
    ("perfect", "none", None, False),
])
def test_subdiagrams_export_the_documented_ports(vv01, navigation, integration, sensor_out,
                                                  filter_status):
    built = build_diagram(_scenario(vv01, navigation=navigation, integration=integration))
    parts = {name: _ports(d) for name, d in built.subdiagrams.items()}
    assert set(parts) == {"Truth", "Sensors", "Onboard", "Analysis"}
    assert parts["Truth"] == (["tvc_command", "roll_torque", "racs_torque", "engine_command"],
                              ["truth_state", "sensed_integrals", "flight_quantities",
                               "tvc_at_limit"])
    sensors_in, sensors_out = parts["Sensors"]
    assert sensors_out == ([sensor_out] if sensor_out else []) + ["gps_observables"]
    assert "truth_state" in sensors_in
    assert ("sensed_integrals" in sensors_in) == (sensor_out is not None)
    onboard_in, onboard_out = parts["Onboard"]
    assert set(onboard_in) == ({sensor_out} if sensor_out else {"truth_state"}) | {
        "gps_observables"}
    # an integration scheme flies the INS alone beside it (simulation.ins_alone_beside)
    alone = {"ins_nav_solution"} if filter_status else set()
    assert set(onboard_out) == {"nav_solution", "guidance_command", "engine_command",
                                "tvc_command", "roll_torque", "racs_torque", "gps_nav_solution",
                                "gps_status"} | ({"filter_status"} if filter_status else set()) \
        | alone
    analysis_in, analysis_out = parts["Analysis"]
    assert set(analysis_in) == {"truth_state", "gps_nav_solution"} | (
        {"nav_solution"} if sensor_out else set()) | alone
    assert set(analysis_out) == {"gps_error"} | ({"navigation_error"} if sensor_out else set()) \
        | ({"ins_error"} if filter_status else set())


def test_the_kinematic_truth_flies_its_programme_and_exports_no_input(vv01):
    s = copy.deepcopy(vv01)
    s.simulation.plant_mode = "kinematic"
    built = build_diagram(s)
    assert _ports(built.subdiagrams["Truth"]) == (
        [], ["truth_state", "sensed_integrals", "flight_quantities"])
    assert "OpenLoopAttitudeProgram" in built.systems
    assert set(built.subdiagrams) == {"Truth", "Sensors", "Onboard", "Analysis"}
    assert set(built.loggers) == {"truth", "flight", "gps_error", "gps_status"}


def test_connect_by_name_wants_exactly_one_source():
    builder = DiagramBuilder()
    a = builder.AddNamedSystem("a", ConstantVectorSource(np.zeros(1)))
    sink = builder.AddNamedSystem("sink", VectorLogSink(1))  # input "data": no such output
    with pytest.raises(ValueError, match="sink.data: 0 output ports"):
        B.connect_by_name(builder, [a, sink])


# -- the elements ----------------------------------------------------------------------------


def test_add_functions_name_their_systems_and_connect_the_ports_given(vv01):
    """A small diagram of one's own from the add_* functions: the truth plant (its unused
    inputs held at zero), the strapdown IMU and lvnav's navigator, two seconds on the pad;
    the IMU's draws are those of the scenario's run (the same named generator)."""
    s = vv01
    params = B.plant_parameters(s.vehicle, s.environment, s.dispersions, s.launch, "six_dof",
                                s.seed)
    frame, _ = B.launch_frame(s.launch)
    builder = DiagramBuilder()
    zeros = {name: B.add_zero_input(builder, f"no_{name}", layout).get_output_port()
             for name, layout in (("tvc_deflection", msg.TVC_DEFLECTION),
                                  ("roll_torque", msg.ROLL_TORQUE),
                                  ("racs_torque", msg.ATTITUDE_TORQUE),
                                  ("engine_command", msg.ENGINE_COMMAND),
                                  ("attitude_command", msg.ATTITUDE_COMMAND))}
    plant = B.add_plant(builder, params, **zeros)
    period = clock.period_s(s.rates.onboard_clock_hz, s.rates.imu_hz)
    imu = B.add_strapdown_imu(builder, s.ins.strapdown_accelerometer, s.ins.strapdown_gyro,
                              period, element_rng(s.seed, "strapdown_imu"), 0.0,
                              sensed_integrals=plant.GetOutputPort("sensed_integrals"))
    onboard = B.onboard_model(s.ins, s.environment.gravity_zonal_degree, frame)
    alignment = B.pad_alignment(imu, s.launch, s.ins.alignment_time_s,
                                s.environment.gravity_zonal_degree, onboard, frame, period,
                                element_rng(s.seed, "strapdown_imu.alignment"))
    nav = B.add_strapdown_navigator(builder, onboard, alignment.q_LB, 0.0, period, period, True,
                                    imu_measurement=imu.GetOutputPort("measurement"))
    assert (plant.get_name(), imu.get_name(), nav.get_name()) == (
        "LaunchVehiclePlant", "StrapdownImu", "StrapdownNavigator")
    diagram = builder.Build()
    sim = Simulator(diagram)
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(sim.get_mutable_context()))
    sim.AdvanceTo(2.0)
    sol = nav.GetOutputPort("nav_solution").Eval(nav.GetMyContextFromRoot(sim.get_context()))
    truth = plant.GetOutputPort("truth_state").Eval(plant.GetMyContextFromRoot(
        sim.get_context()))
    assert sol.valid
    # two seconds after lift-off the navigator follows the truth (its last sample is 10 ms old)
    assert np.linalg.norm(sol.p_L - frame.p_L_from_I(truth[msg.TRUTH_STATE.p_IB_I])) < 10.0
    built = build_diagram(s)
    assert np.array_equal(alignment.q_LB, built.alignment.q_LB)


def test_a_navigator_of_ones_own_takes_the_place_of_lvnavs(vv01):
    """The swap: a navigator built outside the scenario's builder (here lvnav's own strapdown
    navigator, aligned with an IMU of the same draws, under another name) in place of the
    scenario's; the Onboard computer wires it to the IMU's measurement and to guidance and the
    autopilot, and the flight is the scenario's own, bit for bit."""
    s = copy.deepcopy(vv01)
    s.simulation.end_time_s = 3.0
    r, ins = s.rates, s.ins
    frame, _ = B.launch_frame(s.launch)
    period = clock.period_s(r.onboard_clock_hz, r.imu_hz)
    imu = StrapdownImu(ins.strapdown_accelerometer, ins.strapdown_gyro, period,
                       element_rng(s.seed, "strapdown_imu"), 0.0)
    onboard = B.onboard_model(ins, s.environment.gravity_zonal_degree, frame)
    alignment = B.pad_alignment(imu, s.launch, ins.alignment_time_s,
                                s.environment.gravity_zonal_degree, onboard, frame, period,
                                element_rng(s.seed, "strapdown_imu.alignment"))
    mine = StrapdownNavigator.on_pad(
        onboard, alignment.q_LB, 0.0, period_s=period, offset_s=0.0,
        navigation_period_s=clock.period_s(r.onboard_clock_hz, r.strapdown_navigation_hz),
        vertical_aiding_until_s=0.0)
    mine.set_name("MyNavigator")
    built = build_diagram(s, navigator=mine)
    assert "MyNavigator" in built.systems and "StrapdownNavigator" not in built.systems
    assert mine in built.subdiagrams["Onboard"].GetSystems()
    swapped, reference = simulate(built), run(s)
    np.testing.assert_array_equal(swapped.truth, reference.truth)
    np.testing.assert_array_equal(swapped.navigation_error, reference.navigation_error)


# -- what the onboard filters are handed -----------------------------------------------------


@pytest.fixture
def spy(monkeypatch):
    """Records the arguments each spied system of lvnav.builder is built with."""
    calls = {}

    def wrap(name):
        real = getattr(B, name)

        def make(*args, **kwargs):
            calls[name] = (args, kwargs)
            return real(*args, **kwargs)

        monkeypatch.setattr(B, name, make)

    for name in ("IntegratedStrapdownNavigator", "IntegratedPlatformNavigator",
                 "StrapdownImu", "GpsPvtFilter"):
        wrap(name)
    return calls


def test_the_default_filter_section_gives_the_navigators_their_own_defaults(vv01, spy):
    """Every FilterConfig default is the navigator's own default, and the oscillator of VV01's
    receiver is the TCXO the navigators assumed: VV01 flies as before."""
    build_diagram(_scenario(vv01, integration="tight"))
    _, kwargs = spy["IntegratedStrapdownNavigator"]
    defaults = {}
    for init in (IntegrationFilter.__init__, IntegratedStrapdownNavigator.__init__):
        defaults.update({k: p.default for k, p in inspect.signature(init).parameters.items()
                         if p.default is not inspect.Parameter.empty})
    for key, value in kwargs.items():
        if key not in ("period_s", "offset_s", "gps_period_s", "sigma_phi0_rad"):
            assert value == defaults[key], key
    assert kwargs["clock_allan"] == ekf.TCXO_ALLAN


@pytest.mark.slow
def test_an_ocxo_receiver_s_filters_assume_the_ocxo(vv01, spy):
    """The known defect: both filters assumed a TCXO whatever the receiver carried."""
    s = _scenario(vv01, integration="tight")
    s.gps.receiver_clock = "ocxo"
    build_diagram(s)
    assert spy["IntegratedStrapdownNavigator"][1]["clock_allan"] == (OCXO.h0, OCXO.h_minus2)
    pvt = spy["GpsPvtFilter"][1]
    assert (pvt["clock_h0"], pvt["clock_h_minus2"]) == (OCXO.h0, OCXO.h_minus2)
    s.filter.oscillator = "tcxo"  # the filter's own assumption wins
    build_diagram(s)
    assert spy["IntegratedStrapdownNavigator"][1]["clock_allan"] == (TCXO.h0, TCXO.h_minus2)


@pytest.mark.slow
def test_the_filter_assumes_data_sheet_grades_never_the_truth_s_objects(vv01, spy):
    s = _scenario(vv01, integration="loose")
    s.ins.errors_enabled = False
    build_diagram(s)
    imu_args, _ = spy["StrapdownImu"]
    assert imu_args[0] == AccelerometerGrade.errors_off()
    assert imu_args[1] == GyroGrade.errors_off()
    nav_args, _ = spy["IntegratedStrapdownNavigator"]
    accel, gyro = nav_args[3], nav_args[4]
    assert accel == s.ins.strapdown_accelerometer and gyro == s.ins.strapdown_gyro
    assert accel is not s.ins.strapdown_accelerometer and gyro is not s.ins.strapdown_gyro
    assert accel is not imu_args[0] and gyro is not imu_args[1]
    s.filter.strapdown_gyro = GyroGrade(bias_deg_h=3.0)
    build_diagram(s)
    assert spy["IntegratedStrapdownNavigator"][0][4] == GyroGrade(bias_deg_h=3.0)


def test_the_mismatch_study_s_told_sigmas_reach_the_flown_filter(vv01, spy):
    """filter.sigma_scale = 2 (the mismatch study): the navigator is built with the told
    grades, GPS sigmas and oscillator (lvnav.navigation.filter_config.told_sigmas), the pad's
    priors unchanged, the alignment's attitude sigmas twice the design's (they follow from the
    grades); the truth's IMU keeps the scenario's grades."""
    s = _scenario(vv01, integration="tight")
    build_diagram(s)
    design_args, design = spy["IntegratedStrapdownNavigator"]
    s.filter.sigma_scale = 2.0
    build_diagram(s)
    args, told = spy["IntegratedStrapdownNavigator"]
    assert args[3].bias_ug == 2.0 * design_args[3].bias_ug
    assert args[4].bias_deg_h == 2.0 * design_args[4].bias_deg_h
    assert told["ure_sigma_m"] == 2.0 * design["ure_sigma_m"]
    assert told["sis_sigma_m"] == 2.0 * design["sis_sigma_m"]
    assert told["clock_allan"] == pytest.approx(tuple(4.0 * h for h in design["clock_allan"]))
    assert told["sigma_p0_m"] == design["sigma_p0_m"]
    assert told["sigma_v0_m_s"] == design["sigma_v0_m_s"]
    np.testing.assert_allclose(told["sigma_phi0_rad"], 2.0 * np.asarray(design["sigma_phi0_rad"]))
    imu_args, _ = spy["StrapdownImu"]
    assert imu_args[0] == s.ins.strapdown_accelerometer and imu_args[1] == s.ins.strapdown_gyro


def test_the_platform_filter_takes_its_drift_psd_and_the_filter_s_grade(vv01, spy):
    s = _scenario(vv01, navigation="gsp", integration="tight")
    s.filter.drift_rate_psd = 1e-14
    s.filter.sigma_p0_m = 20.0
    build_diagram(s)
    args, kwargs = spy["IntegratedPlatformNavigator"]
    assert kwargs["drift_rate_psd"] == 1e-14 and kwargs["sigma_p0_m"] == 20.0
    assert args[3] == s.ins.platform and args[3] is not s.ins.platform


def test_filter_options_are_keywords_the_navigators_take():
    accepted = set(inspect.signature(IntegrationFilter.__init__).parameters)
    assert set(FilterConfig().options()) <= accepted


# -- the layers --------------------------------------------------------------------------------


def test_the_builder_and_the_programmes_do_not_import_the_layers_above_them():
    code = ("import sys, lvnav.programmes; "
            "print(sorted(m for m in ('lvnav.diagram', 'lvnav.simulation', 'lvnav.cli', "
            "'lvnav.montecarlo') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=REPO, check=True)
    assert done.stdout.strip() == "[]"


def test_the_package_exports_its_public_api():
    for name in ("build_diagram", "simulate", "run", "load_scenario", "Scenario",
                 "FilterConfig", "assemble", "truth_diagram", "sensors_diagram",
                 "onboard_diagram", "analysis_diagram", "add_plant", "add_strapdown_imu",
                 "add_guidance", "element_rng"):
        assert name in lvnav.__all__
        assert getattr(lvnav, name) is not None
    adds = {name for name in dir(B) if name.startswith("add_")}
    assert adds <= set(lvnav.__all__)


@pytest.mark.slow
def test_precise_products_must_cover_the_run(monkeypatch):
    """gps.precise_*: the products are read and checked against the run's span at build time:
    VV01's 2012 lift-off, or the real-sky scenario flown past the clock file (19:30-20:30
    GPST, so 3540 s after its lift-off), is refused naming the field, the files and the span;
    the scenario's own span is accepted and the constellation flies the products."""
    monkeypatch.chdir(REPO)
    s = lvnav.load_scenario("scenarios/vv01_real_gps.yaml")
    precise = B.gps_precise(s.gps, s.launch, s.simulation.end_time_s, s.name)
    assert 11 not in precise.prn
    late = copy.deepcopy(s)
    late.simulation.end_time_s = 3600.0
    with pytest.raises(lvnav.ScenarioError, match=r"vv01_real_gps: gps.precise_orbit_file: "
                       r".*ORB\.SP3 \+ .*CLK\.CLK: the products do not cover the span"):
        B.gps_precise(late.gps, late.launch, late.simulation.end_time_s, late.name)
    early = copy.deepcopy(s)
    early.launch.epoch_utc = "2012-02-13T10:00:00Z"
    with pytest.raises(lvnav.ScenarioError, match="do not cover"):
        build_diagram(early)
    s.simulation.end_time_s = 5.0
    built = build_diagram(s)
    assert built.systems["GpsConstellation"].model.precise is not None


def test_launch_window_draws_each_run_its_own_lift_off():
    """With dispersions on, a run lifts off inside ``launch.window_s``: the same time for a
    seed, other times for other seeds, spread over the window; to the millisecond (the written
    epoch states it exactly); at ``epoch_utc`` with dispersions off or no window."""
    launch = lvnav.scenario.Launch(epoch_utc="2021-04-28T19:29:43Z", window_s=3200.0)
    t0 = B.launch_epoch(launch)
    offsets = []
    for seed in range(1, 201):
        flown = B.flown_launch(launch, True, seed)
        assert flown.window_s == 0.0
        assert B.flown_launch(launch, True, seed) == flown
        dt = (B.launch_epoch(flown) - t0).total_seconds()
        assert 0.0 <= dt <= 3200.0 and abs(dt * 1e3 - round(dt * 1e3)) < 1e-6
        offsets.append(dt)
    # uniform on [0, 3200 s]: mean 1600 s, sigma of the mean of 200 draws 65 s
    assert abs(np.mean(offsets) - 1600.0) < 4 * 3200.0 / np.sqrt(12 * 200)
    assert min(offsets) < 160.0 and max(offsets) > 3040.0
    assert B.flown_launch(launch, False, 1) is launch
    assert B.flown_launch(lvnav.scenario.Launch(), True, 1) == lvnav.scenario.Launch()


def test_launch_window_must_lie_inside_the_precise_products(monkeypatch):
    """The precise products are checked to cover the run from the window's first lift-off to
    its last one's end: VV01's real sky (clock file 19:30-20:30 GPST) takes a 360 s ascent
    launched in a 3200 s window from 19:30:01 GPST, not a 3300 s window; the built diagram
    flies the run's drawn epoch, which the summary reports."""
    monkeypatch.chdir(REPO)
    s = lvnav.load_scenario("scenarios/vv01_real_gps.yaml", [
        "launch.epoch_utc='2021-04-28T19:29:43Z'", "launch.window_s=3200",
        "simulation.end_time_s=360", "dispersions.enabled=true"], seed=7)
    B.gps_precise(s.gps, s.launch, s.simulation.end_time_s, s.name)
    wide = copy.deepcopy(s)
    wide.launch.window_s = 3300.0
    with pytest.raises(lvnav.ScenarioError, match="do not cover.*launch.window_s = 3300 s"):
        build_diagram(wide)
    s.simulation.end_time_s = 1.0
    built = build_diagram(s)
    assert built.scenario.launch == B.flown_launch(s.launch, True, 7)
    assert built.scenario.launch.epoch_utc != s.launch.epoch_utc
