"""The truth's GPS models: per-run satellite errors, visibility, and the receiver's measurements.

Plain numpy functions (no Drake), on which the ``GpsConstellation`` and ``GpsReceiver``
systems build, over the user algorithms and readers of :mod:`lvnav.models.gnss`. Frames are
those of ``lvnav``: positions and velocities in E (ECEF, WGS 84), velocities relative to E.
Module by concept:

- ``errors``: per-run ephemeris (RTN) and satellite clock errors.
- ``visibility``: Earth and grazing-height clearance, elevation, antenna mask, channel
  selection.
- ``receiver_model``: the receiver's measurement model (clock, C/N0, tracking noise,
  multipath, light time and Sagnac, ionosphere above the receiver, pseudoranges and rates).
- ``trajectory_visibility``: the receiver's visibility and tracking replayed along a
  trajectory, with the PDOP.
"""

from lvnav.sensors.gps.errors import (
    EphemerisErrorSigmas,
    SatelliteErrors,
    apply_orbit_errors,
    draw_satellite_errors,
    rtn_axes_E,
)
from lvnav.sensors.gps.receiver_model import (
    AntennaPattern,
    MultipathParameters,
    ReceiverConfig,
    ReceiverModel,
    TrackingLoops,
    code_noise_sigma_m,
    light_time_geometry,
    pseudorange_rates,
    pseudoranges,
    rate_noise_sigma_m_s,
)
from lvnav.sensors.gps.trajectory_visibility import (
    TrajectoryVisibility,
    visibility_along_trajectory,
)
from lvnav.sensors.gps.visibility import (
    VisibilityParameters,
    earth_clearance,
    elevation_azimuth,
    select_channels,
)

__all__ = [
    "AntennaPattern",
    "EphemerisErrorSigmas",
    "MultipathParameters",
    "ReceiverModel",
    "ReceiverConfig",
    "SatelliteErrors",
    "TrackingLoops",
    "TrajectoryVisibility",
    "VisibilityParameters",
    "apply_orbit_errors",
    "code_noise_sigma_m",
    "draw_satellite_errors",
    "earth_clearance",
    "elevation_azimuth",
    "light_time_geometry",
    "pseudorange_rates",
    "pseudoranges",
    "rate_noise_sigma_m_s",
    "rtn_axes_E",
    "select_channels",
    "visibility_along_trajectory",
]
