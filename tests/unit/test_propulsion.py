"""Propulsion: table interpolation, impulse, the solid motor and its thrust error, liquid flow.

References: linear interpolation and the trapezoid rule (closed forms of a piecewise-linear
table); the scaling F'(tau) = (1 + dF) F((1 + dF) tau) stated in
``lvnav.models.vehicle.propulsion``; an independent numerical integral (scipy.integrate.quad) of
the mass flow; the rocket definitions mdot = F / c and c = g0 Isp.
"""

import math

import pytest
from scipy.integrate import quad

from lvnav.earth import G0_M_S2
from lvnav.models.vehicle.propulsion import (
    SolidMotor,
    delivered_thrust,
    liquid_mass_flow,
    table_impulse,
)
from lvnav.tables import interp

XS = (0.0, 1.0, 3.0, 4.0)
YS = (2.0, 6.0, -2.0, 10.0)

# a trapezoid: rise 0..10 s to 100 kN, flat to 30 s, tail-off to 40 s
TRAP_T = (0.0, 10.0, 30.0, 40.0)
TRAP_F = (0.0, 1.0e5, 1.0e5, 0.0)
TRAP_IMPULSE = 0.5 * 10.0 * 1.0e5 + 20.0 * 1.0e5 + 0.5 * 10.0 * 1.0e5  # 3.0e6 N s


def _solid_stages(scenario):
    return [st for st in scenario.vehicle.stages if st.kind == "solid"]


def _motor(st, thrust_error=0.0):
    return SolidMotor.from_table(st.thrust_time_s, st.vacuum_thrust_N, st.propellant_mass_kg,
                                 st.nozzle_exit_area_m2, thrust_error)


# -- interp ------------------------------------------------------------------------------------


def test_interp_at_nodes():
    """Reference: a table interpolant returns the tabulated value at each node."""
    for x, y in zip(XS, YS, strict=True):
        assert interp(XS, YS, x) == y


def test_interp_between_nodes():
    """Reference: hand computation of the linear interpolant on each segment."""
    assert interp(XS, YS, 0.25) == pytest.approx(2.0 + 0.25 * 4.0)  # 3.0
    assert interp(XS, YS, 2.0) == pytest.approx(2.0)  # midway 6 -> -2
    assert interp(XS, YS, 2.5) == pytest.approx(6.0 - 8.0 * 0.75)  # 0.0
    assert interp(XS, YS, 3.75) == pytest.approx(-2.0 + 12.0 * 0.75)  # 7.0


def test_interp_clamped_beyond_ends():
    """Reference: the documented behaviour, constant (end value) beyond the table."""
    assert interp(XS, YS, -5.0) == 2.0
    assert interp(XS, YS, -1e-12) == 2.0
    assert interp(XS, YS, 4.0 + 1e-12) == 10.0
    assert interp(XS, YS, 1e9) == 10.0


# -- table_impulse -----------------------------------------------------------------------------


def test_table_impulse_triangle():
    """Reference: area of a triangle, base * height / 2 = 6 s * 10 N / 2 = 30 N s."""
    assert table_impulse((0.0, 2.0, 6.0), (0.0, 10.0, 0.0)) == pytest.approx(30.0)


def test_table_impulse_trapezoid():
    """Reference: area of a trapezoid, (a + b) / 2 * h = (40 + 20) / 2 * 1e5 = 3e6 N s."""
    assert table_impulse(TRAP_T, TRAP_F) == pytest.approx(TRAP_IMPULSE)
    assert TRAP_IMPULSE == pytest.approx(0.5 * (40.0 + 20.0) * 1.0e5)


# -- SolidMotor.from_table ---------------------------------------------------------------------


def test_effective_exhaust_velocity_is_impulse_over_propellant():
    """Reference: definition c_eff = I_total / m_p = 3e6 N s / 1000 kg = 3000 m/s."""
    m = SolidMotor.from_table(TRAP_T, TRAP_F, 1000.0, 0.5)
    assert m.exhaust_velocity_m_s == pytest.approx(3000.0)
    assert m.exit_area_m2 == 0.5
    assert m.times_s == TRAP_T
    assert m.vacuum_thrust_N == TRAP_F
    assert m.burn_time_s == 40.0


