"""The onboard model of the world that the navigation software carries (seed paper, problem 3).

The paper asks for two models of the world: the detailed environment model that drives the
truth, and a simpler *onboard* model that is part of the onboard software. This module is the
onboard one, for the navigators (SINS now, GSP later): the gravitational acceleration g(X) of
the navigation equations, computed the paper's way (section III, "Algorithm for Solving a
Navigation Task Using GSP", steps 1 and 2, which the SINS algorithm reuses):

    X_ICS  = A X_INCS                          (here p_I = p_IL_I + R_IL p_L)
    X_EGCS = B X_ICS,   B = R_z(S),  S = S0 + omega_E (t - t0)
    g_EGCS = g(X_EGCS)                         (the onboard gravity field)
    g_ICS  = B^T g_EGCS,   g_INCS = A^T g_ICS  (the paper prints the last one as "g_ICS = A^T
                                                g_ICS"; it is the transform back to INCS)

and the pad's own motion in the inertial L, which a navigator started before lift-off needs.

The paper's A is ``R_IL`` of :class:`lvnav.frames.LaunchFrame`: the printed
A^T = R_y(-90 + Az) R_x(phi) R_z(lambda - 90) with Az replaced by -Az (azimuth from north towards
east), phi read as the geodetic latitude, and the sidereal angle S0 of lift-off included, so
that its ICS is the inertial I (DESIGN section 5, :func:`lvnav.frames.R_EL`).

Differences from the truth environment model (part of the navigation error the simulation
measures, DESIGN section 1):

- Gravity. The truth (``LaunchVehiclePlant``, ``scenario.environment.gravity_zonal_degree``,
  4 by default) uses the zonal field J2..J4 of :mod:`lvnav.earth`. The onboard model uses the same
  formula and the same constants (WGS-84 GM and a, EGM96 J2) but stops at J2 by default
  (``scenario.guidance.onboard_gravity_zonal_degree``). The omitted J3 and J4 terms together
  are 5e-5 m/s^2 (equator) to 1.8e-4 m/s^2 (poles) at the surface, 3e-5 to 1.3e-4 at 400 km
  and 1.6e-5 to 5.9e-5 at 1450 km (they fall as (a/r)^5 and (a/r)^6 against the J2 term's
  (a/r)^4): over a 600 s flight, of the order of ten metres of position.
  ``n_zonal`` 3 and 4 switch them on, to isolate their share of the error; 0 gives central
  gravity only.
- The frames are the truth's: the onboard model takes the same :class:`lvnav.frames.LaunchFrame`
  (pad position, azimuth, S0) and the same Earth rotation rate (``OMEGA_E_RAD_S``). Launch-site
  survey and timing errors are not modelled here; a scenario that wants them builds the onboard
  model from a perturbed LaunchFrame.
- No atmosphere and no tesseral gravity: the navigator needs neither.

Because the zonal field is axisymmetric about the pole, the EGCS step is an identity up to
rounding: ``g_I = gravitation(p_I)`` whatever S is. It is kept (``through_egcs=True``) because the
paper prescribes it and a tesseral onboard field would need it; ``through_egcs=False`` skips it.
"""

from __future__ import annotations

import numpy as np

from lvnav.earth import OMEGA_E_RAD_S, gravitation, gravitation_xyz
from lvnav.frames import LaunchFrame, R_z, rotate_z, w_IE_I


