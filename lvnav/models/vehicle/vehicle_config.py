"""The vehicle as designed: its stages, fairing, payload and aerodynamic tables.

The ``vehicle`` section of a scenario. Both sides read it: the truth plant builds its motors,
mass properties, staging timeline and aerodynamics from it (with this run's errors drawn on
top), and the onboard software its nominal vehicle model (:mod:`lvnav.control.vehicle_model`).

Plain (not frozen) dataclasses without postponed annotations: the scenario loader (pydrake's
``yaml_load_typed``) fills them from YAML and needs real types. Treat them as values.
"""

from dataclasses import dataclass, field


@dataclass
class Stage:
    """One stage of the stack, listed bottom (1st) to top (4th).

    A solid stage has a thrust table against time from ignition, ending at burnout; a liquid
    stage has one constant vacuum thrust and burns when the ``engine_command`` input says so.
    The propellant's mass flow is the thrust divided by the effective exhaust velocity that makes
    the whole table burn exactly ``propellant_mass_kg``; validation checks that velocity against
    ``vacuum_isp_s``.
    """

    name: str = ""
    kind: str = "solid"  # "solid" or "liquid"
    propellant_mass_kg: float = 0.0
    dry_mass_kg: float = 0.0  # inert mass dropped at separation, interstage included
    vacuum_isp_s: float = 0.0
    nozzle_exit_area_m2: float = 0.0  # thrust loss p_atm * A_exit
    thrust_time_s: list[float] = field(default_factory=list)  # from ignition (solid)
    vacuum_thrust_N: list[float] = field(default_factory=list)  # table (solid) or one value
    ignition_delay_s: float = 0.0  # from the previous separation (1st stage: lift-off, 0)
    separation_delay_s: float = 0.0  # from burnout (end of the table) to separation
    top_station_m: float = 0.0  # distance of the stage's top from the nose tip
    length_m: float = 0.0
    diameter_m: float = 0.0
    nozzle_pivot_above_base_m: float = 0.0  # TVC pivot, measured up from the stage's base
    max_deflection_deg: float = 6.0  # TVC nozzle deflection limit
    max_deflection_rate_deg_s: float = 20.0  # TVC slew rate limit


@dataclass
class Fairing:
    """The payload fairing, jettisoned during a stage's burn."""

    mass_kg: float = 0.0
    top_station_m: float = 0.0
    length_m: float = 0.0
    diameter_m: float = 0.0
    jettison_stage: int = 3  # jettisoned while this stage (1-based) burns ...
    jettison_delay_s: float = 5.0  # ... this long after its ignition


@dataclass
class Payload:
    """The payload, a uniform cylinder inside the fairing."""

    mass_kg: float = 0.0
    top_station_m: float = 0.0
    length_m: float = 0.0
    diameter_m: float = 0.0


@dataclass
class Aerodynamics:
    """Rigid-body aerodynamic tables of the stack, referenced to ``reference_area_m2``.

    Coefficient tables have one row per Mach number and one column per angle of attack.
    """

    reference_area_m2: float = 0.0
    reference_length_m: float = 0.0  # for the damping derivative
    mach: list[float] = field(default_factory=list)
    alpha_deg: list[float] = field(default_factory=list)  # total angle of attack
    axial_force_coefficient: list[list[float]] = field(default_factory=list)  # C_A
    normal_force_coefficient: list[list[float]] = field(default_factory=list)  # C_N
    center_of_pressure_station_m: list[float] = field(default_factory=list)  # against mach
    pitch_damping_coefficient: float = 0.0  # C_mq, per rad (negative is damping)
    ceiling_m: float = 150000.0  # above this height aerodynamic forces are not computed


@dataclass
class Vehicle:
    """The stack: stages listed bottom to top, the fairing, the payload and the aerodynamics."""

    stages: list[Stage] = field(default_factory=list)
    fairing: Fairing = field(default_factory=Fairing)
    payload: Payload = field(default_factory=Payload)
    aerodynamics: Aerodynamics = field(default_factory=Aerodynamics)