@pytest.mark.parametrize("dF", [-0.03, 0.01, 0.05])
def test_thrust_error_scales_time_and_thrust(dF):
    """Reference: F'(tau) = (1 + dF) F((1 + dF) tau), module docstring; hand scaling."""
    k = 1.0 + dF
    nominal = SolidMotor.from_table(TRAP_T, TRAP_F, 1000.0, 0.5)
    m = SolidMotor.from_table(TRAP_T, TRAP_F, 1000.0, 0.5, thrust_error=dF)
    assert m.times_s == pytest.approx([t / k for t in TRAP_T], rel=1e-15)
    assert m.vacuum_thrust_N == pytest.approx([f * k for f in TRAP_F], rel=1e-15)
    assert m.burn_time_s == pytest.approx(40.0 / k, rel=1e-15)
    assert table_impulse(m.times_s, m.vacuum_thrust_N) == pytest.approx(TRAP_IMPULSE, rel=1e-12)
    assert m.exhaust_velocity_m_s == pytest.approx(nominal.exhaust_velocity_m_s, rel=1e-15)
    for tau in (0.3, 5.0, 12.0, 25.0, 36.0):
        assert m.vacuum_thrust(tau) == pytest.approx(k * nominal.vacuum_thrust(k * tau),
                                                     rel=1e-12)


def test_vv01_thrust_error_keeps_impulse(vv01):
    """Reference: the impulse of (1 + dF) F((1 + dF) tau) equals that of F (substitution)."""
    for st in _solid_stages(vv01):
        nominal = _motor(st)
        hot = _motor(st, 0.02)
        assert hot.burn_time_s == pytest.approx(st.thrust_time_s[-1] / 1.02, rel=1e-15)
        assert table_impulse(hot.times_s, hot.vacuum_thrust_N) == pytest.approx(
            table_impulse(st.thrust_time_s, st.vacuum_thrust_N), rel=1e-12)
        assert hot.exhaust_velocity_m_s == nominal.exhaust_velocity_m_s


# -- propellant burnt --------------------------------------------------------------------------


@pytest.mark.parametrize("dF", [0.0, -0.02, 0.03])
def test_propellant_burnt_at_burnout_is_loaded_propellant(vv01, dF):
    """Reference: c_eff is defined so the whole table burns exactly m_p (module docstring)."""
    for st in _solid_stages(vv01):
        m = _motor(st, dF)
        assert m.propellant_burnt(m.burn_time_s) == pytest.approx(st.propellant_mass_kg,
                                                                  rel=1e-9)
        assert m.propellant_burnt(m.burn_time_s + 50.0) == pytest.approx(
            st.propellant_mass_kg, rel=1e-9)
        assert m.propellant_burnt(0.0) == 0.0
        assert m.propellant_burnt(-1.0) == 0.0


@pytest.mark.parametrize("dF", [0.0, 0.015])
def test_propellant_burnt_equals_integral_of_mass_flow(vv01, dF):
    """Reference: an independent integral, scipy.integrate.quad of mass_flow over [0, tau] with
    break points at the table nodes."""
    for st in _solid_stages(vv01):
        m = _motor(st, dF)
        T = m.burn_time_s
        for frac in (0.003, 0.1, 0.37, 0.5, 0.81, 0.999):
            tau = frac * T
            pts = [t for t in m.times_s if 0.0 < t < tau]
            ref, _ = quad(m.mass_flow, 0.0, tau, points=pts or None, limit=200,
                          epsabs=1e-9, epsrel=1e-12)
            assert m.propellant_burnt(tau) == pytest.approx(ref, rel=1e-9)