class OnboardModel:
    """Onboard gravity and frame transforms for a navigator, in the launch frame L.

    Args:
        frame: the launch frame L (pad, azimuth, sidereal angle S0 at lift-off).
        n_zonal: highest zonal degree of the onboard gravity: 2 (J2, the default), 0 (central),
            3 (J2, J3) or 4 (J2..J4, the truth's field).
        through_egcs: evaluate g(X) in EGCS as the paper does (True) or directly in ICS.

    Times are s from lift-off, positions m, accelerations m/s^2. Instances are immutable.
    """

    def __init__(self, frame: LaunchFrame, n_zonal: int = 2, through_egcs: bool = True):
        if n_zonal not in (0, 2, 3, 4):
            raise ValueError(f"n_zonal must be 0, 2, 3 or 4, got {n_zonal!r}")
        self._frame = frame
        self._n_zonal = int(n_zonal)
        self._through_egcs = bool(through_egcs)
        R = np.array(frame.R_IL, dtype=float)
        self._R = tuple(float(x) for x in R.ravel())  # R_IL row-major, for the hot path
        self._p0 = tuple(float(x) for x in frame.p_IL_I)
        self._S0 = float(frame.S0_rad)

    @property
    def frame(self) -> LaunchFrame:
        return self._frame

    @property
    def n_zonal(self) -> int:
        return self._n_zonal

    @property
    def through_egcs(self) -> bool:
        return self._through_egcs

    # -- transforms ---------------------------------------------------------------------------

    def p_I_from_L(self, p_L):
        """INCS -> ICS: p_I = p_IL_I + R_IL p_L (m), (3,) or (n, 3): the paper's X_ICS = A X."""
        return self._frame.p_I_from_L(p_L)

    def p_E_from_L(self, p_L, t_s):
        """INCS -> ICS -> EGCS at time t (s from lift-off): p_E = R_z(S(t)) p_I (m)."""
        return self._frame.p_E_from_I(self.p_I_from_L(p_L), t_s)

    def S_rad(self, t_s):
        """The sidereal angle S = S0 + omega_E t, rad."""
        return self._frame.S_rad(t_s)

    def R_L_Lt(self, t_s):
        """``R_L_Lt`` (3, 3): the pad frame Lt carried by the rotating Earth at time t, to L.

        Lt is the launch frame's triad (azimuth, up, right) fixed to the Earth at the pad; it
        coincides with L at lift-off (t = 0). ``R_L_Lt = R_LI R_IE(t) R_EL = R_EL^T R_z(-omega_E
        t) R_EL`` (S0 cancels). An attitude found on the pad in Lt at time t is
        ``R_LB = R_L_Lt(t) R_LtB`` in L.
        """
        R_EL = np.asarray(self._frame.R_EL)
        return R_EL.T @ R_z(-OMEGA_E_RAD_S * float(t_s)) @ R_EL

    # -- gravity --------------------------------------------------------------------------

    def gravity_I(self, p_I):
        """Onboard gravitational acceleration (m/s^2, in I) at ``p_I`` (m, (3,) or (n, 3))."""
        return gravitation(p_I, self._n_zonal)

    def gravity_E(self, p_E):
        """Onboard gravitational acceleration (m/s^2, in E) at ``p_E`` (m, (3,) or (n, 3))."""
        return gravitation(p_E, self._n_zonal)

    def gravity_L(self, p_L, t_s):
        """The paper's g(X) in INCS (m/s^2) at ``p_L`` (m, (3,)) and time t (s from lift-off).

        INCS -> ICS -> EGCS, the field in EGCS, then EGCS -> ICS -> INCS (see the module
        docstring); plain float arithmetic, for the navigator's per-step hot path.
        """
        gx, gy, gz = self.gravity_L_xyz(float(p_L[0]), float(p_L[1]), float(p_L[2]), t_s)
        return np.array([gx, gy, gz])

    def gravity_L_xyz(self, x, y, z, t_s):
        """``gravity_L`` on floats: (gx, gy, gz), m/s^2 in L, of (x, y, z), m in L."""
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._R
        # INCS -> ICS (the paper's A).
        xi = self._p0[0] + r00 * x + r01 * y + r02 * z
        yi = self._p0[1] + r10 * x + r11 * y + r12 * z
        zi = self._p0[2] + r20 * x + r21 * y + r22 * z
        if self._through_egcs:
            # ICS -> EGCS (the paper's B = R_z(S)), the field, and back (B^T).
            S = self._S0 + OMEGA_E_RAD_S * t_s
            ge = gravitation_xyz(*rotate_z(S, (xi, yi, zi)), self._n_zonal)
            gx_, gy_, gz_ = rotate_z(-S, ge)
        else:
            gx_, gy_, gz_ = gravitation_xyz(xi, yi, zi, self._n_zonal)
        # ICS -> INCS (the paper's A^T).
        return (r00 * gx_ + r10 * gy_ + r20 * gz_,
                r01 * gx_ + r11 * gy_ + r21 * gz_,
                r02 * gx_ + r12 * gy_ + r22 * gz_)

    # -- the pad ------------------------------------------------------------------------

    def pad_state_L(self, t_s):
        """(p_L, v_L) of a point at rest on the pad (L's origin) at time t, m and m/s in L.

        The pad turns with the Earth: p_I = R_IE(t) p_EL_E, v_I = w_IE x p_I. At t = 0 the
        position is zero and the velocity is the Earth's rotation at the pad (465 m/s cos lat).
        """
        p_I = self._frame.p_I_from_E(self._frame.p_EL_E, t_s)
        v_I = np.cross(w_IE_I, p_I)
        return self._frame.p_L_from_I(p_I), self._frame.v_L_from_I(v_I)

    def pad_vertical_aiding(self, p_L, v_L, t_s):
        """Replace the vertical components of (p_L, v_L) by the pad's at time t (on the pad).

        The known pad altitude aids the vertical channel before lift-off: along the pad's up
        (Y of the Earth-carried pad frame Lt, in L at time t) position and velocity are the
        pad's, the horizontal components are left free (the Schuler loop stays unaided).
        Without this a free inertial vertical channel diverges with the time constant
        sqrt(r / 2 g) = 9.5 min, which a long pad hold would make visible. Returns new arrays.
        """
        p_pad, v_pad = self.pad_state_L(t_s)
        up = self.R_L_Lt(t_s)[:, 1]
        p = np.asarray(p_L, dtype=float)
        v = np.asarray(v_L, dtype=float)
        return (p - up * float(up @ (p - p_pad)), v - up * float(up @ (v - v_pad)))

    def specific_force_at_rest_E(self, p_E):
        """What an accelerometer at rest on the Earth senses, in E (m/s^2): -(g + centrifugal).

        f = -(g(p_E) - w_IE x (w_IE x p_E)): points up along the onboard model's plumb line.
        """
        p = np.asarray(p_E, dtype=float)
        g = self.gravity_E(p)
        w2 = OMEGA_E_RAD_S * OMEGA_E_RAD_S
        g[..., 0] += w2 * p[..., 0]
        g[..., 1] += w2 * p[..., 1]
        return -g

    def reference_vectors_Lt(self):
        """The alignment's two reference vectors at the pad, in the pad frame Lt (= L at t=0).

        Returns (f_Lt, w_Lt): the specific force at rest (m/s^2, the plumb-line up of the
        onboard gravity plus the centrifugal term) and the Earth's rate w_IE (rad/s).
        """
        R_LE = np.asarray(self._frame.R_EL).T
        f_Lt = R_LE @ self.specific_force_at_rest_E(self._frame.p_EL_E)
        w_Lt = R_LE @ w_IE_I
        return f_Lt, w_Lt
