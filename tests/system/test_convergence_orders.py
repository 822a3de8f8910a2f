"""Convergence orders of the master's couplings, measured on systems with exact solutions.

A two-mass oscillator split into two blocks (each mass a ``state_space`` block fed the
other's position through the coupling spring): its exact solution is the matrix
exponential of the whole 4-state system. Measured orders (errors at h and h/2):

- continuous coupling (the default), both blocks native: RK4 over the whole system, 4;
- held inputs (Jacobi): 1, whatever the integrator;
- mass 2 as a co-simulation FMU (our exporter's, exact ZOH inside its doStep): with
  extrapolation 0 the coupling holds its input and output over the step, order 1; with
  linear extrapolation (the default), 2; quadratic, 2 as well (smaller errors, 5.2e-6
  against 3.2e-5 at 4 ms): the FMU holds the one input value it is given over its step,
  which caps the order at 2 however well the input is predicted.

And a sampled controller (``sample_time``) in a loop with a continuous plant: at the
sample instants it is the sampled-data system python-control's zero-order-hold
discretisation gives, to RK4's error inside the sample period.
"""
from __future__ import annotations

import math

import control
import numpy as np
import pytest
from scipy.linalg import expm

import cosim
from cosim.core.block_options import BlockOptions

M1, M2, K1, K2, K12 = 1.0, 2.0, 4.0, 3.0, 5.0
X0 = [1.0, 0.0]                     # mass 1 displaced 1 m, mass 2 at rest
T_END = 2.0

OSCILLATOR = """
simulation: {{t_end: {t_end}, step: {step}, error_estimate: none, coupling: {coupling}}}
blocks:
  mass1:
    type: state_space
    A: [[0.0, 1.0], [{a1}, 0.0]]
    B: [[0.0], [{b1}]]
    C: [[1.0, 0.0]]
    x0: [1.0, 0.0]
  mass2: {mass2}
connections:
  - [mass2.y, mass1.u]
  - [mass1.y, mass2.u]
"""
MASS2 = ("{type: state_space, A: [[0.0, 1.0], [%r, 0.0]], B: [[0.0], [%r]], C: [[1.0, 0.0]]}"
         % (-(K2 + K12) / M2, K12 / M2))


def oscillator_text(step: float, coupling: str = "continuous", mass2: str = MASS2) -> str:
    return OSCILLATOR.format(t_end=T_END, step=step, coupling=coupling, mass2=mass2,
                             a1=-(K1 + K12) / M1, b1=K12 / M1)


def exact_positions(t: np.ndarray) -> np.ndarray:
    """x1(t), x2(t) of the whole system from (1, 0, 0, 0)."""
    A = np.array([[0, 1, 0, 0], [-(K1 + K12) / M1, 0, K12 / M1, 0],
                  [0, 0, 0, 1], [K12 / M2, 0, -(K2 + K12) / M2, 0]])
    x0 = np.array([1.0, 0.0, 0.0, 0.0])
    return np.array([(expm(A * ti) @ x0)[[0, 2]] for ti in t])


def error_of(diagram: cosim.Diagram) -> float:
    results = cosim.run(diagram)
    assert results.summary["status"] == "ok"
    exact = exact_positions(results.time)
    got = np.column_stack([results["mass1.y[0]"], results["mass2.y[0]"]])
    return float(np.max(np.abs(got - exact)))


def order(errors: list[float]) -> float:
    return math.log2(errors[0] / errors[1])


@pytest.mark.parametrize("coupling, expected", [("continuous", 4.0), ("jacobi", 1.0)])
def test_native_split_oscillator(coupling, expected):
    errors = [error_of(cosim.diagram_from_text(oscillator_text(h, coupling)))
              for h in (0.02, 0.01)]
    assert abs(order(errors) - expected) < 0.15, errors
    if coupling == "continuous":
        assert errors[1] < 1e-6       # measured 3.7e-8: RK4 over the whole system


@pytest.fixture(scope="module")
def mass2_fmu(tmp_path_factory):
    """Mass 2 exported as an FMI 2 co-simulation FMU (its doStep: exact ZOH)."""
    folder = tmp_path_factory.mktemp("mass2")
    diagram = cosim.diagram_from_text(oscillator_text(0.01))
    try:
        return cosim.export_fmu(diagram, ["mass2"], folder / "mass2.fmu", fmi_version="2",
                                interface="cs").path
    except cosim.CosimError as error:
        pytest.skip(f"cannot export the FMU: {error}")


