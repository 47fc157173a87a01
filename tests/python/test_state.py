"""FMU state: get/set and serialize/deserialize round trips are bit-identical, foreign bytes are
refused, instances are independent, the thread count does not change results, fmi2Reset
returns to the start."""

import pytest
from fmpy.fmi1 import FMICallException

from conftest import SMALL

PARAMS = SMALL
H = 0.02


def run(inst, t_end, **extra):
    inst.initialize(**PARAMS, **extra)
    return inst.step_to(t_end, h=H)


def test_get_set_state_round_trip_is_bit_identical(make):
    inst = make()
    run(inst, 0.1)
    state = inst.slave.getFMUstate()
    t_saved = inst.time
    first = inst.step_to(0.16, h=H)
    inst.slave.setFMUstate(state)
    inst.time = t_saved
    assert inst.outputs() == inst.outputs()
    second = inst.step_to(0.16, h=H)
    assert first == second
    inst.slave.freeFMUstate(state)


def test_serialized_state_restores_in_another_instance(make):
    a, b = make("a"), make("b")
    run(a, 0.1)
    state = a.slave.getFMUstate()
    blob = a.slave.serializeFMUstate(state)
    a.slave.freeFMUstate(state)
    t_saved = a.time
    first = a.step_to(0.16, h=H)

    b.initialize(**PARAMS)
    restored = b.slave.deSerializeFMUstate(blob)
    b.slave.setFMUstate(restored)
    b.time = t_saved
    second = b.step_to(0.16, h=H)
    assert first == second
    b.slave.freeFMUstate(restored)


@pytest.mark.parametrize(
    "blob",
    [b"", b"not a state at all", b"PISPHFMU" + b"\x63\x00\x00\x00" + b"{x}" * 20, bytes(256)],
    ids=["empty", "text", "other-version", "zeros"],
)
def test_foreign_bytes_are_refused(make, blob):
    inst = make()
    run(inst, 0.04)
    with pytest.raises(FMICallException):
        inst.slave.deSerializeFMUstate(blob)
    assert inst.errors(), "the refusal was not logged"


def test_truncated_state_is_refused(make):
    inst = make()
    run(inst, 0.04)
    state = inst.slave.getFMUstate()
    blob = inst.slave.serializeFMUstate(state)
    with pytest.raises(FMICallException):
        inst.slave.deSerializeFMUstate(blob[:-7])


def test_two_instances_give_what_one_gives_alone(make):
    alone = make("alone")
    expected = run(alone, 0.1)
    a, b = make("a"), make("b")
    a.initialize(**PARAMS)
    b.initialize(**PARAMS, valve_opening=0.5)  # a different run interleaved with the first
    while a.time < 0.1 - 1e-12:
        a.step_to(a.time + H, h=H)
        b.step_to(b.time + H, h=H)
    assert a.outputs() == expected


def test_thread_count_does_not_change_results(make):
    one, two = make("one"), make("two")
    assert run(one, 0.1, threads=1) == run(two, 0.1, threads=2)


def test_reset_returns_to_the_start(make):
    fresh = make("fresh")
    expected = run(fresh, 0.06)
    inst = make("reset")
    run(inst, 0.1, valve_opening=0.3)
    inst.slave.reset()
    assert run(inst, 0.06) == expected
