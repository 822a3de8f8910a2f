"""FMU blocks against fmpy's own simulate_fmu on FMUs not made by our exporter.

The FMUs are built from the C sources in tests/fmus/ (see tests/fmu_helpers.py): an FMI 2 CS
first-order filter and an FMI 2 ME bouncing ball (state event, time event, an input).
"""
from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest

import cosim
from cosim.cli.main import main
from tests.fmu_helpers import build_fmus, compiler, load_written

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    return build_fmus(tmp_path_factory.mktemp("fmus"), "filter_cs", "bouncing_ball_me")


FILTER = """
simulation: {{t_end: {t_end}, step: {step}, coupling: jacobi}}   # inputs held, as fmpy does
blocks:
  src: {{type: disturbance, form: sine, amplitude: [1.5], frequency: 7.0, size: 1}}
  f:
    type: fmu
    path: filter_cs.fmu
    inputs: {{u: [u]}}
    outputs: {{y: [y], yd: [yd]}}
    parameters: {{k: 2.0, T: 0.02, d: 0.5}}
  native: {{type: transfer_function, numerator: [2.0], denominator: [0.02, 1.0]}}
connections:
  - [src.d, f.u]
  - [src.d, native.u]
"""


def fmpy_input(time: np.ndarray, name: str, values: np.ndarray) -> np.ndarray:
    signals = np.zeros(len(time), dtype=[("time", float), (name, float)])
    signals["time"], signals[name] = time, values
    return signals


def test_cs_filter_matches_fmpy_simulate_fmu(fmus):
    results = cosim.run(load_written(fmus, FILTER.format(t_end=0.5, step=0.001)))
    assert results.summary["status"] == "ok"
    t, u = results.time, results["src.d"][:, 0]
    reference = fmpy.simulate_fmu(str(fmus / "filter_cs.fmu"), stop_time=0.5,
                                  output_interval=0.001, input=fmpy_input(t, "u", u),
                                  start_values={"k": 2.0, "T": 0.02, "d": 0.5},
                                  output=["y"])
    assert np.allclose(reference["time"], t, rtol=0, atol=1e-12)
    # the same binary doing the same steps on the same inputs: equal to rounding
    assert np.max(np.abs(results["f.y"][:, 0] - reference["y"])) < 1e-12
    assert np.max(np.abs(results["f.y"])) > 0.5          # the test is not trivially zero


def test_cs_filter_matches_the_native_transfer_function(fmus):
    # both advance k/(T s + 1) exactly under a zero-order hold
    results = cosim.run(load_written(fmus, FILTER.format(t_end=1.0, step=0.002)))
    assert np.max(np.abs(results["f.y"] - results["native.y"])) < 1e-12


def test_cs_feedthrough_comes_from_the_model_structure(fmus):
    d = load_written(fmus, FILTER.format(t_end=0.1, step=0.001))
    block = d.blocks["f"]
    assert block.feedthrough == {"y": (), "yd": ("u",)}
    assert [p.unit for p in block.input_ports] == ["N.m"]
    results = cosim.run(d)
    # yd = y + d u with the input of the same communication point (fed through)
    expected = results["f.y"][:, 0] + 0.5 * results["src.d"][:, 0]
    assert np.max(np.abs(results["f.yd"][:, 0] - expected)) < 1e-14


def test_default_mapping_is_one_port_per_variable(fmus):
    text = """
simulation: {t_end: 0.01, step: 0.001}
blocks:
  src: {type: constant, value: [1.0]}
  f: {type: fmu, path: filter_cs.fmu}
connections: [[src.y, f.u]]
"""
    block = load_written(fmus, text).blocks["f"]
    assert [p.name for p in block.input_ports] == ["u"]
    assert [p.name for p in block.output_ports] == ["y", "yd"]


def test_a_block_can_be_run_twice(fmus):
    d = load_written(fmus, FILTER.format(t_end=0.05, step=0.001))
    first, second = cosim.run(d), cosim.run(d)
    assert np.array_equal(first["f.y"], second["f.y"])


BALL = """
simulation: {{t_end: {t_end}, step: {step}, coupling: jacobi}}   # inputs held, as fmpy does
blocks:
  push: {{type: constant, value: [{a_ext}]}}
  ball:
    type: fmu
    path: bouncing_ball_me.fmu
    interface: me
    inputs: {{a: [a_ext]}}
    outputs: {{h: [h], v: [v]}}
    parameters: {parameters}
    substeps: {substeps}
connections:
  - [push.y, ball.a]
"""