@pytest.mark.needs_cc
@pytest.mark.parametrize("extrapolation, expected", [(0, 1.0), (1, 2.0), (2, 2.0)])
def test_split_across_a_cosimulation_fmu(mass2_fmu, extrapolation, expected):
    fmu_block = ("{type: fmu, path: %s, interface: cs, inputs: {u: ['mass2.u[0]']}, "
                 "outputs: {y: ['mass2.y[0]']}, extrapolation: %d}"
                 % (mass2_fmu, extrapolation))
    errors = [error_of(cosim.diagram_from_text(oscillator_text(h, mass2=fmu_block)))
              for h in (0.004, 0.002)]
    assert abs(order(errors) - expected) < 0.1, errors       # measured 1.000, 2.000, 2.021


def test_sampled_controller_is_the_zoh_sampled_system():
    """Plant 1/(s + 1) (a state_space block), controller u = 2 (r - y) sampled every
    T = 50 ms from a 1 ms step: at the sample instants y is that of python-control's
    c2d(plant, T, 'zoh') closed with the gain, to RK4's error over each period."""
    T, h, t_end = 0.05, 0.001, 2.0
    diagram = cosim.diagram_from_text(f"""
        simulation: {{t_end: {t_end}, step: {h}, error_estimate: none}}
        blocks:
          r: {{type: constant, value: [1.0]}}
          e: {{type: sum, signs: "+-", size: 1}}
          controller: {{type: gain, k: [2.0], sample_time: {T}}}
          plant: {{type: state_space, A: [[-1.0]], B: [[1.0]], C: [[1.0]]}}
        connections:
          - [r.y, e.u1]
          - [plant.y, e.u2]
          - [e.y, controller.u]
          - [controller.y, plant.u]
        """)
    assert diagram.options_of("controller") == BlockOptions(sample_time=T)
    results = cosim.run(diagram)
    plant = control.c2d(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), T, "zoh")
    closed = control.feedback(control.ss([[0.0]], [[0.0]], [[0.0]], [[2.0]], T) * plant,
                              1)        # y = P K (r - y)
    n = int(round(t_end / T))
    # the sampled controller reads y at t_j and holds u over [t_j, t_j + T): the loop
    # closes through P (delay-free in y), so y_{j+1} = Ad y_j + Bd 2 (1 - y_j)
    Ad, Bd = float(plant.A[0, 0]), float(plant.B[0, 0])
    y = [0.0]
    for _ in range(n):
        y.append(Ad * y[-1] + Bd * 2.0 * (1.0 - y[-1]))
    instants = np.round(np.arange(n + 1) * T / h).astype(int)
    got = results["plant.y[0]"][instants]
    assert np.max(np.abs(got - np.array(y))) < 1e-10      # RK4 at h a = 1e-3: ~1e-14
    # and python-control's closed loop says the same (its step response at the instants)
    response = control.step_response(closed, T=np.arange(n + 1) * T)
    assert np.max(np.abs(np.squeeze(response.outputs) - np.array(y))) < 1e-12
    # between instants the controller's output is held
    u = results["controller.y[0]"]
    assert np.all(u[instants[0] + 1: instants[1]] == u[instants[0]])


def _estimate_and_truth(text: str, method: str = "richardson") -> tuple[dict, float]:
    diagram = cosim.diagram_from_text(text.replace("error_estimate: none",
                                                   f"error_estimate: {method}"))
    results = cosim.run(diagram)
    exact = exact_positions(results.time)
    got = np.column_stack([results["mass1.y[0]"], results["mass2.y[0]"]])
    return results.summary["error_estimate"], float(np.max(np.abs(got - exact)))


@pytest.mark.parametrize("method", ["richardson", "observed", "halving"])
@pytest.mark.parametrize("coupling", ["continuous", "jacobi"])
def test_the_error_estimate_is_within_3x_of_the_true_error(coupling, method):
    estimate, truth = _estimate_and_truth(oscillator_text(0.01, coupling), method)
    assert estimate["reliable"] and estimate["coupling"] == coupling
    assert estimate["method"].startswith("step" if method == "halving" else method)
    assert truth / 3 < estimate["max_abs_error"] < 3 * truth, (estimate, truth)


@pytest.mark.needs_cc
@pytest.mark.parametrize("method", ["richardson", "observed", "halving"])
@pytest.mark.parametrize("extrapolation", [0, 1])
def test_the_error_estimate_across_an_fmu_is_within_3x(mass2_fmu, extrapolation, method):
    fmu_block = ("{type: fmu, path: %s, interface: cs, inputs: {u: ['mass2.u[0]']}, "
                 "outputs: {y: ['mass2.y[0]']}, extrapolation: %d}"
                 % (mass2_fmu, extrapolation))
    estimate, truth = _estimate_and_truth(oscillator_text(0.004, mass2=fmu_block), method)
    assert estimate["order"] == extrapolation + 1
    assert truth / 3 < estimate["max_abs_error"] < 3 * truth, (estimate, truth)
