"""``simulation.method: bdf | radau`` on the co-simulation master: the continuous system
(native blocks and joined model-exchange FMUs) integrated by scipy's implicit methods
(``cosim.solvers.implicit``), and the stiffness warning of RK4 runs
(``cosim.solvers.stiffness``). Robertson's kinetics written with native blocks."""
from __future__ import annotations

import math

import numpy as np
import pytest

import cosim
from cosim.core.errors import SettingError
from cosim.core.settings import SimulationSettings
from cosim.loading.loader import load_diagram
from cosim.solvers.stiffness import rk4_stable, stiff_mode
from tests.fmu_helpers import build_fmus, compiler

ROBERTSON = """\
simulation: {t_end: 1.0, step: 0.001, error_estimate: none, method: METHOD, rtol: 1.0e-8,
             atol: 1.0e-12}
blocks:
  y: {type: integrator, x0: [1.0, 0.0, 0.0]}
  split: {type: demux, sizes: [1, 1, 1]}
  p23: {type: product, ops: "**"}
  p22: {type: product, ops: "**"}
  terms: {type: mux, sizes: [1, 1, 1]}
  rates: {type: gain, K: [[-0.04, 1.0e4, 0.0], [0.04, -1.0e4, -3.0e7], [0.0, 0.0, 3.0e7]]}
connections:
  - [y.y, split.u]
  - [split.y2, p23.u1]
  - [split.y3, p23.u2]
  - [split.y2, p22.u1]
  - [split.y2, p22.u2]
  - [split.y1, terms.u1]
  - [p23.y, terms.u2]
  - [p22.y, terms.u3]
  - [terms.y, rates.u]
  - [rates.y, y.u]
"""


def robertson(folder, method: str, **overrides):
    path = folder / f"robertson_{method}.yaml"
    path.write_text(ROBERTSON.replace("METHOD", method))
    return cosim.run(load_diagram(path, {f"simulation.{k}": v for k, v in overrides.items()}))


def reference(times: np.ndarray) -> np.ndarray:
    from scipy.integrate import solve_ivp

    def f(t, y):
        return [-0.04 * y[0] + 1e4 * y[1] * y[2],
                0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] ** 2, 3e7 * y[1] ** 2]
    return solve_ivp(f, (0.0, times[-1]), [1.0, 0.0, 0.0], method="Radau", rtol=1e-12,
                     atol=1e-16, t_eval=times).y


@pytest.mark.slow
@pytest.mark.parametrize("method", ["bdf", "radau"])
def test_native_robertson_with_an_implicit_method(tmp_path, method):
    run = robertson(tmp_path, method)
    assert run.summary["status"] == "ok", run.summary.get("message")
    assert run.summary["engine"] == "interpreted"
    exact = reference(run.time)
    for k in range(3):
        assert np.max(np.abs(run["y.y"][:, k] - exact[k])) < 1e-8


def test_rk4_on_robertson_warns_that_it_is_stiff(tmp_path, caplog):
    for engine in ("interpreted", "generated"):
        caplog.clear()
        with caplog.at_level("WARNING"):
            run = robertson(tmp_path, "rk4", engine=engine, t_end=0.1)
        assert run.summary["status"] == "ok" and run.summary["engine"] == engine
        stiff = [r.getMessage() for r in caplog.records if "stiff for RK4" in r.getMessage()]
        assert len(stiff) == 1, (engine, stiff)
        assert "simulation.method: bdf" in stiff[0] and "(y)" in stiff[0]


def test_a_slow_system_does_not_warn(tmp_path, caplog):
    path = tmp_path / "lag.yaml"
    path.write_text("""\
simulation: {t_end: 1.0, step: 0.001}
blocks:
  lag: {type: state_space, A: [[-100.0]], B: [[100.0]], C: [[1.0]]}
  one: {type: constant, value: [1.0]}
connections:
  - [one.y, lag.u]
""")
    with caplog.at_level("WARNING"):
        run = cosim.run(cosim.load(path))
    assert run.summary["status"] == "ok"
    assert not [r for r in caplog.records if "stiff" in r.getMessage()]


