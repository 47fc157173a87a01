"""Every invalid parameter is an error status with a logged message, never a crash; a call in
the wrong state is refused and logged; instantiate refuses a foreign GUID."""

import math

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from conftest import SMALL

INVALID = [
    ("tube_length", -1.0),
    ("tube_length", 0.0),
    ("tube_length", math.nan),
    ("tube_length", math.inf),
    ("tube_length", 0.05),  # shorter than 2 tube_height: refused when the solver is built
    ("tube_height", 0.0),
    ("tube_height", -0.05),
    ("tube_height", math.nan),
    ("tube_width", 0.0),
    ("tube_width", -1.0),
    ("inclination", -1.0),
    ("inclination", 90.5),
    ("inclination", math.nan),
    ("particles_per_height", 0),
    ("particles_per_height", -5),
    ("particles_per_height", 3),
    ("particles_per_height", 1_000_000),  # beyond available memory
    ("density", 0.0),
    ("density", -1000.0),
    ("gravity", 0.0),
    ("gravity", math.nan),
    ("scheme", 2),
    ("scheme", -1),
    ("cfl", 0.0),
    ("cfl", 5.0),
    ("solver_tolerance", 0.0),
    ("solver_tolerance", 1.0),
    ("threads", -1),
    ("threads", 100_000),
    ("valve_opening", 1.5),
    ("valve_opening", -0.1),
    ("valve_opening", math.nan),
]


@pytest.mark.parametrize("name,value", INVALID, ids=[f"{n}={v}" for n, v in INVALID])
def test_invalid_parameter_is_an_error(make, name, value):
    inst = make()
    inst.slave.setupExperiment(startTime=0.0)
    inst.slave.enterInitializationMode()
    with pytest.raises(FMICallException) as e:
        inst.set(**{k: v for k, v in SMALL.items() if k != name})
        inst.set(**{name: value})
        inst.slave.exitInitializationMode()
    assert "error" in str(e.value)
    errors = inst.errors()
    assert errors and any(name in m or "particles" in m for m in errors), errors
    # the instance survives: reset and a valid run work
    inst.slave.reset()
    inst.initialize(**SMALL)
    inst.step_to(0.02)


def test_wrong_state_calls_are_refused(make):
    inst = make()
    with pytest.raises(FMICallException):
        inst.slave.doStep(0.0, 0.01)  # before initialisation
    assert any("illegal call sequence" in m for m in inst.errors())
    inst.slave.reset()
    inst.initialize(**SMALL)
    inst.step_to(0.02)
    with pytest.raises(FMICallException):
        inst.slave.enterInitializationMode()  # after initialisation
    with pytest.raises(FMICallException):
        inst.set(tube_length=2.0)  # a fixed parameter after initialisation
    inst.slave.reset()
    inst.initialize(**SMALL)
    with pytest.raises(FMICallException):
        inst.slave.doStep(0.5, 0.01)  # not the FMU's current time
    inst.slave.reset()
    inst.initialize(**SMALL)
    with pytest.raises(FMICallException):
        inst.slave.doStep(0.0, -0.01)


def test_unknown_value_reference_and_wrong_type(make):
    inst = make()
    inst.initialize(**SMALL)
    with pytest.raises(FMICallException):
        inst.slave.getReal([9999])
    inst.slave.reset()
    inst.initialize(**SMALL)
    with pytest.raises(FMICallException):
        inst.slave.getReal([inst.vr["particles_per_height"]])


def test_foreign_guid_is_refused(md, unzipdir):
    slave = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="foreign")
    with pytest.raises(Exception, match="instantiate"):
        slave.instantiate()
    slave.freeLibrary()


def test_debug_logging_categories(make):
    inst = make(logging_on=False)
    inst.slave.setDebugLogging(True, ["logProgress"])
    inst.initialize(**SMALL)
    inst.step_to(0.04)
    assert any(c == "logProgress" for _, c, _ in inst.messages)
    n = len(inst.messages)
    inst.slave.setDebugLogging(False, ["logProgress"])
    inst.step_to(0.08)
    assert len(inst.messages) == n, "logProgress still logs after being switched off"
    with pytest.raises(FMICallException):
        inst.slave.setDebugLogging(True, ["noSuchCategory"])


def test_percent_in_messages_is_data(make):
    """A message with % in it reaches the logger intact (messages are passed as "%s" data)."""
    inst = make()
    inst.slave.setupExperiment(startTime=0.0)
    inst.slave.enterInitializationMode()
    with pytest.raises(FMICallException):
        inst.slave.setDebugLogging(True, ["%s%n%d"])
    assert any("%s%n%d" in m for m in inst.errors())


def test_a_hard_run_ends_in_a_status_not_a_crash(make):
    """The paper's scheme, no shifting, the largest CFL number: the run either stays finite or a
    step is refused (fmi2Discard or fmi2Error) with the reason logged and the last successful
    time reported; never a crash or a NaN."""
    import math

    inst = make("hard")
    inst.initialize(**SMALL, scheme=0, shifting=False, cfl=1.0)
    try:
        while inst.time < 0.5 - 1e-12:
            inst.slave.doStep(inst.time, 0.05)
            inst.time += 0.05
            assert all(math.isfinite(v) for v in inst.outputs().values())
    except FMICallException as e:
        assert "discard" in str(e) or "error" in str(e)
        assert inst.errors() or any(c == "logStatusDiscard" for _, c, _ in inst.messages)
        if "discard" in str(e):
            from fmpy.fmi2 import fmi2LastSuccessfulTime

            assert inst.slave.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(inst.time)
