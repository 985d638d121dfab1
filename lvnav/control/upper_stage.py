"""The 4th stage's injection plan: computed once from the navigation state at the 3rd stage's
terminal point, then flown open-loop (paper, Introduction; DESIGN section 5).

As VV01 flew it: a first burn soon after separation raises the apoapsis to the target radius, the
stack coasts to the apoapsis, and a second burn centred on it circularises. Each burn is a
finite burn at the engine's constant thrust, along a direction held fixed in inertial space:

- burn 1 along the velocity at its start, turned out of plane by a yaw angle psi1;
- burn 2 along the local horizontal at the predicted apoapsis, turned out of plane by psi2.

The yaws correct the plane left by the ascent (both burns lie near a node for the missions
here, where a plane change is cheap); the least-squares Newton step spreads it between them.
The unknowns (burn durations, yaws, burn 2's timing) are solved by Newton iterations on a
prediction with the onboard gravity model (central + J2) so that the final orbit has the target
perigee and apogee radii and inclination. No navigation data is used after the plan is made.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lvnav.analysis.orbit import apsis_radii
from lvnav.earth import GM_M3_S2, gravitation


@dataclass(frozen=True)
class Burn:
    start_s: float
    duration_s: float
    direction_I: np.ndarray  # unit thrust direction, held fixed during the burn

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s


@dataclass(frozen=True)
class InjectionPlan:
    """The burns, and what the onboard prediction expects them to give."""

    burns: tuple[Burn, ...]
    predicted_perigee_radius_m: float
    predicted_apogee_radius_m: float
    predicted_inclination_rad: float
    converged: bool
    iterations: int
    propellant_needed_kg: float = 0.0
    propellant_available_kg: float = 0.0

    @property
    def feasible(self) -> bool:
        """Converged, and within the stage's propellant."""
        return self.converged and self.propellant_needed_kg <= self.propellant_available_kg


@dataclass(frozen=True)
class UpperStage:
    """The onboard model of the liquid stage: thrust, mass flow, mass at the plan's start."""

    thrust_N: float
    mass_flow_kg_s: float
    mass_kg: float
    propellant_kg: float


def _dynamics(n_zonal):
    def f(t, y, thrust_dir, upper, burn_start):
        p, v, m = y[0:3], y[3:6], y[6]
        a = gravitation(p, n_zonal)
        dm = 0.0
        if thrust_dir is not None:
            a = a + (upper.thrust_N / m) * thrust_dir
            dm = -upper.mass_flow_kg_s
        return np.concatenate([v, a, [dm]])

    return f


def _propagate(y, t0, t1, thrust_dir, upper, n_zonal, events=None):
    from scipy.integrate import solve_ivp  # deferred: used at burnout; ~1 s to import

    if t1 <= t0:
        return y, None
    sol = solve_ivp(_dynamics(n_zonal), (t0, t1), y, method="DOP853", rtol=1e-10, atol=1e-6,
                    args=(thrust_dir, upper, t0), events=events)
    return sol.y[:, -1], sol


def _apoapsis(y, t0, upper, n_zonal, horizon_s=8000.0):
    """Time and state of the next apoapsis (radial velocity falling through zero)."""

    def radial(t, yy, *args):
        return yy[0:3] @ yy[3:6]

    radial.terminal = True
    radial.direction = -1.0
    if y[0:3] @ y[3:6] <= 0.0:  # already past apoapsis: take the next one
        y, _ = _propagate(y, t0, t0 + 10.0, None, upper, n_zonal)
        t0 += 10.0
    y_end, sol = _propagate(y, t0, t0 + horizon_s, None, upper, n_zonal, events=radial)
    if sol is not None and sol.t_events[0].size:
        return float(sol.t_events[0][0]), sol.y_events[0][0]
    return t0 + horizon_s, y_end


def _elements(p, v):
    """(perigee radius, apogee radius, inclination) of the osculating orbit."""
    rp, ra = apsis_radii(p, v)
    h = np.cross(p, v)
    return rp, ra, math.acos(float(np.clip(h[2] / np.linalg.norm(h), -1.0, 1.0)))


def _circular_residual(p, v, a_target, i_target):
    """(a - a_T) in km, the eccentricity vector's two in-plane components in 1e-4, and
    (i - i_T) in 1e-4 rad: smooth at e = 0, unlike the apsis radii."""
    r = np.linalg.norm(p)
    h = np.cross(p, v)
    h_hat = h / np.linalg.norm(h)
    e_vec = ((v @ v - GM_M3_S2 / r) * p - (p @ v) * v) / GM_M3_S2
    a = 1.0 / (2.0 / r - (v @ v) / GM_M3_S2)
    node = np.cross([0.0, 0.0, 1.0], h_hat)
    node = node / np.linalg.norm(node) if np.linalg.norm(node) > 1e-9 else np.array([1.0, 0, 0])
    q = np.cross(h_hat, node)
    inc = math.acos(float(np.clip(h_hat[2], -1.0, 1.0)))
    return np.array([(a - a_target) / 1e3, (e_vec @ node) / 1e-4, (e_vec @ q) / 1e-4,
                     (inc - i_target) / 1e-4])


