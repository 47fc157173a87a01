"""The model description: names, units, capabilities, ModelStructure, as issue 3 specifies."""

import os
import re
import subprocess
import sys

import pytest

PARAMETERS = {
    "tube_length": ("Real", "m"),
    "tube_height": ("Real", "m"),
    "tube_width": ("Real", "m"),
    "inclination": ("Real", "deg"),
    "particles_per_height": ("Integer", None),
    "density": ("Real", "kg/m3"),
    "gravity": ("Real", "m/s2"),
    "scheme": ("Integer", None),
    "shifting": ("Boolean", None),
    "cfl": ("Real", None),
    "solver_tolerance": ("Real", None),
    "threads": ("Integer", None),
}
OUTPUTS = {
    "outflow_rate": "m3/s",
    "front_position": "m",
    "froude_number": None,
    "froude_number_depth": None,
    "cavity_depth": "m",
    "liquid_volume": "m3",
    "closed_end_pressure": "Pa",
}


def test_variables_named_typed_and_united(md):
    by_name = {v.name: v for v in md.modelVariables}
    for name, (ty, unit) in PARAMETERS.items():
        v = by_name[name]
        assert (v.causality, v.type, v.unit) == ("parameter", ty, unit), name
        assert v.start is not None
    valve = by_name["valve_opening"]
    assert (valve.causality, valve.type, float(valve.start), float(valve.min), float(valve.max)) == ("input", "Real", 1.0, 0.0, 1.0)
    for name, unit in OUTPUTS.items():
        v = by_name[name]
        assert (v.causality, v.type, v.unit) == ("output", "Real", unit), name
    declared = {u.name for u in md.unitDefinitions}
    assert {v.unit for v in md.modelVariables if v.unit} <= declared


def test_capabilities_and_experiment(md):
    cs = md.coSimulation
    assert cs.modelIdentifier == "pipe_isph"
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canNotUseMemoryManagementFunctions
    assert md.modelExchange is None
    de = md.defaultExperiment
    assert float(de.startTime) == 0.0 and float(de.stopTime) > 0 and float(de.stepSize) > 0
    assert {c.name for c in md.logCategories} >= {"logStatusError", "logStatusWarning", "logProgress", "logAll"}


def test_model_structure(md):
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs
    # FMI 2.0: the initial unknowns of Co-Simulation are the outputs (all initial="calculated")
    assert [u.variable for u in md.initialUnknowns] == outputs


def test_guid_is_the_one_compiled_in(md, unzipdir):
    so = f"{unzipdir}/binaries/linux64/pipe_isph.so"
    data = open(so, "rb").read()
    assert md.guid.encode() in data
    assert re.fullmatch(r"\{[0-9a-f]{8}(-[0-9a-f]{4}){3}-[0-9a-f]{12}\}", md.guid)


def test_fmpy_simulate_runs_the_default_experiment(fmu_path, md):
    """`fmpy simulate` on the FMU: the default experiment (0 to 3 s, step 0.01 s) on the default
    tube, at a coarse 8 particles across d to stay fast."""
    import csv

    out_file = os.path.join(os.path.dirname(fmu_path), "default_experiment.csv")
    out = subprocess.run(
        [os.path.join(os.path.dirname(sys.executable), "fmpy"), "simulate", fmu_path,
         "--start-values", "particles_per_height", "8", "--output-file", out_file],
        capture_output=True, text=True, timeout=900,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    with open(out_file) as f:
        rows = list(csv.DictReader(f))
    assert float(rows[-1]["time"]) == float(md.defaultExperiment.stopTime)
