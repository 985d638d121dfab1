"""Rotations, quaternions, geodetic coordinates and the launch frame L.

Conventions (see ``lvnav``): ``R_AB`` takes a vector expressed in B to A, ``v_A = R_AB @ v_B``;
``q_AB`` is the same rotation as a unit quaternion [q0, q1, q2, q3], scalar first, Hamilton
product. The paper's elementary matrices ``R_x``, ``R_y``, ``R_z`` are coordinate (passive)
rotations: ``R_z(S)`` maps I coordinates to E coordinates, ``R_EI = R_z(S)``. Every other
rotation here is built from them or from quaternions.

Angles in rad, lengths in m, time in s from lift-off.
"""

import math
from dataclasses import dataclass

import numpy as np

from lvnav.earth import A_M, E2, OMEGA_E_RAD_S, F, sidereal_angle

# --- The paper's elementary (passive) rotations -------------------------------------------


def R_x(a):
    """Passive rotation about X by ``a`` (rad), shape (3, 3): [[1,0,0],[0,c,s],[0,-s,c]]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def R_y(a):
    """Passive rotation about Y by ``a`` (rad), shape (3, 3): [[c,0,-s],[0,1,0],[s,0,c]]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def R_z(a):
    """Passive rotation about Z by ``a`` (rad), shape (3, 3): [[c,s,0],[-s,c,0],[0,0,1]].

    If frame B is frame A turned by ``a`` about their common Z, ``R_BA = R_z(a)``.
    """
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


# --- Quaternions [q0, q1, q2, q3], scalar first, Hamilton ----------------------------------


def quat_multiply(p, q):
    """Hamilton product p (x) q, shape (4,) or (n, 4); ``q_AC = quat_multiply(q_AB, q_BC)``."""
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    p0, p1, p2, p3 = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
            p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0,
        ],
        axis=-1,
    )


def quat_conjugate(q):
    """Conjugate [q0, -q1, -q2, -q3], shape (4,) or (n, 4); for a unit ``q_AB`` it is ``q_BA``."""
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_normalize(q):
    """``q / |q|``, shape (4,) or (n, 4) (the sign is kept)."""
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_rotate(q_AB, v_B):
    """``v_A = q_AB (x) (0, v_B) (x) conj(q_AB)`` for a unit quaternion; v shape (3,) or (n, 3).

    Written as v + 2 q0 (u x v) + 2 u x (u x v), u = (q1, q2, q3).
    """
    q = np.asarray(q_AB, dtype=float)
    v = np.asarray(v_B, dtype=float)
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + q[..., :1] * t + np.cross(u, t)


def quat_to_rotmat(q_AB):
    """Rotation matrix ``R_AB`` (3, 3) of a unit quaternion ``q_AB`` (4,) (or (n,3,3) of (n,4)).

    This is the paper's direction-cosine matrix C (also printed as R_Lambda) with the printed typo
    corrected (DESIGN section 5): element (3,2) is printed 2(l2 l3 - l0 l1) but must be
    2(l2 l3 + l0 l1) for the matrix to be orthonormal.
    """
    q = np.asarray(q_AB, dtype=float)
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    R[..., 0, 1] = 2.0 * (q1 * q2 - q0 * q3)
    R[..., 0, 2] = 2.0 * (q1 * q3 + q0 * q2)
    R[..., 1, 0] = 2.0 * (q1 * q2 + q0 * q3)
    R[..., 1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    R[..., 1, 2] = 2.0 * (q2 * q3 - q0 * q1)
    R[..., 2, 0] = 2.0 * (q1 * q3 - q0 * q2)
    R[..., 2, 1] = 2.0 * (q2 * q3 + q0 * q1)
    R[..., 2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    return R


def _rotmat_to_quat_one(R):
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    # Shepperd (1978): divide by the largest of 4 q0^2, 4 q1^2, 4 q2^2, 4 q3^2.
    k = int(np.argmax([trace, R[0, 0], R[1, 1], R[2, 2]]))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + 2.0 * R[0, 0] - trace)
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + 2.0 * R[1, 1] - trace)
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + 2.0 * R[2, 2] - trace)
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    if q[0] < 0.0:
        q = -q
    return q / np.linalg.norm(q)


