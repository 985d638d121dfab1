"""The truth plant's model terms: thrust, aerodynamics and the rigid-body equations.

Plain functions of floats and tuples, no Drake, composed by
:class:`lvnav.vehicle.plant.LaunchVehiclePlant` at every derivative evaluation (so they are
written out in float arithmetic, DESIGN section 11). Each is tested against its closed form in
``tests/unit/test_plant_dynamics.py``.

Conventions: I is the Earth-centred inertial frame, B the body (X towards the nose); ``R_IB``
is passed row-major as the 9-tuple ``(r00, r01, ..., r22)``; body stations are metres aft of
the nose along -X_B, so a lever arm's X component is ``station_of_cg - station_of_point``
(positive when the point is aft of the centre of mass). Forces in N, moments in N m.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from lvnav.earth import OMEGA_E_RAD_S
from lvnav.models.vehicle.aerodynamics import AeroModel
from lvnav.models.vehicle.propulsion import SolidMotor, delivered_thrust, liquid_mass_flow

Vector3 = tuple[float, float, float]
Rotation = tuple[float, float, float, float, float, float, float, float, float]


# -- attitude --------------------------------------------------------------------------------


def body_rotation(q0: float, q1: float, q2: float, q3: float):
    """The normalised quaternion ``q_IB`` and its rotation ``R_IB`` (B -> I), row-major.

    Returns:
        ``((q0, q1, q2, q3), (r00, r01, ..., r22))``.
    """
    n = 1.0 / math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    q0, q1, q2, q3 = q0 * n, q1 * n, q2 * n, q3 * n
    return (q0, q1, q2, q3), (
        q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3,
        2.0 * (q1 * q2 - q0 * q3),
        2.0 * (q1 * q3 + q0 * q2),
        2.0 * (q1 * q2 + q0 * q3),
        q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3,
        2.0 * (q2 * q3 - q0 * q1),
        2.0 * (q1 * q3 - q0 * q2),
        2.0 * (q2 * q3 + q0 * q1),
        q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3,
    )


def quat_rate(q0, q1, q2, q3, wx, wy, wz) -> list[float]:
    """dq/dt = 1/2 q (x) (0, w_B) for q = q_IB (the paper's [E'] / E* kinematics, DESIGN §5)."""
    return [
        0.5 * (-q1 * wx - q2 * wy - q3 * wz),
        0.5 * (q0 * wx + q2 * wz - q3 * wy),
        0.5 * (q0 * wy + q3 * wx - q1 * wz),
        0.5 * (q0 * wz + q1 * wy - q2 * wx),
    ]


def earth_rate_B(R_IB: Rotation) -> Vector3:
    """Earth's rotation rate ``w_IE`` (along Z_I) expressed in B: ``R_BI (0, 0, omega_E)``."""
    wE = OMEGA_E_RAD_S
    return R_IB[6] * wE, R_IB[7] * wE, R_IB[8] * wE


def pad_motion(R_IB: Rotation, v_IB_I: Vector3, g_I: Vector3):
    """The vehicle clamped to the rotating Earth on the pad (``v = w_IE x p``).

    Returns:
        ``(w_IB_B, a_I, f_I, f_B)``: the body rate (Earth's rate), the acceleration
        ``w_IE x v`` in I, and the specific force ``a - g`` in I and in B.
    """
    wE = OMEGA_E_RAD_S
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R_IB
    vx, vy, _ = v_IB_I
    ax, ay, az = -wE * vy, wE * vx, 0.0
    fI = (ax - g_I[0], ay - g_I[1], az - g_I[2])
    f_B = (r00 * fI[0] + r10 * fI[1] + r20 * fI[2],
           r01 * fI[0] + r11 * fI[1] + r21 * fI[2],
           r02 * fI[0] + r12 * fI[1] + r22 * fI[2])
    return earth_rate_B(R_IB), (ax, ay, az), fI, f_B


# -- rigid-body equations --------------------------------------------------------------------


