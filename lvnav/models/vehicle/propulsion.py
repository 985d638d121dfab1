"""Propulsion: the thrust of a solid motor against burn time, and of the liquid upper stage.

Plain functions and small immutable objects, evaluated in the plant's per-step hot path with
``bisect`` and float arithmetic (DESIGN section 11).

Model (paper, Conclusion 1.1 "thrust errors"):
- A solid motor delivers the tabulated vacuum thrust ``F_vac(tau)`` against the time ``tau``
  since ignition, less the exit-pressure loss ``p_atm * A_exit``.
- Its mass flow is ``F_vac / c_eff``, with the effective exhaust velocity
  ``c_eff = integral(F_vac dt) / m_propellant`` that makes the table burn exactly the loaded
  propellant (the scenario validation checks ``c_eff`` against ``g0 * Isp_vac``).
- A thrust-magnitude error ``dF`` (relative) is a hotter or colder grain: thrust is scaled by
  ``1 + dF`` and the burn shortened by the same factor, ``F'(tau) = (1 + dF) F((1 + dF) tau)``,
  so the total impulse, the propellant and ``c_eff`` are unchanged and burnout moves.
- A specific-impulse error ``dI`` (relative) is excess or missing impulse: the thrust is scaled
  by ``1 + dI`` at the same mass flow, so ``c_eff`` and the total impulse scale by ``1 + dI``.
- A liquid stage delivers a constant vacuum thrust while its engine command is on and it has
  propellant left; its mass flow is ``F_vac / (g0 Isp_vac)``.
"""

from dataclasses import dataclass

from lvnav.earth import G0_M_S2
from lvnav.tables import interp


def table_impulse(times_s, thrust_N) -> float:
    """Total impulse (N s) of a piecewise-linear thrust table."""
    return sum(
        0.5 * (thrust_N[k] + thrust_N[k + 1]) * (times_s[k + 1] - times_s[k])
        for k in range(len(times_s) - 1)
    )


@dataclass(frozen=True)
class SolidMotor:
    """A solid motor's vacuum thrust table (this run's, thrust error applied)."""

    times_s: tuple[float, ...]  # since ignition
    vacuum_thrust_N: tuple[float, ...]
    exhaust_velocity_m_s: float  # c_eff
    exit_area_m2: float

    @classmethod
    def from_table(cls, times_s, vacuum_thrust_N, propellant_mass_kg: float,
                   exit_area_m2: float, thrust_error: float = 0.0,
                   isp_error: float = 0.0) -> "SolidMotor":
        """Build from the nominal table and this run's relative thrust error ``dF`` and
        specific-impulse error ``dI``."""
        k = 1.0 + thrust_error
        g = 1.0 + isp_error
        c_eff = g * table_impulse(times_s, vacuum_thrust_N) / propellant_mass_kg
        return cls(tuple(t / k for t in times_s), tuple(f * k * g for f in vacuum_thrust_N),
                   c_eff, exit_area_m2)

    @property
    def burn_time_s(self) -> float:
        """Burnout: the end of the table."""
        return self.times_s[-1]

    def vacuum_thrust(self, tau_s: float) -> float:
        """Vacuum thrust (N) at ``tau_s`` after ignition; zero outside the burn."""
        if tau_s < 0.0 or tau_s > self.times_s[-1]:
            return 0.0
        return interp(self.times_s, self.vacuum_thrust_N, tau_s)

    def mass_flow(self, tau_s: float) -> float:
        """Propellant mass flow (kg/s)."""
        return self.vacuum_thrust(tau_s) / self.exhaust_velocity_m_s

    def propellant_burnt(self, tau_s: float) -> float:
        """Propellant (kg) burnt from ignition to ``tau_s``: the table's integral, exactly."""
        ts, fs = self.times_s, self.vacuum_thrust_N
        if tau_s <= 0.0:
            return 0.0
        total = 0.0
        for k in range(len(ts) - 1):
            if tau_s <= ts[k]:
                break
            t1 = min(tau_s, ts[k + 1])
            f1 = interp(ts, fs, t1)
            total += 0.5 * (fs[k] + f1) * (t1 - ts[k])
        return total / self.exhaust_velocity_m_s


def delivered_thrust(vacuum_thrust_N: float, ambient_pressure_Pa: float,
                     exit_area_m2: float) -> float:
    """Thrust (N) less the exit-pressure loss, never negative."""
    if vacuum_thrust_N <= 0.0:
        return 0.0
    f = vacuum_thrust_N - ambient_pressure_Pa * exit_area_m2
    return f if f > 0.0 else 0.0


def liquid_mass_flow(vacuum_thrust_N: float, isp_s: float) -> float:
    """Mass flow (kg/s) of a liquid engine at ``vacuum_thrust_N``."""
    return vacuum_thrust_N / (G0_M_S2 * isp_s)
