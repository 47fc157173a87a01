"""The physics a master sees (the spec, from Benjamin 1968): a horizontal tube empties with a
cavity whose nose runs at Fr = c / sqrt(g d) = 1/2, the liquid leaving at q = 0.25 sqrt(g d^3)
per unit width; a closed valve keeps the tube full, and closing it stops the outflow.
The horizontal checks run the FMU's defaults (20 particles across d, L = 20 d: the spec says
"horizontal defaults"; at 12 across d the outflow sat on its 5% bound, −4.9% to −5.3% as the core
changed, a check that flips with round-off); the valve checks run a short, coarse tube."""

import math

import numpy as np
import pytest

from conftest import D, G, L, benjamin_flow, benjamin_speed

SHORT = {"particles_per_height": 10, "tube_length": 10 * D, "tube_height": D}

WIDTH = 0.2  # a tube 0.2 m wide: outflow_rate and liquid_volume scale with it
T_NOSE_AT_END = 2 * (L / D) * math.sqrt(D / G)  # Benjamin: the nose reaches x = 0 then


@pytest.fixture(scope="module")
def horizontal(fmu_path):
    """The horizontal defaults (20 particles across d, L = 20 d), a tube 0.2 m wide, run by fmpy's
    simulate_fmu with outputs every 0.01 s until 0.85 of Benjamin's time for the nose to reach
    the closed end."""
    from fmpy import simulate_fmu

    result = simulate_fmu(
        fmu_path,
        stop_time=0.85 * T_NOSE_AT_END,
        output_interval=0.01,
        start_values={"tube_width": WIDTH},
        output=["front_position", "froude_number", "outflow_rate", "liquid_volume", "cavity_depth"],
    )
    t = result["time"]
    return t, {k: result[k] for k in result.dtype.names if k != "time"}


def quasi_steady(t, out):
    """The stretch after the opening transient and before the nose feels the closed end:
    the nose between 0.75 L and 0.25 L."""
    x = out["front_position"]
    sel = (x < 0.75 * L) & (x > 0.25 * L)
    assert sel.sum() >= 10, (
        f"no quasi-steady stretch: front_position ran from {x.max():.3f} to {x.min():.3f} m "
        f"(tube {L} m) over {t[-1]:.2f} s"
    )
    return sel


# At the defaults the FMU measured, on 2026-12-17 (seventh session; fmpy, outputs every 0.01 s):
# mean Fr 0.4920 (max 0.4939) over the quasi-steady stretch, nose speed 0.3443 m/s against
# Benjamin's 0.3502 (-1.7%), outflow 0.997 of Benjamin's. Until then the nose was 4% slow and
# these two checks were strict xfail.
def test_froude_number_is_one_half(horizontal):
    t, out = horizontal
    sel = quasi_steady(t, out)
    fr = out["froude_number"][sel]
    assert abs(fr.mean() - 0.5) <= 0.03 * 0.5, f"mean Fr = {fr.mean():.4f}"
    assert fr.max() <= 0.5273, "no flow can exceed Benjamin's largest Fr = 0.5273"


def test_front_falls_at_benjamins_speed(horizontal):
    t, out = horizontal
    sel = quasi_steady(t, out)
    slope = np.polyfit(t[sel], out["front_position"][sel], 1)[0]
    c = benjamin_speed()
    assert abs(-slope - c) <= 0.03 * c, f"nose speed {-slope:.4f} m/s, Benjamin {c:.4f} m/s"


def test_outflow_rate_is_benjamins(horizontal):
    t, out = horizontal
    sel = quasi_steady(t, out)
    q = out["outflow_rate"][sel].mean()
    expected = benjamin_flow(width=WIDTH)
    assert abs(q - expected) <= 0.05 * expected, f"outflow {q:.4e} m3/s, expected {expected:.4e} m3/s"


def test_outputs_are_finite(horizontal):
    t, out = horizontal
    for k, v in out.items():
        assert np.isfinite(v).all(), k


def test_closed_valve_keeps_the_tube_full(make):
    inst = make("closed")
    inst.slave.setupExperiment(startTime=0.0)
    inst.slave.enterInitializationMode()
    inst.set(**SHORT, tube_width=WIDTH, valve_opening=0.0)
    inst.slave.exitInitializationMode()
    out = inst.step_to(0.3, h=0.05)
    length = SHORT["tube_length"]
    full = length * D * WIDTH
    assert abs(out["outflow_rate"]) <= 0.01 * benjamin_flow(width=WIDTH), out
    assert abs(out["liquid_volume"] - full) <= 0.02 * full, out
    assert abs(out["front_position"] - length) <= 0.02 * length, out


def test_valve_closed_midway_stops_the_outflow(make):
    inst = make("closing")
    inst.initialize(**SHORT, tube_width=WIDTH)
    full = SHORT["tube_length"] * D * WIDTH
    before = inst.step_to(0.5, h=0.05)
    assert before["outflow_rate"] > 0.5 * benjamin_flow(width=WIDTH), f"no outflow with the valve open: {before}"
    for k in range(1, 11):  # a valve manoeuvre: closed over 0.2 s
        inst.set(valve_opening=1.0 - k / 10)
        inst.step_to(0.5 + 0.02 * k, h=0.02)
    assert inst.get("valve_opening") == 0.0
    inst.step_to(0.9, h=0.05)  # let the flow settle against the gate
    record = []
    inst.step_to(1.2, h=0.05, record=record)
    q = np.array([r[1]["outflow_rate"] for r in record])
    v = np.array([r[1]["liquid_volume"] for r in record])
    assert np.abs(q).max() <= 0.02 * benjamin_flow(width=WIDTH), f"outflow after closing: {q}"
    assert abs(v[-1] - v[0]) <= 0.01 * full, "liquid still leaves the tube"
    assert v[-1] < 0.95 * full, "the tube should have drained before the valve closed"


def test_a_gentle_slope_stepped_by_the_master_reaches_the_closed_end(make):
    """A master's communication steps must not change the flow. A tube at 0.5 degrees, 10 across
    d, L = 5 d, stepped every 0.05 sqrt(d/g) (a few solver steps each): before the twentieth
    session the steps cut to land on each point took it to a runaway at t = 0.146 s (fmi2Discard),
    where the free-running solver reached the closed end. Benjamin's nose gets there at
    2 (L/d) sqrt(d/g); at this coarse resolution within 15% (the free run: 10% late)."""
    inst = make("slope")
    inst.initialize(particles_per_height=10, tube_length=5 * D, tube_height=D, inclination=0.5, tube_width=WIDTH)
    tau = math.sqrt(D / G)
    t_benjamin = 2 * 5 * tau
    arrival = None
    while arrival is None and inst.time < 1.3 * t_benjamin:
        out = inst.step_to(inst.time + 0.05 * tau, h=0.05 * tau)
        assert all(math.isfinite(v) for v in out.values()), out
        if 0.25 * 5 * D < out["front_position"] < 0.75 * 5 * D:  # past the opening's transient
            assert out["froude_number"] <= 0.5273, f"Fr {out['froude_number']:.4f} at t = {inst.time:.3f} s"
        if out["front_position"] <= 0.2 * D:
            arrival = inst.time
    assert arrival is not None, f"the nose is at {out['front_position']:.4f} m at t = {inst.time:.3f} s"
    assert abs(arrival / t_benjamin - 1) <= 0.15, f"arrival {arrival:.3f} s, Benjamin {t_benjamin:.3f} s"
