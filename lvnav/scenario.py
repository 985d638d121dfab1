"""The scenario: the YAML schema of one run, as dataclasses, and its validation.

The :class:`Scenario` composes each element's own config dataclass, defined beside the element:
the vehicle (:mod:`lvnav.models.vehicle.vehicle_config`), the truth's world and dispersions
(:mod:`lvnav.vehicle.plant_config`), the open-loop programme, guidance and the autopilot
(:mod:`lvnav.control`), the sensor grades (:mod:`lvnav.models.grades`), the receiver
(:class:`lvnav.sensors.gps.receiver_model.ReceiverConfig`) and the onboard filters'
assumptions (:mod:`lvnav.navigation.filter_config`). What is defined here is the mission and
the run (launch, target orbit, rates, simulation) and the sections that gather several
elements' settings under the keys the scenario files use (``ins``, ``gps``).

A scenario file is loaded with pydrake's ``yaml_load_typed`` into :class:`Scenario`. Before that,
:func:`load_scenario` walks the raw YAML against the schema so that an unknown key or a wrong type
is reported with the file and the dotted path of the field; after it, :func:`validate` rejects
impossible values (a negative mass, a rate that the onboard clock cannot realise, an altitude
table that is not increasing ...). Every failure raises one :class:`ScenarioError` whose message
names the file and the field.

Units are in the field names (``_m``, ``_s``, ``_kg``, ``_deg``, ``_hz``, ``_N``) or in the field's
comment where a name would be unwieldy. Degrees appear only in this schema, at the file
boundary: the elements take radians from their configs, or from the builder's derived values.
The element configs are plain dataclasses in modules that do not postpone their annotations,
so that the loader sees real types; an optional field is ``X | None`` and takes ``null``.

A scenario is a plain tree of dataclasses: picklable, so a campaign ships scenarios and seeds to
its workers, and a run is fully determined by the scenario and its ``seed``.
"""


import copy
import dataclasses
import datetime
import math
import re
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed

from lvnav import clock
from lvnav.control.autopilot import AutopilotConfig
from lvnav.control.guidance import GuidanceConfig
from lvnav.control.open_loop import OpenLoopProgram
from lvnav.earth import utc_to_gps_week_seconds
from lvnav.frames import geodetic_to_ecef
from lvnav.models.gnss.precise import PRECISE_SPAN_MARGIN_S, read_precise
from lvnav.models.grades import (
    DEFAULT_STRAPDOWN_UNIT,
    STRAPDOWN_UNITS,
    AccelerometerGrade,
    GyroGrade,
    PlatformGrade,
)
from lvnav.models.vehicle.vehicle_config import Stage, Vehicle
from lvnav.navigation.filter_config import BIAS_MODELS, OSCILLATORS, FilterConfig
from lvnav.sensors.gps.receiver_model import (
    IONOSPHERE_TRUTHS,
    TROPOSPHERE_TRUTHS,
    ReceiverConfig,
)
from lvnav.sensors.gps_faults import GpsFault
from lvnav.vehicle.plant_config import Dispersions, Environment


class ScenarioError(ValueError):
    """A scenario that cannot be run: one message naming the file and the field."""

    def __init__(self, source: str, field_path: str, problem: str):
        self.source = source
        self.field_path = field_path
        self.problem = problem
        where = f"{source}: {field_path}" if field_path else source
        super().__init__(f"{where}: {problem}")


# ---------------------------------------------------------------------------------------------
# The schema
# ---------------------------------------------------------------------------------------------


@dataclass
class Site:
    """The launch pad."""

    latitude_deg: float = 5.236  # geodetic latitude, north positive
    longitude_deg: float = -52.775  # east positive
    height_m: float = 20.0  # above the WGS-84 ellipsoid


@dataclass
class Launch:
    """Where and when."""

    epoch_utc: str = "2012-02-13T10:00:00Z"  # lift-off (t = 0), ISO 8601 UTC
    site: Site = field(default_factory=Site)
    azimuth_deg: float = 0.0  # launch azimuth: the L frame's X axis, from north towards east
    pad_hold_s: float = 0.0  # time on the pad before lift-off; the run starts at t = -pad_hold_s
    # the launch window, s after epoch_utc: with dispersions on, each run lifts off at a time
    # drawn uniformly inside it (its own GPS sky); 0 (or dispersions off): at epoch_utc
    window_s: float = 0.0


@dataclass
class TargetOrbit:
    perigee_altitude_km: float = 0.0
    apogee_altitude_km: float = 0.0
    inclination_deg: float = 0.0


@dataclass
class InsConfig:
    """The inertial navigation systems (seed paper, section III): sensors and onboard software.

    ``navigation`` (a top-level field of :class:`Scenario`) picks which navigator guidance flies
    on; the grades of both inertial systems live here, whichever is flown.
    """

    errors_enabled: bool = True  # false: error-free sensors, leaving the algorithm's own error
    onboard_model: str = "onboard"  # "onboard": the navigators' simpler model; "truth": the truth's
    onboard_gravity_zonal_degree: int = 2  # the onboard model's gravity: 0 (central), 2, 3, 4
    alignment_time_s: float = 300.0  # SINS pad alignment: averaging time ending at the run's start
    pad_vertical_aiding: bool = True  # the pad's altitude holds the vertical channel until lift-off
    # The strapdown unit's data sheet (lvnav.models.grades.STRAPDOWN_UNITS): "hg9900", a
    # navigation-grade ring-laser unit (the default), or "tactical" (1 deg/h class). A grade
    # given below overrides the unit's field by field; left out (or null), it is the unit's.
    strapdown_unit: str = DEFAULT_STRAPDOWN_UNIT
    strapdown_accelerometer: AccelerometerGrade | None = None
    strapdown_gyro: GyroGrade | None = None
    platform: PlatformGrade = field(default_factory=PlatformGrade)

    def __post_init__(self):
        unit = STRAPDOWN_UNITS.get(self.strapdown_unit)
        if unit is not None:  # an unknown name is validate()'s to report
            if self.strapdown_accelerometer is None:
                self.strapdown_accelerometer = dataclasses.replace(unit.accelerometer)
            if self.strapdown_gyro is None:
                self.strapdown_gyro = dataclasses.replace(unit.gyro)


@dataclass
class GpsConfig(ReceiverConfig):
    """The GPS constellation and the receiver (seed paper: problems 5 and 6, Conclusion 1.4-1.5).

    The receiver's own fields are those of :class:`ReceiverConfig` (the receiver's config, one
    schema), under the same ``gps`` keys; this section adds the constellation's, the receiver's
    own solution and the scripted faults. With ``enabled`` the diagram carries the
    constellation, the receiver and its own PVT filter; the integration schemes fly on them.
    """

    enabled: bool = False
    ephemeris_file: str = ""  # RINEX navigation file or YUMA/SEM almanac; "" = the nominal 24
    exclude_prns: list[int] = field(default_factory=list)
    ephemeris_errors_enabled: bool = True  # per-run orbit (RTN) and clock errors of each satellite
    # the truth from the day's precise products: an SP3 orbit file ("" = none: the drawn errors
    # above) and a RINEX clock file ("" = the SP3's clocks); with an orbit file the true
    # satellites are the products' (ephemeris_errors_enabled does not apply), ephemeris_file
    # must be the day's RINEX navigation file, and the products must cover the flight from
    # lift-off (or the pad hold's start) to simulation.end_time_s
    precise_orbit_file: str = ""
    precise_clock_file: str = ""
    solution: str = "kf"  # the receiver's own solution: "kf" (its filter) or "ls" (per epoch)
    # scripted faults on the receiver's epochs (degraded-sky tests): each {kind: outage |
    # satellite_limit | pseudorange_step, start_s, end_s, max_satellites, prn, step_m}
    faults: list[GpsFault] = field(default_factory=list)


