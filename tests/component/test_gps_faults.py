"""Scripted GPS faults: each kind on a synthetic epoch, the activity window, the validation, the
system in a diagram, and the faults' pickling (Monte Carlo workers receive them)."""

import math
import pickle

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource

from lvnav import messages as msg
from lvnav.sensors.gps_faults import GpsFault, GpsFaultInjector, apply_faults, as_faults

PRNS = [3, 5, 7, 9, 11, 13, 15, 17]


def epoch(t_s=110.0, prn=PRNS):
    """A synthetic epoch of len(prn) satellites, every field distinct per satellite."""
    n = len(prn)
    i = np.arange(n, dtype=float)
    return msg.GpsObservables.make(
        t_s, 1570, 345600.0 + t_s, prn, 2.0e7 + 1.0e5 * i, -300.0 + 10.0 * i,
        np.column_stack([2.0e7 + i, 1.0e7 + i, 5.0e6 + i]),
        np.column_stack([1.0e3 + i, -2.0e3 + i, 3.0e3 + i]),
        1.0e-4 * (i + 1.0), 1.0e-11 * (i + 1.0), cn0_dbhz=40.0 + i,
        sigma_pseudorange_m=1.0 + 0.1 * i, sigma_rate_m_s=0.05 + 0.01 * i,
        ion_alpha=[1e-8, 2e-8, -6e-8, -1e-7], ion_beta=[9e4, 1e5, -6e4, -5e5])


ARRAYS = ["prn", "pseudorange_m", "pseudorange_rate_m_s", "sat_p_E", "sat_v_E", "sat_clock_s",
          "sat_clock_drift", "cn0_dbhz", "sigma_pseudorange_m", "sigma_rate_m_s"]


def assert_rows(out, obs, rows):
    """``out`` is ``obs`` restricted to ``rows`` (indices), the epoch and ionosphere kept."""
    assert (out.t_s, out.gps_week, out.gps_seconds) == (obs.t_s, obs.gps_week, obs.gps_seconds)
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(out, name), getattr(obs, name)[rows], err_msg=name)
        assert not getattr(out, name).flags.writeable
    np.testing.assert_array_equal(out.ion_alpha, obs.ion_alpha)
    np.testing.assert_array_equal(out.ion_beta, obs.ion_beta)


def test_outage_keeps_the_epoch_with_no_satellite():
    obs = epoch(110.0)
    out = apply_faults(obs, [GpsFault("outage", 100.0, 130.0)])
    assert out.valid and len(out) == 0
    assert out.t_s == 110.0 and out.gps_week == 1570 and out.gps_seconds == 345710.0
    assert out.sat_p_E.shape == (0, 3) and out.sat_v_E.shape == (0, 3)
    assert_rows(out, obs, [])


def test_satellite_limit_keeps_the_lowest_prns():
    obs = epoch(110.0)
    out = apply_faults(obs, [GpsFault("satellite_limit", 100.0, 160.0, max_satellites=3)])
    assert out.prn.tolist() == [3, 5, 7]
    assert_rows(out, obs, [0, 1, 2])
    # two limits: the smaller wins; a limit above the satellites tracked changes nothing
    two = [GpsFault("satellite_limit", 0.0, 200.0, max_satellites=5),
           GpsFault("satellite_limit", 100.0, 160.0, max_satellites=2)]
    assert apply_faults(obs, two).prn.tolist() == [3, 5]
    assert apply_faults(obs, [GpsFault("satellite_limit", 0.0, 200.0, max_satellites=8)]) is obs
    assert len(apply_faults(obs, [GpsFault("satellite_limit", 0.0, 200.0,
                                           max_satellites=0)])) == 0


def test_satellite_limit_picks_by_prn_even_out_of_order():
    obs = epoch(110.0, prn=[9, 3, 17, 5])
    out = apply_faults(obs, [GpsFault("satellite_limit", 100.0, 160.0, max_satellites=2)])
    assert out.prn.tolist() == [3, 5]
    assert_rows(out, obs, [1, 3])


