"""Terminal steering of the upper solid stages: a linear-tangent law re-solved by prediction.

The paper's "terminal algorithm, that provides accuracy of the 3rd stage launching to the
calculated point of separation of the 4th stage": from the navigation state at each major cycle,
the onboard software predicts the rest of the powered flight (the remaining 2nd-stage burn, the
coast, the 3rd-stage burn, with the nominal thrust and mass histories and the onboard gravity
model) under the steering law

    u = cos(psi) (cos(theta) x + sin(theta) y) + sin(psi) z,
    tan(theta) = A + B tau,   psi = C + D tau,   tau = t - t_ref,

in an inertially fixed frame (x downrange, y up at the reference point, z the target plane's
normal), and corrects (A, B, C, D) by a Newton step so that the predicted burnout meets the four
terminal conditions: radius, flight-path angle, and zero position and velocity out of the target
plane. The linear-tangent form is the optimal thrust direction in a uniform field.

Energy management: solid motors cannot be shut down, so the burnout speed is not targeted; it is
what the propellant gives along the steered path. The terminal point is chosen (in the scenario)
so that the nominal burnout speed lies below what the target orbit needs, and the 4th stage's
first burn, computed from the navigation solution at separation, supplies the difference. A
stage with excess or missing impulse shows up as a faster or slower burnout, absorbed there.

One Newton step costs one prediction of the trial parameter sets (the nominal and four
perturbed ones), in plain floats (:func:`predict`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lvnav.earth import (
    A_M,
    GM_M3_S2,
    J2,
    J3,
    J4,
    _legendre,  # gravitation's own polynomials: the same bits
)


@dataclass(frozen=True)
class TerminalTarget:
    """Burnout conditions of the last solid stage, in I."""

    radius_m: float
    flight_path_angle_rad: float
    plane_normal_I: np.ndarray  # unit normal of the target orbit plane (angular momentum)


@dataclass(frozen=True)
class SteeringFrame:
    """The inertially fixed frame of the linear-tangent law, and its time origin.

    x is downrange, y up at the reference point, z the target plane's normal (the orbit's
    angular momentum): with these meanings the triad is left-handed (x = z cross y); only the
    axes are used, never a cross product of them.
    """

    x_I: np.ndarray
    y_I: np.ndarray
    z_I: np.ndarray
    t_ref_s: float

    @classmethod
    def at(cls, p_I: np.ndarray, plane_normal_I: np.ndarray, t_ref_s: float) -> SteeringFrame:
        z = plane_normal_I / np.linalg.norm(plane_normal_I)
        y = p_I - (p_I @ z) * z
        y = y / np.linalg.norm(y)
        x = np.cross(z, y)  # downrange for a prograde orbit
        return cls(x, y, z, t_ref_s)


def thrust_direction(params: np.ndarray, frame: SteeringFrame, t_s: float) -> np.ndarray:
    """Unit thrust direction(s) in I for parameter rows (A, B, C, D); shape (n, 3)."""
    params = np.atleast_2d(params)
    tau = t_s - frame.t_ref_s
    theta = np.arctan(params[:, 0] + params[:, 1] * tau)
    psi = params[:, 2] + params[:, 3] * tau
    cp = np.cos(psi)
    return ((cp * np.cos(theta))[:, None] * frame.x_I + (cp * np.sin(theta))[:, None] * frame.y_I
            + np.sin(psi)[:, None] * frame.z_I)


def thrust_direction_xyz(params, frame: SteeringFrame, t_s: float) -> tuple[float, float, float]:
    """``thrust_direction`` of one parameter row (A, B, C, D) on floats (the per-cycle path)."""
    a, b, c, d = params
    tau = t_s - frame.t_ref_s
    theta = math.atan(a + b * tau)
    psi = c + d * tau
    cp = math.cos(psi)
    cpc, cps, sp = cp * math.cos(theta), cp * math.sin(theta), math.sin(psi)
    x, y, z = frame.x_I.tolist(), frame.y_I.tolist(), frame.z_I.tolist()
    return (cpc * x[0] + cps * y[0] + sp * z[0], cpc * x[1] + cps * y[1] + sp * z[1],
            cpc * x[2] + cps * y[2] + sp * z[2])


def params_from_direction(u_I: np.ndarray, frame: SteeringFrame) -> np.ndarray:
    """Parameters (A, 0, C, 0) that point along ``u_I`` now."""
    ux, uy, uz = u_I @ frame.x_I, u_I @ frame.y_I, u_I @ frame.z_I
    return np.array([uy / max(ux, 1e-3), 0.0, np.arcsin(np.clip(uz, -1.0, 1.0)), 0.0])


def _thrust_vectors(params: np.ndarray, frame: SteeringFrame, times: np.ndarray,
                    accelerations: np.ndarray) -> list[list[tuple[float, float, float]]]:
    """``accelerations[i] * thrust_direction(params, frame, times[i])`` for every time at
    once: per time, per parameter row, (x, y, z) in I as floats.

    The same elementwise numpy arithmetic as :func:`thrust_direction` (which gives the same
    bits at any array length), on a (times, rows) grid instead of one time per call.
    """
    tau = (times - frame.t_ref_s)[:, None]
    theta = np.arctan(params[:, 0] + params[:, 1] * tau)
    psi = params[:, 2] + params[:, 3] * tau
    cp = np.cos(psi)
    cpc, cps, sp = cp * np.cos(theta), cp * np.sin(theta), np.sin(psi)
    a = np.asarray(accelerations, dtype=float)[:, None]
    x, y, z = frame.x_I, frame.y_I, frame.z_I
    ux = a * (cpc * x[0] + cps * y[0] + sp * z[0])
    uy = a * (cpc * x[1] + cps * y[1] + sp * z[1])
    uz = a * (cpc * x[2] + cps * y[2] + sp * z[2])
    return [list(zip(*row, strict=True))
            for row in zip(ux.tolist(), uy.tolist(), uz.tolist(), strict=True)]


def gravitation_kernel(n_zonal: int, *, array_power: bool = True):
    """``lvnav.earth.gravitation`` of one point on floats: ``(x, y, z) -> (gx, gy, gz)``.

    The operations of the numpy form in its order, so the bits are the same: the sums
    ``0.0 + ...`` of its series and ``(a/r)**n`` as numpy takes it. numpy squares an array for
    ``**2`` but calls ``pow`` on a scalar: ``array_power`` True mirrors the form on (n, 3)
    arrays (the batched prediction), False on one (3,) point. Not ``earth.gravitation_xyz``,
    which groups the series differently (a few last bits).
    """
    terms = [(n, (J2, J3, J4)[n - 2]) for n in range(2, n_zonal + 1)]
    if n_zonal == 2 and array_power:  # the prediction's usual field, written out

        def gravity_j2(x, y, z):
            r = math.sqrt(x * x + y * y + z * z)
            u = z / r
            ar = A_M / r
            k = J2 * (ar * ar)
            s_r = 0.0 + k * (3 * (1.5 * u * u - 0.5) + u * (3.0 * u))
            s_z = 0.0 + k * (3.0 * u)
            gm_r2 = GM_M3_S2 / (r * r)
            radial = gm_r2 * (s_r - 1.0) / r
            return x * radial, y * radial, z * radial - gm_r2 * s_z

        return gravity_j2

    def gravity(x, y, z):
        r = math.sqrt(x * x + y * y + z * z)
        u = z / r
        s_r = 0.0
        s_z = 0.0
        for n, jn in terms:
            pn, dpn = _legendre(n, u)
            ar = A_M / r
            k = jn * (ar * ar if n == 2 and array_power else ar**n)
            s_r = s_r + k * ((n + 1) * pn + u * dpn)
            s_z = s_z + k * dpn
        gm_r2 = GM_M3_S2 / (r * r)
        radial = gm_r2 * (s_r - 1.0) / r
        return x * radial, y * radial, z * radial - gm_r2 * s_z

    return gravity


def predict(p_I, v_I, t0_s: float, tf_s: float, params: np.ndarray, frame: SteeringFrame,
            thrust_acceleration, n_zonal: int = 2, step_s: float = 2.0):
    """Integrate the powered flight from (p_I, v_I) at t0 to tf under each parameter row.

    Classical RK4 on a fixed step (at most ``step_s``, the span split evenly), gravity of the
    onboard zonal model (``n_zonal``) plus the nominal thrust acceleration along the steering
    law. The thrust vectors of all stage times are computed first, in one numpy pass (they do
    not depend on the state); the integration then runs in plain floats, one trajectory after
    the other: the per-step numpy calls on five 3-vectors cost far more than the arithmetic.
    The operations and their order are those of the batched numpy integration it replaced,
    so the results are the same to the bit.

    Args:
        thrust_acceleration: vectorised ``f(t_array) -> (F/m)`` nominal thrust acceleration, m/s^2.

    Returns:
        (p_f, v_f), each (n, 3), in I.
    """
    params = np.atleast_2d(np.asarray(params, dtype=float))
    n = params.shape[0]
    span = tf_s - t0_s
    if span <= 0.0:
        return (np.tile(np.asarray(p_I, float), (n, 1)),
                np.tile(np.asarray(v_I, float), (n, 1)))
    steps = max(1, int(np.ceil(span / step_s)))
    h = span / steps
    times = t0_s + h * np.arange(steps + 1)
    starts = times[:-1]
    mids = starts + 0.5 * h
    # thrust vectors at each step's start (k1), middle (k2, k3) and end (k4); the end's time
    # is t + h as the step computes it, with the acceleration of the next node
    a_nodes = np.asarray(thrust_acceleration(times), dtype=float)
    f1 = _thrust_vectors(params, frame, starts, a_nodes[:-1])
    f2 = _thrust_vectors(params, frame, mids, thrust_acceleration(mids))
    f4 = _thrust_vectors(params, frame, starts + h, a_nodes[1:])
    gravity = gravitation_kernel(n_zonal)
    half, sixth = 0.5 * h, h / 6.0
    p0 = tuple(float(c) for c in np.asarray(p_I, float))
    v0 = tuple(float(c) for c in np.asarray(v_I, float))
    p_out, v_out = [], []
    for j in range(n):
        px, py, pz = p0
        vx, vy, vz = v0
        for k in range(steps):
            a = f1[k][j]
            g = gravity(px, py, pz)
            k1vx, k1vy, k1vz = g[0] + a[0], g[1] + a[1], g[2] + a[2]
            a = f2[k][j]
            g = gravity(px + half * vx, py + half * vy, pz + half * vz)
            k2vx, k2vy, k2vz = g[0] + a[0], g[1] + a[1], g[2] + a[2]
            k2px, k2py, k2pz = vx + half * k1vx, vy + half * k1vy, vz + half * k1vz
            g = gravity(px + half * k2px, py + half * k2py, pz + half * k2pz)
            k3vx, k3vy, k3vz = g[0] + a[0], g[1] + a[1], g[2] + a[2]
            k3px, k3py, k3pz = vx + half * k2vx, vy + half * k2vy, vz + half * k2vz
            a = f4[k][j]
            g = gravity(px + h * k3px, py + h * k3py, pz + h * k3pz)
            k4vx, k4vy, k4vz = g[0] + a[0], g[1] + a[1], g[2] + a[2]
            k4px, k4py, k4pz = vx + h * k3vx, vy + h * k3vy, vz + h * k3vz
            px = px + sixth * (vx + 2.0 * k2px + 2.0 * k3px + k4px)
            py = py + sixth * (vy + 2.0 * k2py + 2.0 * k3py + k4py)
            pz = pz + sixth * (vz + 2.0 * k2pz + 2.0 * k3pz + k4pz)
            vx = vx + sixth * (k1vx + 2.0 * k2vx + 2.0 * k3vx + k4vx)
            vy = vy + sixth * (k1vy + 2.0 * k2vy + 2.0 * k3vy + k4vy)
            vz = vz + sixth * (k1vz + 2.0 * k2vz + 2.0 * k3vz + k4vz)
        p_out.append((px, py, pz))
        v_out.append((vx, vy, vz))
    return np.array(p_out), np.array(v_out)


_SCALE = np.array([1000.0, 1e-3, 1000.0, 1.0])  # m, rad, m, m/s


def terminal_residuals(p_f: np.ndarray, v_f: np.ndarray, target: TerminalTarget) -> np.ndarray:
    """(radius error, flight-path-angle error, out-of-plane position, out-of-plane velocity),
    scaled by 1 km, 1 mrad, 1 km, 1 m/s; shape (n, 4)."""
    r = np.linalg.norm(p_f, axis=1)
    gamma = np.arcsin(np.sum(p_f * v_f, axis=1) / (r * np.linalg.norm(v_f, axis=1)))
    nrm = target.plane_normal_I
    res = np.stack([r - target.radius_m, gamma - target.flight_path_angle_rad, p_f @ nrm,
                    v_f @ nrm], axis=1)
    return res / _SCALE


_FD_STEP = np.array([1e-4, 1e-6, 1e-5, 1e-7])  # forward-difference steps of (A, B, C, D)


def newton_step(p_I, v_I, t0_s, tf_s, params, frame, target, thrust_acceleration,
                max_step=(0.5, 0.02, 0.05, 0.002),
                jacobian: np.ndarray | None = None) -> tuple[np.ndarray, float, np.ndarray]:
    """One damped Newton correction of (A, B, C, D).

    With ``jacobian`` None the Jacobian of the scaled residuals is a forward difference at
    ``params`` (the nominal and four perturbed predictions). With a Jacobian given (one an
    earlier step returned) only the nominal trajectory is predicted and that Jacobian is used:
    a chord step, one prediction in place of five.

    Returns the corrected parameters, the norm of the scaled residual before the step and the
    Jacobian used.
    """
    d = _FD_STEP
    trial = np.vstack([params, params + np.diag(d)]) if jacobian is None else params
    p_f, v_f = predict(p_I, v_I, t0_s, tf_s, trial, frame, thrust_acceleration)
    res = terminal_residuals(p_f, v_f, target)
    r0 = res[0]
    J = (res[1:] - r0).T / d if jacobian is None else jacobian
    try:
        delta = np.linalg.lstsq(J, -r0, rcond=1e-10)[0]
    except np.linalg.LinAlgError:
        return params, float(np.linalg.norm(r0)), J
    limit = np.asarray(max_step)
    scale = np.max(np.abs(delta) / limit)
    if scale > 1.0:
        delta = delta / scale
    return params + delta, float(np.linalg.norm(r0)), J


def solve(p_I, v_I, t0_s, tf_s, params, frame, target, thrust_acceleration,
          iterations: int = 12, tolerance: float = 1e-3) -> tuple[np.ndarray, float]:
    """Newton iterations until the scaled residual is below ``tolerance`` (1 m, 1 urad ...)."""
    norm = np.inf
    for _ in range(iterations):
        params, norm, _ = newton_step(p_I, v_I, t0_s, tf_s, params, frame, target,
                                      thrust_acceleration)
        if norm < tolerance:
            break
    return params, norm
