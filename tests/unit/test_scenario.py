"""The scenario schema: loading, validation with one message naming the file and the field,
command-line style overrides, units in field names, pickling and the YAML round trip."""

import copy
import dataclasses
import math
import pickle
import types
import typing
from pathlib import Path

import pytest
import yaml
from conftest import GNSS_COPY, REFERENCE

from lvnav import scenario as sc
from lvnav.scenario import (
    Scenario,
    ScenarioError,
    load_scenario,
    load_scenario_text,
    to_yaml,
    validate,
)

SafeDumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # the same output, faster
REFERENCE_DATA = yaml.safe_load(REFERENCE.read_text(encoding="utf-8"))


def write_variant(tmp_path, mutate, name="variant.yaml"):
    """The reference scenario, changed by ``mutate(data)``, written to ``tmp_path / name``."""
    data = copy.deepcopy(REFERENCE_DATA)
    mutate(data)
    path = tmp_path / name
    path.write_text(yaml.dump(data, Dumper=SafeDumper, sort_keys=False), encoding="utf-8")
    return path


def expect_error(path, overrides=None, seed=None, source=None) -> ScenarioError:
    """The one-line error of loading ``path`` with ``overrides``, named by ``source``: by
    default the override when there is one (its value is at fault), else the file."""
    if source is None:
        source = f"--set {overrides[0]}" if overrides and len(overrides) == 1 else str(path)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides, seed)
    e = info.value
    message = str(e)
    assert "\n" not in message, "one message, on one line"
    assert e.source == source
    assert message.startswith(f"{source}: "), message
    return e


# ---------------------------------------------------------------------------------------------
# The reference scenario
# ---------------------------------------------------------------------------------------------


def test_reference_scenario_loads_and_validates(vv01):
    assert isinstance(vv01, Scenario)
    assert vv01.name == "vv01_lares"
    assert vv01.seed == 1
    assert [st.name for st in vv01.vehicle.stages] == ["P80", "Z23", "Z9", "AVUM"]
    assert [st.kind for st in vv01.vehicle.stages] == ["solid", "solid", "solid", "liquid"]
    assert vv01.vehicle.stages[0].propellant_mass_kg == 88365.0
    assert vv01.vehicle.stages[1].thrust_time_s[-1] == 86.0
    assert vv01.vehicle.stages[3].vacuum_thrust_N == [2450.0]
    assert vv01.open_loop.upper_stage_burns_s == [[354.1, 170.9], [2887.0, 304.0]]
    assert vv01.environment.wind.gusts[0].amplitude_m_s == 9.0
    assert vv01.simulation.plant_mode == "six_dof"
    assert vv01.guidance.algorithm == "terminal"
    assert vv01.rates.onboard_clock_hz == 100.0
    validate(vv01, str(REFERENCE))  # a loaded scenario validates again


def test_loading_twice_gives_equal_scenarios():
    a = load_scenario(REFERENCE)
    b = load_scenario(REFERENCE)
    assert a == b
    assert a is not b
    assert a.vehicle.stages[0] is not b.vehicle.stages[0]


def test_scenario_survives_pickle(vv01):
    back = pickle.loads(pickle.dumps(vv01))
    assert back == vv01
    assert back is not vv01


def test_to_yaml_round_trip(vv01):
    text = to_yaml(vv01)
    assert load_scenario_text(text, "round-trip") == vv01
    # and with values that differ from the file's
    changed = load_scenario(REFERENCE, ["vehicle.stages.2.dry_mass_kg=1100.5",
                                        "simulation.integrator=runge_kutta5"], seed=99)
    back = load_scenario_text(to_yaml(changed), "round-trip")
    assert back == changed
    assert back != vv01


ROUND_TRIP_OVERRIDES = [
    [],
    ["gps.faults=[{kind: outage, start_s: 10}]"],  # end_s left out: infinite
    ["gps.faults=[{kind: pseudorange_step, start_s: 1, prn: 3}, "
     "{kind: satellite_limit, start_s: 5, end_s: 9, max_satellites: 3}]"],
    ["integration=tight", "gps.enabled=true", "gps.exclude_prns=[3, 5]"],
    ["ins.strapdown_unit=tactical", "filter.strapdown_gyro.bias_deg_h=0.1"],
    ["ins.errors_enabled=false", "filter.sis_time_s=.inf", "filter.aggressive_r_factor=2"],
    ["launch.epoch_utc=2021-04-28T19:31:00Z", "simulation.end_time_s=12"],
    ["environment.wind.gusts=[]", "name=yes", "seed=9223372036854775807"],
]


@pytest.mark.parametrize("overrides", ROUND_TRIP_OVERRIDES, ids=map(str, range(8)))
@pytest.mark.parametrize("name", sorted(p.name for p in REFERENCE.parent.glob("*.yaml")))
def test_every_reference_scenario_round_trips(monkeypatch, name, overrides):
    """load -> to_yaml -> load gives an equal scenario, for each file of scenarios/ and each
    set of overrides: what a run writes as its scenario.yaml loads again, unchanged."""
    monkeypatch.chdir(REFERENCE.parents[1])  # vv01_real_gps.yaml's data paths
    s = load_scenario(REFERENCE.parent / name, overrides)
    assert load_scenario_text(to_yaml(s), "<round trip>") == s


