"""The co-simulation stability predictor against the master's actual runs and the one-step
maps derived by hand."""
from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
import scipy.linalg

import cosim
from cosim.analysis.linearize import operating_point_at
from cosim.analysis.stability import largest_stable_step, stability_report, step_map
from cosim.cli.main import main

# two masses (1 kg), each on a spring to the wall (10 N/m) and a damper (0.4 N s/m), coupled
# by a spring of 10 N/m, split into two state_space blocks that exchange positions
TWO_MASSES = """
simulation: {{t_end: 10.0, step: 0.01, coupling: {coupling}, error_estimate: none}}
blocks:
  mass1: {{type: state_space, A: [[0.0, 1.0], [-20.0, -0.4]], B: [[0.0], [10.0]],
          C: [[1.0, 0.0]], x0: [1.0, 0.0]}}
  mass2: {{type: state_space, A: [[0.0, 1.0], [-20.0, -0.4]], B: [[0.0], [10.0]],
          C: [[1.0, 0.0]]}}
connections:
  - [mass2.y, mass1.u]
  - [mass1.y, mass2.u]
"""
A1 = np.array([[0.0, 1.0], [-20.0, -0.4]])
B1 = np.array([[0.0], [10.0]])
C1 = np.array([[1.0, 0.0]])


def two_masses(tmp_path, coupling="jacobi"):
    path = tmp_path / f"two-masses-{coupling}.yaml"
    path.write_text(TWO_MASSES.format(coupling=coupling))
    return cosim.load(str(path))


def zoh(h):
    d = control.c2d(control.ss(A1, B1, C1, 0), h, "zoh")
    return np.asarray(d.A), np.asarray(d.B)


def test_jacobi_map_is_the_held_input_map_derived_by_hand(tmp_path):
    h = 0.05
    Ad, Bd = zoh(h)
    hand = np.block([[Ad, Bd @ C1], [Bd @ C1, Ad]])
    found = step_map(two_masses(tmp_path), step=h)
    assert found.phi == pytest.approx(hand, abs=1e-8)
    assert found.spectral_radius == pytest.approx(max(abs(np.linalg.eigvals(hand))), rel=1e-9)


def test_gauss_seidel_map_feeds_the_second_mass_the_new_position(tmp_path):
    h = 0.05
    Ad, Bd = zoh(h)
    first = np.hstack([Ad, Bd @ C1])
    second = Bd @ C1 @ first + np.hstack([np.zeros((2, 2)), Ad])
    found = step_map(two_masses(tmp_path, "gauss-seidel"), step=h)
    assert found.phi == pytest.approx(np.vstack([first, second]), abs=1e-8)


def test_continuous_coupling_follows_the_exact_flow(tmp_path):
    diagram = two_masses(tmp_path, "continuous")
    found = step_map(diagram)
    A = np.block([[A1, B1 @ C1], [B1 @ C1, A1]])
    M = A * 0.01
    rk4 = np.eye(4) + M + M @ M / 2 + M @ M @ M / 6 + M @ M @ M @ M / 24
    assert found.phi == pytest.approx(rk4, abs=1e-10)       # one RK4 step of the whole system
    assert found.phi == pytest.approx(scipy.linalg.expm(M), abs=2e-8)
    assert found.verdict == "stable"


def _grows(diagram, h: float, horizon: float = 800.0) -> bool:
    """Whether a run of the master at step h grows: its amplitude over the last quarter of
    the run above that over the quarter before (the transients have died by then)."""
    settings = dataclasses.replace(diagram.settings, step=h, t_end=h * round(horizon / h))
    results = cosim.run(dataclasses.replace(diagram, settings=settings))
    if results.status != "ok":
        return True
    y = np.abs(np.asarray(results["mass1.y"]).reshape(-1))
    n = len(y) // 4
    return bool(y[-n:].max() > y[-2 * n:-n].max())


@pytest.mark.slow
def test_predicts_where_the_jacobi_split_oscillator_diverges(tmp_path):
    diagram = two_masses(tmp_path)
    predicted = largest_stable_step(diagram)
    assert step_map(diagram, step=0.95 * predicted).verdict == "stable"
    assert step_map(diagram, step=1.05 * predicted).verdict == "unstable"
    low, high = 0.02, 0.2                       # the runs' own boundary, by bisection
    assert not _grows(diagram, low) and _grows(diagram, high)
    while high - low > 1e-4:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if not _grows(diagram, middle) else (low, middle)
    assert abs(predicted - low) <= 0.05 * low
    # measured: predicted 0.081328 s, the runs' boundary 0.081329..0.081335 s
    assert abs(predicted - low) <= 0.005 * low