def test_propellant_burnt_trapezoid_closed_form():
    """Reference: hand integral of the trapezoid: during the rise m(tau) = F_max tau^2 /
    (2 t_r c), during the flat part m = F_max (t_r / 2 + (tau - t_r)) / c."""
    c = 3000.0
    m = SolidMotor.from_table(TRAP_T, TRAP_F, 1000.0, 0.5)
    assert m.propellant_burnt(4.0) == pytest.approx(1.0e5 * 16.0 / (2 * 10.0 * c))
    assert m.propellant_burnt(20.0) == pytest.approx(1.0e5 * (5.0 + 10.0) / c)
    assert m.propellant_burnt(35.0) == pytest.approx(1000.0 - 1.0e5 * 5.0 * 0.5 * 0.5 / c)


# -- thrust ------------------------------------------------------------------------------------


def test_vacuum_thrust_zero_outside_burn(vv01):
    """Reference: module docstring, no thrust before ignition or after burnout."""
    for st in _solid_stages(vv01):
        m = _motor(st, 0.01)
        assert m.vacuum_thrust(-1e-9) == 0.0
        assert m.vacuum_thrust(-10.0) == 0.0
        assert m.vacuum_thrust(m.burn_time_s + 1e-9) == 0.0
        assert m.vacuum_thrust(m.burn_time_s + 100.0) == 0.0
        assert m.mass_flow(m.burn_time_s + 1.0) == 0.0
        assert m.vacuum_thrust(0.0) == pytest.approx(1.01 * st.vacuum_thrust_N[0])
        assert m.vacuum_thrust(0.5 * m.burn_time_s) > 0.0


def test_mass_flow_is_thrust_over_c_eff():
    """Reference: mdot = F / c_eff; at 20 s on the trapezoid 1e5 N / 3000 m/s."""
    m = SolidMotor.from_table(TRAP_T, TRAP_F, 1000.0, 0.5)
    assert m.mass_flow(20.0) == pytest.approx(1.0e5 / 3000.0)
    assert m.mass_flow(5.0) == pytest.approx(0.5e5 / 3000.0)


def test_delivered_thrust_subtracts_exit_pressure_loss():
    """Reference: F = F_vac - p_a A_e; 1e6 N - 101325 Pa * 2 m^2 = 797350 N."""
    assert delivered_thrust(1.0e6, 101325.0, 2.0) == pytest.approx(797350.0)
    assert delivered_thrust(1.0e6, 0.0, 2.0) == 1.0e6


def test_delivered_thrust_never_negative():
    """Reference: documented clamp, the exit-pressure loss cannot make thrust negative."""
    assert delivered_thrust(1.0e5, 101325.0, 2.0) == 0.0  # loss 202650 N > 1e5 N
    assert delivered_thrust(0.0, 101325.0, 2.0) == 0.0
    assert delivered_thrust(-5.0, 0.0, 2.0) == 0.0
    assert delivered_thrust(0.0, 0.0, 0.0) == 0.0


def test_liquid_mass_flow():
    """Reference: mdot = F / (g0 Isp); AVUM 2450 N at 315 s gives 0.7931 kg/s."""
    assert liquid_mass_flow(2450.0, 315.0) == pytest.approx(2450.0 / (9.80665 * 315.0),
                                                            rel=1e-15)
    assert liquid_mass_flow(2450.0, 315.0) == pytest.approx(0.79311, rel=1e-4)
    assert liquid_mass_flow(0.0, 315.0) == 0.0


# -- VV01 ---------------------------------------------------------------------------------------


def test_vv01_solid_stages_c_eff_matches_isp(vv01):
    """Reference: ESA vacuum Isp (scenario file): c_eff / g0 within 3 % of vacuum_isp_s."""
    stages = _solid_stages(vv01)
    assert [st.name for st in stages] == ["P80", "Z23", "Z9"]
    for st in stages:
        isp = _motor(st).exhaust_velocity_m_s / G0_M_S2
        assert math.isclose(isp, st.vacuum_isp_s, rel_tol=0.03), st.name
