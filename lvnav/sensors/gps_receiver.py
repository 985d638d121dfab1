"""The GPS receiver: code pseudoranges and pseudorange rates of the tracked satellites."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from lvnav import messages as msg
from lvnav.earth import OMEGA_E_RAD_S
from lvnav.frames import LaunchFrame, R_z, quat_to_rotmat
from lvnav.sensors.gps.receiver_model import (
    RECEIVER_STATE_SIZE,
    ReceiverConfig,
    ReceiverModel,
)

_TS = msg.TRUTH_STATE


def earth_fixed_state(frame, t_s, truth):
    """(p_E m, v_E m/s relative to E, R_EB) of the vehicle from a ``TRUTH_STATE`` vector.

    Args:
        frame: a ``LaunchFrame`` or a callable t_s -> sidereal angle S (rad), R_EI = R_z(S).
        t_s: time from lift-off, s.
        truth: the plant's ``TRUTH_STATE`` (p_IB_I, v_IB_I, q_IB ...).
    """
    x = np.asarray(truth, dtype=float)
    p_I = x[_TS.p_IB_I]
    v_I = x[_TS.v_IB_I]
    q = x[_TS.q_IB]
    R_IB = quat_to_rotmat(q / np.linalg.norm(q))
    if isinstance(frame, LaunchFrame):
        R_EI = frame.R_EI(t_s)
    else:
        R_EI = R_z(float(frame(t_s)))
    w = OMEGA_E_RAD_S
    v_rel = np.array([v_I[0] + w * p_I[1], v_I[1] - w * p_I[0], v_I[2]])
    return R_EI @ p_I, R_EI @ v_rel, R_EI @ R_IB


class GpsReceiver(LeafSystem):
    """A multichannel L1 C/A GPS receiver on the vehicle: pseudoranges and pseudorange rates.

    .. pydrake_system::

        name: GpsReceiver
        input_ports:
        - truth_state
        - satellites
        output_ports:
        - observables

    Ports (contracts in :mod:`lvnav.messages`):
        truth_state: ``TRUTH_STATE`` of the plant: p_IB_I (m), v_IB_I (m/s) in I, q_IB (B to
            I); the antenna is at the vehicle's reference point and its boresight fixed in B.
        satellites: ``GpsSatellites`` of the ``GpsConstellation`` (E frame), read at each
            epoch, with its ``evaluate`` for the transmit times.
        observables: abstract ``GpsObservables`` of the last epoch (``GPS_OBSERVABLES_NONE``
            before the first): per tracked satellite, in PRN order, the PRN, pseudorange (m),
            pseudorange rate (m/s), the broadcast satellite position (m, in E at the transmit
            time) and velocity (m/s), clock offset (s) and rate (s/s) at the transmit time,
            C/N0 (dB-Hz) and the tracking loops' noise sigmas; the epoch is the true GPS time
            of reception. It is the abstract state (``DeclareStateOutputPort``): no direct
            feedthrough.

    Model: :class:`lvnav.sensors.gps.receiver_model.ReceiverModel` (its module docstring has
    the measurement equations: light time and Sagnac, receiver clock of Allan parameters h0,
    h-2, satellite clock, Klobuchar ionosphere scaled by a Chapman layer with the height,
    Saastamoinen troposphere vanishing with altitude, elevation-dependent Gauss-Markov
    multipath fading above the pad, DLL and FLL thermal noise from C/N0) and the visibility
    and channel rules of :mod:`lvnav.sensors.gps.visibility` (Earth and grazing-height
    clearance, antenna mask in the antenna frame through the vehicle's attitude, elevation mask
    near the ground, N channels, the tracked satellites keep their channels).

    Update type: a periodic *unrestricted* update at ``offset_s + k period_s`` (1 Hz default,
    0.1 s for the 10 Hz option), so a navigator with a discrete update at the same instants
    reads this instant's fresh epoch (DESIGN section 10), as with ``StrapdownImu``.

    State: discrete (``RECEIVER_STATE_SIZE``: time of the last epoch, epoch count, clock bias
    and drift, 32 multipath states and 32 tracked flags by PRN slot) and abstract (the
    observables).

    Randomness: the run's draws (the clock at switch-on, the ionospheric and tropospheric model
    errors, the multipath states, a noise seed) at construction from ``rng``; epoch k's noise
    from ``default_rng(SeedSequence([noise_seed, k]))`` (``ReceiverModel``), so a run is a pure
    function of its seed.

    Assumptions and limitations: no lever arm (the antenna at the vehicle's reference point);
    one antenna; acquisition is instantaneous (a satellite becomes tracked at the first epoch
    it is trackable) and a loss of lock lasts one epoch; no receiver dynamics stress, cycle
    slips or loss of lock from high acceleration; the thermal noise is white from epoch to
    epoch (at 10 Hz the loops' correlation, about 1 / (4 B_L), is neglected); the epoch is
    the true time of reception (the clock bias enters the pseudoranges, not the time tag), and
    the broadcast satellite states are given at the true transmit time; single frequency,
    code only (no carrier phase).

    Paper: Introduction, problem 6 (a multichannel GPS receiver model, pseudorange and
    pseudovelocity, multipath) and Conclusion 1.5 (code measurements with zenith errors, clock
    drift and receiver noise); Table 1 (the channels of the small receivers).
    """

    def __init__(self, config: ReceiverConfig, frame: LaunchFrame | Callable[[float], float],
                 rng: np.random.Generator, period_s: float = 1.0, offset_s: float = 0.0,
                 pad_height_m: float | None = None):
        """
        Args:
            config: the receiver.
            frame: the launch frame (I to E at t through its sidereal angle) or a callable
                t_s -> sidereal angle S (rad).
            rng: this receiver's generator (``lvnav.rng.element_rng(seed, "gps_receiver")``).
            period_s: the epoch period, s (1.0 default; 0.1 for 10 Hz).
            offset_s: the first epoch, s from lift-off.
            pad_height_m: the pad's ellipsoidal height (m), above which multipath fades;
                default the launch frame's h_m (0 with a callable).
        """
        super().__init__()
        if not period_s > 0.0:
            raise ValueError(f"period_s must be > 0, got {period_s}")
        if pad_height_m is None:
            pad_height_m = frame.h_m if isinstance(frame, LaunchFrame) else 0.0
        self._frame = frame
        self._model = ReceiverModel(config, rng, pad_height_m)
        self._period_s = float(period_s)
        self._offset_s = float(offset_s)
        self._truth = self.DeclareVectorInputPort("truth_state", _TS.size)
        self._sats = self.DeclareAbstractInputPort(
            "satellites", AbstractValue.Make(msg.GPS_SATELLITES_NONE))
        self._x = self.DeclareDiscreteState(self._model.initial_state())
        self._obs = self.DeclareAbstractState(AbstractValue.Make(msg.GPS_OBSERVABLES_NONE))
        self.DeclareStateOutputPort("observables", self._obs)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, offset_s, self._update)

    @property
    def model(self) -> ReceiverModel:
        """The measurement model with this run's draws."""
        return self._model

    @property
    def period_s(self) -> float:
        return self._period_s

    @property
    def offset_s(self) -> float:
        return self._offset_s

    def state_vector(self, context) -> np.ndarray:
        """This receiver's discrete state in ``context`` (a copy)."""
        return np.array(context.get_discrete_state(self._x).get_value())

    def _update(self, context, state):
        t = context.get_time()
        x = context.get_discrete_state(self._x).get_value()
        if np.isfinite(x[0]) and t <= x[0]:
            return  # this epoch is already measured
        sats = self._sats.Eval(context)
        p_E, v_E, R_EB = earth_fixed_state(self._frame, t, self._truth.Eval(context))
        obs, x_new, _ = self._model.epoch(x, t, p_E, v_E, R_EB, sats)
        state.get_mutable_discrete_state(self._x).SetFromVector(x_new)
        state.get_mutable_abstract_state(self._obs).set_value(obs)


__all__ = ["RECEIVER_STATE_SIZE", "GpsReceiver", "earth_fixed_state"]
