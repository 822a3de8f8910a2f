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