def run_ball(fmus, t_end=2.0, step=0.01, a_ext=0.0, parameters="{}", substeps=1,
             coupling="jacobi"):
    d = load_written(fmus, BALL.format(t_end=t_end, step=step, a_ext=a_ext, parameters=parameters,
                                       substeps=substeps).replace("coupling: jacobi",
                                                                  f"coupling: {coupling}"))
    results = cosim.run(d)
    assert results.summary["status"] == "ok", results.summary
    return results, d.blocks["ball"]


def reference_ball(fmus, t_end, step, start_values=None, a_ext=None):
    kwargs = {}
    if a_ext is not None:
        kwargs["input"] = fmpy_input(np.array([0.0, t_end]), "a_ext", np.array([a_ext, a_ext]))
    return fmpy.simulate_fmu(str(fmus / "bouncing_ball_me.fmu"), fmi_type="ModelExchange",
                             stop_time=t_end, output_interval=step, relative_tolerance=1e-10,
                             start_values=start_values or {}, output=["h", "v"], **kwargs)


def on_grid(reference, time: np.ndarray) -> np.ndarray:
    """fmpy's rows at our grid times. fmpy adds a row before and after each event; at an
    event on a grid point the master's outputs are those after it (the last row)."""
    rows = np.searchsorted(reference["time"], time + 1e-9) - 1
    assert np.max(np.abs(reference["time"][rows] - time)) < 1e-9
    return reference[rows]


# Tolerance against fmpy: between bounces the ball's solution is a quadratic in t, which
# RK4 integrates exactly, and our event location is to 1e-12 s (the first bounce is checked
# against the analytic time); the difference is fmpy's CVode (rtol 1e-10) and its root
# finding, measured at most 1.1e-9 m in h, 8.5e-9 m/s in v and 7e-10 s in the bounce times
# (growing bounce by bounce). 1e-7 leaves a margin of ~10x.
ME_TOLERANCE = 1e-7


def bounce_times(reference) -> np.ndarray:
    t = reference["time"]
    return np.unique(np.round(t[1:][np.diff(t) == 0], 12))


@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_me_bouncing_ball_matches_fmpy_simulate_fmu(fmus, coupling):
    # jacobi: the FMU steps itself; continuous: it joins the master's continuous system,
    # whose events are located for the whole system: the same bounces either way
    results, ball = run_ball(fmus, t_end=2.0, step=0.01, coupling=coupling)
    reference = reference_ball(fmus, 2.0, 0.01)
    grid = on_grid(reference, results.time)
    assert np.max(np.abs(results["ball.h"][:, 0] - grid["h"])) < ME_TOLERANCE
    assert np.max(np.abs(results["ball.v"][:, 0] - grid["v"])) < ME_TOLERANCE
    ours = np.array(ball.event_times)
    theirs = bounce_times(reference)
    assert len(ours) == len(theirs) == 4
    assert np.max(np.abs(ours - theirs)) < 1e-8
    assert abs(ours[0] - np.sqrt(2.0 / 9.81)) < 1e-12       # the analytic first bounce


def test_me_bouncing_ball_comes_to_rest(fmus):
    results, _ = run_ball(fmus, t_end=3.0, step=0.01)
    assert np.all(results["ball.h"][-20:] == 0.0)
    assert np.all(results["ball.h"] >= -1e-12)


@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_me_time_event_and_input_match_fmpy(fmus, coupling):
    parameters = "{t_kick: 0.3, kick: 4.0}"
    results, ball = run_ball(fmus, t_end=1.5, step=0.005, a_ext=-1.0, parameters=parameters,
                             substeps=2, coupling=coupling)
    reference = reference_ball(fmus, 1.5, 0.005, {"t_kick": 0.3, "kick": 4.0}, a_ext=-1.0)
    grid = on_grid(reference, results.time)
    assert np.max(np.abs(results["ball.h"][:, 0] - grid["h"])) < ME_TOLERANCE
    assert np.max(np.abs(results["ball.v"][:, 0] - grid["v"])) < ME_TOLERANCE
    assert 0.3 in ball.event_times                   # the kick, handled exactly at t_kick
    i = int(np.searchsorted(results.time, 0.3 + 1e-9))
    assert results["ball.v"][i, 0] > 0.0             # it went up


def test_me_event_location_does_not_depend_on_the_step(fmus):
    _, coarse = run_ball(fmus, t_end=1.2, step=0.05)
    _, fine = run_ball(fmus, t_end=1.2, step=0.001, substeps=3)
    assert np.max(np.abs(np.array(coarse.event_times) - np.array(fine.event_times))) < 1e-11


