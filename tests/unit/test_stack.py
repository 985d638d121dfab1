"""StackModel: mass, centre of mass and inertias of hand-built stacks and of VV01.

References: closed-form inertias of a thin cylindrical shell (I_axial = m r^2,
I_transverse = m (6 r^2 + l^2) / 12) and of a uniform solid cylinder (m r^2 / 2,
m (3 r^2 + l^2) / 12); the parallel axis theorem; the ESA lift-off mass of Vega (137 t).
"""

import pytest

from lvnav.models.vehicle.stack import StackModel
from lvnav.models.vehicle.vehicle_config import Fairing, Payload, Stage, Vehicle


def _stage(name, dry, prop, top, length, diameter, pivot=0.0, kind="solid"):
    return Stage(name=name, kind=kind, propellant_mass_kg=prop, dry_mass_kg=dry,
                 top_station_m=top, length_m=length, diameter_m=diameter,
                 nozzle_pivot_above_base_m=pivot)


def _one_stage():
    """One stage only: dry 120 kg, propellant 600 kg, r = 1 m, l = 6 m, top at 2 m."""
    return Vehicle(stages=[_stage("S1", 120.0, 600.0, 2.0, 6.0, 2.0, pivot=0.5)],
                   fairing=Fairing(mass_kg=0.0, top_station_m=0.0, length_m=1.0,
                                   diameter_m=1.0),
                   payload=Payload(mass_kg=0.0, top_station_m=1.0, length_m=1.0,
                                   diameter_m=1.0))


def _two_stage():
    return Vehicle(
        stages=[_stage("A", 100.0, 400.0, 5.0, 4.0, 2.0, pivot=0.5),
                _stage("B", 50.0, 150.0, 2.0, 3.0, 1.0, pivot=0.25)],
        fairing=Fairing(mass_kg=30.0, top_station_m=0.0, length_m=2.0, diameter_m=1.2),
        payload=Payload(mass_kg=20.0, top_station_m=0.5, length_m=1.0, diameter_m=0.8),
    )


def _shell(m, top, length, r):
    return (m, top + length / 2, m * r**2, m * (6 * r**2 + length**2) / 12)


def _solid(m, top, length, r):
    return (m, top + length / 2, m * r**2 / 2, m * (3 * r**2 + length**2) / 12)


def _sum(parts):
    """Total mass, centre-of-mass station and inertias about it (parallel axis theorem)."""
    m = sum(p[0] for p in parts)
    s = sum(p[0] * p[1] for p in parts) / m
    ixx = sum(p[2] for p in parts)
    iyy = sum(p[3] + p[0] * (p[1] - s) ** 2 for p in parts)
    return m, s, ixx, iyy


def test_one_stage_closed_form():
    """Reference: hand computation. Shell 120 kg and solid 600 kg, both centred at 5 m:
    Ixx = 120 * 1 + 600 * 1 / 2 = 420; Iyy = 120 (6 + 36) / 12 + 600 (3 + 36) / 12 = 2370."""
    sm = StackModel(_one_stage())
    assert sm.n_stages == 1
    assert sm.full_mass(1, True) == pytest.approx(720.0)
    mp, s, ixx, iyy = sm.properties(1, True, 720.0)
    assert mp == pytest.approx(600.0)
    assert s == pytest.approx(5.0)
    assert ixx == pytest.approx(420.0)
    assert iyy == pytest.approx(2370.0)
    # half burnt: centroid unchanged, Ixx = 120 + 300 / 2, Iyy = 420 + 300 * 3.25
    mp, s, ixx, iyy = sm.properties(1, True, 420.0)
    assert (mp, s) == pytest.approx((300.0, 5.0))
    assert ixx == pytest.approx(270.0)
    assert iyy == pytest.approx(420.0 + 975.0)


def test_nozzle_pivot_station():
    """Reference: pivot station = top + length - height above base = 2 + 6 - 0.5 = 7.5 m."""
    assert StackModel(_one_stage()).configuration(1, True).nozzle_pivot_station_m == 7.5
    sm = StackModel(_two_stage())
    assert sm.configuration(1, False).nozzle_pivot_station_m == pytest.approx(8.5)
    assert sm.configuration(2, False).nozzle_pivot_station_m == pytest.approx(4.75)


def _two_stage_parts(k, fairing_on, mp):
    """Hand list of the elements of configuration k with mp kg left in the burning stage."""
    parts = []
    if k == 1:
        parts += [_shell(100.0, 5.0, 4.0, 1.0), _solid(mp, 5.0, 4.0, 1.0),
                  _shell(50.0, 2.0, 3.0, 0.5), _solid(150.0, 2.0, 3.0, 0.5)]
    else:
        parts += [_shell(50.0, 2.0, 3.0, 0.5), _solid(mp, 2.0, 3.0, 0.5)]
    parts.append(_solid(20.0, 0.5, 1.0, 0.4))
    if fairing_on:
        parts.append(_shell(30.0, 0.0, 2.0, 0.6))
    return parts


