"""Exported FMUs expose a discrete block's discrete state (issue 22): a local variable
``<block>.discrete[k]`` with variability discrete, FMI 2 and FMI 3, that fmpy records;
its value at a point is the state after the updates at the last instant reached (at t
in [t_k, t_k+1): d_k+1). Against the difference equation computed by hand from the
master's plant output (the discrete PI) and against the analytic input (a unit delay of
a sine)."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

import cosim
from cosim.fmi.exporter.package import export_fmu
from tests.hybrid_blocks import DiscretePI, FirstOrder, diagram

pytestmark = [pytest.mark.needs_cc, pytest.mark.slow]
STEP, PERIOD = 1e-3, 0.01


def last_rows(time) -> np.ndarray:
    """The last row at each time (after an event there)."""
    return np.append(np.diff(np.asarray(time)) > 0, True)


def instant_index(time) -> np.ndarray:
    """k such that t_k <= t < t_k+1 (t_k = k PERIOD)."""
    return np.floor(np.asarray(time) / PERIOD + 1e-6).astype(int)


@pytest.fixture(scope="module")
def pi_fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("discrete_state")
    d = diagram(DiscretePI("pi"), FirstOrder("plant"), t_end=0.2,
                connections=[("pi.u", "plant.u"), ("plant.y", "pi.y")])
    return d, {v: export_fmu(d, ["pi", "plant"], folder / f"pi{v}.fmu", v, "both").path
               for v in ("2", "3")}


@pytest.mark.parametrize("version", ["2", "3"])
def test_the_discrete_state_is_a_local_discrete_variable(pi_fmus, version):
    _, paths = pi_fmus
    variables = {v.name: v for v in read_model_description(str(paths[version])).modelVariables}
    d = variables["pi.discrete[0]"]
    assert (d.causality, d.variability) == ("local", "discrete")


@pytest.mark.parametrize("interface, tolerance", [("CoSimulation", 1e-12),
                                                  ("ModelExchange", 1e-8)])
@pytest.mark.parametrize("version", ["2", "3"])
def test_fmpy_records_the_pis_integral_state(pi_fmus, version, interface, tolerance):
    """I_k+1 = I_k + ki T (r - y(t_k)), y from the master's run (measured: CS 0.0, bit for
    bit; ME, fmpy's CVode at rtol 1e-10, 1.2e-9)."""
    d, paths = pi_fmus
    run = cosim.run(d)
    keep = last_rows(run.time)
    on_instant = np.abs(run.time[keep] / PERIOD - np.round(run.time[keep] / PERIOD)) < 1e-9
    y = run["plant.y[0]"][keep][on_instant]
    integral = [0.0]
    for yk in y:
        integral.append(integral[-1] + 3.0 * PERIOD * (1.0 - yk))
    result = simulate_fmu(str(paths[version]), stop_time=0.2, output_interval=STEP,
                          fmi_type=interface, relative_tolerance=1e-10,
                          output=["pi.discrete[0]"])
    keep = last_rows(result["time"])
    time, recorded = result["time"][keep], result["pi.discrete[0]"][keep]
    expected = np.array(integral)[instant_index(time) + 1]
    assert len(time) > 150 and len(set(np.round(recorded, 9))) > 15   # it does change
    assert np.max(np.abs(recorded - expected)) <= tolerance


UNIT_DELAY = """simulation: {t_end: 0.2, step: 0.001, error_estimate: none}
blocks:
  wave: {type: sine, amplitude: 1.5, frequency: 3.7}
  delay: {type: unit_delay, sample_time: 0.01, initial: [0.25]}
  i: {type: integrator}
connections: [[wave.y, delay.u], [delay.y, i.u]]
"""


@pytest.mark.parametrize("version", ["2", "3"])
def test_fmpy_records_a_unit_delays_state_the_input_at_its_last_instant(tmp_path, version):
    d = cosim.diagram_from_text(UNIT_DELAY)
    path = export_fmu(d, ["wave", "delay", "i"], tmp_path / f"delay{version}.fmu", version,
                      "cs").path
    result = simulate_fmu(str(path), stop_time=0.2, output_interval=STEP,
                          output=["delay.discrete[0]", "delay.y[0]"])
    time = result["time"]
    k = instant_index(time)
    expected = 1.5 * np.sin(3.7 * k * PERIOD)                 # frequency in rad/s
    assert np.max(np.abs(result["delay.discrete[0]"] - expected)) <= 1e-12
    assert result["delay.y[0]"][0] == 0.25                 # y_0 = the initial state
