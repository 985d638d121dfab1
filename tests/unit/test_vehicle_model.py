"""The onboard nominal vehicle model of VV01: thrust, mass, staging and aerodynamic instability
against the scenario's own tables and hand sums."""

import numpy as np
import pytest

from lvnav.control.vehicle_model import NominalVehicle


@pytest.fixture(scope="module")
def veh(vv01):
    return NominalVehicle.from_vehicle(vv01.vehicle)


def test_lift_off_mass_is_the_whole_loaded_stack(veh, vv01):
    """Hand sum of the scenario: every stage's dry + propellant mass, the payload, the fairing."""
    v = vv01.vehicle
    hand = (sum(st.dry_mass_kg + st.propellant_mass_kg for st in v.stages) + v.payload.mass_kg
            + v.fairing.mass_kg)
    assert veh.stack.full_mass(1, True) == pytest.approx(hand, rel=1e-12)
    assert veh.mass_at(0.0) == pytest.approx(hand, rel=1e-12)
    assert veh.mass_kg[0] == pytest.approx(hand, rel=1e-12)


@pytest.mark.parametrize("stage, tau", [(1, 0.0), (1, 0.25), (1, 45.0), (1, 101.2), (2, 1.7),
                                        (2, 60.0), (3, 0.5), (3, 126.0)])
def test_thrust_is_the_motor_table(veh, vv01, stage, tau):
    """Nominal thrust at ignition + tau = the scenario's table, interpolated linearly (np.interp
    on the raw YAML numbers)."""
    st = vv01.vehicle.stages[stage - 1]
    t = veh.timeline.solid_stages[stage - 1].ignition_s + tau
    expected = np.interp(tau, st.thrust_time_s, st.vacuum_thrust_N)
    assert veh.thrust_at(t) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("t", [114.0, 115.5, 210.0, 347.0, 400.0])
def test_no_thrust_outside_the_burns(veh, t):
    assert not any(st.ignition_s <= t <= st.burnout_s for st in veh.timeline.solid_stages)
    assert veh.thrust_at(t) == 0.0
    assert veh.peak_thrust(t) == 0.0


def test_mass_falls_during_each_burn_and_all_propellant_is_burnt(veh, vv01):
    """On the grid inside each burn the mass never rises and falls wherever there is thrust;
    at burnout exactly the stage's propellant is gone (c_eff = impulse / propellant)."""
    for st in veh.timeline.solid_stages:
        inside = (veh.t_s >= st.ignition_s) & (veh.t_s <= st.burnout_s)
        m = veh.mass_kg[inside]
        f = veh.thrust_N[inside]
        dm = np.diff(m)
        assert np.all(dm <= 0.0)
        assert np.all(dm[(f[:-1] > 0.0) & (f[1:] > 0.0)] < 0.0)
        fairing = st.burnout_s < veh.timeline.fairing_jettison_s
        loaded = veh.stack.full_mass(st.stage, fairing)
        burnt = vv01.vehicle.stages[st.stage - 1].propellant_mass_kg
        assert veh.mass_at(st.burnout_s) == pytest.approx(loaded - burnt, rel=1e-9)


def test_mass_drops_by_the_dry_stage_at_each_separation_and_by_the_fairing(veh, vv01):
    """Across a separation the mass falls by the spent stage's dry mass (its propellant is
    gone) to the next configuration's loaded mass; at jettison by the fairing's mass."""
    stages = vv01.vehicle.stages
    for st in veh.timeline.solid_stages:
        before, after = veh.mass_at(st.separation_s - 0.01), veh.mass_at(st.separation_s + 0.01)
        assert before - after == pytest.approx(stages[st.stage - 1].dry_mass_kg, rel=1e-9)
        fairing = st.separation_s < veh.timeline.fairing_jettison_s
        assert after == pytest.approx(veh.stack.full_mass(st.stage + 1, fairing), rel=1e-12)
    tj = veh.timeline.fairing_jettison_s
    drop = veh.mass_at(tj - 1e-6) - veh.mass_at(tj + 1e-6)
    assert drop == pytest.approx(vv01.vehicle.fairing.mass_kg, abs=0.01)  # + 2 us of burning
    assert veh.upper_stage_mass_kg == pytest.approx(
        stages[-1].dry_mass_kg + stages[-1].propellant_mass_kg + vv01.vehicle.payload.mass_kg,
        rel=1e-12)


def test_grid_arrays_agree_with_the_exact_functions(veh):
    for i in range(0, len(veh.t_s), 97):
        t = float(veh.t_s[i])
        assert veh.mass_kg[i] == pytest.approx(veh.mass_at(t), rel=1e-12)
        assert veh.thrust_N[i] == pytest.approx(veh.thrust_at(t), rel=1e-12, abs=1e-9)


def test_peak_thrust_is_the_burning_motors_table_maximum(veh, vv01):
    stages = vv01.vehicle.stages
    for t in (0.0, 30.0, 100.0, 113.5):
        assert veh.peak_thrust(t) == max(stages[0].vacuum_thrust_N)
    assert veh.peak_thrust(150.0) == max(stages[1].vacuum_thrust_N)
    assert veh.peak_thrust(300.0) == max(stages[2].vacuum_thrust_N)


def test_first_stage_is_aerodynamically_unstable_at_mach_1_5(veh):
    """Centre of pressure ahead of the centre of mass (smaller station from the nose) gives a
    positive S C_N_alpha (s_cg - s_cp) / I_yy."""
    t = 30.0
    _, _, s_cp = veh.aero.coefficients(1.5, np.radians(2.0))
    assert s_cp < veh.cg_station_m[veh.index(t)]
    assert veh.aero_instability(t, 1.5) > 0.0


def test_nozzle_arm_and_inertia_are_physical(veh):
    """The pivot is behind the centre of mass and the transverse inertia exceeds the axial one
    (a long slender stack) on the whole grid."""
    assert np.all(veh.arm_m > 0.0)
    assert np.all(veh.Iyy > veh.Ixx)
    assert np.all(veh.Ixx > 0.0)


def test_stage_follows_the_timeline(veh):
    tl = veh.timeline.solid_stages
    assert veh.stage_at(0.0) == 1
    for st in tl:
        assert veh.stage_at(st.ignition_s + 1.0) == st.stage
        assert veh.stage_at(st.separation_s - 0.05) == st.stage
        assert veh.stage_at(st.separation_s + 0.05) == st.stage + 1
    assert veh.stage_at(tl[-1].separation_s + 0.05) == 4  # the AVUM


def test_stage_after_the_last_solid_separation_is_the_upper_stage(veh, vv01):
    n = len(vv01.vehicle.stages)
    for t in (veh.t_s[-1], 400.0, 3000.0):
        assert veh.stage_at(t) == n