@dataclass
class Rates:
    """Onboard sample rates; each must be a whole number of onboard clock ticks."""

    onboard_clock_hz: float = 100.0
    guidance_hz: float = 10.0
    autopilot_hz: float = 50.0
    imu_hz: float = 100.0
    platform_hz: float = 50.0
    platform_navigation_hz: float = 1.0
    strapdown_navigation_hz: float = 100.0
    gps_hz: float = 1.0


@dataclass
class Simulation:
    plant_mode: str = "kinematic"  # "kinematic" (attitude follows a programme) or "six_dof"
    end_time_s: float = 600.0  # extended to 5 s past the last planned upper-stage burn ...
    extend_past_injection: bool = True  # ... unless false: then the run stops at end_time_s
    integrator: str = "runge_kutta3"  # "runge_kutta2", "runge_kutta3" or "runge_kutta5"
    fixed_step: bool = False  # steps of max_step_s, no error control (runge_kutta2: always)
    accuracy: float = 1e-7  # for the error-controlled integrators
    max_step_s: float = 0.1
    log_period_s: float = 0.5
    # with an integration scheme, also fly the INS alone on the same sensor (it steers
    # nothing): its error beside the integrated one, the seed paper's Fig. 6-9
    ins_alone_beside: bool = True


@dataclass
class Scenario:
    """One run: the mission, the vehicle, the world, the errors and the simulation settings."""

    name: str = ""
    seed: int = 0
    navigation: str = "perfect"  # what guidance flies on: "perfect" (the truth), "gsp", "sins"
    integration: str = "none"  # GPS/INS scheme: none, uncoupled, loose, loose_aggressive, tight
    launch: Launch = field(default_factory=Launch)
    target_orbit: TargetOrbit = field(default_factory=TargetOrbit)
    vehicle: Vehicle = field(default_factory=Vehicle)
    environment: Environment = field(default_factory=Environment)
    dispersions: Dispersions = field(default_factory=Dispersions)
    open_loop: OpenLoopProgram = field(default_factory=OpenLoopProgram)
    guidance: GuidanceConfig = field(default_factory=GuidanceConfig)
    autopilot: AutopilotConfig = field(default_factory=AutopilotConfig)
    ins: InsConfig = field(default_factory=InsConfig)
    gps: GpsConfig = field(default_factory=GpsConfig)
    filter: FilterConfig = field(default_factory=FilterConfig)
    rates: Rates = field(default_factory=Rates)
    simulation: Simulation = field(default_factory=Simulation)


PLANT_MODES = ("kinematic", "six_dof")
NAVIGATION_SOURCES = ("perfect", "gsp", "sins")
INTEGRATION_SCHEMES = ("none", "uncoupled", "loose", "loose_aggressive", "tight")
ONBOARD_MODELS = ("onboard", "truth")
INTEGRATORS = ("runge_kutta2", "runge_kutta3", "runge_kutta5")
STAGE_KINDS = ("solid", "liquid")


# ---------------------------------------------------------------------------------------------
# Loading
# ---------------------------------------------------------------------------------------------


class _DuplicateKey(Exception):
    def __init__(self, key, line: int):
        super().__init__(key)
        self.key, self.line = key, line


class _StrictLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """YAML's safe loader (the C one when PyYAML has it) that rejects a key given twice."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise _DuplicateKey(key, key_node.start_mark.line + 1)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_Dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
"""YAML's safe dumper (the C one when PyYAML has it): the checked data handed to pydrake."""


def load_scenario(path: str | Path, overrides: list[str] | None = None,
                  seed: int | None = None) -> Scenario:
    """Load, override and validate a scenario file.

    A file may start from another: ``base: other.yaml`` (relative to its own folder) takes that
    scenario's fields and puts this file's over them, mappings merged key by key (a list or a
    value replaces the base's whole).

    Args:
        path: the YAML file.
        overrides: ``dotted.field=value`` strings applied in order (list elements by index,
            ``vehicle.stages.0.dry_mass_kg=7000``); the value is parsed as YAML.
        seed: replaces the file's seed when given.

    Raises:
        ScenarioError: naming the file and the field.
    """
    source = str(path)
    return load_scenario_text(_read_text(source), source, overrides, seed,
                              base_dir=Path(path).parent)


def _read_text(source: str) -> str:
    try:
        return Path(source).read_text(encoding="utf-8")
    except OSError as e:
        raise ScenarioError(source, "", f"cannot read the file ({e.strerror})") from None
    except UnicodeDecodeError:
        raise ScenarioError(source, "", "not UTF-8 text") from None