def _fly(x, p0, v0, t_burn1, upper, n_zonal, retro=False):
    """The plan for unknowns x = (burn-1 duration, psi1, burn-2 duration, burn-2 shift from
    centring on the apoapsis, psi2) and its final state; ``retro`` turns burn 1 against the
    velocity (for a burnout with too much energy)."""
    t_b1, psi1, t_b2, shift, psi2 = (float(c) for c in x)
    y = np.concatenate([p0, v0, [upper.mass_kg]])
    h_hat = np.cross(p0, v0)
    h_hat /= np.linalg.norm(h_hat)
    v_hat = v0 / np.linalg.norm(v0)
    if retro:
        v_hat = -v_hat
    d1 = math.cos(psi1) * v_hat + math.sin(psi1) * h_hat
    y, _ = _propagate(y, t_burn1, t_burn1 + t_b1, d1, upper, n_zonal)
    t = t_burn1 + t_b1
    t_apo, y_apo = _apoapsis(y, t, upper, n_zonal)
    p_a, v_a = y_apo[0:3], y_apo[3:6]
    h2 = np.cross(p_a, v_a)
    h2 /= np.linalg.norm(h2)
    d2 = np.cross(h2, p_a)
    d2 = math.cos(psi2) * d2 / np.linalg.norm(d2) + math.sin(psi2) * h2
    start2 = max(t, t_apo - 0.5 * t_b2 + shift)
    y, _ = _propagate(y, t, start2, None, upper, n_zonal)
    y, _ = _propagate(y, start2, start2 + t_b2, d2, upper, n_zonal)
    burns = (Burn(t_burn1, t_b1, d1), Burn(start2, t_b2, d2))
    return burns, y


def plan_injection(p_I, v_I, t_s: float, t_burn1_s: float, upper: UpperStage,
                   target_perigee_radius_m: float, target_apogee_radius_m: float,
                   target_inclination_rad: float, n_zonal: int = 2,
                   iterations: int = 20) -> InjectionPlan:
    """Solve the two-burn injection from the state (p_I, v_I) at ``t_s``.

    A circular target is solved for (a, e_vector, i) with four unknowns, burn 2's timing among
    them; an elliptical one for (r_p, r_a, i) with burn 2 centred on the apoapsis.

    Args:
        t_burn1_s: ignition of burn 1 (the stage's ignition delay after separation, or later if
            the stack needs longer to turn to the burn's attitude).
    """
    y, _ = _propagate(np.concatenate([p_I, v_I, [upper.mass_kg]]), t_s, t_burn1_s, None, upper,
                      n_zonal)
    p0, v0 = y[0:3], y[3:6]
    # first guess from impulsive two-body estimates
    gm = GM_M3_S2
    r0 = np.linalg.norm(p0)
    a_t = 0.5 * (r0 + target_apogee_radius_m)
    v_need = math.sqrt(gm * (2.0 / r0 - 1.0 / a_t))
    retro = v_need < np.linalg.norm(v0)  # too much energy already: burn 1 brakes
    dv1 = max(abs(v_need - np.linalg.norm(v0)), 5.0)
    v_apo = math.sqrt(gm * (2.0 / target_apogee_radius_m - 1.0 / a_t))
    v_circ = math.sqrt(gm / target_apogee_radius_m)
    accel = upper.thrust_N / upper.mass_kg
    x = np.array([dv1 / accel, 0.0, max(v_circ - v_apo, 5.0) / accel, 0.0, 0.0])
    circular = abs(target_apogee_radius_m - target_perigee_radius_m) < 1e3
    a_target = 0.5 * (target_apogee_radius_m + target_perigee_radius_m)
    unknowns = [0, 1, 2, 3, 4] if circular else [0, 1, 2, 4]

    def residual(xx):
        _, yf = _fly(xx, p0, v0, t_burn1_s, upper, n_zonal, retro)
        if circular:
            return _circular_residual(yf[0:3], yf[3:6], a_target, target_inclination_rad)
        rp, ra, inc = _elements(yf[0:3], yf[3:6])
        return np.array([(rp - target_perigee_radius_m) / 1e3,
                         (ra - target_apogee_radius_m) / 1e3,
                         (inc - target_inclination_rad) / 1e-4])

    converged = False
    used = 0
    step_d = np.array([0.05, 1e-4, 0.05, 0.5, 1e-4])
    limit = np.array([60.0, 0.3, 60.0, 60.0, 0.3])
    for used in range(1, iterations + 1):  # noqa: B007 (the count is reported)
        res = residual(x)
        if np.max(np.abs(res)) < 0.05:  # 50 m, 5e-6 in e, 5e-6 rad
            converged = True
            break
        J = np.empty((len(res), len(unknowns)))
        for col, j in enumerate(unknowns):
            xj = x.copy()
            xj[j] += step_d[j]
            J[:, col] = (residual(xj) - res) / step_d[j]
        # least squares, minimum norm in the scaled unknowns (the yaws share the plane change)
        scale = limit[unknowns]
        step = np.linalg.lstsq(J * scale, -res, rcond=1e-12)[0] * scale
        s = np.max(np.abs(step) / scale)
        if s > 1.0:
            step /= s
        x[unknowns] += step
        x[0] = max(x[0], 1.0)
        x[2] = max(x[2], 1.0)
    burns, yf = _fly(x, p0, v0, t_burn1_s, upper, n_zonal, retro)
    rp, ra, inc = _elements(yf[0:3], yf[3:6])
    needed = sum(b.duration_s for b in burns) * upper.mass_flow_kg_s
    return InjectionPlan(burns, rp, ra, inc, converged, used, needed, upper.propellant_kg)
