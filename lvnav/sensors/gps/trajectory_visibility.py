"""Which GPS satellites a receiver sees and tracks along a whole trajectory, and its PDOP.

The receiver's own rules replayed epoch after epoch on a given trajectory (the VV01 visibility
figure): :func:`lvnav.sensors.gps.visibility.visibility`, then the tracking of
:func:`lvnav.sensors.gps.visibility.track` with the C/N0 of the receiver's antenna pattern.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from lvnav.frames import ecef_to_geodetic, quat_normalize, quat_to_rotmat
from lvnav.models.gnss.geometry import dilution_of_precision
from lvnav.sensors.gps.receiver_model import AntennaPattern, ReceiverConfig, receiver_visibility
from lvnav.sensors.gps.visibility import VisibilityParameters, track, visibility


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
        return quat_to_rotmat(quat_normalize(a))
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
            ``ReceiverConfig``, whose visibility rules and antenna pattern are then used.
        cn0_model: callable antenna_elevation_rad (n,) -> C/N0 dB-Hz (n,); default the antenna
            pattern of ``params`` if it is a ``ReceiverConfig``, else the default
            ``AntennaPattern``.

    Returns:
        ``TrajectoryVisibility``.
    """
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
