"""FMI 3 event mode in co-simulation, early return, and time-based clocks (issue 14).

The FMU is tests/fmus/events3.c: x' = 1 reset to 0 when it reaches level (0.23 here) (a state
event: CS returns early at the crossing when allowed, ME has an event indicator), an input
clock 'tick' (intervalVariability fixed, the interval from fmi3GetIntervalDecimal: the
parameter period) that samples x into 'sampled', and an output clock 'sampled_clock'
ticking with it. fmpy.simulate_fmu runs the same FMU with event mode and early return (but
knows no clocks: the clock only changes 'sampled' and 'ticks', not x or 'crossings').
"""
from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest

import cosim
from cosim.cli.main import main
from tests.fmu_helpers import build_fmu, compiler, load_written, model_xml

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]

PERIOD = 0.12
LEVEL = 0.23           # crossings at 0.23, 0.46, 0.69, 0.92: off the grid and the ticks
TICKS = [k * PERIOD for k in range(9)]                     # 0 .. 0.96 within t_end = 1


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("clocks")
    build_fmu("events3", folder, platform=fmpy.platform_tuple)
    return folder


DIAGRAM = """
simulation: {{t_end: 1.0, step: 0.1, coupling: {coupling}, substeps: 4}}
blocks:
  f:
    type: fmu
    path: {path}
    interface: {interface}
    outputs: {{x: [x], crossings: [crossings], sampled: [sampled], ticks: [ticks]}}
    parameters: {{period: {period}, level: {level}}}
"""


def diagram(fmus: Path, interface: str, coupling: str = "jacobi", path: str = "events3.fmu"):
    return load_written(fmus, DIAGRAM.format(interface=interface, coupling=coupling,
                                             path=path, period=PERIOD, level=LEVEL))


def fmpy_on_the_grid(fmus: Path, fmi_type: str, **options) -> np.ndarray:
    """fmpy's result at the grid points (after the events there): it also records a row at
    each early return and two at an event."""
    r = fmpy.simulate_fmu(str(fmus / "events3.fmu"), fmi_type=fmi_type, stop_time=1.0,
                          output_interval=0.1, start_values={"period": PERIOD, "level": LEVEL},
                          output=["x", "crossings"], **options)
    grid = np.round(np.arange(11) * 0.1, 12)
    rows = [max(i for i, t in enumerate(r["time"]) if abs(t - g) < 1e-9) for g in grid]
    return r[rows]


def sawtooth(t) -> np.ndarray:
    return np.mod(np.asarray(t) + 1e-9, LEVEL) - 1e-9


def check_clock(results, block, tolerance: float) -> None:
    """The input clock ticked at 0, 0.12, ..., 0.96, the output clock with it, and sampled
    holds x at the last tick."""
    assert np.allclose(block.clocks.ticks["tick"], TICKS, rtol=0, atol=1e-9)
    assert np.allclose(block.clocks.ticks["sampled_clock"], TICKS, rtol=0, atol=1e-9)
    t = results.time
    last_tick = np.array([max(s for s in TICKS if s <= ti + 1e-9) for ti in t])
    assert np.max(np.abs(results["f.sampled"][:, 0] - sawtooth(last_tick))) < tolerance
    assert results["f.ticks"][:, 0].tolist() == [1.0 + np.floor(ti / PERIOD + 1e-9) for ti in t]
    assert np.max(results["f.sampled"]) > 0.1


@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_cs_with_event_mode_and_early_return_matches_fmpy(fmus, coupling):
    d = diagram(fmus, "cs", coupling)
    block = d.blocks["f"]
    assert block.event_mode
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    ref = fmpy_on_the_grid(fmus, "CoSimulation", use_event_mode=True, early_return_allowed=True)
    # the same doStep calls, except cosim also cuts them at the clock's ticks: x' = 1 summed
    # over other pieces rounds differently (1e-16 per piece)
    assert np.max(np.abs(results["f.x"][:, 0] - ref["x"])) < 1e-13
    assert np.array_equal(results["f.crossings"][:, 0], ref["crossings"].astype(float))
    assert results["f.crossings"][-1, 0] == 4.0
    assert np.max(np.abs(results["f.x"][:, 0] - sawtooth(results.time))) < 1e-12
    check_clock(results, block, 1e-12)


