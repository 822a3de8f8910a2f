"""The loop opened at the actuator: analytic poles, margins, smallest cut-off, checks."""
from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest

import cosim
from cosim.cli.main import main
from cosim.paper.loop_check import simulate_point
from cosim.paper.loop_margins import MarginStudy, closed_loop_matrix, margins
from cosim.paper.loop_model import LoopModel, trajectory_times

FIGURE2 = "diagrams/figure2.yaml"
IDENTITY = control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), np.eye(2))


@pytest.fixture(scope="module")
def loop():
    return LoopModel(cosim.load(FIGURE2))


def desired(t):
    """(6.3) and its derivative."""
    q = [math.sin(t) + 0.1 * math.sin(3 * t), 0.1 * math.sin(2 * t) + 0.1 * math.sin(4 * t)]
    w = [math.cos(t) + 0.3 * math.cos(3 * t), 0.2 * math.cos(2 * t) + 0.4 * math.cos(4 * t)]
    return q, w


@pytest.mark.parametrize("t, phi", [(0.7, 0.1), (2.9, 1.0)])
def test_loop_without_actuator_has_the_error_dynamics_poles(loop, t, phi):
    """With P-hat = P and S = 0, D(q)(q'' - qr'') + H(q, q')(q' - qr') = tau - Y P, so the
    linearised loop is D S' + (H + Kd + d0/phi) S = 0 and qbar' = -Lambda qbar + S:
    poles -20, -15 and eig(-D^-1 (H + K)), D and H at (qd(t), qd'(t)) by (6.1)."""
    R = loop.plant_side(t, phi)
    poles = np.linalg.eigvals(closed_loop_matrix(R, IDENTITY))
    (q1, q2), (w1, w2) = desired(t)
    c2, s2 = math.cos(q2), math.sin(q2)
    D = np.array([[1 / 3 + 4 / 3 + c2, 1 / 3 + c2 / 2], [1 / 3 + c2 / 2, 1 / 3]])
    H = np.array([[-s2 * w2, -s2 * w2 / 2], [s2 * w1 / 2, 0.0]])
    K = (2.0 + 2.0 / phi) * np.eye(2)
    expected = np.concatenate([[-20.0, -15.0], np.linalg.eigvals(-np.linalg.solve(D, H + K))])
    key = lambda p: (p.real, p.imag)  # noqa: E731
    np.testing.assert_allclose(sorted(poles, key=key), sorted(expected, key=key), rtol=1e-6)


def test_closed_loop_matrix_matches_python_control_feedback(loop):
    R = loop.plant_side(0.3, 0.1)
    A = loop.actuator_system(50.0)
    closed = control.feedback(control.series(A, R), np.eye(2), sign=1)
    key = lambda p: (p.real, p.imag)  # noqa: E731
    np.testing.assert_allclose(sorted(np.linalg.eigvals(closed_loop_matrix(R, A)), key=key),
                               sorted(np.linalg.eigvals(closed.A), key=key), rtol=1e-9)


@pytest.mark.parametrize("k, delay", [(10.0, 0.0), (10.0, 0.05), (3.0, 0.2)])
def test_margins_of_a_textbook_loop(k, delay):
    """L = k e^{-s tau} / (s (s + 1)): |L| = 1 at wc^2 = (sqrt(1 + 4 k^2) - 1) / 2,
    PM = 90 deg - atan(wc) - wc tau."""
    def L(w):
        s = 1j * np.asarray(w)
        return k * np.exp(-s * delay) / (s * (s + 1.0))
    result = margins(L, stable=True)
    wc = math.sqrt((math.sqrt(1 + 4 * k * k) - 1) / 2)
    assert result.crossover_rad_s == pytest.approx(wc, rel=1e-8)
    assert result.phase_margin_deg == pytest.approx(
        90.0 - math.degrees(math.atan(wc) + wc * delay), abs=1e-6)
    if delay == 0.0:
        assert math.isinf(result.gain_margin_db)


def test_margins_agree_with_python_control(loop):
    """One joint opened, the other closed, built with control.feedback, against
    control.stability_margins."""
    t, phi, cutoff = 0.0, 0.1, 100.0
    study = MarginStudy(loop, [t])
    G = control.series(loop.actuator_system(cutoff), study.plant_side(t, phi))
    for channel in (0, 1):
        other = np.zeros((2, 2))
        other[1 - channel, 1 - channel] = 1.0
        closed_other = control.feedback(G, other, sign=1)
        L = -control.ss(closed_other.A, np.asarray(closed_other.B)[:, [channel]],
                        np.asarray(closed_other.C)[[channel], :],
                        np.asarray(closed_other.D)[[channel]][:, [channel]])
        gm, pm, _, _, wc, _ = control.stability_margins(L)
        mine = margins(lambda w: np.array([complex(L(1j * x)) for x in np.atleast_1d(w)]), True)
        assert mine.phase_margin_deg == pytest.approx(pm, abs=1e-4)
        assert mine.crossover_rad_s == pytest.approx(wc, rel=1e-6)
    worst = study.margins_at(t, phi, cutoff)
    assert worst.stable
    assert 0.0 < worst.phase_margin_deg < 90.0


def test_thinner_layer_needs_a_faster_actuator(loop):
    """The paper's trade-off, quantified: at a fixed actuator a thin boundary layer raises
    the crossover and lowers the phase margin."""
    study = MarginStudy(loop, [0.0])
    thin, thick = study.margins_at(0.0, 0.01, 100.0), study.margins_at(0.0, 1.0, 100.0)
    assert thin.crossover_rad_s > 5 * thick.crossover_rad_s
    assert thin.phase_margin_deg < thick.phase_margin_deg - 30.0


