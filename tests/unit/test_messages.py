"""Port layouts: sizes, names, slices, units and the namedview.

References: the layouts' group definitions in ``lvnav.messages`` (hand-counted element
offsets, e.g. TRUTH_STATE: p 0-2, v 3-5, q 6-9, w 10-12, mass 13, stage 14).
"""

import dataclasses

import numpy as np
import pytest

from lvnav import messages as msg
from lvnav.messages import StageEvent, VectorLayout

LAYOUTS = [v for v in vars(msg).values() if isinstance(v, VectorLayout)]


def test_all_layouts_found():
    """Reference: the module's list of port layouts."""
    names = {lay.name for lay in LAYOUTS}
    assert {"TruthState", "SensedIntegrals", "FlightQuantities",
            "TvcDeflection", "RollTorque", "AttitudeTorque", "EngineCommand",
            "AttitudeCommand"} <= names


@pytest.mark.parametrize("layout", LAYOUTS, ids=lambda x: x.name)
def test_layout_consistency(layout):
    """Reference: definition, size = sum of group sizes, contiguous slices in order, one
    unique field name and one unit per element."""
    sizes = [s.stop - s.start for s in layout.slices.values()]
    assert layout.size == sum(sizes)
    assert len(layout.fields) == layout.size
    assert len(set(layout.fields)) == layout.size
    assert len(layout.units) == layout.size
    start = 0
    for group, s in layout.slices.items():
        assert s.start == start and s.stop > s.start, group
        assert getattr(layout, group) == s
        expected = [group] if s.stop - s.start == 1 else [
            f"{group}_{i}" for i in range(s.stop - s.start)]
        assert layout.fields[s] == expected
        assert len(set(layout.units[s])) == 1
        start = s.stop
    assert start == layout.size
    assert layout.zeros().shape == (layout.size,)
    assert not layout.zeros().any()


def test_truth_state_slices():
    """Reference: hand count of the TruthState groups (3, 3, 4, 3, 1, 1)."""
    t = msg.TRUTH_STATE
    assert t.size == 15
    assert t.p_IB_I == slice(0, 3)
    assert t.v_IB_I == slice(3, 6)
    assert t.q_IB == slice(6, 10)
    assert t.w_IB_B == slice(10, 13)
    assert t.index("mass") == 13
    assert t.index("stage") == 14
    assert t.units[t.index("mass")] == "kg"
    assert t.units[t.v_IB_I] == ["m/s"] * 3
    assert t.fields[6:10] == ["q_IB_0", "q_IB_1", "q_IB_2", "q_IB_3"]


def test_other_slices():
    """Reference: hand count of the other layouts' groups."""
    assert msg.SENSED_INTEGRALS.W_I == slice(6, 9)
    assert msg.FLIGHT_QUANTITIES.size == 12
    assert msg.FLIGHT_QUANTITIES.index("speed_E") == 11
    assert msg.TVC_DEFLECTION.index("yaw") == 1
    assert msg.ATTITUDE_COMMAND.w_IB_B == slice(4, 7)
    assert msg.ENGINE_COMMAND.index("throttle") == 0


def test_index_rejects_multi_element_groups():
    """Reference: documented, ``index`` is for one-element groups only."""
    with pytest.raises(KeyError):
        msg.TRUTH_STATE.index("p_IB_I")
    with pytest.raises(KeyError):
        msg.ATTITUDE_TORQUE.index("torque_B")
    with pytest.raises(KeyError):
        msg.TRUTH_STATE.index("no_such_group")


def test_unknown_group_is_attribute_error():
    """Reference: Python attribute protocol (hasattr must work on a layout)."""
    with pytest.raises(AttributeError):
        _ = msg.TRUTH_STATE.no_such_group
    assert not hasattr(msg.TRUTH_STATE, "no_such_group")


@pytest.mark.parametrize("layout", LAYOUTS, ids=lambda x: x.name)
def test_view_round_trips_names(layout):
    """Reference: namedview semantics, element i is the field named fields[i], and writes
    through a name land in the underlying array."""
    arr = np.arange(layout.size, dtype=float)
    v = layout.view(arr)
    assert tuple(layout.view.get_fields()) == tuple(layout.fields)
    for i, name in enumerate(layout.fields):
        assert getattr(v, name) == i
    setattr(v, layout.fields[-1], -5.0)
    assert arr[-1] == -5.0
    assert np.array_equal(v[:], arr)


def test_custom_layout():
    """Reference: hand construction, groups (a, 2), (b, 1) give fields a_0, a_1, b."""
    lay = VectorLayout("Custom", [("a", 2, "m"), ("b", 1, "s")])
    assert lay.fields == ["a_0", "a_1", "b"]
    assert lay.units == ["m", "m", "s"]
    assert lay.a == slice(0, 2) and lay.index("b") == 2


def test_stage_event_is_frozen():
    """Reference: DESIGN section 10, abstract port values must be immutable."""
    e = StageEvent("p80_separation", 114.8)
    with pytest.raises(dataclasses.FrozenInstanceError):
        e.t_s = 0.0
    assert e == StageEvent("p80_separation", 114.8)