@pytest.mark.parametrize("k", [1, 2])
@pytest.mark.parametrize("fairing_on", [True, False])
@pytest.mark.parametrize("burnt_fraction", [0.0, 0.4, 1.0])
def test_two_stage_against_parallel_axis_theorem(k, fairing_on, burnt_fraction):
    """Reference: shell and solid-cylinder closed forms summed with the parallel axis
    theorem (hand list of elements, independent of the library's sums)."""
    sm = StackModel(_two_stage())
    loaded = 400.0 if k == 1 else 150.0
    mp = loaded * (1.0 - burnt_fraction)
    m_ref, s_ref, ixx_ref, iyy_ref = _sum(_two_stage_parts(k, fairing_on, mp))
    got_mp, s, ixx, iyy = sm.properties(k, fairing_on, m_ref)
    assert got_mp == pytest.approx(mp, abs=1e-9)
    assert s == pytest.approx(s_ref, rel=1e-12)
    assert ixx == pytest.approx(ixx_ref, rel=1e-12)
    assert iyy == pytest.approx(iyy_ref, rel=1e-12)


def test_two_stage_full_mass_by_hand():
    """Reference: hand sums. Config 1: 100 + 400 + 50 + 150 + 20 + 30 = 750 kg; config 2
    without fairing: 50 + 150 + 20 = 220 kg."""
    sm = StackModel(_two_stage())
    assert sm.full_mass(1, True) == pytest.approx(750.0)
    assert sm.full_mass(1, False) == pytest.approx(720.0)
    assert sm.full_mass(2, True) == pytest.approx(250.0)
    assert sm.full_mass(2, False) == pytest.approx(220.0)
    # config 1 loaded, with fairing: cg = sum m s / m by hand
    first = 100 * 7 + 400 * 7 + 50 * 3.5 + 150 * 3.5 + 20 * 1.0 + 30 * 1.0
    assert sm.properties(1, True, 750.0)[1] == pytest.approx(first / 750.0)


def test_properties_clip_propellant():
    """Reference: documented clip of the propellant to [0, loaded]."""
    sm = StackModel(_two_stage())
    fixed = sm.configuration(1, True).fixed_mass_kg
    assert fixed == pytest.approx(350.0)
    empty = sm.properties(1, True, fixed)
    below = sm.properties(1, True, fixed - 50.0)
    assert below[0] == 0.0
    assert below == pytest.approx(empty)
    full = sm.properties(1, True, 750.0)
    above = sm.properties(1, True, 900.0)
    assert above[0] == pytest.approx(400.0)
    assert above == pytest.approx(full)


def test_mass_above_is_next_configuration_loaded(vv01):
    """Reference: definition, what is left at separation of stage k is configuration k + 1."""
    for vehicle in (_two_stage(), vv01.vehicle):
        sm = StackModel(vehicle)
        for k in range(1, sm.n_stages):
            for fairing_on in (True, False):
                assert sm.mass_above(k, fairing_on) == sm.full_mass(k + 1, fairing_on)
        with pytest.raises(ValueError):
            sm.mass_above(sm.n_stages, True)


def test_fairing_mass_difference(vv01):
    """Reference: the fairing is one element; on minus off is exactly its mass."""
    for vehicle in (_two_stage(), vv01.vehicle):
        sm = StackModel(vehicle)
        for k in range(1, sm.n_stages + 1):
            diff = sm.full_mass(k, True) - sm.full_mass(k, False)
            assert diff == pytest.approx(vehicle.fairing.mass_kg, rel=1e-12)


def test_vv01_lift_off_mass(vv01):
    """Reference: ESA Vega fact page, lift-off mass 137 t (within 0.5 %)."""
    assert StackModel(vv01.vehicle).full_mass(1, True) == pytest.approx(137.0e3, rel=5e-3)


def test_vv01_lift_off_mass_is_sum_of_elements(vv01):
    """Reference: hand sum of the scenario's stage, fairing and payload masses."""
    v = vv01.vehicle
    total = (sum(st.dry_mass_kg + st.propellant_mass_kg for st in v.stages)
             + v.fairing.mass_kg + v.payload.mass_kg)
    assert StackModel(v).full_mass(1, True) == pytest.approx(total, rel=1e-12)


def test_vv01_cg_moves_forward_as_p80_burns(vv01):
    """Reference: the P80 propellant centroid (24.15 m) is aft of the stack's centre of mass,
    so removing it moves the centre of mass forward (smaller station)."""
    sm = StackModel(vv01.vehicle)
    c = sm.configuration(1, True)
    assert c.propellant_station_m == pytest.approx(18.3 + 11.7 / 2)
    stations = [sm.properties(1, True, c.fixed_mass_kg + f * c.full_propellant_kg)[1]
                for f in (1.0, 0.75, 0.5, 0.25, 0.0)]
    assert all(b < a for a, b in zip(stations, stations[1:], strict=False))
    assert stations[0] < c.propellant_station_m


def test_vv01_axial_inertia_drops_as_propellant_burns(vv01):
    """Reference: Ixx is a sum of positive per-element terms, linear in the propellant left
    (m_p r^2 / 2), so burning lowers it; Iyy stays positive."""
    sm = StackModel(vv01.vehicle)
    for k in range(1, sm.n_stages + 1):
        fairing_on = k < 3
        c = sm.configuration(k, fairing_on)
        full = sm.properties(k, fairing_on, c.fixed_mass_kg + c.full_propellant_kg)
        dry = sm.properties(k, fairing_on, c.fixed_mass_kg)
        r = vv01.vehicle.stages[k - 1].diameter_m / 2
        assert full[2] - dry[2] == pytest.approx(c.full_propellant_kg * r**2 / 2, rel=1e-9)
        assert 0.0 < dry[2] < full[2]
        assert dry[3] > 0.0 and full[3] > 0.0
