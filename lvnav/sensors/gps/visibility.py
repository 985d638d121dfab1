"""Which GPS satellites a receiver on a launch vehicle sees, and which it tracks.

Plain numpy functions, vectorized over the satellites (seed paper, Introduction, problem 5:
"conditions of geometric visibility of a navigation satellite on different parts of the
trajectory"). Positions are in E (ECEF, WGS 84), angles in rad. A satellite is *visible* when

1. its line of sight clears the Earth and its atmosphere (``earth_clearance``): the segment
   from the antenna to the satellite does not pass below the grazing height;
2. it is above the antenna's mask (``antenna_elevation``): the antenna is mounted on the
   vehicle with its boresight along a body axis, so the vehicle's attitude decides which half
   of the sky it sees;
3. near the ground, it is above the local elevation mask (terrain, the launch tower, and the
   low-elevation troposphere).

The receiver then tracks at most ``n_channels`` of the visible, healthy satellites whose C/N0
is above its tracking threshold (``select_channels``).

Geometry of the grazing test: the surface at the grazing height h_g is taken as the ellipsoid
of semi-axes (a + h_g, a + h_g, b + h_g), which is within tens of metres of the true
constant-height surface for h_g of 100 km. Scaling z by (a + h_g) / (b + h_g) turns it into a
sphere, on which the closest approach of the segment is a closed form.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from lvnav.earth import A_M, B_M
from lvnav.frames import ecef_to_geodetic, geodetic_from_xyz, quat_to_rotmat


@dataclass(frozen=True)
class VisibilityParameters:
    """The receiver's visibility and channel-selection rules.

    Attributes:
        antenna_boresight_B: the antenna's boresight in B (normalized when used); default the
            nose, +X_B, which is the zenith on the pad.
        antenna_mask_rad: the lowest elevation above the antenna's plane (90 deg minus the
            angle from the boresight) at which the antenna receives; 0 is the hemisphere in
            front of it, a negative value admits part of the back lobe.
        elevation_mask_rad: the local (geodetic ENU) elevation mask ...
        elevation_mask_max_height_m: ... applied while the antenna is below this height above
            the ellipsoid (near the ground); higher up only the grazing test applies.
        grazing_height_m: the lowest height above the ellipsoid a line of sight may pass
            through (the atmosphere: refraction and unmodelled delays below it).
        n_channels: the receiver's channels (the paper's Table 1: 5 L1 C/A channels for the
            small receivers, 10 for the L1/L2 one; 12 is a common modern value).
        selection: "antenna_elevation" (default: the highest elevation above the antenna
            plane first) or "cn0" (the highest C/N0 first). Satellites already tracked keep
            their channel while they stay trackable, whatever the rule.
        min_cn0_dbhz: the tracking threshold, dB-Hz.
    """

    antenna_boresight_B: tuple[float, float, float] = (1.0, 0.0, 0.0)
    antenna_mask_rad: float = 0.0
    elevation_mask_rad: float = float(np.deg2rad(5.0))
    elevation_mask_max_height_m: float = 10.0e3
    grazing_height_m: float = 100.0e3
    n_channels: int = 12
    selection: str = "antenna_elevation"
    min_cn0_dbhz: float = 30.0

    def __post_init__(self):
        if self.selection not in ("antenna_elevation", "cn0"):
            raise ValueError(f"selection must be 'antenna_elevation' or 'cn0', "
                             f"got {self.selection!r}")
        if self.n_channels < 1:
            raise ValueError(f"n_channels must be >= 1, got {self.n_channels}")
        if not np.linalg.norm(self.antenna_boresight_B) > 0.0:
            raise ValueError("antenna_boresight_B must be a non-zero vector")


def _rows(p):
    return np.atleast_2d(np.asarray(p, dtype=float))


def line_of_sight(p_rx_E, p_sat_E):
    """Unit lines of sight from the receiver to the satellites, and the distances.

    Args:
        p_rx_E: (3,) receiver position in E, m.
        p_sat_E: (n, 3) satellite positions in E, m.

    Returns:
        (u_E (n, 3) unit vectors, distance_m (n,)).
    """
    d = _rows(p_sat_E) - np.asarray(p_rx_E, dtype=float)
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    return d / r[:, None], r


def earth_clearance(p_rx_E, p_sat_E, grazing_height_m=0.0):
    """Whether each line of sight clears the Earth plus a grazing-height margin.

    The segment from the receiver to the satellite is tested against the ellipsoid of
    semi-axes (a + h_g, a + h_g, b + h_g) (module docstring). A segment whose closest approach
    to the Earth's centre (in the scaled space) is the receiver itself, i.e. a line of sight
    rising from the receiver, always clears: a receiver below the grazing height (on the pad,
    in the lower atmosphere) sees the sky above its horizon, and the elevation mask deals with
    it. A segment that dips below the receiver clears if its lowest point stays above h_g.

    Args:
        p_rx_E: (3,) receiver position in E, m.
        p_sat_E: (n, 3) satellite positions in E, m.
        grazing_height_m: h_g, m (0: the bare ellipsoid).

    Returns:
        (clear (n,) bool, ray_height_m (n,)): the approximate height above the WGS-84
        ellipsoid of the lowest point of each segment (exact in the equatorial plane; for a
        rising line of sight, the receiver's).
    """
    big = A_M + grazing_height_m
    scale = big / (B_M + grazing_height_m)
    r = np.asarray(p_rx_E, dtype=float) * (1.0, 1.0, scale)
    s = _rows(p_sat_E) * (1.0, 1.0, scale)
    d = s - r
    dd = np.einsum("ij,ij->i", d, d)
    t = np.clip(-(d @ r) / dd, 0.0, 1.0)
    closest = r + t[:, None] * d
    dist = np.sqrt(np.einsum("ij,ij->i", closest, closest))
    clear = (t <= 0.0) | (dist >= big)
    return clear, dist - big + grazing_height_m


def enu_axes_E(lat_rad, lon_rad):
    """(east, north, up) unit vectors in E, each (3,), at geodetic lat, lon (rad)."""
    sl, cl = np.sin(lat_rad), np.cos(lat_rad)
    so, co = np.sin(lon_rad), np.cos(lon_rad)
    return (np.array([-so, co, 0.0]), np.array([-sl * co, -sl * so, cl]),
            np.array([cl * co, cl * so, sl]))


def elevation_azimuth(p_rx_E, p_sat_E):
    """Elevation and azimuth of the satellites in the receiver's local geodetic ENU frame.

    Args:
        p_rx_E: (3,) receiver position in E, m.
        p_sat_E: (n, 3) satellite positions in E, m.

    Returns:
        (elevation_rad (n,), in [-pi/2, pi/2], negative below the local horizontal plane;
        azimuth_rad (n,), from north towards east, in (-pi, pi]).
    """
    u, _ = line_of_sight(p_rx_E, p_sat_E)
    lat, lon, _h = geodetic_from_xyz(*(float(x) for x in np.asarray(p_rx_E, dtype=float)))
    east, north, up = enu_axes_E(lat, lon)
    el = np.arcsin(np.clip(u @ up, -1.0, 1.0))
    az = np.arctan2(u @ east, u @ north)
    return el, az


def antenna_elevation(u_E, R_EB, boresight_B):
    """Elevation of each line of sight above the antenna's plane, rad.

    The antenna's boresight b_E = R_EB b_B; the angle from the boresight is
    acos(u . b_E), and the elevation above the antenna plane is pi/2 minus it (pi/2 on the
    boresight, 0 in the antenna's plane, negative behind it).

    Args:
        u_E: (n, 3) unit lines of sight in E.
        R_EB: (3, 3) attitude of the body, B to E.
        boresight_B: (3,) the boresight in B (normalized here).
    """
    b = np.asarray(boresight_B, dtype=float)
    b_E = np.asarray(R_EB, dtype=float) @ (b / np.linalg.norm(b))
    return np.arcsin(np.clip(_rows(u_E) @ b_E, -1.0, 1.0))


class Visibility(NamedTuple):
    """The visibility of every satellite from one receiver position and attitude.

    Attributes (each (n,) over the satellites):
        u_E: (n, 3) unit lines of sight in E.
        distance_m: receiver-to-satellite distance, m.
        elevation_rad, azimuth_rad: local geodetic ENU elevation and azimuth.
        antenna_elevation_rad: elevation above the antenna plane.
        ray_height_m: height of the lowest point of the line of sight (``earth_clearance``).
        earth_clear: the line of sight clears the Earth and the grazing height.
        above_antenna_mask, above_elevation_mask: the two masks (the second is all True
            above ``elevation_mask_max_height_m``).
        visible: the three together.
        height_m: the receiver's height above the ellipsoid (a float).
    """

    u_E: np.ndarray
    distance_m: np.ndarray
    elevation_rad: np.ndarray
    azimuth_rad: np.ndarray
    antenna_elevation_rad: np.ndarray
    ray_height_m: np.ndarray
    earth_clear: np.ndarray
    above_antenna_mask: np.ndarray
    above_elevation_mask: np.ndarray
    visible: np.ndarray
    height_m: float


def visibility(p_rx_E, R_EB, p_sat_E, params: VisibilityParameters) -> Visibility:
    """Visibility of the satellites from an antenna at ``p_rx_E`` on a body of attitude R_EB.

    Args:
        p_rx_E: (3,) antenna position in E, m (lvnav puts it at the vehicle's reference point).
        R_EB: (3, 3) body attitude, B to E.
        p_sat_E: (n, 3) satellite positions in E, m.
        params: the rules.
    """
    p_rx = np.asarray(p_rx_E, dtype=float)
    u, dist = line_of_sight(p_rx, p_sat_E)
    lat, lon, h = geodetic_from_xyz(float(p_rx[0]), float(p_rx[1]), float(p_rx[2]))
    east, north, up = enu_axes_E(lat, lon)
    el = np.arcsin(np.clip(u @ up, -1.0, 1.0))
    az = np.arctan2(u @ east, u @ north)
    ant_el = antenna_elevation(u, R_EB, params.antenna_boresight_B)
    clear, ray_h = earth_clearance(p_rx, p_sat_E, params.grazing_height_m)
    above_ant = ant_el >= params.antenna_mask_rad
    if h < params.elevation_mask_max_height_m:
        above_el = el >= params.elevation_mask_rad
    else:
        above_el = np.ones(el.shape, dtype=bool)
    return Visibility(u, dist, el, az, ant_el, ray_h, clear, above_ant, above_el,
                      clear & above_ant & above_el, float(h))


def select_channels(candidates, priority, n_channels, keep=None):
    """The satellites given a channel: at most ``n_channels`` of the candidates.

    Rule: candidates that were tracked before (``keep``) keep their channels first (a receiver
    does not drop a satellite it tracks for a better one), by decreasing priority; the free
    channels go to the other candidates by decreasing priority. Ties go to the lower index.

    Args:
        candidates: (n,) bool, the satellites that can be tracked.
        priority: (n,) float, larger first (antenna elevation or C/N0).
        n_channels: the number of channels.
        keep: (n,) bool, the satellites tracked at the previous epoch, or None.

    Returns:
        (n,) bool, the tracked satellites.
    """
    candidates = np.asarray(candidates, dtype=bool)
    priority = np.asarray(priority, dtype=float)
    kept = candidates if keep is None else candidates & np.asarray(keep, dtype=bool)
    # sort key: kept first, then by decreasing priority, then by index
    index = np.arange(candidates.size)
    order = np.lexsort((index, -priority, ~kept))
    order = order[candidates[order]][:n_channels]
    tracked = np.zeros(candidates.size, dtype=bool)
    tracked[order] = True
    return tracked


def track(vis: Visibility, healthy, cn0_dbhz, params: VisibilityParameters, keep=None):
    """The tracked satellites: visible, healthy, C/N0 at or above the threshold, at most
    ``n_channels`` of them by the selection rule (``select_channels``).

    Args:
        vis: ``visibility(...)`` of the satellites.
        healthy: (n,) bool.
        cn0_dbhz: (n,) C/N0, dB-Hz.
        params: the rules.
        keep: (n,) bool, tracked at the previous epoch, or None.
    """
    cn0 = np.asarray(cn0_dbhz, dtype=float)
    candidates = vis.visible & np.asarray(healthy, dtype=bool) & (cn0 >= params.min_cn0_dbhz)
    priority = vis.antenna_elevation_rad if params.selection == "antenna_elevation" else cn0
    return select_channels(candidates, priority, params.n_channels, keep)


def dilution_of_precision(u_E, lat_rad, lon_rad):
    """Unit-weight DOPs of a geometry: (GDOP, PDOP, HDOP, VDOP, TDOP).

    G has rows (-u^T, 1) (position in m and clock bias in m); Q = (G^T G)^-1, its position
    block rotated to the local ENU frame at (lat, lon). All nan below four satellites or for a
    singular geometry.

    Args:
        u_E: (n, 3) unit lines of sight receiver -> satellite, in E.
        lat_rad, lon_rad: geodetic latitude and longitude of the receiver, rad.
    """
    u = _rows(u_E)
    nan = (float("nan"),) * 5
    if u.shape[0] < 4:
        return nan
    G = np.hstack([-u, np.ones((u.shape[0], 1))])
    try:
        Q = np.linalg.inv(G.T @ G)
    except np.linalg.LinAlgError:
        return nan
    east, north, up = enu_axes_E(lat_rad, lon_rad)
    R_NE = np.vstack([east, north, up])
    Q_enu = R_NE @ Q[:3, :3] @ R_NE.T
    e, n, v, t = Q_enu[0, 0], Q_enu[1, 1], Q_enu[2, 2], Q[3, 3]
    if min(e, n, v, t) <= 0.0:
        return nan
    return (float(np.sqrt(e + n + v + t)), float(np.sqrt(e + n + v)), float(np.sqrt(e + n)),
            float(np.sqrt(v)), float(np.sqrt(t)))


class TrajectoryVisibility(NamedTuple):
    """Satellite visibility along a trajectory (the VV01 visibility figure).

    Attributes:
        t_s: (m,) times from lift-off, s.
        prn: (n,) the constellation's PRNs (columns of the masks).
        n_visible: (m,) visible and healthy satellites (geometry and masks, before C/N0 and
            channels).
        n_tracked: (m,) tracked satellites.
        pdop: (m,) unit-weight PDOP of the tracked satellites (nan below four).
        visible: (m, n) bool.
        tracked: (m, n) bool.
        height_m: (m,) the receiver's height above the ellipsoid, m.
    """

    t_s: np.ndarray
    prn: np.ndarray
    n_visible: np.ndarray
    n_tracked: np.ndarray
    pdop: np.ndarray
    visible: np.ndarray
    tracked: np.ndarray
    height_m: np.ndarray


def _rotations(attitude, m):
    a = np.asarray(attitude, dtype=float)
    if a.shape == (m, 4):
        return quat_to_rotmat(a / np.linalg.norm(a, axis=1, keepdims=True))
    if a.shape == (m, 3, 3):
        return a
    raise ValueError(f"attitude must be (m, 4) quaternions q_EB or (m, 3, 3) R_EB, "
                     f"got shape {a.shape}")


def visibility_along_trajectory(t_s, p_E, attitude_EB, satellites_at, params=None,
                                cn0_model=None):
    """Counts of visible and tracked satellites, and the PDOP, along a trajectory.

    The receiver's rules, epoch after epoch (the tracked set carries over from one time to
    the next, as in the receiver): ``visibility``, then ``track`` with the C/N0 of
    ``cn0_model``.

    Args:
        t_s: (m,) times from lift-off, s, increasing.
        p_E: (m, 3) antenna positions in E, m.
        attitude_EB: (m, 4) quaternions q_EB (scalar first, B to E) or (m, 3, 3) R_EB.
        satellites_at: callable t_s -> ``lvnav.messages.GpsSatellites`` (for instance
            ``GpsConstellationModel.satellites_at``); the true positions are used.
        params: ``VisibilityParameters`` (default ones if None), or a
            ``lvnav.sensors.gps.receiver_model.ReceiverConfig``, whose visibility rules
            and antenna pattern are then used.
        cn0_model: callable antenna_elevation_rad (n,) -> C/N0 dB-Hz (n,); default the antenna
            pattern of ``params`` if it is a ``ReceiverConfig``, else the default
            ``AntennaPattern``.

    Returns:
        ``TrajectoryVisibility``.
    """
    from lvnav.sensors.gps.receiver_model import (
        AntennaPattern,
        ReceiverConfig,
        receiver_visibility,
    )

    if params is None:
        params = VisibilityParameters()
    if isinstance(params, ReceiverConfig):
        pattern = params.antenna
        params = receiver_visibility(params)
    else:
        pattern = AntennaPattern()
    if cn0_model is None:
        cn0_model = pattern.cn0_dbhz
    t = np.asarray(t_s, dtype=float).reshape(-1)
    m = t.size
    p = np.asarray(p_E, dtype=float).reshape(m, 3)
    R = _rotations(attitude_EB, m)
    first = satellites_at(float(t[0]))
    n = len(first)
    visible = np.zeros((m, n), dtype=bool)
    tracked = np.zeros((m, n), dtype=bool)
    pdop = np.full(m, np.nan)
    height = np.empty(m)
    keep = None
    for k in range(m):
        sats = first if k == 0 else satellites_at(float(t[k]))
        vis = visibility(p[k], R[k], sats.p_true_E, params)
        cn0 = cn0_model(vis.antenna_elevation_rad)
        tr = track(vis, sats.healthy, cn0, params, keep)
        keep = tr
        visible[k] = vis.visible & sats.healthy
        tracked[k] = tr
        height[k] = vis.height_m
        if tr.sum() >= 4:
            lat, lon, _ = ecef_to_geodetic(p[k])
            pdop[k] = dilution_of_precision(vis.u_E[tr], lat, lon)[1]
    return TrajectoryVisibility(t, np.array(first.prn), visible.sum(axis=1),
                                tracked.sum(axis=1), pdop, visible, tracked, height)
