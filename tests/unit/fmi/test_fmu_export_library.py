"""FMU export of diagrams of the library's hybrid blocks (saturation, relay, the integrator
with limits, lookup_table nearest, step, pulse, table, discrete_transfer_function,
discrete_pid): FMI 2 and 3 Co-Simulation FMUs run by fmpy at the diagram's step give the master's numbers (the
interpreted engine), and Model Exchange FMUs of the relay and the limited integrator find
the master's events in fmpy's CVode.

Tolerances as tests/unit/fmi/test_fmu_export_hybrid.py's, for the same reasons: CS runs
the master's own algorithm in C (runtime/cosim_hybrid.c), 1e-10; ME is CVode's integrator
and root finder at relative_tolerance 1e-12: event times within 1e-9 s, values within 1e-8.
"""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import cosim
from cosim.fmi.exporter.package import export_fmu
from tests.unit.fmi.test_fmu_export_hybrid import (
    CS_TOLERANCE,
    ME_EVENT_TOLERANCE,
    ME_VALUE_TOLERANCE,
    STEP,
    grid_values,
)

# compiles 20 FMUs and runs fmpy (~25 s): slow, and needs a C compiler
pytestmark = [pytest.mark.needs_cc, pytest.mark.slow]
T_END = 1.0
SIM = f"simulation: {{t_end: {T_END}, step: {STEP}, error_estimate: none}}\n"
WAVE = "  wave: {type: sine, amplitude: 1.5, frequency: 7.0, bias: 0.1}\n"


def through(block: str) -> str:
    """The wave through the block, its output integrated by i."""
    return (SIM + "blocks:\n" + WAVE + f"  b: {block}\n  i: {{type: integrator}}\n"
            "connections: [[wave.y, b.u], [b.y, i.u]]\n")


def source(block: str) -> str:
    """The source block integrated by i."""
    return SIM + f"blocks:\n  b: {block}\n  i: {{type: integrator}}\nconnections: [[b.y, i.u]]\n"


CASES = {
    "saturation": through("{type: saturation, lower: -0.8, upper: 1.0}"),
    "relay": through("{type: relay, on_threshold: 0.5, off_threshold: -0.5, on_value: 1.0, "
                     "off_value: -1.0}"),
    "integrator_limits": through("{type: integrator, x0: 0.0, lower: -0.05, upper: 0.08}"),
    "lookup_table": through("{type: lookup_table, breakpoints: [-1.0, 0.0, 0.5, 1.2], "
                            "values: [1.0, 0.0, 2.0, -1.0], interpolation: nearest}"),
    "step": source("{type: step, time: 0.2503, initial: 0.5, final: 2.0}"),
    "pulse": source("{type: pulse, amplitude: 3.0, period: 0.3, duty: 0.37, delay: 0.05}"),
    "table": source("{type: table, time: [0.0, 0.33, 0.61], values: [1.0, -2.0, 0.5], "
                    "interpolation: previous}"),
    "discrete_transfer_function": through("{type: discrete_transfer_function, numerator: "
                                          "[0.5], denominator: [1.0, -0.5], sample_time: "
                                          "0.01}"),
    "discrete_pid": through("{type: discrete_pid, kp: 1.0, ki: 2.0, kd: 0.1, n: 20.0, "
                            "sample_time: 0.01}"),
}
ME_CASES = ("relay", "integrator_limits")
#: the signal compared: the integral of the block's output (or the limited integrator's own)
SIGNAL = {name: ("b.y", "b.y[0]") if name == "integrator_limits" else ("i.y", "i.y[0]")
          for name in CASES}


def diagram(name: str) -> cosim.Diagram:
    return cosim.diagram_from_text(CASES[name], overrides={"simulation.engine": "interpreted"})


@pytest.fixture(scope="module")
def masters():
    """The master's run of each case: (grid times, grid values, event times)."""
    runs = {}
    for name in CASES:
        run = cosim.run(diagram(name))
        assert run.summary["engine"] == "interpreted"
        runs[name] = (*grid_values(run.time, run[SIGNAL[name][0]]), [e[0] for e in run.events])
    return runs


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """Each case exported as one FMU of all its blocks, FMI 2 and 3 (CS, and ME for
    ME_CASES): {(name, version): path}."""
    folder = tmp_path_factory.mktemp("library_fmus")
    paths = {}
    for name in CASES:
        d = diagram(name)
        kinds = "both" if name in ME_CASES else "cs"
        for version in ("2", "3"):
            paths[(name, version)] = export_fmu(d, list(d.blocks),
                                                folder / f"{name}{version}.fmu", version,
                                                kinds).path
    return paths


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", list(CASES))
def test_co_simulation_gives_the_masters_numbers(fmus, masters, name, version):
    assert validate_fmu(str(fmus[(name, version)])) == []
    result = simulate_fmu(str(fmus[(name, version)]), stop_time=T_END, fmi_type="CoSimulation",
                          output_interval=STEP)
    t_master, y_master, events = masters[name]
    time, values = grid_values(result["time"], result[SIGNAL[name][1]])
    assert len(time) == len(t_master) == round(T_END / STEP) + 1
    assert np.max(np.abs(time - t_master)) < 1e-12
    assert np.max(np.abs(values - y_master)) <= CS_TOLERANCE
    if not name.startswith("discrete"):
        assert events, "the case has events"         # not a trivially continuous run


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", ME_CASES)
def test_model_exchange_in_fmpy_finds_the_masters_events(fmus, masters, name, version):
    result = simulate_fmu(str(fmus[(name, version)]), stop_time=T_END, fmi_type="ModelExchange",
                          output_interval=STEP, relative_tolerance=1e-12)
    t_master, y_master, events = masters[name]
    times = result["time"]
    fmpy_events = times[np.nonzero(np.diff(times) == 0)[0]]      # two rows at an event
    assert events
    for t in events:
        assert np.min(np.abs(fmpy_events - t)) <= ME_EVENT_TOLERANCE, t
    time, values = grid_values(times, result[SIGNAL[name][1]])
    assert np.max(np.abs(time - t_master)) < 1e-12
    assert np.max(np.abs(values - y_master)) <= ME_VALUE_TOLERANCE