def test_to_yaml_writes_every_field(vv01):
    data = yaml.safe_load(to_yaml(vv01))
    assert set(data) == {f.name for f in dataclasses.fields(Scenario)}
    assert set(data["vehicle"]["stages"][0]) == {f.name for f in dataclasses.fields(sc.Stage)}
    assert data["launch"]["epoch_utc"] == "2012-02-13T10:00:00Z"  # stays a string


# ---------------------------------------------------------------------------------------------
# Bad input: one ScenarioError naming the file and the exact field
# ---------------------------------------------------------------------------------------------


def _set(*keys_and_value):
    """A mutation that sets data[k0][k1]...[kn] = value."""
    *keys, value = keys_and_value

    def mutate(data):
        node = data
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value

    return mutate


def _liquid_middle_stage(data):
    data["vehicle"]["stages"][2].update(kind="liquid", thrust_time_s=[],
                                        vacuum_thrust_N=[3.0e5])


def _wind_not_increasing(data):
    data["environment"]["wind"]["altitude_m"][3] = 2000.0  # after 3000


def _thrust_table_short(data):
    data["vehicle"]["stages"][0]["vacuum_thrust_N"].pop()


def _thrust_table_late_start(data):
    data["vehicle"]["stages"][1]["thrust_time_s"][0] = 0.2


BAD_INPUTS = [
    ("unknown top-level key", _set("colour", "red"), "colour", "unknown field"),
    ("unknown key in a stage", _set("vehicle", "stages", 1, "dry_mass", 1.0),
     "vehicle.stages[1].dry_mass", "unknown field"),
    ("string for a float", _set("vehicle", "stages", 1, "dry_mass_kg", "heavy"),
     "vehicle.stages[1].dry_mass_kg", "number"),
    ("float for the int seed", _set("seed", 1.5), "seed", "integer"),
    ("bool for a float", _set("simulation", "end_time_s", True), "simulation.end_time_s",
     "number"),
    ("mapping for a list", _set("vehicle", "stages", {"name": "P80"}), "vehicle.stages",
     "list"),
    ("not finite", _set("simulation", "max_step_s", float("inf")), "simulation.max_step_s",
     "finite"),
    ("negative propellant mass", _set("vehicle", "stages", 2, "propellant_mass_kg", -5.0),
     "vehicle.stages[2].propellant_mass_kg", "positive"),
    ("negative dry mass", _set("vehicle", "stages", 1, "dry_mass_kg", -5.0),
     "vehicle.stages[1].dry_mass_kg", "positive"),
    ("guidance rate not on the clock", _set("rates", "guidance_hz", 7.0), "rates.guidance_hz",
     "100 Hz onboard clock"),
    ("imu rate above the clock", _set("rates", "imu_hz", 300.0), "rates.imu_hz",
     "100 Hz onboard clock"),
    ("wind altitudes not increasing", _wind_not_increasing, "environment.wind.altitude_m[3]",
     "increasing"),
    ("thrust table length mismatch", _thrust_table_short, "vehicle.stages[0].vacuum_thrust_N",
     "has 16 entries"),
    ("thrust table not starting at 0", _thrust_table_late_start,
     "vehicle.stages[1].thrust_time_s[0]", "0 s"),
    ("Isp inconsistent with the thrust table",
     _set("vehicle", "stages", 0, "vacuum_isp_s", 250.0), "vehicle.stages[0].vacuum_thrust_N",
     "vacuum_isp_s"),
    ("plant_mode typo", _set("simulation", "plant_mode", "six-dof"), "simulation.plant_mode",
     "six_dof"),
    ("integrator typo", _set("simulation", "integrator", "runge_kutta4"),
     "simulation.integrator", "runge_kutta3"),
    ("jacobian refresh below one", _set("guidance", "jacobian_refresh_cycles", 0),
     "guidance.jacobian_refresh_cycles", "whole number"),
    ("stage kind typo", _set("vehicle", "stages", 0, "kind", "hybrid"),
     "vehicle.stages[0].kind", "solid"),
    ("liquid stage not on top", _liquid_middle_stage, "vehicle.stages[2].kind",
     "only the top stage"),
    ("overlapping upper-stage burns",
     _set("open_loop", "upper_stage_burns_s", [[354.1, 170.9], [400.0, 10.0]]),
     "open_loop.upper_stage_burns_s[1]", "overlap"),
    ("fairing jettisoned by a stage that does not exist",
     _set("vehicle", "fairing", "jettison_stage", 5), "vehicle.fairing.jettison_stage", "[1, 4]"),
]


@pytest.mark.parametrize(("mutate", "field_path", "problem"),
                         [case[1:] for case in BAD_INPUTS], ids=[case[0] for case in BAD_INPUTS])
def test_bad_input_names_file_and_field(tmp_path, mutate, field_path, problem):
    path = write_variant(tmp_path, mutate, "bad_scenario.yaml")
    e = expect_error(path)
    assert e.field_path == field_path
    assert str(e).startswith(f"{path}: {field_path}: "), str(e)
    assert "bad_scenario.yaml" in str(e)
    assert problem in e.problem, e.problem


