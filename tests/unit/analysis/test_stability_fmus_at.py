"""The stability predictor with a nonlinear co-simulation FMU at an operating time T:
a first-order lag whose rate gain depends on its state, dx/dt = (1 + x^2) (u - x),
exported by the project's own export (FMI 2 CS), in a loop with u = 3 (2 - x). The
master runs the real FMU to T, the FMU is identified from its own step responses from
its state there (cosim.analysis.cs_fmu_map), and the predicted largest stable step is
compared with real runs of the FMU started from that state."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.analysis.linearize import OperatingPoint
from cosim.analysis.stability import largest_stable_step, step_map
from cosim.cli.main import main
from cosim.core.errors import LinearizationError

pytestmark = pytest.mark.needs_cc

NATIVE = """
simulation: {t_end: 10.0, step: 0.01, coupling: jacobi, error_estimate: none}
blocks:
  lag: {type: integrator, x0: 0.0}
  rate: {type: expression, expression: "(1 + x**2)*(u - x)", inputs: [u, x]}
  ctrl: {type: expression, expression: "3*(2 - v)", inputs: [v]}
connections:
  - [rate.y, lag.u]
  - [lag.y, rate.x]
  - [ctrl.y, rate.u]
  - [lag.y, ctrl.v]
"""
LOOP = """
simulation: {{t_end: {t_end}, step: {h}, coupling: jacobi, error_estimate: none}}
blocks:
  lag: {{type: fmu, path: {path}, interface: cs, inputs: {{u: ['rate.u[0]']}},
        outputs: {{y: ['lag.y[0]']}}, parameters: {{'lag.state[0]': {x0}}}}}
  ctrl: {{type: expression, expression: "3*(2 - v)", inputs: [v]}}
connections:
  - [ctrl.y, lag.u]
  - [lag.y, ctrl.v]
"""
T = 5.0


@pytest.fixture(scope="module")
def path(tmp_path_factory):
    """The lag and its state-dependent rate exported as one FMI 2 CS FMU."""
    out = tmp_path_factory.mktemp("lag") / "lag.fmu"
    try:
        cosim.export_fmu(cosim.diagram_from_text(NATIVE), ["lag", "rate"], out,
                         fmi_version="2", interface="cs")
    except cosim.CosimError as error:
        pytest.skip(f"cannot export the FMU: {error}")
    return out


def loop(path, h=0.01, t_end=10.0, x0=0.0) -> cosim.Diagram:
    return cosim.diagram_from_text(LOOP.format(path=path, h=h, t_end=t_end, x0=x0))


def state_at_T(path) -> float:
    results = cosim.run(loop(path, t_end=T))
    return float(np.asarray(results["lag.y"]).ravel()[-1])


def real_run_grows(path, h: float, x_T: float, steps: int = 400) -> bool:
    """The FMU started from its state at T, 1e-4 off: does the deviation grow?"""
    results = cosim.run(loop(path, h=h, t_end=round(steps * h, 12), x0=x_T + 1e-4))
    y = np.asarray(results["lag.y"], dtype=float).ravel()
    return results.status != "ok" or not np.all(np.isfinite(y)) or abs(y[-1] - x_T) > 1e-4


def test_the_fmu_is_identified_from_its_state_at_T(path):
    """At T the run has settled at x = 1.5 (3 (2 - x) = x): the FMU's map there is of
    order 1 and reproduces its measured responses; the map's one eigenvalue is the
    deviation's ratio from one step to the next in a real run from that state."""
    found = step_map(loop(path), OperatingPoint(t=T), step=0.1)
    assert [(name, order) for name, order, _ in found.identified] == [("lag", 1)]
    assert found.identified[0][2] < 1e-6
    x_T = state_at_T(path)
    assert x_T == pytest.approx(1.5, abs=1e-9)
    results = cosim.run(loop(path, h=0.1, t_end=1.0, x0=x_T + 1e-4))
    y = np.asarray(results["lag.y"], dtype=float).ravel() - x_T
    eigenvalue = float(np.linalg.eigvals(found.phi)[0].real)
    assert y[2] / y[1] == pytest.approx(eigenvalue, rel=1e-3)


def test_a_transient_at_t_start_is_not_one_linear_map(path):
    """At t_start the FMU is driven hard (u - x = 6): its responses from there are not
    those of one linear map (the state moves through the nonlinearity), so the
    identification refuses; at T it succeeds (above)."""
    with pytest.raises(LinearizationError, match="not identified"):
        step_map(loop(path), step=0.1)


@pytest.mark.slow
def test_largest_stable_step_at_T_agrees_with_real_runs_from_T(path):
    predicted = largest_stable_step(loop(path), OperatingPoint(t=T))
    x_T = state_at_T(path)
    low, high = 0.05, 0.5
    assert not real_run_grows(path, low, x_T) and real_run_grows(path, high, x_T)
    while high - low > 1e-3 * low:
        middle = 0.5 * (low + high)
        if real_run_grows(path, middle, x_T):
            high = middle
        else:
            low = middle
    assert predicted == pytest.approx(low, rel=0.05)


def test_validate_stability_at(path, tmp_path, capsys):
    diagram = tmp_path / "loop.yaml"
    diagram.write_text(LOOP.format(path=path, h=0.01, t_end=10.0, x0=0.0))
    assert main(["validate", str(diagram), "--at", "5"]) == 2
    assert "--at T applies to --stability" in capsys.readouterr().err
    assert main(["validate", str(diagram), "--stability", "--at", "20", "--load"]) == 2
    assert "--at 20: outside the run" in capsys.readouterr().err
    assert main(["validate", str(diagram), "--stability", "--at", "5", "--load"]) == 0
    out = capsys.readouterr().out
    assert "FMU 'lag' identified by its state get/set: order 1" in out
    assert "stable; largest stable step 0.15" in out


def test_a_state_given_for_an_fmu_diagram_is_refused(path):
    with pytest.raises(LinearizationError, match="its state cannot be given"):
        step_map(loop(path), OperatingPoint(t=T, states={"ctrl": []}))
