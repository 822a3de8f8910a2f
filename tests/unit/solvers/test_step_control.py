"""Step control: the communication step adapted to an error estimate, with rollback.

A unit step at t_s = 0.5037 s (between output points) into a lag 20/(s + 20): exact
y = 1 - exp(-20 (t - t_s)) after t_s. A fixed step puts the jump inside a step, an O(h)
error (measured: 1.0e-3 at 0.1 ms, 20000 steps); step control rejects the steps across
the jump until it is bracketed, and takes the output interval (0.1 s) elsewhere.
"""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.fmi.importer.block import CoSimulationFmu

T_JUMP = 0.5037
NATIVE = """
simulation: {{t_end: 2.0, step: {step}, error_estimate: {estimate} {control}}}
blocks:
  src: {{type: disturbance, form: step, amplitude: 1.0, start: 0.5037, size: 1}}
  lag: {{type: transfer_function, cutoff: 20.0}}
connections:
  - [src.d, lag.u]
"""


def exact(t: np.ndarray) -> np.ndarray:
    return np.where(t > T_JUMP, 1.0 - np.exp(-20.0 * (t - T_JUMP)), 0.0)


def run(text: str) -> tuple[cosim.Results, float]:
    results = cosim.run(cosim.diagram_from_text(text))
    assert results.summary["status"] == "ok", results.summary.get("message")
    return results, float(np.max(np.abs(results["lag.y[0]"] - exact(results.time))))


def native(step: str = "0.1", control: str = "", estimate: str = "none") -> str:
    return NATIVE.format(step=step, control=control, estimate=estimate)


def test_a_native_step_change_takes_few_steps_and_rolls_back_native_state():
    controlled, error = run(native(control=", step_control: {tolerance: 0.00000001}"))
    stats = controlled.summary["step_control"]
    assert controlled.summary["engine"] == "interpreted"
    assert stats["rejected"] > 0 and stats["rollback"] == "native and FMU states"
    assert stats["steps"] < 200 and error < 2e-6           # measured 66 steps, 6.3e-7
    assert len(controlled.time) == 21                      # still the 0.1 s output grid
    fixed, fixed_error = run(native(step="0.0001"))
    assert fixed_error > 100 * error                       # 20000 steps: 1.0e-3


def test_a_tighter_tolerance_is_more_accurate():
    _, loose = run(native(control=", step_control: {tolerance: 0.000001}"))
    _, tight = run(native(control=", step_control: {tolerance: 0.00000001}"))
    assert tight < loose / 10


def test_the_estimate_of_a_step_controlled_run_is_within_3x():
    results, error = run(native(control=", step_control: {tolerance: 0.00000001}",
                                estimate="halving"))
    estimate = results.summary["error_estimate"]
    assert estimate["method"].startswith("tolerance tenth")
    assert error / 3 < estimate["signals"]["lag.y"] < 3 * error


@pytest.fixture(scope="module")
def step_fmu(tmp_path_factory):
    """The unit step source exported as an FMI 2 co-simulation FMU (it can get and set
    its state)."""
    folder = tmp_path_factory.mktemp("step")
    source = cosim.diagram_from_text(native())
    try:
        return cosim.export_fmu(source, ["src"], folder / "src.fmu", fmi_version="2",
                                interface="cs").path
    except cosim.CosimError as error:
        pytest.skip(f"cannot export the FMU: {error}")


def with_fmu(fmu, step: str = "0.1", control: str = "") -> str:
    return native(step, control).replace(
        "{type: disturbance, form: step, amplitude: 1.0, start: 0.5037, size: 1}",
        f"{{type: fmu, path: {fmu}, interface: cs, outputs: {{d: ['src.d[0]']}}}}")


@pytest.mark.needs_cc
def test_a_step_change_inside_an_fmu_is_tracked_with_rollback(step_fmu):
    controlled, error = run(with_fmu(step_fmu, control=", step_control: {tolerance: 0.00000001}"))
    stats = controlled.summary["step_control"]
    assert stats["rejected"] > 0 and stats["rollback"] == "native and FMU states"
    assert stats["steps"] < 200 and error < 1e-6           # measured 78 steps, 2.9e-7
    fixed, fixed_error = run(with_fmu(step_fmu, step="0.0001"))
    assert fixed.summary["steps"] == 20000 and fixed_error > 100 * error   # 1.0e-3


@pytest.mark.needs_cc
def test_an_fmu_that_cannot_save_its_state_is_adapted_forward_only(step_fmu, monkeypatch):
    monkeypatch.setattr(CoSimulationFmu, "can_save_state", lambda self: False)
    controlled, _ = run(with_fmu(step_fmu, control=", step_control: {tolerance: 0.00000001}"))
    stats = controlled.summary["step_control"]
    assert stats["rejected"] == 0 and stats["rollback"].startswith("forward only: src")
    # the step across the jump cannot be redone: the lag saw the extrapolated 0 over it
    # (0.85 off at 0.6 s, as exact - 0); that decays as exp(-20 t), and the steps after it
    # are made small, so from 1 s the run is within 1e-3 again
    error = np.abs(controlled["lag.y[0]"] - exact(controlled.time))
    assert error[controlled.time == pytest.approx(0.6)] == pytest.approx(
        exact(np.array([0.6]))[0], abs=1e-3)
    assert np.max(error[controlled.time >= 1.0]) < 1e-3


@pytest.mark.parametrize("control, message", [
    ("{min_step: 0.001}", "must be a mapping with a tolerance"),
    ("{tolerance: 0.001, tol: 1}", "unknown key 'tol'"),
    ("{tolerance: -1}", "tolerance must be a finite number > 0"),
    ("{tolerance: .inf}", "tolerance must be a finite number > 0"),
    ("{tolerance: 0.001, max_step: 1.0}", "larger than the output interval"),
    ("0.001", "must be a mapping"),
])
def test_bad_step_control_is_one_line_with_file_and_line(cli, write_yaml, control, message):
    path = write_yaml(native(control=f", step_control: {control}"))
    code, out, err = cli("validate", path)
    assert code == 2 and err.count("\n") == 1, err
    assert f"{path}:1:" in err and message in err       # the simulation line


def test_step_control_needs_the_continuous_coupling(cli, write_yaml):
    path = write_yaml(native(control=", coupling: jacobi, step_control: {tolerance: 0.001}"))
    code, _, err = cli("run", path, "--out", str(path.parent / "out"))
    assert code == 2 and "needs solver: cosim and coupling: continuous" in err