def test_type_messages_read_as_english(tmp_path):
    e = expect_error(REFERENCE, ["seed=1.5"])
    assert "expected an integer" in e.problem, e.problem
    e = expect_error(REFERENCE, ["vehicle.stages=7"])
    assert "expected a list of mappings" in e.problem, e.problem


def test_invalid_yaml_names_file_and_line(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: broken\nseed: 1\nlaunch: {site: [1, 2}\nrates: {}\n",
                    encoding="utf-8")
    e = expect_error(path)
    assert e.field_path == "line 3, column 21"
    assert "broken.yaml" in str(e)
    assert "line 3" in str(e)
    assert "YAML" in e.problem
    assert "expected ',' or ']'" in e.problem, "what the parser expected"


def test_top_level_must_be_a_mapping(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- name: x\n", encoding="utf-8")
    e = expect_error(path)
    assert "mapping" in e.problem


def test_missing_file(tmp_path):
    path = tmp_path / "no_such_scenario.yaml"
    e = expect_error(path)
    assert "no_such_scenario.yaml" in str(e)
    assert "cannot read" in e.problem


def test_file_not_utf8(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: caf\u00e9\n".encode("latin-1"))
    e = expect_error(path)
    assert "latin1.yaml" in str(e)
    assert "UTF-8" in e.problem


def test_integer_too_large_for_a_float(tmp_path):
    path = write_variant(tmp_path, _set("simulation", "end_time_s", 10**400))
    e = expect_error(path)
    assert e.field_path == "simulation.end_time_s"


def test_exponent_without_a_dot_is_a_number(tmp_path):
    # YAML 1.1 reads 1e-6 as a string; a float field takes it as the number it means
    s = load_scenario(REFERENCE, ["simulation.accuracy=1e-6", "vehicle.stages.3.dry_mass_kg=7E2"])
    assert s.simulation.accuracy == 1e-6
    assert s.vehicle.stages[3].dry_mass_kg == 700.0
    e = expect_error(REFERENCE, ["simulation.accuracy=1e"])
    assert e.field_path == "simulation.accuracy"
    assert load_scenario(REFERENCE, ["name=1e3"]).name == "1e3"  # a string field keeps it
    assert expect_error(REFERENCE, ["seed=1e3"]).field_path == "seed"  # and an int is whole


# ---------------------------------------------------------------------------------------------
# Overrides and the seed
# ---------------------------------------------------------------------------------------------


def test_numeric_override(vv01):
    s = load_scenario(REFERENCE, ["simulation.end_time_s=30"])
    assert s.simulation.end_time_s == 30.0
    assert isinstance(s.simulation.end_time_s, float)
    assert s.simulation.max_step_s == vv01.simulation.max_step_s
    assert dataclasses.replace(s, simulation=vv01.simulation) == vv01


def test_nested_list_index_overrides(vv01):
    s = load_scenario(REFERENCE, ["vehicle.stages.0.dry_mass_kg=8000",
                                  "open_loop.upper_stage_burns_s.1.1=190",
                                  "environment.wind.speed_m_s.0=6.5",
                                  "simulation.plant_mode=six_dof"])
    assert s.vehicle.stages[0].dry_mass_kg == 8000.0
    assert s.vehicle.stages[1:] == vv01.vehicle.stages[1:]
    assert s.open_loop.upper_stage_burns_s == [[354.1, 170.9], [2887.0, 190.0]]
    assert s.environment.wind.speed_m_s[0] == 6.5
    assert s.environment.wind.speed_m_s[1:] == vv01.environment.wind.speed_m_s[1:]
    assert s.simulation.plant_mode == "six_dof"


def test_overrides_apply_in_order():
    s = load_scenario(REFERENCE, ["simulation.end_time_s=30", "simulation.end_time_s=45"])
    assert s.simulation.end_time_s == 45.0


def test_override_reaches_a_section_of_defaults(tmp_path):
    def defaults(d):
        d["simulation"] = {}
        d["environment"] = {}
    path = write_variant(tmp_path, defaults)
    s = load_scenario(path, ["simulation.end_time_s=30", "environment.wind.turbulence.top_m=9e3"])
    assert s.simulation == sc.Simulation(end_time_s=30.0)
    assert s.environment.wind == dataclasses.replace(
        sc.Environment().wind, turbulence=dataclasses.replace(
            sc.Environment().wind.turbulence, top_m=9000.0))


def _cut_before(section: str) -> str:
    """The reference file cut at the line boundary before ``section:`` (a truncated file)."""
    lines = REFERENCE.read_text(encoding="utf-8").splitlines(keepends=True)
    return "".join(lines[:next(i for i, line in enumerate(lines)
                               if line.startswith(f"{section}:"))])


@pytest.mark.parametrize(("section", "also"), [("rates", "simulation"), ("gps", "filter")])
def test_a_truncated_file_names_the_missing_section(tmp_path, section, also):
    path = tmp_path / "cut.yaml"
    path.write_text(_cut_before(section), encoding="utf-8")
    e = expect_error(path)
    assert e.field_path == section
    assert "the section is missing" in e.problem and also in e.problem
    e = expect_error(path, [f"{section}.{dataclasses.fields(getattr(Scenario(), section))[1].name}"
                            "=1"], source=str(path))
    assert e.field_path == section, "an override does not stand for the section"


def test_every_section_is_required(tmp_path):
    for name in sc.SECTIONS:
        e = expect_error(write_variant(tmp_path, lambda d, name=name: d.pop(name)))
        assert e.field_path == name
    assert {"launch", "vehicle", "ins", "gps", "filter", "rates", "simulation"} <= set(
        sc.SECTIONS)


def test_a_base_file_states_the_sections(tmp_path):
    (tmp_path / "child.yaml").write_text(f"base: {REFERENCE}\nname: child\n", encoding="utf-8")
    assert load_scenario(tmp_path / "child.yaml").name == "child"


def test_the_written_scenario_lists_the_defaults_filled(tmp_path):
    """A section stated as {} is the schema's defaults, and the written scenario gives each."""
    path = write_variant(tmp_path, lambda d: d.update(rates={}, simulation={}))
    data = yaml.safe_load(to_yaml(load_scenario(path)))
    assert data["rates"] == dataclasses.asdict(sc.Rates())
    assert data["simulation"] == dataclasses.asdict(sc.Simulation())


@pytest.mark.parametrize(("override", "field_path", "problem"), [
    ("simulation.end_tme_s=30", "simulation.end_tme_s", "unknown field"),
    ("vehicle.stages.0.dry_mass=1", "vehicle.stages.0.dry_mass", "unknown field"),
    ("seed.x=1", "seed.x", "unknown field"),
    ("vehicle.stages.9.dry_mass_kg=1", "vehicle.stages.9", "no list element 9"),
    ("simulation.end_time_s=abc", "simulation.end_time_s", "number"),
    ("simulation.end_time_s=[1", "simulation.end_time_s", "cannot parse"),
    ("vehicle.stages.1.dry_mass_kg=-1", "vehicle.stages[1].dry_mass_kg", "positive"),
    ("simulation.end_time_s", "simulation.end_time_s", "dotted.field=value"),
])
def test_bad_override_names_the_field(override, field_path, problem):
    """The error names the override (``--set ...``), not the file, whose values are fine."""
    e = expect_error(REFERENCE, [override])
    assert e.field_path == field_path
    assert str(e).startswith(f"--set {override}: {field_path}: ")
    assert "vv01_lares.yaml" not in str(e)
    assert problem in e.problem, e.problem


def test_seed_argument(vv01):
    s = load_scenario(REFERENCE, seed=42)
    assert s.seed == 42
    assert dataclasses.replace(s, seed=vv01.seed) == vv01
    # the argument wins over a --set of the seed
    assert load_scenario(REFERENCE, ["seed=5"], seed=6).seed == 6


@pytest.mark.parametrize("seed", [-1, 2**63])
def test_bad_seed_argument(seed):
    e = expect_error(REFERENCE, seed=seed, source=f"--seed {seed}")
    assert e.field_path == "seed"


# ---------------------------------------------------------------------------------------------
# Units in the field names
# ---------------------------------------------------------------------------------------------

UNIT_SUFFIXES = ("_m", "_s", "_kg", "_deg", "_hz", "_N", "_m2", "_m_s", "_deg_s", "_km", "_Pa",
                 "_ug", "_ppm", "_arcsec", "_deg_h", "_per_sqrt_h", "_per_g", "_per_g2",
                 "_kPa", "_K", "_rad", "_rad_s", "_m_s2", "_per_s", "_per_s2", "_N_m", "_dbhz",
                 "_db", "_chips", "_m2_s3")

# Float fields that are dimensionless (their meaning, and units where any, in their comment).
DIMENSIONLESS = {
    ("GpsConfig", "antenna_boresight_B"),  # a direction in B
    ("Aerodynamics", "mach"),
    ("Aerodynamics", "axial_force_coefficient"),
    ("Aerodynamics", "normal_force_coefficient"),
    ("Aerodynamics", "pitch_damping_coefficient"),
    ("Dispersions", "thrust_magnitude_sigma"),
    ("Dispersions", "isp_sigma"),
    ("Dispersions", "density_sigma"),
    ("Dispersions", "wind_speed_sigma"),
    ("Dispersions", "liquid_thrust_sigma"),
    ("Dispersions", "liquid_isp_sigma"),
    ("Dispersions", "dry_mass_sigma"),
    ("Dispersions", "propellant_mass_sigma"),
    ("Simulation", "accuracy"),
    ("AutopilotConfig", "tvc_damping"),
    ("AutopilotConfig", "racs_damping"),
    ("GpsConfig", "initial_clock_drift_sigma"),  # s/s
    ("GpsConfig", "ionosphere_model_error_sigma"),  # relative errors of the delay models
    ("GpsConfig", "troposphere_model_error_sigma"),
    ("TrackingLoops", "fll_factor"),
    ("FilterConfig", "gate_probability"),
    ("FilterConfig", "loose_r_factor"),
    ("FilterConfig", "aggressive_r_factor"),
    ("FilterConfig", "sigma_scale"),
    ("FilterConfig", "iono_scale_sigma"),  # relative
    ("FilterConfig", "iono_ray_sigma"),  # relative
    ("FilterConfig", "iono_rate_sigma"),  # relative
    ("FilterConfig", "tropo_scale_sigma"),  # relative
    ("FilterConfig", "tropo_model_sigma"),  # relative
    ("FilterConfig", "tropo_rate_sigma"),  # relative
    ("FilterConfig", "fix_white_fraction"),
    ("FilterConfig", "g_sensitivity_sigma"),  # (rad/s)/(m/s^2), the navigator's keyword's name
    ("FilterConfig", "drift_rate_psd"),  # (rad/s)^2/s, the navigator's keyword's name
    ("GpsReceiverFilterConfig", "iono_model_sigma"),  # relative errors of the delay models
    ("GpsReceiverFilterConfig", "iono_rate_sigma"),
    ("GpsReceiverFilterConfig", "tropo_rate_sigma"),
    ("GpsReceiverFilterConfig", "tropo_model_sigma"),
    ("GpsReceiverFilterConfig", "gate_probability"),
    ("FilterHealthConfig", "min_aided_fraction"),
    ("FilterHealthConfig", "nis_probability"),
    ("FilterHealthConfig", "divergence_nis_factor"),
}


def _is_float_type(t) -> bool:
    while typing.get_origin(t) in (list, typing.Union, types.UnionType):
        t = next(a for a in typing.get_args(t) if a is not type(None))
    return t is float


def _schema_classes(root=Scenario) -> list[type]:
    seen: list[type] = []

    def visit(t):
        while typing.get_origin(t) is list:
            (t,) = typing.get_args(t)
        if dataclasses.is_dataclass(t) and t not in seen:
            seen.append(t)
            for sub in typing.get_type_hints(t).values():
                visit(sub)

    visit(root)
    return seen


def _float_fields() -> list[tuple[str, str]]:
    return [(cls.__name__, name)
            for cls in _schema_classes()
            for name, t in typing.get_type_hints(cls).items() if _is_float_type(t)]


def test_schema_walk_sees_every_section():
    names = {cls.__name__ for cls in _schema_classes()}
    assert {"Scenario", "Launch", "Site", "Stage", "Fairing", "Payload", "Aerodynamics", "Gust",
            "Turbulence", "Wind", "Rates", "Simulation", "Dispersions"} <= names
    assert ("Stage", "vacuum_thrust_N") in _float_fields()  # lists of floats count
    assert ("Aerodynamics", "axial_force_coefficient") in _float_fields()  # and tables


def test_every_float_field_has_a_unit_or_is_dimensionless():
    missing = [f"{cls}.{name}" for cls, name in _float_fields()
               if (cls, name) not in DIMENSIONLESS and not name.endswith(UNIT_SUFFIXES)]
    assert not missing, f"float fields without a unit suffix: {missing}"


def test_dimensionless_allow_list_is_current():
    fields = set(_float_fields())
    stale = sorted(DIMENSIONLESS - fields)
    assert not stale, f"allow-list entries that are no longer float fields: {stale}"
    suffixed = sorted(f for f in DIMENSIONLESS if f[1].endswith(UNIT_SUFFIXES))
    assert not suffixed, f"allow-listed fields that have a unit suffix: {suffixed}"


def test_a_key_given_twice_is_rejected_with_its_line(tmp_path):
    path = tmp_path / "twice.yaml"
    path.write_text("name: a\nseed: 1\nseed: 2\n", encoding="utf-8")
    e = expect_error(path)
    assert e.field_path == "line 3" and "'seed' is given twice" in e.problem


def test_an_override_may_name_a_list_element_as_errors_print_it():
    s = load_scenario(REFERENCE, ["vehicle.stages[1].dry_mass_kg=2400"])
    assert s.vehicle.stages[1].dry_mass_kg == 2400.0


@pytest.mark.parametrize("override, field", [
    ("gps.receiver_clock=quartz", "gps.receiver_clock"),
    ("gps.channels=0", "gps.channels"),
    ("gps.antenna_boresight_B=[0, 0, 0]", "gps.antenna_boresight_B"),
    ("gps.ephemeris_file=no/such/file.21n", "gps.ephemeris_file"),
    ("navigation=ultra", "navigation"),
    ("integration=ultra_tight", "integration"),
    ("ins.onboard_model=exact", "ins.onboard_model"),
    ("ins.platform.deadband_m_s=-1", "ins.platform.deadband_m_s"),
    ("ins.strapdown_gyro.markov_time_s=0", "ins.strapdown_gyro.markov_time_s"),
])
def test_bad_navigation_and_gps_values_name_their_field(override, field):
    with pytest.raises(ScenarioError) as e:
        load_scenario(REFERENCE, [override])
    assert e.value.field_path == field


@pytest.mark.parametrize("overrides", [["integration=loose", "navigation=perfect"],
                                       ["integration=tight", "gps.enabled=false"]])
def test_an_integration_scheme_needs_an_ins_and_the_receiver(overrides):
    with pytest.raises(ScenarioError) as e:
        load_scenario(REFERENCE, overrides)
    assert e.value.field_path == "integration"


# ---------------------------------------------------------------------------------------------
# The filter section: the onboard filters' own assumptions
# ---------------------------------------------------------------------------------------------


def test_the_reference_filter_section_is_the_filters_defaults(vv01):
    """scenarios/*.yaml list every field of FilterConfig with its source, at its default."""
    from lvnav.navigation.filter_config import FilterConfig

    assert vv01.filter == FilterConfig()
    assert set(REFERENCE_DATA["filter"]) == {f.name for f in dataclasses.fields(FilterConfig)}
    assert vv01.filter.sis_time_s == math.inf and vv01.filter.aggressive_r_factor is None


def test_filter_overrides_optional_fields_and_infinity():
    from lvnav.models.grades import HG9900

    s = load_scenario(REFERENCE, ["filter.strapdown_gyro.bias_deg_h=2.0",
                                  "filter.aggressive_r_factor=3", "filter.sis_time_s=600",
                                  "filter.oscillator=ocxo"])
    # a grade of its own: the fields left out are the data sheet of ins.strapdown_unit
    assert s.filter.strapdown_gyro == dataclasses.replace(HG9900.gyro, bias_deg_h=2.0)
    assert s.ins.strapdown_gyro == HG9900.gyro
    assert s.filter.aggressive_r_factor == 3.0 and s.filter.sis_time_s == 600.0
    assert load_scenario(REFERENCE, ["filter.aggressive_r_factor=null"]).filter == \
        load_scenario(REFERENCE).filter
    assert load_scenario_text(to_yaml(s), "<round trip>") == s


@pytest.mark.parametrize("override, field", [
    ("filter.oscillator=quartz", "filter.oscillator"),
    ("filter.bias_model=white", "filter.bias_model"),
    ("filter.gate_probability=1.0", "filter.gate_probability"),
    ("filter.covariance_period_s=0.015", "filter.covariance_period_s"),
    ("filter.aggressive_r_factor=-2", "filter.aggressive_r_factor"),
    ("filter.sis_time_s=soon", "filter.sis_time_s"),
    ("filter.fix_bias_time_s=.inf", "filter.fix_bias_time_s"),
    ("filter.strapdown_gyro.markov_time_s=0", "filter.strapdown_gyro.markov_time_s"),
    ("filter.platform.deadband_m_s=-1", "filter.platform.deadband_m_s"),
    ("filter.receiver.range_bias_channels=40", "filter.receiver.range_bias_channels"),
    ("filter.iono_scale_height_m=0", "filter.iono_scale_height_m"),
    ("filter.tropo_mask_deg=100", "filter.tropo_mask_deg"),
    ("filter.multipath_horizon_sigma_m=-0.5", "filter.multipath_horizon_sigma_m"),
    ("filter.accel_gain_time_s=0", "filter.accel_gain_time_s"),
    ("filter.receiver.tropo_rate_sigma=-1", "filter.receiver.tropo_rate_sigma"),
    ("filter.receiver.multipath_elevation_scale_deg=0",
     "filter.receiver.multipath_elevation_scale_deg"),
    ("filter.receiver.unknown=1", "filter.receiver.unknown"),
    ("gps.channel_selection=best", "gps.channel_selection"),
    ("gps.loops.correlator_spacing_chips=2", "gps.loops.correlator_spacing_chips"),
    ("gps.ionosphere_truth=iri", "gps.ionosphere_truth"),
    ("gps.troposphere_truth=gmf", "gps.troposphere_truth"),
    ("gps.zenith_wet_delay_m=0.9", "gps.zenith_wet_delay_m"),
    ("gps.surface_pressure_Pa=1013", "gps.surface_pressure_Pa"),
])
def test_bad_filter_and_receiver_values_name_their_field(override, field):
    with pytest.raises(ScenarioError) as e:
        load_scenario(REFERENCE, [override])
    assert e.value.field_path == field
    assert e.value.source == f"--set {override}"


def test_strapdown_unit_names_the_data_sheet_and_fields_override_it():
    from lvnav.models.grades import HG9900, TACTICAL, AccelerometerGrade, GyroGrade

    s = load_scenario(REFERENCE)
    assert s.ins.strapdown_unit == "hg9900"
    assert s.ins.strapdown_gyro == HG9900.gyro and s.ins.strapdown_accelerometer == \
        HG9900.accelerometer
    assert s.ins.strapdown_gyro.bias_deg_h == 0.0035  # the HG9900 brochure's gyro bias
    t = load_scenario(REFERENCE, ["ins.strapdown_gyro.arw_deg_per_sqrt_h=0.01",
                                  "ins.strapdown_unit=tactical"])
    # the unit applies after every override, whatever their order: the field given wins
    assert t.ins.strapdown_gyro == dataclasses.replace(TACTICAL.gyro, arw_deg_per_sqrt_h=0.01)
    assert t.ins.strapdown_accelerometer == TACTICAL.accelerometer
    # tactical: the dataclasses' eq. (1)-(2) defaults, with unmodelled truth terms of its class
    assert TACTICAL.gyro.bias_deg_h == GyroGrade().bias_deg_h
    assert TACTICAL.accelerometer.bias_ug == AccelerometerGrade().bias_ug
    assert load_scenario_text(to_yaml(t), "<round trip>") == t
    with pytest.raises(ScenarioError, match=r"ins\.strapdown_unit.*unknown unit 'ln200'"):
        load_scenario(REFERENCE, ["ins.strapdown_unit=ln200"])


_PRECISE_ORBIT = GNSS_COPY / "COD0MGXFIN_20211180000_01D_05M_ORB.SP3"
_PRECISE_CLOCK = GNSS_COPY / "COD0MGXFIN_20211180000_01D_30S_CLK.CLK"


@pytest.mark.parametrize("overrides, field", [
    ([f"gps.precise_clock_file={_PRECISE_CLOCK}"], "gps.precise_clock_file"),
    (["gps.precise_orbit_file=no/such/file.sp3"], "gps.precise_orbit_file"),
    ([f"gps.precise_orbit_file={_PRECISE_ORBIT}", "gps.precise_clock_file=no/such.clk"],
     "gps.precise_clock_file"),
    ([f"gps.precise_orbit_file={_PRECISE_ORBIT}"], "gps.ephemeris_file"),  # nominal 24
    ([f"gps.precise_orbit_file={_PRECISE_ORBIT}",
      f"gps.ephemeris_file={GNSS_COPY / 'yuma377.txt'}"], "gps.ephemeris_file"),  # almanac
])
def test_bad_precise_products_name_their_field(overrides, field):
    """The precise truth needs existing files, an orbit for the clocks, and a RINEX navigation
    file for the broadcast states (not the nominal constellation or an almanac)."""
    with pytest.raises(ScenarioError) as e:
        load_scenario(REFERENCE, overrides)
    assert e.value.field_path == field


def test_real_gps_scenario_names_the_repository_copies(monkeypatch):
    """scenarios/vv01_real_gps.yaml (run from the repository's root, where its relative paths
    point): VV01 with the broadcast file and the precise products of 2021-04-28, tight."""
    monkeypatch.chdir(REFERENCE.parents[1])
    s = load_scenario("scenarios/vv01_real_gps.yaml")
    assert s.integration == "tight" and s.gps.enabled
    assert s.gps.ephemeris_file == "tests/data/gnss/brdc1180.21n"
    assert s.gps.precise_orbit_file.endswith("COD0MGXFIN_20211180000_01D_05M_ORB.SP3")
    assert s.gps.precise_clock_file.endswith("COD0MGXFIN_20211180000_01D_30S_CLK.CLK")
    assert s.launch.epoch_utc == "2021-04-28T19:30:42Z"
    reference = load_scenario(REFERENCE)
    assert s.vehicle == reference.vehicle and s.filter == reference.filter
    assert s.guidance == reference.guidance and s.open_loop == reference.open_loop


def test_a_scenario_changes_its_base_and_names_a_bad_base(tmp_path):
    """Reference: load_scenario's docstring: ``base:`` takes the other file's fields, this
    file's over them, mappings merged key by key, lists and values replaced whole."""
    child = tmp_path / "child.yaml"
    base = Path(REFERENCE).resolve()
    child.write_text(f"base: {base}\nname: child\nlaunch:\n  azimuth_deg: 20.0\n"
                     "open_loop:\n  upper_stage_burns_s: [[400.0, 10.0]]\n")
    s, ref = load_scenario(child), load_scenario(REFERENCE)
    assert s.name == "child" and s.launch.azimuth_deg == 20.0
    assert s.launch.site == ref.launch.site and s.launch.epoch_utc == ref.launch.epoch_utc
    assert s.open_loop.upper_stage_burns_s == [[400.0, 10.0]]  # a list replaces the base's
    assert s.vehicle == ref.vehicle and s.filter == ref.filter
    # relative to the file's own folder, and to any depth
    (tmp_path / "grandchild.yaml").write_text("base: child.yaml\nseed: 7\n")
    g = load_scenario(tmp_path / "grandchild.yaml")
    assert g.seed == 7 and g.launch.azimuth_deg == 20.0
    (tmp_path / "missing.yaml").write_text("base: nowhere.yaml\n")
    with pytest.raises(ScenarioError, match="nowhere.yaml.*cannot read"):
        load_scenario(tmp_path / "missing.yaml")
    (tmp_path / "loop.yaml").write_text("base: loop.yaml\n")
    with pytest.raises(ScenarioError, match="includes itself") as e:
        load_scenario(tmp_path / "loop.yaml")
    assert e.value.field_path == "base"


# ---------------------------------------------------------------------------------------------
# Issue 18: values checked at load time, one rule for seeds, overrides named as given
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("override", "field", "problem"), [
    ("rates.imu_hz=50", "rates.imu_hz", "does not divide rates.strapdown_navigation_hz"),
    ("rates.platform_hz=0.5", "rates.platform_hz", "does not divide"),
    ("rates.imu_hz=0", "rates.imu_hz", "must be positive"),
    ("rates.onboard_clock_hz=1e6", "rates.onboard_clock_hz", "must lie in"),
    ("simulation.end_time_s=1e7", "simulation.end_time_s", "at most 86400 s"),
    ("simulation.end_time_s=1e308", "simulation.end_time_s", "largest magnitude"),
    ("launch.pad_hold_s=1e6", "launch.pad_hold_s", "must lie in"),
    ("simulation.log_period_s=4000", "simulation.log_period_s", "must not exceed"),
    ("simulation.log_period_s=1e-300", "simulation.log_period_s", "samples"),
    ("simulation.max_step_s=1e-300", "simulation.max_step_s", "at least"),
    ("filter.covariance_period_s=1e300", "filter.covariance_period_s", "beyond"),
    ("target_orbit.inclination_deg=3", "target_orbit.inclination_deg", "passes over the pad"),
    ("vehicle.payload.mass_kg=1e200", "vehicle.payload.mass_kg", "largest magnitude"),
])
def test_values_that_cannot_fly_are_rejected_at_load_time(override, field, problem):
    """What used to fail while building (rates the navigator cannot divide), leave a partial
    folder (a log period longer than the run) or never end (a flight of 1e308 s)."""
    e = expect_error(REFERENCE, [override])
    assert e.field_path == field
    assert problem in e.problem, e.problem


def test_a_log_period_of_the_whole_run_is_accepted():
    s = load_scenario(REFERENCE, ["simulation.end_time_s=5", "simulation.log_period_s=5"])
    assert s.simulation.log_period_s == 5.0


def test_an_override_into_a_value_names_the_override():
    e = expect_error(REFERENCE, ["simulation=5", "simulation.end_time_s=3"],
                     source="--set simulation.end_time_s=3")
    assert e.field_path == "simulation"
    assert "expected a mapping to set end_time_s in, got 5" in e.problem
    e = expect_error(REFERENCE, ["vehicle.stages=[1, 2]", "vehicle.stages.0.dry_mass_kg=3"],
                     source="--set vehicle.stages.0.dry_mass_kg=3")
    assert e.field_path == "vehicle.stages.0"


def test_an_error_the_file_causes_names_the_file():
    """An override elsewhere does not take the blame for a field it did not set."""
    e = expect_error(REFERENCE, ["simulation.end_time_s=30", "gps.ephemeris_file=no/such.n"],
                     source="--set gps.ephemeris_file=no/such.n")
    assert e.field_path == "gps.ephemeris_file"
    e = expect_error(REFERENCE, ["rates.onboard_clock_hz=30"], source=str(REFERENCE))
    assert e.field_path == "rates.autopilot_hz"  # the clock's override broke the file's rate


@pytest.mark.parametrize(("override", "value"), [
    ("launch.epoch_utc=2010-07-01T02:00:00Z", "2010-07-01T02:00:00Z"),
    ("launch.epoch_utc='2010-07-01T02:00:00Z'", "2010-07-01T02:00:00Z"),
    ("name=yes", "yes"),
    ("name=1e5", "1e5"),
    ("filter.oscillator=ocxo", "ocxo"),
])
def test_a_string_field_takes_the_text_typed(override, value):
    """``--set`` of a string field: a plain value is the text typed, which YAML would read
    as a time, a boolean or a number."""
    s = load_scenario(REFERENCE, [override])
    field, _, _ = override.partition("=")
    obj = s
    for part in field.split("."):
        obj = getattr(obj, part)
    assert obj == value


def test_a_timestamp_in_the_file_says_to_quote_it(tmp_path):
    path = write_variant(tmp_path, lambda d: d["launch"].update(
        epoch_utc=__import__("datetime").datetime(2010, 7, 1, 2)))
    assert "2010-07-01 02:00:00" in path.read_text(encoding="utf-8")  # unquoted in the file
    e = expect_error(path)
    assert e.field_path == "launch.epoch_utc"
    assert "write it in quotes" in e.problem


@pytest.mark.parametrize(("seed", "problem"), [(-1, "negative"), (2**63, "below 2**63"),
                                                (2**70, "below 2**63"), (2**63 - 1, None),
                                                (0, None)])
def test_one_rule_for_seeds(seed, problem):
    """``seed_problem`` is the rule of ``seed``, ``--seed`` and each seed of a campaign."""
    if problem is None:
        assert sc.seed_problem(seed) is None
        assert load_scenario(REFERENCE, seed=seed).seed == seed
    else:
        assert problem in sc.seed_problem(seed)
        assert problem in expect_error(REFERENCE, seed=seed, source=f"--seed {seed}").problem


@pytest.mark.parametrize("override", ["simulation.end_time_s=3600",
                                      "launch.epoch_utc=2012-02-13T10:00:00Z"])
def test_precise_products_that_do_not_cover_the_run_are_refused_at_load_time(
        monkeypatch, override):
    """The span of the precise products was checked only while building: a loaded scenario
    then failed to build (found by the mutation test: vv01_real_gps.yaml without its
    simulation or launch section flies the base's, outside the products)."""
    monkeypatch.chdir(REFERENCE.parents[1])
    path = Path("scenarios/vv01_real_gps.yaml")
    e = expect_error(path, [override], source=str(path))
    assert e.field_path == "gps.precise_orbit_file"
    assert "the products do not cover the span" in e.problem