def test_pseudorange_step_adds_exactly_step_m_to_one_satellite():
    obs = epoch(110.0)
    out = apply_faults(obs, [GpsFault("pseudorange_step", 100.0, 130.0, prn=11, step_m=100.0)])
    expected = np.array(obs.pseudorange_m)
    expected[4] += 100.0  # PRN 11
    np.testing.assert_array_equal(out.pseudorange_m, expected)
    assert out.pseudorange_m[4] - obs.pseudorange_m[4] == 100.0
    for name in ARRAYS:
        if name != "pseudorange_m":
            np.testing.assert_array_equal(getattr(out, name), getattr(obs, name), err_msg=name)
    # a negative step; two steps on one satellite add
    two = [GpsFault("pseudorange_step", 100.0, 130.0, prn=3, step_m=-40.0),
           GpsFault("pseudorange_step", 105.0, 115.0, prn=3, step_m=15.0)]
    out = apply_faults(obs, two)
    assert out.pseudorange_m[0] == obs.pseudorange_m[0] - 25.0
    np.testing.assert_array_equal(out.pseudorange_m[1:], obs.pseudorange_m[1:])
    # a satellite not tracked: nothing changes
    assert apply_faults(obs, [GpsFault("pseudorange_step", 100.0, 130.0, prn=4)]) is obs


def test_pseudorange_step_prn_zero_is_the_lowest_tracked():
    obs = epoch(110.0, prn=[12, 8, 30, 21])
    out = apply_faults(obs, [GpsFault("pseudorange_step", 100.0, 130.0, step_m=250.0)])
    np.testing.assert_array_equal(out.pseudorange_m - obs.pseudorange_m, [0.0, 250.0, 0.0, 0.0])
    # resolved on the receiver's satellites, before a limit: the lowest survives the limit
    both = [GpsFault("satellite_limit", 100.0, 130.0, max_satellites=2),
            GpsFault("pseudorange_step", 100.0, 130.0, step_m=250.0)]
    out = apply_faults(obs, both)
    assert out.prn.tolist() == [12, 8]
    np.testing.assert_array_equal(out.pseudorange_m,
                                  obs.pseudorange_m[:2] + np.array([0.0, 250.0]))


@pytest.mark.parametrize("kind", ["outage", "satellite_limit", "pseudorange_step"])
def test_inactive_before_start_and_from_end(kind):
    fault = GpsFault(kind, 100.0, 130.0, max_satellites=3)
    for t in (0.0, 99.999, 130.0, 200.0):
        obs = epoch(t)
        assert apply_faults(obs, [fault]) is obs
    for t in (100.0, 129.999):
        out = apply_faults(epoch(t), [fault])
        assert out is not epoch(t)
        if kind == "outage":
            assert len(out) == 0
        elif kind == "satellite_limit":
            assert out.prn.tolist() == [3, 5, 7]
        else:
            assert out.pseudorange_m[0] == epoch(t).pseudorange_m[0] + 100.0
    assert fault.active(100.0) and not fault.active(130.0)
    assert GpsFault(kind, 100.0, math.inf).active(1e9)


def test_no_epoch_yet_and_no_fault_return_the_input():
    none = msg.GPS_OBSERVABLES_NONE
    assert apply_faults(none, [GpsFault("outage", -1e9, math.inf)]) is none
    obs = epoch(110.0)
    assert apply_faults(obs, []) is obs
    empty = epoch(110.0, prn=[])
    assert apply_faults(empty, [GpsFault("pseudorange_step", 0.0, 200.0)]) is empty


@pytest.mark.parametrize("kwargs, field", [
    ({"kind": "jamming", "end_s": 1.0}, "kind"),
    ({"start_s": 10.0, "end_s": 10.0}, "end_s must be greater than start_s"),
    ({"start_s": 10.0, "end_s": 5.0}, "end_s must be greater than start_s"),
    ({"end_s": math.nan}, "end_s"),
    ({"start_s": math.nan, "end_s": 1.0}, "start_s must be finite"),
    ({"start_s": -math.inf, "end_s": 1.0}, "start_s must be finite"),
    ({"kind": "satellite_limit", "end_s": 1.0, "max_satellites": -1}, "max_satellites"),
    ({"kind": "satellite_limit", "end_s": 1.0, "max_satellites": 2.5}, "max_satellites"),
    ({"kind": "pseudorange_step", "end_s": 1.0, "step_m": math.inf}, "step_m"),
    ({"kind": "pseudorange_step", "end_s": 1.0, "step_m": "big"}, "step_m"),
    ({"kind": "pseudorange_step", "end_s": 1.0, "prn": -3}, "prn"),
])
def test_validation_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        GpsFault(**kwargs)