@pytest.mark.slow
def test_figure2_at_one_millisecond_is_stable():
    diagram = cosim.load("diagrams/figure2.yaml")
    report = stability_report(diagram, search=False)
    assert report["step_s"] == 0.001 and report["verdict"] == "stable"
    # at t = 0 the linearised arm grows by itself (a transient); the master tracks it
    assert report["model_spectral_radius"] > 1.0
    assert report["spectral_radius"] <= report["model_spectral_radius"]
    # on the trajectory, after the transient, every mode of the master's map decays
    on_track = step_map(diagram, operating_point_at(diagram, 5.0))
    assert on_track.spectral_radius < 1.0 and on_track.verdict == "stable"


def test_validate_stability_prints_the_verdict(tmp_path, capsys):
    path = tmp_path / "two.yaml"
    path.write_text(TWO_MASSES.format(coupling="jacobi"))
    assert main(["validate", str(path), "--stability"]) == 0
    out = capsys.readouterr().out
    assert "coupling jacobi): spectral radius of the master's one-step map 0.99825" in out
    assert "stable; largest stable step 0.08133 s" in out


def test_validate_stability_refuses_the_monolithic_solver_in_one_line(tmp_path, capsys):
    path = tmp_path / "two.yaml"
    path.write_text(TWO_MASSES.format(coupling="continuous").replace(
        "coupling: continuous", "solver: monolithic"))
    assert main(["validate", str(path), "--stability"]) == 2
    err = capsys.readouterr().err
    assert "linearises the co-simulation master; solver: monolithic has none" in err
    assert err.count("\n") == 1


def test_sampled_blocks_map_over_their_period_per_step():
    from cosim.core.block_options import BlockOptions

    diagram = cosim.load("diagrams/pid-loop.yaml")
    diagram.options["pid"] = BlockOptions(sample_time=0.05)       # 5 steps of 10 ms
    found = step_map(diagram)
    assert found.steps == 5 and found.verdict == "stable"
    # against the sampled-data model's own poles (continuous part: RK4 against its ZOH)
    assert found.spectral_radius == pytest.approx(found.model_radius, rel=1e-6)
    # the steps that divide 50 ms: 50 ms itself is stable (RK4 on 1/(s+1)^3 at 50 ms)
    assert largest_stable_step(diagram) == pytest.approx(0.05, rel=1e-12)


# sampled controllers at two rates (200 ms and 300 ms, from a 10 ms step) on a plant
# 1/(s + 1): u = c1 + c2, c_i = K (r - y) sampled; the map spans the hyperperiod, 600 ms
MULTIRATE = """
simulation: {t_end: 30.0, step: 0.01, error_estimate: none}
blocks:
  r: {type: constant, value: [1.0]}
  e: {type: sum, signs: "+-", size: 1}
  c1: {type: gain, k: [8.0], sample_time: 0.2}
  c2: {type: gain, k: [8.0], sample_time: 0.3}
  u: {type: sum, signs: "++", size: 1}
  plant: {type: state_space, A: [[-1.0]], B: [[1.0]], C: [[1.0]]}
connections:
  - [r.y, e.u1]
  - [plant.y, e.u2]
  - [e.y, c1.u]
  - [e.y, c2.u]
  - [c1.y, u.u1]
  - [c2.y, u.u2]
  - [u.y, plant.u]
"""