def _parse(text: str, source: str) -> dict:
    try:
        data = yaml.load(text, Loader=_StrictLoader)
    except _DuplicateKey as e:
        raise ScenarioError(source, f"line {e.line}", f"the key {e.key!r} is given twice") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise ScenarioError(source, where, f"not valid YAML{_yaml_problem(e)}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ScenarioError(source, "", "the top level must be a mapping of fields")
    return data


def _yaml_problem(e: yaml.YAMLError) -> str:
    """': <what the parser expected> (<while parsing what>)', from PyYAML's error, in one line."""
    problem = " ".join(str(getattr(e, "problem", "") or "").split())
    context = " ".join(str(getattr(e, "context", "") or "").split())
    if not problem:
        return ""
    return f": {problem}" + (f" ({context})" if context else "")


def _merged(base: dict, data: dict) -> dict:
    """``data`` over ``base``: mappings merge key by key, any other value replaces."""
    out = dict(base)
    for key, value in data.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merged(out[key], value)
        else:
            out[key] = value
    return out


def _with_base(data: dict, source: str, base_dir: Path | None, seen: tuple = ()) -> dict:
    """Resolve ``base: FILE`` (a scenario this one changes, its path relative to this file's
    folder): the base's fields, with this file's over them (mappings merged key by key)."""
    if "base" not in data:
        return data
    name = data.pop("base")
    if not isinstance(name, str) or not name:
        raise ScenarioError(source, "base", "must name a scenario file")
    path = (base_dir or Path(".")) / name
    key = str(path.resolve())
    if key in seen:
        raise ScenarioError(source, "base", f"{name} includes itself")
    base = _with_base(_parse(_read_text(str(path)), str(path)), str(path), path.parent,
                      (*seen, key))
    return _merged(base, data)


def load_scenario_text(text: str, source: str = "<scenario>",
                       overrides: list[str] | None = None, seed: int | None = None, *,
                       base_dir: Path | None = None) -> Scenario:
    """:func:`load_scenario` from a string; ``source`` names it in error messages, and a
    ``base:`` file is found relative to ``base_dir`` (default the working directory)."""
    data = _parse(text, source)
    data = _with_base(data, source, base_dir)
    _check_sections(data, source)
    overrides = list(overrides or [])
    for item in overrides:
        _apply_override(data, item, override_source(item))
    if seed is not None:
        data["seed"] = seed
    try:
        _resolve_strapdown_unit(data, source)
        data = _check_types(data, Scenario, "", source)
        try:
            scenario = yaml_load_typed(schema=Scenario, data=yaml.dump(data, Dumper=_Dumper))
        except (RuntimeError, ValueError, TypeError) as e:  # _check_types should have caught it
            raise ScenarioError(source, "", str(e)) from None
        validate(scenario, source)
    except ScenarioError as e:
        raise _blamed(e, overrides, seed) from None
    return scenario


def override_source(item: str) -> str:
    """How an error names an override: ``--set dotted.field=value`` (not the file)."""
    return f"--set {item.strip()}"


def _dotted(path: str) -> str:
    return re.sub(r"\[(\d+)\]", r".\1", path)


def _blamed(e: ScenarioError, overrides: list[str], seed: int | None) -> ScenarioError:
    """``e`` as the error of the last override (or ``--seed``) that set its field or a section
    holding it: the file is not at fault for a value given on the command line."""
    field_path = _dotted(e.field_path)
    if seed is not None and field_path == "seed":
        return ScenarioError(f"--seed {seed}", e.field_path, e.problem)
    for item in reversed(overrides):
        key = _dotted(item.partition("=")[0].strip())
        if field_path == key or field_path.startswith(key + "."):
            return ScenarioError(override_source(item), e.field_path, e.problem)
    return e


SECTIONS = tuple(f.name for f in dataclasses.fields(Scenario)
                 if dataclasses.is_dataclass(f.type))
"""The top-level sections (mappings) that every scenario file states, itself or through its
``base:`` file: a file cut short (``rates:`` and ``simulation:`` lost) is an error, not a run
of the schema's defaults."""


def _check_sections(data: dict, source: str) -> None:
    """Raise naming the first section that the file (with its base) does not state."""
    missing = [name for name in SECTIONS if name not in data]
    if missing:
        also = f"; also missing: {', '.join(missing[1:])}" if missing[1:] else ""
        raise ScenarioError(source, missing[0], "the section is missing: a scenario file "
                            "states every section (or takes it from a base: file; a section "
                            "of defaults is written as {})" + also)


def _apply_override(data: dict, item: str, source: str) -> None:
    key, sep, raw = item.partition("=")
    key = re.sub(r"\[(\d+)\]", r".\1", key.strip())  # stages[0].x, as errors print it
    if not sep or not key:
        raise ScenarioError(source, item, "an override must read dotted.field=value")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as e:
        raise ScenarioError(source, key, f"cannot parse the value {raw.strip()!r} as YAML"
                            f"{_yaml_problem(e)}") from None
    parts = key.split(".")
    node: typing.Any = data
    schema: typing.Any = Scenario
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        path = ".".join(parts[: i + 1])
        if i > 0:
            _check_container(node, schema, ".".join(parts[:i]), part, source)
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ScenarioError(source, path, f"no list element {part}")
            idx = int(part)
            schema = typing.get_args(_optional_inner(schema))[0]
            if last:
                node[idx] = _typed_as_given(value, raw, schema)
            else:
                node = node[idx]
            continue
        if not (dataclasses.is_dataclass(schema) and part in _field_types(schema)):
            raise ScenarioError(source, path, "unknown field")
        field_type = _optional_inner(_field_types(schema)[part])
        if last:
            node[part] = _typed_as_given(value, raw, field_type)
            return
        if part not in node or node[part] is None:
            if schema in (InsConfig, FilterConfig) and part in _UNIT_GRADES:
                node[part] = {}  # filled from the named unit's data sheet after the overrides
                node = node[part]
                schema = field_type
                continue
            default = getattr(schema(), part)
            # an optional section left out (None) starts from its own type's defaults
            node[part] = _to_plain(field_type() if default is None else default)
        node = node[part]
        schema = field_type


def _check_container(node, schema, path: str, part: str, source: str) -> None:
    """An override goes into ``path`` (to set ``part``): that must be a mapping (a section)
    or a list, as the schema has it, not a value (``--set simulation=5`` before it)."""
    schema = _optional_inner(schema)
    want_list = typing.get_origin(schema) is list
    if not (want_list or dataclasses.is_dataclass(schema)):
        return  # a value has no fields: "unknown field", below
    if want_list and not isinstance(node, list):
        raise ScenarioError(source, path, f"expected a list to set element {part} of, "
                            f"got {node!r}")
    if not want_list and not isinstance(node, dict):
        raise ScenarioError(source, path, f"expected a mapping to set {part} in, got {node!r}")


def _typed_as_given(value, raw: str, field_type):
    """The override's YAML value; for a string field a plain scalar stays the text typed
    (``--set launch.epoch_utc=2010-07-01T02:00:00Z``, ``--set name=yes``), which YAML
    would read as a time or a boolean."""
    if (_optional_inner(field_type) is str and value is not None
            and not isinstance(value, (str, list, dict))):
        return raw.strip()
    return value


_UNIT_GRADES = {"strapdown_accelerometer": "accelerometer", "strapdown_gyro": "gyro"}
"""The grade sections (of ``ins`` and ``filter``) whose fields left out come from the data sheet
of ``ins.strapdown_unit``, and the unit's part each is."""


def _resolve_strapdown_unit(data: dict, source: str) -> None:
    """Complete the strapdown grades of ``ins`` (and those ``filter`` gives) from the data sheet
    of the unit ``ins.strapdown_unit`` names: a field given wins, a field left out is the
    unit's; ``ins``'s grades left out altogether are the unit's whole sheet."""
    ins = data.get("ins")
    if not isinstance(ins, dict):
        return  # no ins section: InsConfig's defaults (the default unit); or a type error
    name = ins.get("strapdown_unit", DEFAULT_STRAPDOWN_UNIT)
    unit = STRAPDOWN_UNITS.get(name) if isinstance(name, str) else None
    if unit is None:
        raise ScenarioError(source, "ins.strapdown_unit",
                            f"unknown unit {name!r}: one of {sorted(STRAPDOWN_UNITS)}")
    sections = [(ins, True)]
    if isinstance(data.get("filter"), dict):
        sections.append((data["filter"], False))
    for section, fill_missing in sections:
        for key, part in _UNIT_GRADES.items():
            sheet = _to_plain(getattr(unit, part))
            given = section.get(key)
            if given is None:
                if fill_missing:
                    section[key] = sheet
            elif isinstance(given, dict):
                section[key] = {**sheet, **given}


def _to_plain(value):
    if dataclasses.is_dataclass(value):
        return {f.name: _to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, list):
        return [_to_plain(v) for v in value]
    return copy.copy(value)


def _field_types(schema) -> dict[str, typing.Any]:
    return typing.get_type_hints(schema)


def _optional_inner(t):
    """X of ``typing.Optional[X]`` (the only union the schema uses); other types unchanged."""
    if typing.get_origin(t) in (typing.Union, types.UnionType):
        args = typing.get_args(t)
        if len(args) != 2 or type(None) not in args:
            raise TypeError("the scenario schema's only unions are typing.Optional[X]")
        return next(a for a in args if a is not type(None))
    return t


def _infinite_defaults(schema) -> set[str]:
    """The float fields of a dataclass whose default is infinite: they accept ``.inf``."""
    return {f.name for f in dataclasses.fields(schema)
            if isinstance(f.default, float) and math.isinf(f.default)}


_TYPE_NAMES = {float: ("a number", "numbers"), int: ("an integer", "integers"),
               str: ("a string", "strings"), bool: ("a boolean (true/false)", "booleans")}


def _type_name(t, plural: bool = False) -> str:
    """'a number', 'a list of numbers', 'a list of lists of numbers', 'a mapping' ..."""
    if dataclasses.is_dataclass(t):
        return "mappings" if plural else "a mapping"
    if typing.get_origin(t) is list:
        inner = _type_name(typing.get_args(t)[0], plural=True)
        return f"lists of {inner}" if plural else f"a list of {inner}"
    if _optional_inner(t) is not t:
        inner = _type_name(_optional_inner(t), plural)
        return f"{inner} or null"
    one, many = _TYPE_NAMES.get(t, (str(t), str(t)))
    return many if plural else one


MAX_MAGNITUDE = 1e12
"""The largest magnitude of a number in a scenario: far above any physical value of the
schema in its unit (thrusts of 1e7 N, heights of 1e7 m), far below what overflows the models
(a value scaled by 1e308)."""

_YAML11_MISSED_FLOAT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def _check_types(value, t, path: str, source: str, infinite_ok: bool = False):
    """Walk raw YAML data against the schema type ``t``; raise at the first mismatch.

    Returns the value, with exponent floats that YAML 1.1 reads as strings (``1e-7``) made
    floats where the schema wants a float. Numbers must be finite, except in a field whose
    default is infinite (``infinite_ok``); ``typing.Optional`` fields also take null.
    """
    where = path or "<top level>"
    if dataclasses.is_dataclass(t):
        if not isinstance(value, dict):
            raise ScenarioError(source, where, f"expected a mapping, got {value!r}")
        types_ = _field_types(t)
        infinite = _infinite_defaults(t)
        for key, sub in value.items():
            sub_path = f"{path}.{key}" if path else str(key)
            if key not in types_:
                raise ScenarioError(source, sub_path, "unknown field")
            value[key] = _check_types(sub, types_[key], sub_path, source, key in infinite)
        return value
    origin = typing.get_origin(t)
    if origin is list:
        if not isinstance(value, list):
            raise ScenarioError(source, where, f"expected {_type_name(t)}, got {value!r}")
        (item_type,) = typing.get_args(t)
        return [_check_types(item, item_type, f"{path}[{i}]", source)
                for i, item in enumerate(value)]
    if origin in (typing.Union, types.UnionType):
        if value is None:
            return None
        return _check_types(value, _optional_inner(t), path, source, infinite_ok)
    if t is float and isinstance(value, str) and _YAML11_MISSED_FLOAT.match(value.strip()):
        value = float(value)
    ok = {
        float: isinstance(value, (int, float)) and not isinstance(value, bool),
        int: isinstance(value, int) and not isinstance(value, bool),
        bool: isinstance(value, bool),
        str: isinstance(value, str),
    }[t]
    if not ok and t is str and isinstance(value, (bool, int, float, datetime.date)):
        raise ScenarioError(source, where, f"expected a string, got {value!r} (YAML reads this "
                            f"unquoted text as a {type(value).__name__}): write it in quotes")
    if not ok:
        raise ScenarioError(source, where, f"expected {_type_name(t)}, got {value!r}")
    if t is float:
        try:
            value = float(value)
        except OverflowError:
            raise ScenarioError(source, where, f"too large for a number: {value!r}") from None
        if not (math.isfinite(value) or (infinite_ok and value == math.inf)):
            raise ScenarioError(source, where, f"must be finite, got {value!r}")
        if math.isfinite(value) and abs(value) > MAX_MAGNITUDE:
            raise ScenarioError(source, where, f"{value!r} is beyond +-{MAX_MAGNITUDE:g}, the "
                                f"largest magnitude of any value of the schema")
    return value


# ---------------------------------------------------------------------------------------------
# Validation of values
# ---------------------------------------------------------------------------------------------


class _Checker:
    def __init__(self, source: str):
        self.source = source

    def fail(self, path: str, problem: str):
        raise ScenarioError(self.source, path, problem)

    def positive(self, path: str, value: float):
        if not value > 0:
            self.fail(path, f"must be positive, got {value!r}")

    def non_negative(self, path: str, value: float):
        if not value >= 0:
            self.fail(path, f"must not be negative, got {value!r}")

    def within(self, path: str, value: float, lo: float, hi: float):
        if not lo <= value <= hi:
            self.fail(path, f"must lie in [{lo:g}, {hi:g}], got {value!r}")

    def one_of(self, path: str, value: str, choices: tuple[str, ...]):
        if value not in choices:
            self.fail(path, f"must be one of {', '.join(choices)}; got {value!r}")

    def increasing(self, path: str, values: list[float], min_len: int = 2):
        if len(values) < min_len:
            self.fail(path, f"needs at least {min_len} entries, got {len(values)}")
        for i in range(1, len(values)):
            if not values[i] > values[i - 1]:
                self.fail(f"{path}[{i}]", f"the table must be strictly increasing "
                          f"({values[i - 1]!r} then {values[i]!r})")

    def same_length(self, path: str, values: list, other_path: str, n: int):
        if len(values) != n:
            self.fail(path, f"has {len(values)} entries but {other_path} has {n}")


MAX_FLIGHT_S = 86400.0
"""[s] the longest run (and pad hold) a scenario may ask for: a day, which the day's GPS
products cover; the reference flights last under an hour."""
MIN_STEP_S = 1e-5
"""[s] the shortest ``simulation.max_step_s``: a thousandth of the finest onboard period."""
MAX_LOG_SAMPLES = 1e7
"""The most log samples a run may take (``end_time_s / log_period_s``)."""

SEED_LIMIT = 2**63
"""Seeds are 0 .. SEED_LIMIT - 1 (the random streams take a 64-bit signed entropy)."""


def seed_problem(seed: int) -> str | None:
    """Why ``seed`` cannot seed a run, or None: the one rule of ``seed``, ``--seed`` and each
    seed of a campaign (``--first-seed`` .. ``--first-seed + --runs - 1``)."""
    if seed < 0:
        return f"must not be negative, got {seed!r}"
    if seed >= SEED_LIMIT:
        return f"must be below 2**63, got {seed!r}"
    return None


def validate(s: Scenario, source: str = "<scenario>") -> None:
    """Reject impossible values with one :class:`ScenarioError` naming the field."""
    c = _Checker(source)
    problem = seed_problem(s.seed)
    if problem:
        c.fail("seed", problem)
    _validate_launch(c, s.launch)
    _validate_vehicle(c, s.vehicle)
    _validate_environment(c, s.environment)
    _validate_dispersions(c, s.dispersions)
    t = s.target_orbit
    c.non_negative("target_orbit.perigee_altitude_km", t.perigee_altitude_km)
    if t.apogee_altitude_km < t.perigee_altitude_km:
        c.fail("target_orbit.apogee_altitude_km", "must not be below the perigee altitude")
    c.within("target_orbit.inclination_deg", t.inclination_deg, 0.0, 180.0)
    _validate_plane_through_pad(c, t, s.launch.site)
    _validate_program(c, s.open_loop, s.vehicle)
    _validate_guidance(c, s.guidance, s.autopilot, s.vehicle)
    _validate_rates(c, s.rates)
    c.one_of("navigation", s.navigation, NAVIGATION_SOURCES)
    c.one_of("integration", s.integration, INTEGRATION_SCHEMES)
    if s.integration != "none":
        if s.navigation not in ("sins", "gsp"):
            c.fail("integration", f"the integration schemes aid an INS (navigation: sins or "
                   f"gsp), not navigation: {s.navigation}")
        if not s.gps.enabled:
            c.fail("integration", f"integration: {s.integration} needs gps.enabled: true")
    _validate_ins(c, s.ins)
    _validate_gps(c, s.gps)
    _validate_filter(c, s.filter, s)
    m = s.simulation
    c.one_of("simulation.plant_mode", m.plant_mode, PLANT_MODES)
    c.one_of("simulation.integrator", m.integrator, INTEGRATORS)
    c.positive("simulation.end_time_s", m.end_time_s)
    if not m.end_time_s <= MAX_FLIGHT_S:
        c.fail("simulation.end_time_s", f"must be at most {MAX_FLIGHT_S:g} s (a day), got "
               f"{m.end_time_s!r}")
    c.within("simulation.accuracy", m.accuracy, 1e-14, 1e-1)
    if not m.max_step_s >= MIN_STEP_S:
        c.fail("simulation.max_step_s", f"must be at least {MIN_STEP_S:g} s, got "
               f"{m.max_step_s!r}")
    c.positive("simulation.log_period_s", m.log_period_s)
    _validate_precise_span(c, s)
    if not m.log_period_s <= m.end_time_s:
        c.fail("simulation.log_period_s", f"must not exceed simulation.end_time_s = "
               f"{m.end_time_s:g} s (the run logs from its start to its end), got "
               f"{m.log_period_s!r}")
    samples = (m.end_time_s + s.launch.pad_hold_s) / m.log_period_s
    if not samples <= MAX_LOG_SAMPLES:
        c.fail("simulation.log_period_s", f"{m.log_period_s!r} s logs {samples:.3g} samples "
               f"of the run, more than {MAX_LOG_SAMPLES:.0e}")


def _validate_plane_through_pad(c: _Checker, t: TargetOrbit, site: Site) -> None:
    """The target plane passes through the pad at lift-off: it reaches the pad's geocentric
    latitude (``lvnav.analysis.orbit.raan_through_point``'s condition)."""
    x, y, z = geodetic_to_ecef(math.radians(site.latitude_deg),
                               math.radians(site.longitude_deg), site.height_m)
    latitude = math.degrees(abs(math.atan2(z, math.hypot(x, y))))
    highest = min(t.inclination_deg, 180.0 - t.inclination_deg)
    if latitude > highest + 1e-10:
        c.fail("target_orbit.inclination_deg", f"a plane inclined {t.inclination_deg:g} deg "
               f"reaches latitudes up to {highest:g} deg, below the pad's {latitude:.4f} deg "
               f"(geocentric): no such orbit passes over the pad")


def _validate_launch(c: _Checker, launch: Launch) -> None:
    try:
        datetime.datetime.fromisoformat(launch.epoch_utc.replace("Z", "+00:00"))
    except ValueError:
        c.fail("launch.epoch_utc", f"not an ISO 8601 time: {launch.epoch_utc!r}")
    c.within("launch.site.latitude_deg", launch.site.latitude_deg, -90.0, 90.0)
    c.within("launch.site.longitude_deg", launch.site.longitude_deg, -180.0, 360.0)
    c.within("launch.site.height_m", launch.site.height_m, -500.0, 9000.0)
    c.within("launch.azimuth_deg", launch.azimuth_deg, -360.0, 360.0)
    c.within("launch.pad_hold_s", launch.pad_hold_s, 0.0, MAX_FLIGHT_S)
    c.within("launch.window_s", launch.window_s, 0.0, 86400.0)


def _validate_vehicle(c: _Checker, v: Vehicle) -> None:
    if not v.stages:
        c.fail("vehicle.stages", "needs at least one stage")
    for i, st in enumerate(v.stages):
        p = f"vehicle.stages[{i}]"
        if not st.name:
            c.fail(f"{p}.name", "must not be empty")
        c.one_of(f"{p}.kind", st.kind, STAGE_KINDS)
        c.positive(f"{p}.propellant_mass_kg", st.propellant_mass_kg)
        c.positive(f"{p}.dry_mass_kg", st.dry_mass_kg)
        c.within(f"{p}.vacuum_isp_s", st.vacuum_isp_s, 50.0, 500.0)
        c.non_negative(f"{p}.nozzle_exit_area_m2", st.nozzle_exit_area_m2)
        c.non_negative(f"{p}.ignition_delay_s", st.ignition_delay_s)
        c.non_negative(f"{p}.separation_delay_s", st.separation_delay_s)
        c.non_negative(f"{p}.top_station_m", st.top_station_m)
        c.positive(f"{p}.length_m", st.length_m)
        c.positive(f"{p}.diameter_m", st.diameter_m)
        c.within(f"{p}.nozzle_pivot_above_base_m", st.nozzle_pivot_above_base_m, 0.0, st.length_m)
        c.within(f"{p}.max_deflection_deg", st.max_deflection_deg, 0.0, 20.0)
        c.non_negative(f"{p}.max_deflection_rate_deg_s", st.max_deflection_rate_deg_s)
        if st.kind == "solid":
            c.increasing(f"{p}.thrust_time_s", st.thrust_time_s)
            c.same_length(f"{p}.vacuum_thrust_N", st.vacuum_thrust_N, f"{p}.thrust_time_s",
                          len(st.thrust_time_s))
            if st.thrust_time_s[0] != 0.0:
                c.fail(f"{p}.thrust_time_s[0]", "the thrust table starts at ignition, 0 s")
            for k, f in enumerate(st.vacuum_thrust_N):
                c.non_negative(f"{p}.vacuum_thrust_N[{k}]", f)
            _check_isp(c, p, st)
        else:
            if st.thrust_time_s:
                c.fail(f"{p}.thrust_time_s", "a liquid stage has no thrust table; leave it empty")
            if len(st.vacuum_thrust_N) != 1:
                c.fail(f"{p}.vacuum_thrust_N", "a liquid stage has one constant vacuum thrust")
            c.positive(f"{p}.vacuum_thrust_N[0]", st.vacuum_thrust_N[0])
            if i != len(v.stages) - 1:
                c.fail(f"{p}.kind", "only the top stage may be liquid")
    f = v.fairing
    c.non_negative("vehicle.fairing.mass_kg", f.mass_kg)
    c.within("vehicle.fairing.jettison_stage", f.jettison_stage, 1, len(v.stages))
    c.non_negative("vehicle.fairing.jettison_delay_s", f.jettison_delay_s)
    for name, part in (("fairing", f), ("payload", v.payload)):
        c.non_negative(f"vehicle.{name}.top_station_m", part.top_station_m)
        c.non_negative(f"vehicle.{name}.length_m", part.length_m)
        c.non_negative(f"vehicle.{name}.diameter_m", part.diameter_m)
    c.non_negative("vehicle.payload.mass_kg", v.payload.mass_kg)
    a = v.aerodynamics
    p = "vehicle.aerodynamics"
    c.positive(f"{p}.reference_area_m2", a.reference_area_m2)
    c.positive(f"{p}.reference_length_m", a.reference_length_m)
    c.increasing(f"{p}.mach", a.mach)
    c.increasing(f"{p}.alpha_deg", a.alpha_deg)
    if a.mach[0] != 0.0:
        c.fail(f"{p}.mach[0]", "the Mach table starts at 0")
    if a.alpha_deg[0] != 0.0:
        c.fail(f"{p}.alpha_deg[0]", "the angle-of-attack table starts at 0")
    for tab in ("axial_force_coefficient", "normal_force_coefficient"):
        rows = getattr(a, tab)
        c.same_length(f"{p}.{tab}", rows, f"{p}.mach", len(a.mach))
        for r, row in enumerate(rows):
            c.same_length(f"{p}.{tab}[{r}]", row, f"{p}.alpha_deg", len(a.alpha_deg))
    c.same_length(f"{p}.center_of_pressure_station_m", a.center_of_pressure_station_m,
                  f"{p}.mach", len(a.mach))
    c.positive(f"{p}.ceiling_m", a.ceiling_m)


def _check_isp(c: _Checker, p: str, st: Stage) -> None:
    """The thrust table must burn the propellant at about the stated vacuum Isp (3 %)."""
    from lvnav.earth import G0_M_S2

    impulse = sum(
        0.5 * (st.vacuum_thrust_N[k] + st.vacuum_thrust_N[k + 1])
        * (st.thrust_time_s[k + 1] - st.thrust_time_s[k])
        for k in range(len(st.thrust_time_s) - 1)
    )
    if impulse <= 0:
        c.fail(f"{p}.vacuum_thrust_N", "the thrust table gives no impulse")
    isp_table = impulse / (st.propellant_mass_kg * G0_M_S2)
    if abs(isp_table / st.vacuum_isp_s - 1.0) > 0.03:
        c.fail(f"{p}.vacuum_thrust_N", f"the table's total impulse burns the propellant at an "
               f"Isp of {isp_table:.1f} s, more than 3 % from vacuum_isp_s = {st.vacuum_isp_s}")


def _validate_environment(c: _Checker, e: Environment) -> None:
    c.within("environment.gravity_zonal_degree", e.gravity_zonal_degree, 0, 4)
    if e.gravity_zonal_degree == 1:
        c.fail("environment.gravity_zonal_degree", "must be 0 (central), 2, 3 or 4")
    w = e.wind
    p = "environment.wind"
    if w.altitude_m:
        c.increasing(f"{p}.altitude_m", w.altitude_m, min_len=1)
    c.same_length(f"{p}.speed_m_s", w.speed_m_s, f"{p}.altitude_m", len(w.altitude_m))
    c.same_length(f"{p}.direction_from_deg", w.direction_from_deg, f"{p}.altitude_m",
                  len(w.altitude_m))
    for k, v in enumerate(w.speed_m_s):
        c.non_negative(f"{p}.speed_m_s[{k}]", v)
    for k, g in enumerate(w.gusts):
        c.non_negative(f"{p}.gusts[{k}].start_altitude_m", g.start_altitude_m)
        c.positive(f"{p}.gusts[{k}].length_m", g.length_m)
    t = w.turbulence
    c.non_negative(f"{p}.turbulence.sigma_m_s", t.sigma_m_s)
    c.positive(f"{p}.turbulence.length_m", t.length_m)
    c.positive(f"{p}.turbulence.top_m", t.top_m)


def _validate_dispersions(c: _Checker, d: Dispersions) -> None:
    p = "dispersions"
    c.within(f"{p}.thrust_magnitude_sigma", d.thrust_magnitude_sigma, 0.0, 0.2)
    c.within(f"{p}.isp_sigma", d.isp_sigma, 0.0, 0.1)
    c.within(f"{p}.thrust_misalignment_sigma_deg", d.thrust_misalignment_sigma_deg, 0.0, 2.0)
    c.within(f"{p}.thrust_offset_sigma_m", d.thrust_offset_sigma_m, 0.0, 0.5)
    c.within(f"{p}.cg_offset_sigma_m", d.cg_offset_sigma_m, 0.0, 0.5)
    c.within(f"{p}.density_sigma", d.density_sigma, 0.0, 0.5)
    c.positive(f"{p}.density_correlation_length_m", d.density_correlation_length_m)
    c.within(f"{p}.wind_speed_sigma", d.wind_speed_sigma, 0.0, 1.0)
    c.within(f"{p}.liquid_thrust_sigma", d.liquid_thrust_sigma, 0.0, 0.2)
    c.within(f"{p}.liquid_isp_sigma", d.liquid_isp_sigma, 0.0, 0.1)
    c.within(f"{p}.dry_mass_sigma", d.dry_mass_sigma, 0.0, 0.1)
    c.within(f"{p}.propellant_mass_sigma", d.propellant_mass_sigma, 0.0, 0.1)


def _validate_program(c: _Checker, o: OpenLoopProgram, v: Vehicle) -> None:
    p = "open_loop"
    c.non_negative(f"{p}.vertical_rise_s", o.vertical_rise_s)
    c.positive(f"{p}.pitch_over_duration_s", o.pitch_over_duration_s)
    c.within(f"{p}.pitch_over_angle_deg", o.pitch_over_angle_deg, 0.0, 45.0)
    end = -math.inf
    for k, burn in enumerate(o.upper_stage_burns_s):
        if len(burn) != 2:
            c.fail(f"{p}.upper_stage_burns_s[{k}]", "a burn is [start_s, duration_s]")
        if burn[0] < end:
            c.fail(f"{p}.upper_stage_burns_s[{k}]", "burns must not overlap and must be in order")
        c.positive(f"{p}.upper_stage_burns_s[{k}][1]", burn[1])
        end = burn[0] + burn[1]
    if o.upper_stage_burns_s and v.stages[-1].kind != "liquid":
        c.fail(f"{p}.upper_stage_burns_s", "the top stage is not a liquid stage")


GUIDANCE_ALGORITHMS = ("terminal", "trajectory")


def _validate_guidance(c: _Checker, g: GuidanceConfig, a: AutopilotConfig, v: Vehicle) -> None:
    p = "guidance"
    c.one_of(f"{p}.algorithm", g.algorithm, GUIDANCE_ALGORITHMS)
    c.within(f"{p}.terminal_altitude_km", g.terminal_altitude_km, 80.0, 5000.0)
    c.within(f"{p}.terminal_flight_path_angle_deg", g.terminal_flight_path_angle_deg, -30.0, 30.0)
    c.positive(f"{p}.major_cycle_s", g.major_cycle_s)
    c.non_negative(f"{p}.freeze_before_burnout_s", g.freeze_before_burnout_s)
    c.non_negative(f"{p}.tracking_position_gain_per_s2", g.tracking_position_gain_per_s2)
    c.non_negative(f"{p}.tracking_velocity_gain_per_s", g.tracking_velocity_gain_per_s)
    c.within(f"{p}.max_command_rate_deg_s", g.max_command_rate_deg_s, 0.1, 90.0)
    if g.onboard_gravity_zonal_degree not in (0, 2, 3, 4):
        c.fail(f"{p}.onboard_gravity_zonal_degree", "must be 0 (central), 2, 3 or 4")
    if not (isinstance(g.jacobian_refresh_cycles, int) and g.jacobian_refresh_cycles >= 1):
        c.fail(f"{p}.jacobian_refresh_cycles", "must be a whole number >= 1")
    p = "autopilot"
    n_solid = sum(1 for st in v.stages if st.kind == "solid")
    c.same_length(f"{p}.tvc_natural_frequency_rad_s", a.tvc_natural_frequency_rad_s,
                  "the solid stages", n_solid)
    for k, wn in enumerate(a.tvc_natural_frequency_rad_s):
        c.within(f"{p}.tvc_natural_frequency_rad_s[{k}]", wn, 0.05, 20.0)
    c.within(f"{p}.tvc_damping", a.tvc_damping, 0.05, 3.0)
    c.within(f"{p}.racs_natural_frequency_rad_s", a.racs_natural_frequency_rad_s, 0.01, 10.0)
    c.within(f"{p}.racs_damping", a.racs_damping, 0.05, 3.0)
    c.positive(f"{p}.racs_max_torque_N_m", a.racs_max_torque_N_m)
    c.positive(f"{p}.racs_max_rate_deg_s", a.racs_max_rate_deg_s)
    c.within(f"{p}.tvc_time_constant_s", a.tvc_time_constant_s, 1e-3, 1.0)


def _validate_ins(c: _Checker, ins: InsConfig) -> None:
    c.one_of("ins.onboard_model", ins.onboard_model, ONBOARD_MODELS)
    if ins.onboard_gravity_zonal_degree not in (0, 2, 3, 4):
        c.fail("ins.onboard_gravity_zonal_degree",
               f"must be 0, 2, 3 or 4, got {ins.onboard_gravity_zonal_degree!r}")
    c.positive("ins.alignment_time_s", ins.alignment_time_s)
    c.one_of("ins.strapdown_unit", ins.strapdown_unit, tuple(STRAPDOWN_UNITS))
    for name in ("strapdown_accelerometer", "strapdown_gyro", "platform"):
        _validate_grade(c, f"ins.{name}", getattr(ins, name))


def _validate_gps(c: _Checker, g: GpsConfig) -> None:
    if g.enabled and g.ephemeris_file and not Path(g.ephemeris_file).is_file():
        c.fail("gps.ephemeris_file", f"no such file: {g.ephemeris_file}")
    if g.precise_clock_file and not g.precise_orbit_file:
        c.fail("gps.precise_clock_file", "needs gps.precise_orbit_file (the orbit the clocks "
               "go with)")
    if g.enabled and g.precise_orbit_file:
        for name in ("precise_orbit_file", "precise_clock_file"):
            path = getattr(g, name)
            if path and not Path(path).is_file():
                c.fail(f"gps.{name}", f"no such file: {path}")
        head = (Path(g.ephemeris_file).read_text(encoding="ascii", errors="replace")[:80]
                if g.ephemeris_file else "")
        if "RINEX VERSION" not in head or head[20:21] != "N":
            c.fail("gps.ephemeris_file", f"must be a RINEX GPS navigation file with "
                   f"gps.precise_orbit_file (the broadcast states the precise truth is compared "
                   f"with); got {g.ephemeris_file!r}")
    for i, prn in enumerate(g.exclude_prns):
        c.within(f"gps.exclude_prns[{i}]", prn, 1, 32)
    c.one_of("gps.receiver_clock", g.receiver_clock, ("tcxo", "ocxo"))
    c.within("gps.channels", g.channels, 1, 32)
    if len(g.antenna_boresight_B) != 3 or not math.hypot(*g.antenna_boresight_B) > 0.0:
        c.fail("gps.antenna_boresight_B", "must be a non-zero 3-vector in B")
    c.within("gps.antenna_mask_deg", g.antenna_mask_deg, -90.0, 90.0)
    c.within("gps.elevation_mask_deg", g.elevation_mask_deg, -10.0, 90.0)
    c.non_negative("gps.elevation_mask_max_height_m", g.elevation_mask_max_height_m)
    c.non_negative("gps.grazing_height_m", g.grazing_height_m)
    c.one_of("gps.channel_selection", g.channel_selection, ("antenna_elevation", "cn0"))
    for name in ("initial_clock_bias_sigma_s", "initial_clock_drift_sigma",
                 "ionosphere_model_error_sigma", "troposphere_model_error_sigma",
                 "zenith_wet_delay_m", "zenith_wet_delay_sigma_m"):
        c.non_negative(f"gps.{name}", getattr(g, name))
    c.one_of("gps.ionosphere_truth", g.ionosphere_truth, IONOSPHERE_TRUTHS)
    c.one_of("gps.troposphere_truth", g.troposphere_truth, TROPOSPHERE_TRUTHS)
    c.within("gps.zenith_wet_delay_m", g.zenith_wet_delay_m, 0.0, 0.6)
    c.within("gps.surface_pressure_Pa", g.surface_pressure_Pa, 50000.0, 110000.0)
    for name in ("correlation_time_s", "fade_height_m", "elevation_scale_rad"):
        c.positive(f"gps.multipath.{name}", getattr(g.multipath, name))
    for name in ("sigma_zenith_m", "sigma_low_elevation_m", "airframe_zenith_m",
                 "airframe_low_elevation_m"):
        c.non_negative(f"gps.multipath.{name}", getattr(g.multipath, name))
    for name in ("dll_bandwidth_hz", "integration_time_s", "fll_bandwidth_hz", "fll_factor",
                 "chip_m", "wavelength_m"):
        c.positive(f"gps.loops.{name}", getattr(g.loops, name))
    c.within("gps.loops.correlator_spacing_chips", g.loops.correlator_spacing_chips, 0.01, 1.0)
    c.one_of("gps.solution", g.solution, ("kf", "ls"))
    for i, fault in enumerate(g.faults):
        try:
            GpsFault.from_mapping(dataclasses.asdict(fault))
        except ValueError as e:
            c.fail(f"gps.faults[{i}]", str(e))


def precise_products(gps: GpsConfig, launch: Launch, end_time_s: float,
                     source: str = "<scenario>"):
    """The precise products of ``gps`` (``precise_orbit_file``, ``precise_clock_file``; read
    once per process, :func:`lvnav.models.gnss.precise.read_precise`), checked to cover the run
    from its start (``-pad_hold_s``, less ``PRECISE_SPAN_MARGIN_S``) to ``end_time_s`` after
    the launch window's last lift-off (``launch.window_s`` after ``launch.epoch_utc``); None
    without an orbit file.

    Raises:
        ScenarioError: naming ``source`` and the field, if a file cannot be read or the
            products do not cover the run.
    """
    if not gps.precise_orbit_file:
        return None
    field = "gps.precise_orbit_file"
    try:
        precise = read_precise(gps.precise_orbit_file, gps.precise_clock_file)
    except (OSError, ValueError) as e:
        if gps.precise_clock_file and gps.precise_clock_file in str(e):
            field = "gps.precise_clock_file"
        raise ScenarioError(source, field, str(e)) from None
    lift_off = datetime.datetime.fromisoformat(launch.epoch_utc.replace("Z", "+00:00"))
    week, seconds = utc_to_gps_week_seconds(lift_off)
    try:
        precise.check_span(week, seconds, -launch.pad_hold_s - PRECISE_SPAN_MARGIN_S,
                           launch.window_s + end_time_s)
    except ValueError as e:
        window = (f", lift-off up to launch.window_s = {launch.window_s:g} s after "
                  "launch.epoch_utc" if launch.window_s else "")
        raise ScenarioError(source, field, f"{e} (the run: {-launch.pad_hold_s:g} s to "
                            f"simulation.end_time_s = {end_time_s:g} s from lift-off"
                            f"{window})") from None
    return precise


def _validate_precise_span(c: _Checker, s: Scenario) -> None:
    """The precise products cover the run (:func:`precise_products`)."""
    if s.gps.enabled:
        precise_products(s.gps, s.launch, s.simulation.end_time_s, c.source)


def _validate_filter(c: _Checker, f: FilterConfig, s: Scenario) -> None:
    p = "filter"
    c.one_of(f"{p}.oscillator", f.oscillator, ("", *OSCILLATORS))
    c.one_of(f"{p}.bias_model", f.bias_model, BIAS_MODELS)
    for name in ("sigma_p0_m", "sigma_v0_m_s", "covariance_period_s", "sigma_clock0_m",
                 "sigma_clock_drift0_m_s", "loose_r_factor", "default_fix_sigma_m",
                 "default_fix_sigma_m_s", "sis_time_s", "fix_bias_time_s",
                 "iono_scale_height_m", "multipath_elevation_scale_deg", "sigma_scale"):
        c.positive(f"{p}.{name}", getattr(f, name))
    for name in ("ure_sigma_m", "rate_sigma_floor_m_s", "sis_sigma_m", "iono_scale_sigma",
                 "iono_ray_sigma", "tropo_scale_sigma", "tropo_model_sigma",
                 "multipath_zenith_sigma_m",
                 "multipath_horizon_sigma_m", "iono_rate_sigma", "tropo_rate_sigma",
                 "tropo_mask_height_m"):
        c.non_negative(f"{p}.{name}", getattr(f, name))
    c.within(f"{p}.elevation_mask_deg", f.elevation_mask_deg, -90.0, 90.0)
    c.within(f"{p}.tropo_mask_deg", f.tropo_mask_deg, -90.0, 90.0)
    for name in ("aggressive_r_factor", "fix_bias_sigma_m", "accel_gain_time_s"):
        if getattr(f, name) is not None:
            c.positive(f"{p}.{name}", getattr(f, name))
    for name in ("g_sensitivity_sigma", "drift_rate_psd"):
        if getattr(f, name) is not None:
            c.non_negative(f"{p}.{name}", getattr(f, name))
    if not 0.0 < f.gate_probability < 1.0:
        c.fail(f"{p}.gate_probability", f"must lie in (0, 1), got {f.gate_probability!r}")
    c.within(f"{p}.fix_white_fraction", f.fix_white_fraction, 0.0, 1.0)
    c.within(f"{p}.range_bias_channels", f.range_bias_channels, 0, 32)
    if s.navigation in ("sins", "gsp"):  # the covariance steps a whole number of INS samples
        hz = s.rates.imu_hz if s.navigation == "sins" else s.rates.platform_hz
        ratio = f.covariance_period_s * hz
        if not math.isfinite(ratio) or round(ratio) < 1 or abs(ratio - round(ratio)) > (
                1e-9 * ratio):
            c.fail(f"{p}.covariance_period_s", f"must be a whole number of the INS's sample "
                   f"periods (1 / {hz:g} s), got {f.covariance_period_s!r}")
    for name in ("strapdown_accelerometer", "strapdown_gyro", "platform"):
        if getattr(f, name) is not None:
            _validate_grade(c, f"{p}.{name}", getattr(f, name))
    r = f.receiver
    p = "filter.receiver"
    c.positive(f"{p}.acceleration_psd_m2_s3", r.acceleration_psd_m2_s3)
    c.positive(f"{p}.ure_fade_height_m", r.ure_fade_height_m)
    for name in ("ure_sigma_m", "rate_sigma_floor_m_s", "iono_model_sigma", "tropo_model_sigma",
                 "sis_sigma_m", "multipath_zenith_sigma_m", "multipath_horizon_sigma_m",
                 "iono_rate_sigma", "tropo_rate_sigma"):
        c.non_negative(f"{p}.{name}", getattr(r, name))
    c.positive(f"{p}.multipath_elevation_scale_deg", r.multipath_elevation_scale_deg)
    c.within(f"{p}.range_bias_channels", r.range_bias_channels, 0, 32)
    if r.gate_probability is not None and not 0.0 < r.gate_probability < 1.0:
        c.fail(f"{p}.gate_probability", f"must lie in (0, 1), got {r.gate_probability!r}")
    h = f.health
    p = "filter.health"
    c.within(f"{p}.min_aided_fraction", h.min_aided_fraction, 0.0, 1.0)
    if not 0.0 < h.nis_probability < 1.0:
        c.fail(f"{p}.nis_probability", f"must lie in (0, 1), got {h.nis_probability!r}")
    for name in ("nis_window_epochs", "divergence_epochs", "max_position_sigma_m",
                 "max_velocity_sigma_m_s", "divergence_nis_factor"):
        c.positive(f"{p}.{name}", getattr(h, name))


def _validate_grade(c: _Checker, path: str, grade) -> None:
    """A sensor grade checks itself (``__post_init__``); name the field that it rejects."""
    names = [f.name for f in dataclasses.fields(grade)]
    try:
        type(grade)(**{name: getattr(grade, name) for name in names})
    except (ValueError, TypeError) as e:
        problem = str(e)
        bad = [n for n in names if f".{n} " in problem or problem.startswith(f"{n} ")]
        c.fail(f"{path}.{bad[0]}" if bad else path, problem)


MAX_CLOCK_HZ = 10_000.0
"""[Hz] the fastest onboard clock a scenario may give (100 times the reference's 100 Hz)."""

_NAVIGATION_RATES = (("strapdown_navigation_hz", "imu_hz"),
                     ("platform_navigation_hz", "platform_hz"))
"""(navigation rate, the rate of the sensor it integrates): each navigation step is a whole
number of the sensor's samples."""


def _validate_rates(c: _Checker, r: Rates) -> None:
    c.within("rates.onboard_clock_hz", r.onboard_clock_hz, 1e-3, MAX_CLOCK_HZ)
    for f in dataclasses.fields(r):
        if f.name == "onboard_clock_hz":
            continue
        value = getattr(r, f.name)
        try:
            clock.ticks_per_sample(r.onboard_clock_hz, value)
        except ValueError as e:
            c.fail(f"rates.{f.name}", str(e))
    for navigation, sensor in _NAVIGATION_RATES:
        nav_ticks = clock.ticks_per_sample(r.onboard_clock_hz, getattr(r, navigation))
        sensor_ticks = clock.ticks_per_sample(r.onboard_clock_hz, getattr(r, sensor))
        if nav_ticks % sensor_ticks:
            c.fail(f"rates.{sensor}", f"{getattr(r, sensor):g} Hz does not divide "
                   f"rates.{navigation} = {getattr(r, navigation):g} Hz: each navigation step "
                   f"is a whole number of the sensor's samples")


def to_yaml(s: Scenario) -> str:
    """The scenario as YAML (what a run actually used, after overrides)."""
    return yaml.safe_dump(_to_plain(s), sort_keys=False)