def test_the_default_is_an_outage_to_the_end_and_yaml_mappings_load():
    assert GpsFault() == GpsFault("outage", 0.0, math.inf)
    late = GpsFault()
    late.end_s = -1.0  # a loader that sets fields after construction (yaml_load_typed)
    with pytest.raises(ValueError, match="end_s"):
        as_faults([late])
    with pytest.raises(ValueError, match="end_s"):
        GpsFaultInjector([late])
    f = GpsFault.from_mapping({"kind": "outage", "start_s": 100, "end_s": 130})
    assert f == GpsFault("outage", 100.0, 130.0)
    assert type(f.start_s) is float and type(f.max_satellites) is int
    assert f.max_satellites == 4 and f.prn == 0 and f.step_m == 100.0
    with pytest.raises(ValueError, match="stop_s"):
        GpsFault.from_mapping({"kind": "outage", "stop_s": 130})
    assert as_faults(None) == ()
    assert as_faults([f, {"kind": "satellite_limit", "end_s": 60.0, "max_satellites": 3.0}]) == (
        f, GpsFault("satellite_limit", 0.0, 60.0, max_satellites=3))


def test_pickle_round_trip():
    f = GpsFault("pseudorange_step", 12.5, math.inf, max_satellites=6, prn=17, step_m=-100.0)
    g = pickle.loads(pickle.dumps(f))
    assert g == f and g is not f
    assert (g.kind, g.start_s, g.end_s, g.max_satellites, g.prn, g.step_m) == (
        "pseudorange_step", 12.5, math.inf, 6, 17, -100.0)


def _diagram(obs, faults):
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(obs)))
    injector = builder.AddSystem(GpsFaultInjector(faults))
    builder.Connect(source.get_output_port(), injector.get_input_port())
    builder.ExportOutput(injector.get_output_port(), "observables")
    return builder.Build(), injector


def test_injector_in_a_diagram():
    faults = [GpsFault("satellite_limit", 100.0, 160.0, max_satellites=3),
              GpsFault("pseudorange_step", 120.0, 130.0, prn=5, step_m=100.0)]
    obs = epoch(125.0)
    diagram, injector = _diagram(obs, faults)
    assert injector.faults == tuple(faults)
    assert injector.get_input_port().get_name() == "observables"
    assert injector.get_output_port().get_name() == "observables"
    assert injector.HasDirectFeedthrough(0, 0)
    context = diagram.CreateDefaultContext()
    # the epoch's time tag decides, not the time at which the port is read
    for t in (0.0, 125.0, 300.0):
        context.SetTime(t)
        out = diagram.GetOutputPort("observables").Eval(context)
        assert out.prn.tolist() == [3, 5, 7]
        np.testing.assert_array_equal(out.pseudorange_m,
                                      obs.pseudorange_m[:3] + np.array([0.0, 100.0, 0.0]))
    # an epoch outside every fault passes through untouched
    before = epoch(50.0)
    diagram, _ = _diagram(before, faults)
    context = diagram.CreateDefaultContext()
    context.SetTime(125.0)
    out = diagram.GetOutputPort("observables").Eval(context)
    assert out.t_s == 50.0 and out.prn.tolist() == PRNS
    np.testing.assert_array_equal(out.pseudorange_m, before.pseudorange_m)


def test_injector_model_value_and_no_faults():
    injector = GpsFaultInjector([{"kind": "outage", "start_s": 100.0, "end_s": 130.0}])
    assert injector.faults == (GpsFault("outage", 100.0, 130.0),)
    assert not injector.get_output_port().Allocate().get_value().valid  # the model value
    context = injector.CreateDefaultContext()
    injector.get_input_port().FixValue(context, AbstractValue.Make(msg.GPS_OBSERVABLES_NONE))
    assert injector.get_output_port().Eval(context) is msg.GPS_OBSERVABLES_NONE
    injector.get_input_port().FixValue(context, AbstractValue.Make(epoch(100.0)))
    assert len(injector.get_output_port().Eval(context)) == 0
    passthrough = GpsFaultInjector()
    assert passthrough.faults == ()
    context = passthrough.CreateDefaultContext()
    obs = epoch(100.0)
    passthrough.get_input_port().FixValue(context, AbstractValue.Make(obs))
    assert passthrough.get_output_port().Eval(context).prn.tolist() == PRNS