def test_a_stiff_linear_system_bdf_against_its_exact_solution(tmp_path, caplog):
    """lambda = -1e4 1/s at h = 1 ms: RK4 diverges (and warned first); BDF follows
    y = 1 - exp(-1e4 t) to its tolerance."""
    path = tmp_path / "fast.yaml"
    path.write_text("""\
simulation: {t_end: 0.05, step: 0.001, error_estimate: none, method: METHOD}
blocks:
  lag: {type: state_space, A: [[-1.0e4]], B: [[1.0e4]], C: [[1.0]]}
  one: {type: constant, value: [1.0]}
connections:
  - [one.y, lag.u]
""".replace("METHOD", "bdf"))
    run = cosim.run(cosim.load(path))
    assert run.summary["status"] == "ok", run.summary.get("message")
    exact = 1.0 - np.exp(-1e4 * run.time)
    assert np.max(np.abs(run["lag.y"][:, 0] - exact)) < 1e-6
    with caplog.at_level("WARNING"):
        rk4 = cosim.run(load_diagram(path, {"simulation.method": "rk4"}))
    assert rk4.summary["status"] == "diverged"
    assert any("stiff for RK4" in r.getMessage() for r in caplog.records)


def test_the_stiffness_estimate():
    assert rk4_stable(-2.7) and not rk4_stable(-2.8) and rk4_stable(2.8j) and not rk4_stable(2.9j)
    f = lambda t, x: [-1.0 * x[0], -3000.0 * x[1]]
    assert stiff_mode(f, 0.0, [1.0, 1.0], 1e-3) == pytest.approx(-3000.0, rel=1e-5)
    assert stiff_mode(f, 0.0, [1.0, 1.0], 1e-4) is None


@pytest.mark.parametrize("values, expected", [
    ({"method": "bdf", "coupling": "jacobi"}, "coupling"),
    ({"method": "radau", "engine": "generated"}, "interpreted engine"),
    ({"method": "bdf", "step_control": {"tolerance": 1e-6}}, "step_control"),
    ({"method": "rk4", "solver": "monolithic"}, "monolithic"),
    ({"method": "cvode"}, "must be one of"),
])
def test_methods_that_do_not_fit_are_refused(values, expected):
    with pytest.raises(SettingError, match=expected):
        SimulationSettings.from_dict({"t_end": 1.0, **values})


def test_monolithic_takes_the_lower_case_names():
    assert SimulationSettings.from_dict({"solver": "monolithic", "method": "bdf"}).method == "BDF"
    settings = SimulationSettings.from_dict({"method": "Radau"})
    assert settings.implicit_method == "radau"
    assert SimulationSettings.from_dict({}).implicit_method is None


@pytest.mark.slow
@pytest.mark.needs_cc
@pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")
def test_robertson_fmu_joined_by_simulation_method_agrees_with_fmpy(tmp_path):
    """The ME FMU joins the master's continuous system, integrated by BDF: within 1e-6
    of fmpy's CVode (measured 4.4e-8)."""
    import fmpy
    build_fmus(tmp_path, "robertson_me")
    path = tmp_path / "rf.yaml"
    path.write_text("""\
simulation: {t_end: 1.0, step: 0.001, error_estimate: none, method: bdf, rtol: 1.0e-8,
             atol: 1.0e-12}
blocks:
  r: {type: fmu, path: robertson_me.fmu, record: [y1, y2, y3]}
""")
    run = cosim.run(cosim.load(path))
    assert run.summary["status"] == "ok", run.summary.get("message")
    theirs = fmpy.simulate_fmu(str(tmp_path / "robertson_me.fmu"), fmi_type="ModelExchange",
                               stop_time=1.0, output_interval=0.001, relative_tolerance=1e-8,
                               output=["y1", "y2", "y3"])
    for name in ("y1", "y2", "y3"):
        other = np.interp(run.time, theirs["time"], theirs[name])
        assert np.max(np.abs(run[f"r.{name}"][:, 0] - other)) < 1e-6, name
    assert math.isclose(run["r.y1"][-1, 0] + run["r.y2"][-1, 0] + run["r.y3"][-1, 0], 1.0,
                        abs_tol=1e-9)