def rotmat_to_quat(R_AB):
    """Unit quaternion ``q_AB`` (4,) with q0 >= 0 of a rotation matrix ``R_AB`` (3, 3).

    Shepperd's method (J. Guidance Control 1, 1978): pivots on the largest diagonal combination,
    so it is accurate for every rotation. Accepts (n, 3, 3) too, returning (n, 4).
    """
    R = np.asarray(R_AB, dtype=float)
    if R.ndim == 2:
        return _rotmat_to_quat_one(R)
    return np.array([_rotmat_to_quat_one(Ri) for Ri in R.reshape(-1, 3, 3)]).reshape(
        R.shape[:-2] + (4,)
    )


def quat_from_axis_angle(axis, angle_rad):
    """Quaternion ``q_AB`` of frame B turned from A by ``angle_rad`` about ``axis`` (in A).

    Active (right-hand) sense: ``quat_to_rotmat`` gives ``R_AB``, which equals the paper's passive
    ``R_axis(angle).T``. ``axis`` need not be unit length.
    """
    n = np.asarray(axis, dtype=float)
    n = n / np.linalg.norm(n)
    h = 0.5 * angle_rad
    return np.concatenate([[math.cos(h)], math.sin(h) * n])


_SMALL_ANGLE = 1e-4


def quat_from_rotation_vector(phi):
    """Exact quaternion of the rotation vector ``phi`` (rad, (3,) or (n, 3)): angle |phi| about it.

    q = (cos(|phi|/2), sin(|phi|/2)/|phi| phi); below 1e-4 rad the ratio is its Taylor series
    1/2 - |phi|^2/48 + |phi|^4/3840 (error far below eps).
    """
    phi = np.asarray(phi, dtype=float)
    theta2 = np.sum(phi * phi, axis=-1)
    theta = np.sqrt(theta2)
    small = theta < _SMALL_ANGLE
    safe = np.where(small, 1.0, theta)
    ratio = np.where(
        small, 0.5 - theta2 / 48.0 + theta2 * theta2 / 3840.0, np.sin(0.5 * safe) / safe
    )
    q0 = np.cos(0.5 * theta)
    return np.concatenate(
        [np.asarray(q0)[..., np.newaxis], np.asarray(ratio)[..., np.newaxis] * phi], axis=-1
    )


_SMALL_ANGLE_SQ = 1e-8  # (1e-4 rad)^2: below it the float kernel uses the series


def quat_from_rotation_vector_xyz(x, y, z):
    """``quat_from_rotation_vector`` on floats, for the per-sample hot paths (DESIGN section 11).

    (w, x, y, z) of the rotation vector (x, y, z), rad: cos(a/2) and sin(a/2)/a, by their
    series below 1e-4 rad (truncation error below 1e-26).
    """
    a2 = x * x + y * y + z * z
    if a2 < _SMALL_ANGLE_SQ:
        w = 1.0 - a2 / 8.0 + a2 * a2 / 384.0
        k = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0
    else:
        a = math.sqrt(a2)
        w = math.cos(0.5 * a)
        k = math.sin(0.5 * a) / a
    return w, k * x, k * y, k * z