def test_step_control_goes_forward_only_with_event_mode(fmus):
    """Restoring the FMU's state would not restore the block's clock schedule and time
    event: the block says it cannot save its state, so no step is redone; the clock ticks
    once at each of its times. (The FMU here claims canGetAndSetFMUState; its
    fmi3GetFMUState, never called now, refuses.)"""
    xml = model_xml("events3").replace('hasEventMode="true"',
                                       'hasEventMode="true" canGetAndSetFMUState="true"')
    build_fmu("events3", fmus, xml=xml, platform=fmpy.platform_tuple, name="with_state")
    text = DIAGRAM.format(interface="cs", coupling="continuous", path="with_state.fmu",
                          period=PERIOD, level=LEVEL).replace(
        "substeps: 4}", "substeps: 4, step_control: {tolerance: 0.000001}}")
    d = load_written(fmus, text, name="controlled.yaml")
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    stats = results.summary["step_control"]
    assert stats["rejected"] == 0 and stats["rollback"].startswith("forward only: f")
    check_clock(results, d.blocks["f"], 1e-12)


@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_me_state_events_and_clock_ticks_match_fmpy(fmus, coupling):
    d = diagram(fmus, "me", coupling)
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    ref = fmpy_on_the_grid(fmus, "ModelExchange", relative_tolerance=1e-10)
    # x' = 1: RK4 is exact; the crossings are located to 1e-12 s (cosim), CVODE's roots to
    # its tolerance: x agrees to ~1e-9
    assert np.max(np.abs(results["f.x"][:, 0] - ref["x"])) < 1e-8
    assert np.array_equal(results["f.crossings"][:, 0], ref["crossings"].astype(float))
    assert results["f.crossings"][-1, 0] == 4.0
    check_clock(results, d.blocks["f"], 1e-9)


def test_an_me_fmu_with_clocks_runs_interpreted_by_default(fmus):
    """Without event indicators the generated loop would call the FMU, but not tick its
    clocks: the engine choice keeps it interpreted and says why, and the clock ticks at its
    times (x is not checked: without the indicator its crossings are seen only at ticks)."""
    from cosim.solvers.run import choose_engine

    xml = "\n".join(line for line in model_xml("events3").splitlines()
                     if "<EventIndicator" not in line)
    build_fmu("events3", fmus, xml=xml, platform=fmpy.platform_tuple, name="no_indicators")
    d = diagram(fmus, "me", "continuous", path="no_indicators.fmu")
    choice = choose_engine(d, d.check())
    assert choice.engine == "interpreted" and "has clocks" in choice.reason
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    assert np.allclose(d.blocks["f"].clocks.ticks["tick"], TICKS, rtol=0, atol=1e-9)
    assert results["f.ticks"][:, 0].tolist() == [1.0 + np.floor(t / PERIOD + 1e-9)
                                                 for t in results.time]


def test_an_input_clock_that_is_not_time_based_is_refused(fmus, capsys):
    xml = model_xml("events3").replace('intervalVariability="fixed"',
                                       'intervalVariability="countdown"')
    build_fmu("events3", fmus, xml=xml, platform=fmpy.platform_tuple, name="countdown")
    path = fmus / "countdown.yaml"
    path.write_text(DIAGRAM.format(interface="me", coupling="jacobi", path="countdown.fmu",
                                   period=PERIOD, level=LEVEL))
    capsys.readouterr()
    assert main(["run", str(path), "--out", str(fmus / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"cosim: error: {path}:4:")
    assert "block 'f'" in err and "input clock 'tick' has intervalVariability 'countdown'" in err


def test_a_cs_fmu_with_clocks_but_no_event_mode_is_refused(fmus, capsys):
    xml = model_xml("events3").replace('hasEventMode="true"', 'hasEventMode="false"')
    build_fmu("events3", fmus, xml=xml, platform=fmpy.platform_tuple, name="no_event_mode")
    path = fmus / "no_event_mode.yaml"
    path.write_text(DIAGRAM.format(interface="cs", coupling="jacobi",
                                   path="no_event_mode.fmu", period=PERIOD, level=LEVEL))
    capsys.readouterr()
    assert main(["run", str(path), "--out", str(fmus / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "has input clocks (tick) but no event mode (hasEventMode is false)" in err
