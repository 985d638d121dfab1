"""The GPS receiver's solution in the launch frame L, as the navigation solution's port type.

The receiver navigates in E (ECEF); the onboard navigators, guidance and the navigation-error
monitor work in the inertial launch frame L. :func:`gps_solution_in_L` converts one solution
(position, velocity and their covariance); :class:`GpsSolutionInL` is the diagram's adapter,
which the integration schemes will also read.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from lvnav import messages as msg
from lvnav.frames import LaunchFrame, R_z, w_IE_I

GPS_STATUS = msg.VectorLayout(
    "GpsStatus",
    [
        ("t", 1, "s"),  # time of validity of the solution (nan before the first)
        ("n_satellites", 1, "1"),  # satellites the solution used
        ("pdop", 1, "1"),
        ("valid", 1, "1"),
        ("n_excluded", 1, "1"),  # satellites the receiver's gate or fault exclusion left out
        ("alarms", 1, "1"),  # its filter's health alarms active (filter_health.ALARMS bits)
    ],
)
"""The receiver's solution status, for logs: the `GpsSolutionInL` `gps_status` port."""


def gps_solution_in_L(solution: msg.GpsSolution, frame: LaunchFrame) -> msg.NavSolution:
    """A ``GpsSolution`` (E) as a ``NavSolution`` (L): p_L, inertial v_L and their covariance.

    p_I = R_IE(t) p_E, v_I = R_IE(t) v_E + w_IE x p_I (the receiver's velocity is relative to
    E), then L; the 6x6 covariance of (p, v) is rotated with the same matrices, the Earth-rate
    term's contribution to the velocity covariance (w x dp) included. No attitude: q_LB is the
    identity and w_IB_B zero (a GPS solution does not give them).
    """
    t = solution.t_s
    R_IE = R_z(-frame.S_rad(t))  # = R_z(S).T, row-major
    p_I = R_IE @ solution.p_E
    v_I = R_IE @ solution.v_E + np.cross(w_IE_I, p_I)
    R_LI = np.asarray(frame.R_IL).T
    W = np.array([[0.0, -w_IE_I[2], w_IE_I[1]], [w_IE_I[2], 0.0, -w_IE_I[0]],
                  [-w_IE_I[1], w_IE_I[0], 0.0]])
    A = R_LI @ R_IE
    J = np.zeros((6, 6))
    J[0:3, 0:3] = A
    J[3:6, 0:3] = R_LI @ W @ R_IE
    J[3:6, 3:6] = A
    cov = J @ np.asarray(solution.covariance)[0:6, 0:6] @ J.T
    return msg.NavSolution.make(t, frame.p_L_from_I(p_I), frame.v_L_from_I(v_I),
                                [1.0, 0.0, 0.0, 0.0], np.zeros(3), valid=solution.valid,
                                source=solution.source, covariance=0.5 * (cov + cov.T))


class GpsSolutionInL(LeafSystem):
    """The receiver's solution converted to the launch frame L, and its status for the logs.

    .. pydrake_system::

        name: GpsSolutionInL
        input_ports:
        - gps_solution
        output_ports:
        - nav_solution
        - gps_status

    Ports:
        gps_solution: the ``GpsNavigator``'s ``GpsSolution`` (E).
        nav_solution: ``NavSolution`` in L (:func:`gps_solution_in_L`), valid at the solution's
            time; ``valid`` False before the first fix.
        gps_status: ``GPS_STATUS`` (time, satellites used, PDOP, valid, satellites excluded,
            the health alarms).

    Both outputs are direct feedthrough of the input; the input is computed from the
    navigator's state, so nothing loops.
    """

    def __init__(self, frame: LaunchFrame):
        super().__init__()
        self._frame = frame
        self._in = self.DeclareAbstractInputPort("gps_solution",
                                                 AbstractValue.Make(msg.GPS_SOLUTION_INVALID))
        self.DeclareAbstractOutputPort(
            "nav_solution", lambda: AbstractValue.Make(msg.NAV_INVALID), self._calc_nav,
            prerequisites_of_calc={self._in.ticket()})
        self.DeclareVectorOutputPort("gps_status", GPS_STATUS.size, self._calc_status,
                                     prerequisites_of_calc={self._in.ticket()})

    def _calc_nav(self, context, output):
        sol = self._in.Eval(context)
        if not sol.valid:
            output.set_value(msg.NAV_INVALID)
            return
        output.set_value(gps_solution_in_L(sol, self._frame))

    def _calc_status(self, context, output):
        sol = self._in.Eval(context)
        output.SetFromVector([sol.t_s, float(sol.n_satellites), sol.pdop,
                              1.0 if sol.valid else 0.0, float(sol.n_excluded),
                              float(sol.alarms)])