def cross_xyz(a, b):
    """a x b on 3-sequences of floats (a tuple), for the per-sample hot paths."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def quat_multiply_xyz(p, q):
    """``quat_multiply`` on 4-sequences of floats (a tuple), for the per-sample hot paths."""
    p0, p1, p2, p3 = p
    q0, q1, q2, q3 = q
    return (p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
            p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0)


def quat_rotate_xyz(q, v0, v1, v2):
    """``quat_rotate(q, v)`` on floats: R(q) v = v + q0 t + u x t, t = 2 u x v (unit q)."""
    q0, u0, u1, u2 = q
    t0 = 2.0 * (u1 * v2 - u2 * v1)
    t1 = 2.0 * (u2 * v0 - u0 * v2)
    t2 = 2.0 * (u0 * v1 - u1 * v0)
    return (v0 + q0 * t0 + u1 * t2 - u2 * t1,
            v1 + q0 * t1 + u2 * t0 - u0 * t2,
            v2 + q0 * t2 + u0 * t1 - u1 * t0)


def quat_rotate_inverse_xyz(q, v0, v1, v2):
    """R(q)^T v on floats for a unit quaternion q: the rotation by its conjugate."""
    return quat_rotate_xyz((q[0], -q[1], -q[2], -q[3]), v0, v1, v2)


def rotation_vector_from_quat(q):
    """Rotation vector (rad, (3,) or (n, 3)) of a unit quaternion, angle in [0, pi].

    q and -q give the same rotation; the shorter one (q0 >= 0) is used.
    """
    q = np.asarray(q, dtype=float)
    sign = np.where(q[..., :1] < 0.0, -1.0, 1.0)
    q = q * sign
    u = q[..., 1:]
    s = np.sqrt(np.sum(u * u, axis=-1))
    q0 = q[..., 0]
    small = s < 1e-8
    # 2 atan2(s, q0) / s -> 2 / q0 as s -> 0 (relative error s^2 / 3).
    factor = np.where(
        small, 2.0 / np.where(small, q0, 1.0), 2.0 * np.arctan2(s, q0) / np.where(small, 1.0, s)
    )
    return np.asarray(factor)[..., np.newaxis] * u


# --- Orientation angles of the vehicle in L -----------------------------------------------


def rotmat_from_pitch_yaw_roll(pitch_rad, yaw_rad, roll_rad):
    """``R_LB`` (3, 3) of the paper's pitch theta, yaw psi, roll gamma (rad).

    Defined by R_BL = R_x(roll) R_y(yaw) R_z(pitch) (passive): pitch about Z_L, then yaw about the
    new Y, then roll about the body X. The body X axis in L is
    (cos yaw cos pitch, cos yaw sin pitch, -sin yaw); pitch = 90 deg, yaw = roll = 0 is the
    vehicle standing on the pad (Y_L up). The paper's C is this R_LB; its printed arcsin forms
    (3) for the angles are garbled (DESIGN section 5), so lvnav defines the sequence above.
    """
    return (R_x(roll_rad) @ R_y(yaw_rad) @ R_z(pitch_rad)).T


def pitch_yaw_roll_from_rotmat(R_LB):
    """(pitch, yaw, roll), rad, of ``R_LB``: the inverse of ``rotmat_from_pitch_yaw_roll``.

    atan2 forms, well defined over the whole flight (pitch in (-pi, pi], roll in (-pi, pi], yaw
    in [-pi/2, pi/2]); singular only at yaw = +-90 deg:
    pitch = atan2(R21, R11), yaw = atan2(-R31, hypot(R11, R21)), roll = atan2(R32, R33)
    (1-based elements of R_LB; the paper's C).
    """
    R = np.asarray(R_LB, dtype=float)
    pitch = math.atan2(R[1, 0], R[0, 0])
    yaw = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    roll = math.atan2(R[2, 1], R[2, 2])
    return pitch, yaw, roll


# --- Geodetic coordinates (WGS-84) --------------------------------------------------------

_B_OVER_A = 1.0 - F
_EP2 = E2 / (1.0 - E2)  # second eccentricity squared
_B_M = A_M * _B_OVER_A
_BOWRING_MAX_PASSES = 6


def geodetic_to_ecef(lat_rad, lon_rad, h_m):
    """ECEF position ``p_E`` (m) of geodetic latitude, longitude (rad) and height (m), WGS-84.

    Scalars give shape (3,) (plain ``math``, fast); arrays broadcast and give shape (n, 3).
    """
    if np.ndim(lat_rad) == 0 and np.ndim(lon_rad) == 0 and np.ndim(h_m) == 0:
        sl, cl = math.sin(lat_rad), math.cos(lat_rad)
        N = A_M / math.sqrt(1.0 - E2 * sl * sl)
        rho = (N + h_m) * cl
        return np.array(
            [rho * math.cos(lon_rad), rho * math.sin(lon_rad), (N * (1.0 - E2) + h_m) * sl]
        )
    lat, lon, h = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (lat_rad, lon_rad, h_m))
    )
    sl, cl = np.sin(lat), np.cos(lat)
    N = A_M / np.sqrt(1.0 - E2 * sl * sl)
    rho = (N + h) * cl
    return np.stack([rho * np.cos(lon), rho * np.sin(lon), (N * (1.0 - E2) + h) * sl], axis=-1)


def ecef_to_geodetic(p_E):
    """Geodetic (lat_rad, lon_rad, h_m), WGS-84, of an ECEF position ``p_E`` (m, (3,) or (n, 3)).

    Bowring's parametric-latitude iteration run to convergence (at most 6 passes; 2 suffice near
    the surface), then h = rho cos(lat) + z sin(lat) - a sqrt(1 - e^2 sin^2 lat), which is well
    conditioned at every latitude. Better than 1e-12 rad and 1e-6 m from -10 km to beyond
    40000 km, poles and equator included (not at the Earth's centre). Longitude in (-pi, pi].
    A (3,) input gives floats, an (n, 3) input arrays of shape (n,).
    """
    p = np.asarray(p_E, dtype=float)
    if p.ndim == 1:
        return geodetic_from_xyz(float(p[0]), float(p[1]), float(p[2]))
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    rho = np.hypot(x, y)
    beta = np.arctan2(z, _B_OVER_A * rho)
    lat = np.arctan2(z, rho)
    for _ in range(_BOWRING_MAX_PASSES):
        sb, cb = np.sin(beta), np.cos(beta)
        lat_new = np.arctan2(z + _EP2 * _B_M * sb * sb * sb, rho - E2 * A_M * cb * cb * cb)
        converged = np.all(np.abs(lat_new - lat) < 1e-15)
        lat = lat_new
        if converged:
            break
        beta = np.arctan2(_B_OVER_A * np.sin(lat), np.cos(lat))
    sl = np.sin(lat)
    h = rho * np.cos(lat) + z * sl - A_M * np.sqrt(1.0 - E2 * sl * sl)
    return lat, np.arctan2(y, x), h


def geodetic_from_xyz(x, y, z):
    """``ecef_to_geodetic`` for one point given as floats, in plain float arithmetic (hot path).

    Latitude and height depend only on (rho, z), so I coordinates give the geodetic latitude
    and height too, with the inertial longitude in place of the Earth-fixed one.
    """
    rho = math.hypot(x, y)
    beta = math.atan2(z, _B_OVER_A * rho)
    lat = math.atan2(z, rho)
    for _ in range(_BOWRING_MAX_PASSES):
        sb, cb = math.sin(beta), math.cos(beta)
        lat_new = math.atan2(z + _EP2 * _B_M * sb * sb * sb, rho - E2 * A_M * cb * cb * cb)
        converged = abs(lat_new - lat) < 1e-15
        lat = lat_new
        if converged:
            break
        beta = math.atan2(_B_OVER_A * math.sin(lat), math.cos(lat))
    sl = math.sin(lat)
    h = rho * math.cos(lat) + z * sl - A_M * math.sqrt(1.0 - E2 * sl * sl)
    return lat, math.atan2(y, x), h


def R_EN_enu(lat_rad, lon_rad):
    """``R_EN`` (3, 3) for N = local East-North-Up at geodetic lat, lon (rad): ENU -> E.

    Columns are east, north, up in E. Built as (R_x(pi/2 - lat) R_z(pi/2 + lon)).T.
    """
    return (R_x(0.5 * math.pi - lat_rad) @ R_z(0.5 * math.pi + lon_rad)).T


def R_EN_ned(lat_rad, lon_rad):
    """``R_EN`` (3, 3) for N = local North-East-Down at geodetic lat, lon (rad): NED -> E.

    Columns are north, east, down in E. Built as (R_y(-pi/2 - lat) R_z(lon)).T.
    """
    return (R_y(-0.5 * math.pi - lat_rad) @ R_z(lon_rad)).T


# --- Launch frame L (INCS) ----------------------------------------------------------------


def R_EL(lat_rad, lon_rad, azimuth_rad):
    """``R_EL`` (3, 3): the launch frame L at the pad, to E.

    X_L horizontal along the launch azimuth (from north towards east), Y_L along the geodetic up
    normal, Z_L = X_L x Y_L. In ENU: X_L = (sin Az, cos Az, 0), Y_L = (0, 0, 1),
    Z_L = (cos Az, -sin Az, 0). Built as R_LE = R_y(-pi/2 - Az) R_x(lat) R_z(lon - pi/2).

    This is the paper's printed A (X_ICS = A X_INCS, A^T = R_y(-90 + Az) R_x(phi) R_z(lam - 90))
    with Az replaced by -Az and phi read as the geodetic latitude: ``R_EL(lat, lon, Az) ==
    A_paper(-Az, lat, lon)``. Taken literally, the printed A puts X_L at azimuth -Az (108 deg
    west of north for the paper's Az = 108 deg) and its "ICS" is the Earth-fixed frame frozen at
    lift-off (Greenwich at S = 0), since it uses the geographic longitude (DESIGN section 5).
    """
    return (R_y(-0.5 * math.pi - azimuth_rad) @ R_x(lat_rad) @ R_z(lon_rad - 0.5 * math.pi)).T


def A_paper(Az_rad, phi_rad, lam_rad):
    """The paper's printed A (3, 3): X_ICS = A X_INCS, A^T = R_y(-90 + Az) R_x(phi) R_z(lam - 90).

    Angles in rad (the paper's 90 is pi/2). Kept to pin the paper's form in a test: it puts the
    INCS X axis at azimuth -Az (north towards west) and Y along the up direction of latitude phi.
    lvnav uses ``R_EL`` instead.
    """
    return (R_y(-0.5 * math.pi + Az_rad) @ R_x(phi_rad) @ R_z(lam_rad - 0.5 * math.pi)).T


def R_EI(S_rad):
    """``R_EI = R_z(S)`` (3, 3), I -> E, with S the sidereal angle (rad) of ``sidereal_angle``."""
    return R_z(S_rad)


def R_IE(S_rad):
    """``R_IE = R_z(S).T`` (3, 3), E -> I."""
    return R_z(S_rad).T


w_IE_I = np.array([0.0, 0.0, OMEGA_E_RAD_S])
"""Angular velocity of E in I, expressed in I (and in E), rad/s."""
w_IE_I.setflags(write=False)


def rotate_z(S, p):
    """R_z(S) @ p for p (3,) or (n, 3), S scalar or (n,), without building matrices.

    The one rotation about z of the code base: the Earth's rotation (E <-> I at a time, and the
    Sagnac turn of a satellite's position over the signal's flight). A tuple of three floats
    with a float S takes the plain-float path of the per-sample hot paths (DESIGN section 11)
    and returns a tuple; the arithmetic is the same.
    """
    if isinstance(p, tuple):
        c, s = math.cos(S), math.sin(S)
        return (c * p[0] + s * p[1], -s * p[0] + c * p[1], p[2])
    p = np.asarray(p, dtype=float)
    S = np.asarray(S, dtype=float)
    c, s = np.cos(S), np.sin(S)
    x, y = p[..., 0], p[..., 1]
    out = np.empty(np.broadcast_shapes(p.shape, S.shape + (3,)))
    out[..., 0] = c * x + s * y
    out[..., 1] = -s * x + c * y
    out[..., 2] = p[..., 2]
    return out


@dataclass(frozen=True, eq=False)
class LaunchFrame:
    """The launch inertial navigation frame L (INCS), frozen in I at lift-off (t = 0).

    Fields:
        lat_rad, lon_rad, h_m: geodetic pad position (WGS-84), rad, rad, m.
        azimuth_rad: launch azimuth, from north towards east, rad.
        S0_rad: sidereal angle at lift-off, rad (R_EI(0) = R_z(S0)).
        p_EL_E: pad position in E, m, (3,).
        R_EL: L -> E at lift-off, (3, 3); later, R_EL(t) = R_EI(t) R_IL.
        p_IL_I: pad position in I at lift-off (origin of L), m, (3,).
        R_IL: L -> I, (3, 3), constant since L and I are both inertial.

    Arrays are read-only. Positions accept (3,) or (n, 3); times are s from lift-off (scalar, or
    (n,) matching (n, 3) positions).
    """

    lat_rad: float
    lon_rad: float
    h_m: float
    azimuth_rad: float
    S0_rad: float
    p_EL_E: np.ndarray
    R_EL: np.ndarray
    p_IL_I: np.ndarray
    R_IL: np.ndarray

    @classmethod
    def from_site(cls, lat_rad, lon_rad, h_m, azimuth_rad, S0_rad):
        """Build L from the pad's geodetic position (rad, rad, m), azimuth (rad) and S0 (rad)."""
        p_EL_E = geodetic_to_ecef(lat_rad, lon_rad, h_m)
        R_EL_ = R_EL(lat_rad, lon_rad, azimuth_rad)
        R_IE0 = R_IE(S0_rad)
        p_IL_I = R_IE0 @ p_EL_E
        R_IL = R_IE0 @ R_EL_
        for a in (p_EL_E, R_EL_, p_IL_I, R_IL):
            a.setflags(write=False)
        return cls(
            float(lat_rad),
            float(lon_rad),
            float(h_m),
            float(azimuth_rad),
            float(S0_rad),
            p_EL_E,
            R_EL_,
            p_IL_I,
            R_IL,
        )

    def p_L_from_I(self, p_I):
        """Position in L (m) of a position in I (m): R_LI (p_I - p_IL_I)."""
        return (np.asarray(p_I, dtype=float) - self.p_IL_I) @ self.R_IL

    def p_I_from_L(self, p_L):
        """Position in I (m) of a position in L (m): p_IL_I + R_IL p_L."""
        return self.p_IL_I + np.asarray(p_L, dtype=float) @ self.R_IL.T

    def v_L_from_I(self, v_I):
        """Velocity in L (m/s) of an inertial velocity in I (m/s): L is inertial, R_LI v_I."""
        return np.asarray(v_I, dtype=float) @ self.R_IL

    def v_I_from_L(self, v_L):
        """Inertial velocity in I (m/s) of a velocity in L (m/s): R_IL v_L."""
        return np.asarray(v_L, dtype=float) @ self.R_IL.T

    def S_rad(self, t_s):
        """Sidereal angle S(t) = S0 + omega_E t, rad, t in s from lift-off."""
        return sidereal_angle(t_s, self.S0_rad)

    def R_EI(self, t_s):
        """``R_EI(t) = R_z(S0 + omega_E t)`` (3, 3) at scalar time t (s from lift-off)."""
        return R_z(self.S0_rad + OMEGA_E_RAD_S * t_s)

    def p_E_from_I(self, p_I, t_s):
        """Position in E (m) of a position in I (m) at time t (s from lift-off)."""
        return rotate_z(self.S_rad(t_s), p_I)

    def p_I_from_E(self, p_E, t_s):
        """Position in I (m) of a position in E (m) at time t (s from lift-off)."""
        return rotate_z(-self.S_rad(t_s), p_E)

    def v_E_from_I(self, p_I, v_I, t_s):
        """Ground-relative velocity in E (m/s): R_EI (v_I - w_IE x p_I), p_I in m, v_I in m/s."""
        p = np.asarray(p_I, dtype=float)
        v = np.array(v_I, dtype=float)
        v[..., 0] += OMEGA_E_RAD_S * p[..., 1]
        v[..., 1] -= OMEGA_E_RAD_S * p[..., 0]
        return rotate_z(self.S_rad(t_s), v)

    def geodetic_from_I(self, p_I, t_s):
        """Geodetic (lat_rad, lon_rad, h_m) of a position in I (m) at time t (s from lift-off)."""
        return ecef_to_geodetic(self.p_E_from_I(p_I, t_s))