def test_smallest_cutoff_is_the_edge_of_the_requirement(loop):
    study = MarginStudy(loop, [0.0])
    target = 45.0
    edge = study.smallest_cutoff(0.1, target, 1.0, 1e4, tolerance=1e-3)
    assert edge is not None
    assert study.margins_at(0.0, 0.1, edge).phase_margin_deg >= target
    assert study.margins_at(0.0, 0.1, edge / 1.002).phase_margin_deg < target
    stable_from = study.smallest_cutoff(0.1, None, 1.0, 1e4)
    assert study.stable_at(0.0, 0.1, stable_from)
    assert not study.stable_at(0.0, 0.1, stable_from / 1.002)
    assert study.smallest_cutoff(0.1, 89.9, 1.0, 20.0) is None


def test_delay_of_one_step_costs_wc_h_of_phase(loop):
    h = 1e-3
    now, later = MarginStudy(loop, [0.0]), MarginStudy(loop, [0.0], delay=h)
    a, b = now.margins_at(0.0, 0.1, 100.0), later.margins_at(0.0, 0.1, 100.0)
    assert b.crossover_rad_s == pytest.approx(a.crossover_rad_s, rel=1e-6)
    assert b.phase_margin_deg == pytest.approx(
        a.phase_margin_deg - math.degrees(a.crossover_rad_s * h), abs=1e-4)


def test_frozen_times_cover_one_period():
    times = trajectory_times(cosim.load(FIGURE2), 4)
    assert times == pytest.approx([0.0, math.pi / 2, math.pi, 3 * math.pi / 2])


def test_simulation_agrees_with_the_prediction_at_two_points(loop):
    """phi = 1: the linear loop (with one step of delay) is stable from about 14 rad/s.
    Well below it the nonlinear diagram runs away; well above it stays in the layer."""
    study = MarginStudy(loop, trajectory_times(loop.diagram, 4), delay=0.001)
    slow, fast = 7.0, 28.0
    assert not all(study.stable_at(t, 1.0, slow) for t in study.times)
    assert all(study.stable_at(t, 1.0, fast) for t in study.times)
    bad = simulate_point(loop, 1.0, slow, predicted_stable=False, t_end=4.0)
    good = simulate_point(loop, 1.0, fast, predicted_stable=True, t_end=4.0)
    assert bad.outcome == "diverges" and bad.agrees
    assert good.outcome == "tracks" and good.agrees
    assert good.max_s_over_phi < 1.0 and good.max_abs_error_rad < 0.05


def test_cli_loop_study_writes_table_and_plots(tmp_path, capsys):
    out = tmp_path / "loop"
    code = main(["analyze", FIGURE2, "--loop", "--phi", "0.1", "--cutoff", "100",
                 "--times", "1", "--no-check", "--out", str(out)])
    assert code == 0
    for name in ("loop.json", "loop.md", "loop_bandwidth.png", "loop_margins.png"):
        assert (out / name).stat().st_size > 0
    report = json.loads((out / "loop.json").read_text())
    row = report["table"]["continuous"][0]
    assert row["phi"] == 0.1 and row["stable"] is True
    assert report["checks"] == []
    assert "smallest actuator cut-off" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["--actuator", "nope"], "unknown actuator block 'nope'"),
    (["--actuator", "plant"], "is not a linear block"),
    (["--phi", "0"], "every phi must be > 0"),
    (["--times", "0"], "--times must be >= 1"),
])
def test_cli_loop_bad_requests_exit_2(argv, message, capsys, tmp_path):
    code = main(["analyze", FIGURE2, "--loop", *argv, "--no-check", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1


def test_the_communication_step_delay_decides_between_two_held_input_runs():
    """phi = 0.1, cut-off 19 rad/s: the continuous loop is stable (from 15.0 rad/s), the
    loop with one step of delay is not at h = 1 ms (stable from 23.1 rad/s) but is at
    h = 0.1 ms (from 15.6 rad/s). Runs that hold the torque over each step (Jacobi) side
    with the delayed model both times."""
    outcomes = {}
    for h in (1e-3, 1e-4):
        loop = LoopModel(cosim.load(FIGURE2, {"simulation.step": h,
                                              "simulation.coupling": "jacobi"}))
        times = trajectory_times(loop.diagram, 4)
        continuous, delayed = MarginStudy(loop, times), MarginStudy(loop, times, delay=h)
        assert all(continuous.stable_at(t, 0.1, 19.0) for t in times)
        predicted = all(delayed.stable_at(t, 0.1, 19.0) for t in times)
        result = simulate_point(loop, 0.1, 19.0, predicted, t_end=4.0)
        assert result.agrees
        outcomes[h] = (predicted, result.outcome)
    assert outcomes == {1e-3: (False, "chatters"), 1e-4: (True, "tracks")}


def test_the_continuous_coupling_closes_the_loop_without_the_step_delay():
    """The same point, phi = 0.1 and 19 rad/s at h = 1 ms, on the default coupling: the
    actuator and the arm are solved together, so the run tracks as the continuous
    analysis predicts (the held-input run above chatters)."""
    loop = LoopModel(cosim.load(FIGURE2))
    times = trajectory_times(loop.diagram, 4)
    continuous = MarginStudy(loop, times)
    predicted = all(continuous.stable_at(t, 0.1, 19.0) for t in times)
    result = simulate_point(loop, 0.1, 19.0, predicted, t_end=4.0)
    assert predicted and result.agrees and result.outcome == "tracks"
