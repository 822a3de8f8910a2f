"""Model-exchange FMUs integrated by scipy's implicit methods (``integrator: bdf | radau``):
Robertson's stiff kinetics (tests/fmus/robertson_me.c, no outputs, its states recorded)
against fmpy's CVode and a tight scipy reference; time and state events on that path; the
option refused where it does not apply."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cosim
from cosim.cli.main import main
from tests.fmu_helpers import build_fmus, compiler

pytestmark = [pytest.mark.needs_cc, pytest.mark.slow,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    return build_fmus(tmp_path_factory.mktemp("implicit"), "robertson_me", "bouncing_ball_me",
                      "van_der_pol_me", "filter_cs")


def robertson(folder: Path, integrator: str, name: str, t_end: float = 1.0):
    path = folder / name
    path.write_text(f"""\
simulation: {{t_end: {t_end}, step: 0.001, error_estimate: none}}
blocks:
  r:
    type: fmu
    path: robertson_me.fmu
    record: [y1, y2, y3]
    integrator: {integrator}
    tolerance: 1e-8
    atol: 1e-12
""")
    return cosim.run(cosim.load(path))


def robertson_reference(times: np.ndarray) -> np.ndarray:
    from scipy.integrate import solve_ivp

    def f(t, y):
        return [-0.04 * y[0] + 1e4 * y[1] * y[2],
                0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] ** 2, 3e7 * y[1] ** 2]
    return solve_ivp(f, (0.0, times[-1]), [1.0, 0.0, 0.0], method="Radau", rtol=1e-12,
                     atol=1e-16, t_eval=times).y


@pytest.mark.parametrize("integrator", ["bdf", "radau"])
def test_robertson_with_an_implicit_method(fmus, integrator):
    run = robertson(fmus, integrator, f"rob_{integrator}.yaml")
    assert run.summary["status"] == "ok", run.summary.get("message")
    assert run.summary["engine"] == "interpreted"
    exact = robertson_reference(run.time)
    for k, name in enumerate(("y1", "y2", "y3")):
        assert np.max(np.abs(run[f"r.{name}"][:, 0] - exact[k])) < 1e-8, name
    # mass is conserved: y1 + y2 + y3 = 1
    total = run["r.y1"][:, 0] + run["r.y2"][:, 0] + run["r.y3"][:, 0]
    assert np.max(np.abs(total - 1.0)) < 1e-9


def test_robertson_agrees_with_fmpys_cvode(fmus):
    import fmpy
    run = robertson(fmus, "bdf", "rob_fmpy.yaml")
    reference = fmpy.simulate_fmu(str(fmus / "robertson_me.fmu"), fmi_type="ModelExchange",
                                  stop_time=1.0, output_interval=0.001,
                                  relative_tolerance=1e-8, output=["y1", "y2", "y3"])
    for name in ("y1", "y2", "y3"):
        theirs = np.interp(run.time, reference["time"], reference[name])
        assert np.max(np.abs(run[f"r.{name}"][:, 0] - theirs)) < 1e-6, name


def test_state_events_on_the_implicit_path(fmus):
    """The bouncing ball: bounces located by solve_ivp's events agree with RK4's (located
    by regula falsi) to the step's accuracy."""
    runs = {}
    for integrator in ("rk4", "bdf"):
        path = fmus / f"ball_{integrator}.yaml"
        path.write_text(f"""\
simulation: {{t_end: 2.0, step: 0.001, error_estimate: none, engine: interpreted}}
blocks:
  b: {{type: fmu, path: bouncing_ball_me.fmu, integrator: {integrator}, tolerance: 1e-9,
      atol: 1e-12}}
  zero: {{type: constant, value: [0.0]}}
connections:
  - [zero.y, b.a_ext]
""")
        diagram = cosim.load(path)
        runs[integrator] = (cosim.run(diagram), diagram.blocks["b"].event_times)
    (rk4, rk4_events), (bdf, bdf_events) = runs["rk4"], runs["bdf"]
    assert bdf.summary["status"] == "ok", bdf.summary.get("message")
    assert len(bdf_events) == len(rk4_events) >= 2
    assert np.max(np.abs(np.array(bdf_events) - np.array(rk4_events))) < 1e-6
    assert np.max(np.abs(bdf["b.h"] - rk4["b.h"])) < 1e-5


def test_a_time_event_on_the_implicit_path(fmus):
    path = fmus / "vdp_bdf.yaml"
    path.write_text("""\
simulation: {t_end: 0.5, step: 0.001, error_estimate: none}
blocks:
  v: {type: fmu, path: van_der_pol_me.fmu, integrator: radau, tolerance: 1e-10,
      atol: 1e-12, parameters: {time_event: 0.2005}}
  zero: {type: constant, value: [0.0]}
connections:
  - [zero.y, v.u]
""")
    diagram = cosim.load(path)
    run = cosim.run(diagram)
    assert run.summary["status"] == "ok", run.summary.get("message")
    assert any(abs(t - 0.2005) < 1e-12 for t in diagram.blocks["v"].event_times)
    from cosim.loading.loader import load_diagram
    rk4 = cosim.run(load_diagram(path, {"v.integrator": "rk4"}))
    assert np.max(np.abs(run["v.x"] - rk4["v.x"])) < 1e-9


def test_the_integrator_option_on_a_cs_fmu_is_refused(fmus, capsys):
    path = fmus / "cs_bdf.yaml"
    path.write_text("""\
simulation: {t_end: 0.1, step: 0.01}
blocks:
  f: {type: fmu, path: filter_cs.fmu, integrator: bdf}
""")
    assert main(["run", str(path), "--out", str(fmus / "out_cs_bdf")]) == 2
    err = capsys.readouterr().err
    assert "integrator: bdf applies to the model-exchange interface only" in err
    assert f"{path}:3:" in err


# -- an ME FMU without continuous states: its time events --------------------------------------
def test_time_events_of_an_me_fmu_without_states(tmp_path):
    """tests/fmus/stair_me (no state, a counter going up at t = 1, 2, 3 s): it steps
    itself, so its time events are handled (they were never, when it joined the continuous
    system: only blocks with states are the master's); at an event time the value after
    it, as fmpy's second row there."""
    import fmpy
    from tests.fmu_helpers import build_fmu
    fmu = build_fmu("stair_me", tmp_path)
    path = tmp_path / "stair.yaml"
    path.write_text("""\
simulation: {t_end: 3.5, step: 0.25, error_estimate: none}
blocks:
  s: {type: fmu, path: stair_me.fmu}
""")
    run = cosim.run(cosim.load(path))
    assert run.summary["status"] == "ok", run.summary.get("message")
    assert run.summary["engine"] == "interpreted"
    assert "has no continuous state" in run.summary["engine_reason"]
    reference = fmpy.simulate_fmu(str(fmu), stop_time=3.5, output_interval=0.25,
                                  output=["counter"])
    after = {float(t): float(v) for t, v in reference.tolist()}     # the later row wins
    assert [float(v) for v in run["s.counter"][:, 0]] == [after[float(t)] for t in run.time]
    assert run["s.counter"][-1, 0] == 4.0