def translational_acceleration(g_I: Vector3, R_IB: Rotation, force_B: Vector3, mass_kg: float):
    """Newton's law in I: ``dv/dt = g + R_IB F_B / m``.

    Returns:
        ``(f_B, f_I, a_I)``: the specific force ``F_B / m`` in B and in I, and ``dv/dt``.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R_IB
    inv_m = 1.0 / mass_kg
    fx, fy, fz = force_B[0] * inv_m, force_B[1] * inv_m, force_B[2] * inv_m
    fIx = r00 * fx + r01 * fy + r02 * fz
    fIy = r10 * fx + r11 * fy + r12 * fz
    fIz = r20 * fx + r21 * fy + r22 * fz
    return (fx, fy, fz), (fIx, fIy, fIz), (g_I[0] + fIx, g_I[1] + fIy, g_I[2] + fIz)


def euler_rates_axisymmetric(moment_B: Vector3, w_IB_B: Vector3, ixx: float,
                             iyy: float) -> list[float]:
    """Euler's equation ``J dw/dt = M - w x J w`` for ``J = diag(Ixx, Iyy, Iyy)`` (kg m^2).

    The jet-damping and dJ/dt terms of a variable-mass body are neglected (the plant's
    docstring).
    """
    mx, my, mz = moment_B
    wx, wy, wz = w_IB_B
    izz = iyy
    return [
        (mx - (wy * izz * wz - wz * iyy * wy)) / ixx,
        (my - (wz * ixx * wx - wx * izz * wz)) / iyy,
        (mz - (wx * iyy * wy - wy * ixx * wx)) / izz,
    ]


# -- thrust ----------------------------------------------------------------------------------


def solid_thrust(motor: SolidMotor, burn_time_s: float, pressure_Pa: float):
    """A solid motor's delivered thrust (N) and mass flow (kg/s), ``burn_time_s`` after ignition
    in ambient ``pressure_Pa``; ``(0, 0)`` outside the burn."""
    f_vac = motor.vacuum_thrust(burn_time_s)
    if f_vac > 0.0:
        return delivered_thrust(f_vac, pressure_Pa, motor.exit_area_m2), (
            f_vac / motor.exhaust_velocity_m_s)
    return 0.0, 0.0


def liquid_thrust(throttle: float, vacuum_thrust_N: float, isp_s: float):
    """The liquid engine's thrust (N) and mass flow (kg/s) at ``throttle`` (clipped to 1; off
    at 0 or below)."""
    if throttle > 0.0:
        throttle = min(throttle, 1.0)
        f_vac = throttle * vacuum_thrust_N
        return f_vac, liquid_mass_flow(f_vac, isp_s)
    return 0.0, 0.0


def thrust_force_moment_B(thrust_N: float, deflection_rad: tuple[float, float],
                          misalignment_rad: tuple[float, float], cg_station_m: float,
                          cg_offset_m: tuple[float, float], pivot_station_m: float,
                          pivot_offset_m: tuple[float, float]):
    """Force and moment about the centre of mass of the thrust along the nozzle axis.

    The nozzle axis is turned from X_B by the angle ``a_p`` (pitch: deflection plus
    misalignment, about Z_B) and ``a_y`` (yaw, about Y_B):
    ``F_B = T (cos a_p cos a_y, -sin a_p cos a_y, sin a_y)``. It acts at the pivot, at
    ``pivot_station_m`` and laterally offset by ``pivot_offset_m`` (Y_B, Z_B; the thrust-line
    error); the centre of mass is at ``cg_station_m``, offset by ``cg_offset_m`` (the assembly
    error). With the pivot aft of the centre of mass, a positive pitch deflection gives a
    moment about +Z_B and a positive yaw deflection about +Y_B.

    Returns:
        ``(F_B, M_B)``.
    """
    ap, ay_ = deflection_rad[0] + misalignment_rad[0], deflection_rad[1] + misalignment_rad[1]
    cb = math.cos(ay_)
    fbx = thrust_N * math.cos(ap) * cb
    fby = -thrust_N * math.sin(ap) * cb
    fbz = thrust_N * math.sin(ay_)
    rx = cg_station_m - pivot_station_m
    ry = pivot_offset_m[0] - cg_offset_m[0]
    rz = pivot_offset_m[1] - cg_offset_m[1]
    return (fbx, fby, fbz), (ry * fbz - rz * fby, rz * fbx - rx * fbz, rx * fby - ry * fbx)


# -- aerodynamics ----------------------------------------------------------------------------


class AirState(NamedTuple):
    """The air at the vehicle: ambient pressure (Pa), dispersed density (kg/m^3), speed of
    sound (m/s) and wind (east, north, up; m/s)."""

    pressure_Pa: float
    density_kg_m3: float
    sound_speed_m_s: float
    wind_enu_m_s: Vector3


VACUUM = AirState(0.0, 0.0, 0.0, (0.0, 0.0, 0.0))
"""The air above the aerodynamic ceiling: none."""


def air_at(height_m: float, t_s: float, atmosphere, density, wind,
           ceiling_m: float) -> AirState | None:
    """The air at geodetic ``height_m`` and time ``t_s``, or None at or above ``ceiling_m``.

    Args:
        atmosphere: the truth's table (``at(h) -> (T, p, rho, a)``).
        density: the run's density dispersion (``factor(h)``), or None for the table's density.
        wind: the run's wind (``wind_enu(h, t)``).
    """
    if not height_m < ceiling_m:
        return None
    _, pressure, rho, sound = atmosphere.at(height_m)
    if density is not None:
        rho *= density.factor(height_m)
    return AirState(pressure, rho, sound, wind.wind_enu(height_m, t_s))


def air_velocity_B(p_IB_I: Vector3, v_IB_I: Vector3, R_IB: Rotation, wind_enu: Vector3,
                   lat_rad: float, lon_I_rad: float):
    """The velocity relative to the air, ``R_BI (v - w_IE x p - wind_I)``, and its magnitude.

    The rotating atmosphere moves with the Earth; the wind (local east, north, up at the
    geodetic latitude and the inertial longitude ``lon_I_rad``) adds to it. A zero wind skips
    the rotation of the wind into I (``lat_rad`` and ``lon_I_rad`` are then not read).

    Returns:
        ``((u, v, w), airspeed)``: the air-relative velocity in B (m/s) and its norm.
    """
    wE = OMEGA_E_RAD_S
    px, py, _ = p_IB_I
    vx, vy, vz = v_IB_I
    ux, uy, uz = vx + wE * py, vy - wE * px, vz
    we, wn, wu = wind_enu
    if we != 0.0 or wn != 0.0 or wu != 0.0:
        sl, cl = math.sin(lat_rad), math.cos(lat_rad)
        so, co = math.sin(lon_I_rad), math.cos(lon_I_rad)
        ux -= -so * we - sl * co * wn + cl * co * wu
        uy -= co * we - sl * so * wn + cl * so * wu
        uz -= cl * wn + sl * wu
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R_IB
    ub = r00 * ux + r10 * uy + r20 * uz
    vb = r01 * ux + r11 * uy + r21 * uz
    wb = r02 * ux + r12 * uy + r22 * uz
    return (ub, vb, wb), math.sqrt(ub * ub + vb * vb + wb * wb)


class AeroLoads(NamedTuple):
    """The aerodynamic loads and the air data they came from.

    ``damping_moment_B`` is the pitch-damping moment, kept apart from the force's moment
    ``moment_B`` (None when the tables have no pitch damping), so that the plant adds the
    terms in a fixed order.
    """

    force_B: Vector3
    moment_B: Vector3
    damping_moment_B: Vector3 | None
    dynamic_pressure_Pa: float
    mach: float
    alpha_total_rad: float
    alpha_pitch_rad: float
    alpha_yaw_rad: float


def aerodynamic_loads(u_B: Vector3, airspeed_m_s: float, air: AirState, aero: AeroModel,
                      cg_station_m: float, cg_offset_m: tuple[float, float],
                      w_IB_B: Vector3) -> AeroLoads | None:
    """Axial and normal force at the centre of pressure, and the pitch damping.

    With the air-relative velocity ``u_B = (u, v, w)`` and ``q = rho V^2 / 2``:
    ``F_B = (-C_A q S, -C_N q S v / V_lat, -C_N q S w / V_lat)``, ``V_lat = sqrt(v^2 + w^2)``,
    acting at the centre-of-pressure station on the axis; the centre of mass is at
    ``cg_station_m``, offset laterally by ``cg_offset_m``. The damping moment is
    ``C_mq q S l^2 / (2 V) (0, w_y, w_z)``. Angles of attack: total ``atan2(V_lat, u)``,
    pitch ``atan2(-v, u)``, yaw ``atan2(w, u)``.

    Returns:
        the loads, or None when the airspeed is 1 mm/s or less (no defined direction).
    """
    if not airspeed_m_s > 1e-3:
        return None
    ub, vb, wb = u_B
    qbar = 0.5 * air.density_kg_m3 * airspeed_m_s * airspeed_m_s
    mach = airspeed_m_s / air.sound_speed_m_s
    lateral = math.sqrt(vb * vb + wb * wb)
    alpha = math.atan2(lateral, ub)
    alpha_p = math.atan2(-vb, ub)
    alpha_y = math.atan2(wb, ub)
    ca, cn, s_cp = aero.coefficients(mach, alpha)
    qs = qbar * aero.reference_area_m2
    fax = -ca * qs
    fay = faz = 0.0
    if lateral > 0.0:
        fay = -cn * qs * vb / lateral
        faz = -cn * qs * wb / lateral
    rx, ry, rz = cg_station_m - s_cp, -cg_offset_m[0], -cg_offset_m[1]
    damping = None
    if aero.pitch_damping != 0.0:
        ell = aero.reference_length_m
        c = aero.pitch_damping * qs * ell * ell / (2.0 * airspeed_m_s)
        damping = (0.0, c * w_IB_B[1], c * w_IB_B[2])
    return AeroLoads((fax, fay, faz),
                     (ry * faz - rz * fay, rz * fax - rx * faz, rx * fay - ry * fax),
                     damping, qbar, mach, alpha, alpha_p, alpha_y)
