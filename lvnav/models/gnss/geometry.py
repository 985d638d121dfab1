"""The receiver-satellite geometry a user algorithm needs: local ENU axes and the DOPs.

Plain numpy (no Drake). Positions and lines of sight are in E (ECEF, WGS 84); angles in rad.
"""

import numpy as np


def enu_axes_E(lat_rad, lon_rad):
    """(east, north, up) unit vectors in E, each (3,), at geodetic lat, lon (rad)."""
    sl, cl = np.sin(lat_rad), np.cos(lat_rad)
    so, co = np.sin(lon_rad), np.cos(lon_rad)
    return (np.array([-so, co, 0.0]), np.array([-sl * co, -sl * so, cl]),
            np.array([cl * co, cl * so, sl]))


def dilution_of_precision(u_E, lat_rad, lon_rad):
    """Unit-weight DOPs of a geometry: (GDOP, PDOP, HDOP, VDOP, TDOP).

    G has rows (-u^T, 1) (position in m and clock bias in m); Q = (G^T G)^-1, its position
    block rotated to the local ENU frame at (lat, lon). All nan below four satellites or for a
    singular geometry.

    Args:
        u_E: (n, 3) unit lines of sight receiver -> satellite, in E.
        lat_rad, lon_rad: geodetic latitude and longitude of the receiver, rad.
    """
    u = np.atleast_2d(np.asarray(u_E, dtype=float))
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
