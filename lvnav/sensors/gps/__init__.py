"""GPS models: navigation-message and precise-product readers, satellite states, delays.

Plain numpy functions (no Drake), on which the ``GpsConstellation`` and ``GpsReceiver``
systems build. Frames are those of ``lvnav``: satellite positions and velocities are in E
(ECEF, WGS 84), velocities relative to E. Absolute time is GPS time, written as a full GPS
week and seconds of that week. Module by concept:

- ``constants``: the IS-GPS-200 constants (MU, OMEGA_DOT_E, C, F, PI).
- ``rinex``: RINEX 2 / 3 navigation files -> ``NavigationData``.
- ``ephemeris``: broadcast-ephemeris satellite states (IS-GPS-200 Table 20-IV).
- ``orbit``: the shared Keplerian user algorithm and Kepler's equation.
- ``sp3``, ``clock``: precise orbits (SP3) and clocks (RINEX clock) for validation.
- ``almanac``: YUMA / SEM almanacs and almanac satellite states.
- ``constellation``: the nominal 24-slot constellation as almanac records.
- ``atmosphere_delays``: Klobuchar ionosphere, Saastamoinen troposphere, mapping function.
- ``errors``: per-run ephemeris (RTN) and satellite clock errors.
- ``visibility``: Earth and grazing-height clearance, elevation, antenna mask, channel
  selection, DOPs, visibility along a trajectory.
- ``receiver_model``: the receiver's measurement model (clock, C/N0, tracking noise,
  multipath, light time and Sagnac, ionosphere above the receiver, pseudoranges and rates).
"""

from lvnav.sensors.gps.almanac import (
    AlmanacRecords,
    almanac_states,
    read_almanac,
    resolve_almanac_week,
)
from lvnav.sensors.gps.atmosphere_delays import (
    HYDROSTATIC_SCALE_HEIGHT_M,
    WET_SCALE_HEIGHT_M,
    klobuchar_delay_s,
    saastamoinen_zenith_delay_m,
    saastamoinen_zenith_delays_m,
    tropospheric_delay_m,
    tropospheric_mapping_function,
    water_vapour_pressure_hpa,
)
from lvnav.sensors.gps.clock import PreciseClock, read_rinex_clock
from lvnav.sensors.gps.constants import MU, OMEGA_DOT_E, PI, SECONDS_PER_WEEK, C, F
from lvnav.sensors.gps.constellation import NOMINAL_SLOTS, nominal_constellation
from lvnav.sensors.gps.ephemeris import satellite_states, select_ephemeris
from lvnav.sensors.gps.errors import (
    EphemerisErrorSigmas,
    SatelliteErrors,
    apply_orbit_errors,
    draw_satellite_errors,
    rtn_axes_E,
)
from lvnav.sensors.gps.gps_time import gps_week_seconds, seconds_between
from lvnav.sensors.gps.orbit import keplerian_states, solve_kepler
from lvnav.sensors.gps.receiver_model import (
    OCXO,
    TCXO,
    AntennaPattern,
    ClockParameters,
    MultipathParameters,
    ReceiverConfig,
    ReceiverModel,
    TrackingLoops,
    clock_process_noise,
    code_noise_sigma_m,
    ionosphere_height_factor,
    ionospheric_delay_m,
    light_time_geometry,
    pseudorange_rates,
    pseudoranges,
    rate_noise_sigma_m_s,
    satellite_clock_drift,
    simulate_clock,
)
from lvnav.sensors.gps.rinex import EphemerisRecords, NavigationData, read_navigation_file
from lvnav.sensors.gps.sp3 import PreciseOrbit, read_sp3
from lvnav.sensors.gps.visibility import (
    TrajectoryVisibility,
    VisibilityParameters,
    dilution_of_precision,
    earth_clearance,
    elevation_azimuth,
    select_channels,
    visibility_along_trajectory,
)

__all__ = [
    "C",
    "F",
    "HYDROSTATIC_SCALE_HEIGHT_M",
    "MU",
    "NOMINAL_SLOTS",
    "OCXO",
    "OMEGA_DOT_E",
    "PI",
    "SECONDS_PER_WEEK",
    "TCXO",
    "WET_SCALE_HEIGHT_M",
    "AlmanacRecords",
    "AntennaPattern",
    "ClockParameters",
    "EphemerisErrorSigmas",
    "EphemerisRecords",
    "MultipathParameters",
    "NavigationData",
    "PreciseClock",
    "PreciseOrbit",
    "ReceiverModel",
    "ReceiverConfig",
    "SatelliteErrors",
    "TrackingLoops",
    "TrajectoryVisibility",
    "VisibilityParameters",
    "almanac_states",
    "apply_orbit_errors",
    "clock_process_noise",
    "code_noise_sigma_m",
    "dilution_of_precision",
    "draw_satellite_errors",
    "earth_clearance",
    "elevation_azimuth",
    "gps_week_seconds",
    "ionosphere_height_factor",
    "ionospheric_delay_m",
    "keplerian_states",
    "klobuchar_delay_s",
    "light_time_geometry",
    "nominal_constellation",
    "pseudorange_rates",
    "pseudoranges",
    "rate_noise_sigma_m_s",
    "read_almanac",
    "read_navigation_file",
    "read_rinex_clock",
    "read_sp3",
    "resolve_almanac_week",
    "rtn_axes_E",
    "saastamoinen_zenith_delay_m",
    "saastamoinen_zenith_delays_m",
    "satellite_clock_drift",
    "satellite_states",
    "seconds_between",
    "select_channels",
    "select_ephemeris",
    "simulate_clock",
    "solve_kepler",
    "tropospheric_delay_m",
    "tropospheric_mapping_function",
    "visibility_along_trajectory",
    "water_vapour_pressure_hpa",
]
