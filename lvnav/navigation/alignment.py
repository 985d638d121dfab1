"""Initial alignment of the SINS on the pad by vector matching (seed paper, section III).

The paper: "The initial orientation is carried out by method of vector adjustment from
measurements of two non-collinear vectors by SINS (accelerometers, gyroscopes) of the vector of
absolute angular velocity of launch vehicle rotation, gravity vector g". At rest on the pad the
accelerometers sense the specific force f = -(g + centrifugal), the plumb-line up, and the gyros
the Earth's rate w_IE. Both are known in the pad's local frame from the onboard model, so two
non-collinear vectors measured in B and known in the reference frame give the attitude: the
TRIAD method (Black, "A passive system for determining the attitude of a satellite", AIAA J. 2,
1964; Shuster and Oh, JGCD 4(1), 1981). The first vector (specific force, much the more accurate
direction: 1e-4 g against 1e-2 of a 15 deg/h rate) fixes the level exactly; the second only the
azimuth, through its component perpendicular to the first (the horizontal Earth rate
omega_E cos lat).

Reference vectors: the specific force at rest of the *onboard* gravity model (J2 by default,
plus the centrifugal term) at the pad, and w_IE, both in the pad frame Lt (the launch frame's
triad carried by the rotating Earth, equal to L at lift-off). The geodetic normal that defines
L's Y axis and the model's plumb line differ by the model's deflection of the vertical (1.6e-6
rad at Kourou for J2, 3.1e-6 rad for J2..J4): matching the measured specific force to the
model's plumb line, not to the normal, keeps that out of the attitude when the model is right.
With the truth's J2..J4 and the onboard J2 the level error left is the angle between the two
plumb lines (4.7e-6 rad at Kourou: they lie on opposite sides of the normal); a real Earth
would add the geoid's deflection.

Sensitivities (closed forms, for a body at rest in Lt; pinned in
``tests/component/test_alignment.py``):

- an accelerometer bias b_a with a component b_h perpendicular to f tilts the level by
  atan(b_h / |f + b_parallel|) ~ b_h / g about the horizontal axis perpendicular to b_h, and
  turns the azimuth by ~ (b_E / g) tan(lat) (b_E its east component);
- a gyro bias with a component b_E along east (perpendicular to f and w_IE) turns the azimuth by
  atan(b_E / (omega_E cos lat + b_N)) ~ b_E / (omega_E cos lat); the components along the up and
  north only change the vector's magnitude and vertical part, which TRIAD discards;
- white noise of VRW N_a (m/s/sqrt(s)) and ARW N_g (rad/sqrt(s)) averaged over T gives level
  errors of N_a / (g sqrt(T)) and an azimuth error of N_g / (omega_E cos lat sqrt(T)) per axis.

Deviation: the paper does not say which vector-matching algorithm, nor how the measurements are
averaged; this is TRIAD on the means of the increments over the averaging time, with the
specific force as the primary vector.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lvnav.frames import LaunchFrame, rotation_vector_from_quat, rotmat_to_quat
from lvnav.navigation.onboard_model import OnboardModel


@dataclass(frozen=True)
class Alignment:
    """The result of a pad alignment.

    Fields:
        t_s: end of the averaging, s from lift-off: the instant the attitude is valid.
        R_LB: attitude in the launch frame L at t_s (3, 3), B to L.
        q_LB: the same, scalar-first quaternion (4,).
        R_LtB: attitude in the Earth-carried pad frame Lt (3, 3): constant while at rest.
    """

    t_s: float
    R_LB: np.ndarray
    q_LB: np.ndarray
    R_LtB: np.ndarray


def _unit(a):
    return a / np.linalg.norm(a)


def triad(r1_A, r2_A, r1_B, r2_B, min_sin_angle: float = 1e-6):
    """``R_AB`` (3, 3) from two non-collinear vectors known in A and measured in B (TRIAD).

    The triads (r1, r1 x r2, r1 x (r1 x r2)) normalized are built in both frames and
    R_AB = M_A M_B^T. r1 is matched exactly, r2 only through its part perpendicular to r1.
    Raises ValueError when the angle between r1 and r2 (in either frame) has a sine below
    ``min_sin_angle`` (on the pad: at the poles, where Earth rate and gravity are collinear).
    """

    def basis(r1, r2):
        r1 = np.asarray(r1, dtype=float)
        r2 = np.asarray(r2, dtype=float)
        c = np.cross(r1, r2)
        if np.linalg.norm(c) < min_sin_angle * np.linalg.norm(r1) * np.linalg.norm(r2):
            raise ValueError("the two vectors of the alignment are (nearly) collinear")
        t1 = _unit(r1)
        t2 = _unit(c)
        return np.column_stack([t1, t2, np.cross(t1, t2)])

    return basis(r1_A, r2_A) @ basis(r1_B, r2_B).T


def mean_rates_from_increments(dv_B, dtheta_B, period_s: float):
    """Mean specific force (m/s^2) and rate (rad/s) in B of n IMU samples (n, 3) each.

    The increments are integrated in the moving body axes; at rest on the pad the body turns
    with the Earth, and f_B, w_B are constant in B, so sum / (n period) is their exact mean.
    """
    dv = np.asarray(dv_B, dtype=float).reshape(-1, 3)
    dth = np.asarray(dtheta_B, dtype=float).reshape(-1, 3)
    T = dv.shape[0] * period_s
    return dv.sum(axis=0) / T, dth.sum(axis=0) / T


def align_by_vector_matching(f_B_mean, w_B_mean, lat_rad, lon_rad, azimuth_rad, *,
                             h_m: float = 0.0, t_s: float = 0.0, n_zonal: int = 2,
                             min_sin_angle: float = 1e-6) -> Alignment:
    """The attitude in L from the averaged specific force and rate measured on the pad (TRIAD).

    Args:
        f_B_mean: mean specific force over the averaging time, m/s^2 (3,), in B.
        w_B_mean: mean angular rate over the averaging time, rad/s (3,), in B.
        lat_rad, lon_rad, h_m: the pad's geodetic latitude, longitude (rad) and height (m).
        azimuth_rad: the launch azimuth (from north towards east), rad: L's X axis.
        t_s: end of the averaging, s from lift-off (<= 0 on the pad); the attitude returned is
            valid at t_s in the launch frame L frozen at lift-off.
        n_zonal: the onboard gravity model of the reference plumb line (2: J2).
        min_sin_angle: see :func:`triad`.

    Returns:
        :class:`Alignment`. The vehicle is assumed at rest relative to the Earth during the
        averaging (no sway, no wind): its attitude in the pad frame Lt is then constant, and
        R_LB(t_s) = R_L_Lt(t_s) R_LtB.
    """
    frame = LaunchFrame.from_site(lat_rad, lon_rad, h_m, azimuth_rad, 0.0)  # S0 cancels
    onboard = OnboardModel(frame, n_zonal=n_zonal)
    f_Lt, w_Lt = onboard.reference_vectors_Lt()
    R_LtB = triad(f_Lt, w_Lt, f_B_mean, w_B_mean, min_sin_angle)
    R_LB = onboard.R_L_Lt(t_s) @ R_LtB
    for a in (R_LB, R_LtB):
        a.setflags(write=False)
    q = rotmat_to_quat(R_LB)
    q.setflags(write=False)
    return Alignment(float(t_s), R_LB, q, R_LtB)


def attitude_error_L(R_LB_estimate, R_LB_true):
    """The small-angle attitude error, rad (3,): rotation vector of R_est R_true^T, in L.

    Components about X_L, Y_L (up: the azimuth error) and Z_L; the level error is
    hypot(e[0], e[2]). A positive e[1] turns the estimated body from north towards west.
    """
    dR = np.asarray(R_LB_estimate, dtype=float) @ np.asarray(R_LB_true, dtype=float).T
    return rotation_vector_from_quat(rotmat_to_quat(dR))