def test_cs_error_midway_stops_with_the_logged_message(fmus, tmp_path, capsys):
    text = FILTER.format(t_end=0.5, step=0.001).replace("d: 0.5}", "d: 0.5, fail_time: 0.2}")
    results = cosim.run(load_written(fmus, text, "fail.yaml"))
    s = results.summary
    assert s["status"] == "failed"
    assert s["block"] == "f" and s["failed_at"] == pytest.approx(0.2)
    assert "fail_time = 0.2 s reached" in s["message"] and "error" in s["message"]
    assert results.time[-1] == pytest.approx(0.2)                  # results so far kept
    code = main(["run", str(fmus / "fail.yaml"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 4 and len(err.splitlines()) == 1
    assert "block 'f'" in err and "t = 0.2 s" in err and "fail_time = 0.2 s reached" in err
    assert (tmp_path / "out" / "results.csv.gz").exists()


def test_cs_discard_midway_stops_the_run(fmus):
    text = FILTER.format(t_end=0.5, step=0.001).replace("d: 0.5}", "d: 0.5, discard_time: 0.1}")
    s = cosim.run(load_written(fmus, text, "discard.yaml")).summary
    assert s["status"] == "failed" and s["failed_at"] == pytest.approx(0.1)
    assert "discard" in s["message"] and "cannot step past discard_time = 0.1 s" in s["message"]


def test_me_error_midway_stops_with_the_logged_message(fmus):
    d = load_written(fmus, BALL.format(t_end=1.0, step=0.01, a_ext=0.0,
                                  parameters="{fail_time: 0.25}", substeps=1))
    results = cosim.run(d)
    s = results.summary
    assert s["status"] == "failed" and s["block"] == "ball"
    assert 0.25 <= s["failed_at"] <= 0.26
    assert "fmi2GetDerivatives" in s["message"] and "failed on purpose" in s["message"]
    assert results.time[-1] == pytest.approx(0.25)


def test_monolithic_solver_refuses_an_me_fmu_with_events(fmus, capsys):
    path = fmus / "ball-mono.yaml"
    path.write_text(BALL.format(t_end=0.1, step=0.01, a_ext=0.0, parameters="{}",
                                substeps=1).replace("coupling: jacobi", "solver: monolithic"))
    assert main(["run", str(path), "--out", str(fmus / "ball-mono")]) == 2
    err = capsys.readouterr().err
    assert "model-exchange FMU with events" in err and err.count("\n") == 1


def test_monolithic_solver_refuses_an_fmu_block(fmus, capsys):
    path = fmus / "mono.yaml"
    path.write_text(FILTER.format(t_end=0.1, step=0.001).replace(
        "step: 0.001,", "step: 0.001, solver: monolithic,"))
    assert main(["run", str(path), "--out", str(fmus / "mono")]) == 2
    assert "steps itself" in capsys.readouterr().err


def test_a_diagram_with_an_fmu_says_why_it_cannot_run_compiled(fmus, capsys):
    path = fmus / "compiled.yaml"
    path.write_text(FILTER.format(t_end=0.1, step=0.01))
    code = main(["run", str(path), "--compiled", "--out", str(fmus / "out")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "engine: compiled" in err and "'f'" in err and "engine: interpreted" in err


def test_step_control_refuses_a_model_exchange_fmu(fmus, capsys):
    # its step doubling does not go through the event integrator: the bounces would be lost
    path = fmus / "ball-steps.yaml"
    path.write_text(BALL.format(t_end=0.1, step=0.01, a_ext=0.0, parameters="{}",
                                substeps=1).replace("coupling: jacobi",
                                                    "step_control: {tolerance: 0.000001}"))
    assert main(["run", str(path), "--out", str(fmus / "ball-steps")]) == 2
    err = capsys.readouterr().err
    assert "step_control does not handle model-exchange FMUs" in err and "'ball'" in err


def test_a_model_exchange_fmu_keeps_the_error_estimate_at_rk4s_order(fmus):
    # it joins the continuous system (no extrapolation): order 4, as for native blocks
    d = load_written(fmus, BALL.format(t_end=0.5, step=0.01, a_ext=0.0, parameters="{}",
                                       substeps=1).replace("coupling: jacobi",
                                                           "coupling: continuous"))
    assert cosim.run(d).summary["error_estimate"]["order"] == 4


def test_an_fmu_start_value_named_with_dots_is_set_by_a_quoted_path(fmus):
    # the variable is 'k' here; a dotted name goes the same way through the quoted key
    base = {"simulation.t_end": 0.1, "simulation.error_estimate": "none"}
    path = fmus / "quoted.yaml"
    path.write_text(FILTER.format(t_end=0.1, step=0.001))
    one = cosim.run(cosim.load(path, base))
    two = cosim.run(cosim.load(path, {**base, 'f.parameters."k"': 4.0}))
    assert np.max(np.abs(two["f.y"] - 2.0 * one["f.y"])) < 1e-12     # y is k times the lag