def test_multirate_map_over_the_hyperperiod_is_the_hand_composed_one():
    diagram = cosim.diagram_from_text(MULTIRATE)
    found = step_map(diagram)
    assert found.steps == 60 and found.phi.shape == (1, 1)
    # by hand: RK4 on x' = -x + u with u held over a step of h: x+ = R x + (1 - R) u,
    # R = 1 - h + h^2/2 - h^3/6 + h^4/24; c1 re-sampled every 20 steps, c2 every 30, both
    # at step 0: d(x_60)/d(x_0) by the chain rule
    h, K = 0.01, 8.0
    R = 1 - h + h**2 / 2 - h**3 / 6 + h**4 / 24
    dx, dc1, dc2 = 1.0, 0.0, 0.0
    for j in range(60):
        if j % 20 == 0:
            dc1 = -K * dx
        if j % 30 == 0:
            dc2 = -K * dx
        dx = R * dx + (1 - R) * (dc1 + dc2)
    assert float(found.phi[0, 0]) == pytest.approx(dx, rel=1e-7)
    assert found.spectral_radius == pytest.approx(abs(dx) ** (1 / 60), rel=1e-9)
    # the verdict compares like with like: against the exact sampled-data map over the
    # same 60 steps (the plant's flow e^(-h) in place of RK4's R)
    exact, dc1, dc2 = 1.0, 0.0, 0.0
    for j in range(60):
        if j % 20 == 0:
            dc1 = -K * exact
        if j % 30 == 0:
            dc2 = -K * exact
        exact = np.exp(-h) * exact + (1 - np.exp(-h)) * (dc1 + dc2)
    assert found.model_radius == pytest.approx(abs(exact) ** (1 / 60), rel=1e-10)
    assert "exact map over the same span" in found.compared_with
    assert found.verdict == "stable"
    # and the real run: an affine map over each hyperperiod, so the differences of y at
    # its starts shrink by exactly phi each time
    y = np.asarray(cosim.run(diagram)["plant.y"]).reshape(-1)[::60]
    d = np.diff(y)
    ratios = d[1:10] / d[:9]
    assert ratios == pytest.approx([float(found.phi[0, 0])] * 9, rel=1e-6)


def test_multirate_marginal_when_the_exact_system_is_marginal():
    # an integrator plant the two controllers do not act on (gains 0): the exact map over
    # the hyperperiod has radius 1, so has the master's: marginal, not unstable
    text = MULTIRATE.replace("k: [8.0]", "k: [0.0]").replace("A: [[-1.0]]", "A: [[0.0]]")
    found = step_map(cosim.diagram_from_text(text))
    assert found.model_radius == pytest.approx(1.0, abs=1e-12)
    assert found.verdict == "marginal"


# a plant pole at -100 rad/s under a controller sampled every 100 ms: RK4 on the plant is
# stable for h < 2.7853 / 100 s; the steps that divide 100 ms are 100 ms / N
STIFF_SAMPLED = """
simulation: {t_end: 20.0, step: 0.01, error_estimate: none}
blocks:
  r: {type: constant, value: [1.0]}
  e: {type: sum, signs: "+-", size: 1}
  ctrl: {type: gain, k: [0.5], sample_time: 0.1}
  plant: {type: state_space, A: [[-100.0]], B: [[100.0]], C: [[1.0]]}
connections:
  - [r.y, e.u1]
  - [plant.y, e.u2]
  - [e.y, ctrl.u]
  - [ctrl.y, plant.u]
"""


@pytest.mark.slow
def test_step_search_with_a_sampled_block_is_over_the_divisors_of_its_period():
    from scipy.optimize import brentq

    diagram = cosim.diagram_from_text(STIFF_SAMPLED)
    # RK4's stability limit on the negative real axis, |1 + z + z^2/2 + z^3/6 + z^4/24| = 1
    limit = brentq(lambda z: 1 - z + z**2 / 2 - z**3 / 6 + z**4 / 24 - 1, 2.0, 3.0) / 100
    assert limit == pytest.approx(0.027853, abs=1e-6)
    n = int(np.ceil(0.1 / limit))                         # 4: 25 ms
    predicted = largest_stable_step(diagram)
    assert predicted == pytest.approx(0.1 / n, rel=1e-12)
    report = stability_report(diagram)
    assert report["largest_stable_step_s"] == pytest.approx(0.025, rel=1e-12)
    assert "dividing the sample times" in report["search"]

    def grows(h: float) -> bool:
        settings = dataclasses.replace(diagram.settings, step=h)
        results = cosim.run(dataclasses.replace(diagram, settings=settings))
        if results.status != "ok":
            return True
        y = np.abs(np.asarray(results["plant.y"]).reshape(-1) - 1 / 3)   # y* = K/(1+K)
        quarter = len(y) // 4
        return bool(y[-quarter:].max() > y[-2 * quarter:-quarter].max())

    assert grows(0.1 / (n - 1)) and not grows(0.1 / n)   # the real runs agree
