"""The TVC actuator: nozzle servo dynamics with rate and angle limits (pitch and yaw)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydrake.systems.framework import LeafSystem

from lvnav import messages as msg


@dataclass(frozen=True)
class ActuatorLimits:
    """One stage's nozzle actuator, active from ``start_s`` (its stage's separation below)."""

    start_s: float
    max_deflection_rad: float
    max_rate_rad_s: float


def servo_step(delta: float, command: float, dt: float, time_constant_s: float,
               max_deflection: float, max_rate: float) -> tuple[float, bool]:
    """One sample of a first-order servo with rate and angle limits.

    The unconstrained response over ``dt`` is exact for the first-order lag
    ``d(delta)/dt = (command - delta) / tau``; the step is then clipped to ``max_rate * dt``
    and the angle to ``max_deflection``.

    Returns:
        (new deflection, True if a limit was active in this sample).
    """
    return _servo(delta, command, 1.0 - math.exp(-dt / time_constant_s), max_rate * dt,
                  max_deflection)


def _servo(delta: float, command: float, gain: float, max_step: float,
           max_deflection: float) -> tuple[float, bool]:
    """``servo_step`` with its per-sample constants ``1 - exp(-dt / tau)`` and
    ``max_rate * dt`` given (the actuator computes them once)."""
    target = delta + (command - delta) * gain
    step = target - delta
    limited = False
    if abs(step) > max_step:
        step = math.copysign(max_step, step)
        limited = True
    new = delta + step
    if abs(new) >= max_deflection:
        new = math.copysign(max_deflection, new)
        limited = True
    return new, limited


class TvcActuator(LeafSystem):
    """The nozzle actuators of the burning solid stage, as the hardware would respond.

    .. pydrake_system::

        name: TvcActuator
        input_ports:
        - tvc_command
        output_ports:
        - tvc_deflection
        - tvc_at_limit

    Ports:
        tvc_command: ``TVC_DEFLECTION`` layout: commanded (pitch, yaw) deflection, rad.
        tvc_deflection: ``TVC_DEFLECTION``: the actual nozzle deflection, rad (to the plant).
        tvc_at_limit: (pitch, yaw) 1 when that axis was rate- or angle-limited in the last
            sample, else 0 (for the flight extremes).

    Model: per axis a first-order servo (time constant ``time_constant_s``) sampled at the
    actuator's rate, with the slew-rate and angle limits of the stage flying (scenario
    ``max_deflection_deg``, ``max_deflection_rate_deg_s``). Each stage has its own nozzle: at a
    separation the new stage's nozzle starts centred. Discrete (the plant is the only continuous
    system); its state is its output, so it breaks the autopilot -> plant feedthrough.

    Assumptions: no backlash, no hinge-moment load, identical axes, no cross-coupling.
    """

    def __init__(self, limits: list[ActuatorLimits], period_s: float,
                 time_constant_s: float = 0.03, start_time_s: float = 0.0):
        super().__init__()
        self._limits = sorted(limits, key=lambda a: a.start_s)
        self._dt = period_s
        self._tau = time_constant_s
        self._gain = 1.0 - math.exp(-period_s / time_constant_s)
        # per stage: (max_rate dt, max_deflection, whether the limits are flagged)
        self._servo = [(lim.max_rate_rad_s * period_s, lim.max_deflection_rad,
                        lim.max_deflection_rad > 0.0) for lim in self._limits]
        self._cmd = self.DeclareVectorInputPort("tvc_command", msg.TVC_DEFLECTION.size)
        self._defl = self.DeclareDiscreteState(2)
        self._flags = self.DeclareDiscreteState(2)
        self._stage = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("tvc_deflection", self._defl)
        self.DeclareStateOutputPort("tvc_at_limit", self._flags)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, start_time_s, self._update)

    def _active(self, t: float) -> int:
        k = 0
        for i, lim in enumerate(self._limits):
            if t >= lim.start_s:
                k = i
        return k

    def _update(self, context, state):
        t = context.get_time()
        k = self._active(t)
        if k != context.get_discrete_state(self._stage).get_value()[0]:
            d0 = d1 = 0.0  # a new stage's nozzle, centred
            state.set_value(self._stage, (float(k),))
        else:
            d0, d1 = context.get_discrete_state(self._defl).get_value().tolist()
        max_step, max_deflection, flagged = self._servo[k]
        c0, c1 = self._cmd.Eval(context).tolist()
        d0, limited0 = _servo(d0, c0, self._gain, max_step, max_deflection)
        d1, limited1 = _servo(d1, c1, self._gain, max_step, max_deflection)
        state.set_value(self._defl, (d0, d1))
        state.set_value(self._flags, (1.0 if limited0 and flagged else 0.0,
                                      1.0 if limited1 and flagged else 0.0))
