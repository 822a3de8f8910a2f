"""System test: the Figure 2 diagram against references.

1. The monolithic solve of the diagram (LSODA, rtol 1e-8) against the same equations
   written directly with scipy in this file (no cosim code): 1e-6 rad, the level both
   tolerances allow (the difference is solver noise, ~1e-8).
2. The co-simulation at 1 ms (the default continuous coupling) against a tight monolithic
   solve (LSODA rtol 1e-12): the same ODE integrated by RK4, so the difference is RK4's
   error: 1.6e-11 rad after 5 s, 5.3e-6 rad over the start-up transient (measured
   2026-12-16), and it shrinks as RK4's does when h is halved. With ``coupling: jacobi``
   the control and actuator inputs are held over h: a first-order error (2.9e-3 rad).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import cosim

# the module fixture, a monolithic solve of the 20 s, alone takes about 3 s (2-core machine)
pytestmark = pytest.mark.slow


def figure2_direct(t, X, phi=0.1):
    """Figure 2 closed loop, from paper-notes.md: X = (q, q', P-hat, applied torque)."""
    q1, q2, w1, w2, p1, p2, a1, a2 = X
    g, lam, kd, d0, gamma_inv, sigma0, m0 = 9.81, (20.0, 15.0), 2.0, 2.0, 2.3, 5.0, 1.1
    qd = (math.sin(t) + 0.1 * math.sin(3 * t), 0.1 * math.sin(2 * t) + 0.1 * math.sin(4 * t))
    qd1 = (math.cos(t) + 0.3 * math.cos(3 * t), 0.2 * math.cos(2 * t) + 0.4 * math.cos(4 * t))
    qd2 = (-math.sin(t) - 0.9 * math.sin(3 * t), -0.4 * math.sin(2 * t) - 1.6 * math.sin(4 * t))
    e = (q1 - qd[0], q2 - qd[1])
    r1 = (qd1[0] - lam[0] * e[0], qd1[1] - lam[1] * e[1])
    r2 = (qd2[0] - lam[0] * (w1 - qd1[0]), qd2[1] - lam[1] * (w2 - qd1[1]))
    S = (w1 - r1[0], w2 - r1[1])
    c1, c2, s2, c12 = math.cos(q1), math.cos(q2), math.sin(q2), math.cos(q1 + q2)
    Y11 = r2[0] / 3 + g * c1 / 2
    Y12 = ((4 / 3 + c2) * r2[0] + (1 / 3 + c2 / 2) * r2[1] - s2 * w2 * r1[0]
           - s2 * w2 * r1[1] / 2 + g * c12 / 2 + g * c1)
    Y22 = (1 / 3 + c2 / 2) * r2[0] + r2[1] / 3 + s2 * w1 * r1[0] / 2 + g * c12 / 2
    sat = lambda v: max(-1.0, min(1.0, v))
    command = (Y11 * p1 + Y12 * p2 - kd * S[0] - d0 * sat(S[0] / phi),
               Y22 * p2 - kd * S[1] - d0 * sat(S[1] / phi))
    sigma = [sigma0 * min(max(abs(p) / m0 - 1, 0.0), 1.0) for p in (p1, p2)]
    dp1 = -gamma_inv * (Y11 * S[0]) - sigma[0] * gamma_inv * p1
    dp2 = -gamma_inv * (Y12 * S[0] + Y22 * S[1]) - sigma[1] * gamma_inv * p2
    # arm: D q'' + H q' + G = applied torque + d
    D11, D12, D22 = 1 / 3 + 4 / 3 + c2, 1 / 3 + c2 / 2, 1 / 3
    Hq = (-s2 * w2 * w1 - s2 * w2 * w2 / 2, s2 * w1 * w1 / 2)
    G = (g * c1 / 2 + g * c12 / 2 + g * c1, g * c12 / 2)
    d = 2 / (1 + t)
    rhs = np.array([a1 + d - Hq[0] - G[0], a2 + d - Hq[1] - G[1]])
    qdd = np.linalg.solve([[D11, D12], [D12, D22]], rhs)
    return [w1, w2, qdd[0], qdd[1], dp1, dp2, 100 * (command[0] - a1), 100 * (command[1] - a2)]


@pytest.fixture(scope="module")
def monolithic(figure2_yaml):
    return cosim.run(cosim.load(figure2_yaml, {"simulation.solver": "monolithic"}))


def test_monolithic_matches_an_independent_scipy_solve(monolithic):
    assert monolithic.summary["status"] == "ok"
    grid = monolithic.time
    X0 = [0, 0, 0, 0, 0.8, 1.2, 0, 0]
    direct = solve_ivp(figure2_direct, (0, 20), X0, method="LSODA", t_eval=grid,
                       rtol=1e-10, atol=1e-12)
    assert direct.success
    q = monolithic["plant.q"]
    assert np.max(np.abs(q - direct.y[:2].T)) < 1e-6
    assert np.max(np.abs(monolithic["estimator.p_hat"] - direct.y[4:6].T)) < 1e-6


@pytest.fixture(scope="module")
def tight(figure2_yaml):
    """LSODA at rtol 1e-12: its own error is about 1.4e-12 rad after 5 s (where runs at
    0.5 and 0.25 ms stop improving against it)."""
    return cosim.run(cosim.load(figure2_yaml, {"simulation.solver": "monolithic",
                                               "simulation.rtol": 1e-12,
                                               "simulation.atol": 1e-14}))


def test_cosimulation_at_1ms_is_rk4s_error_from_the_tight_solve(figure2_yaml, tight):
    cosimulation = cosim.run(cosim.load(figure2_yaml))
    assert cosimulation.summary["coupling"] == "continuous"
    difference = np.abs(cosimulation["plant.q"] - tight["plant.q"])
    late = tight.time >= 5.0
    assert np.max(difference[late]) < 1e-10           # measured 1.6e-11
    assert np.max(difference) < 1e-5                  # measured 5.3e-6, in the start-up
    # the run's own estimate (step halving) is within a factor 3 of that error
    estimate = cosimulation.summary["error_estimate"]
    assert estimate["reliable"]
    assert np.max(difference) / 3 < estimate["signals"]["plant.q"] < 3 * np.max(difference)


def test_cosimulation_error_shrinks_as_rk4s_with_the_step(figure2_yaml, tight):
    """After 5 s, on a common 4 ms grid, at h = 4, 2, 1 ms: measured 6.0e-9, 1.9e-10,
    1.6e-11 rad: halving h divides the error by 32 and 12 (order 3.6 to 5; RK4 is 4, the
    kinks of sat and clip in the start-up transient blur it). Below 1 ms the tight solve's
    own error (1.4e-12) is reached."""
    late = tight.time >= 5.0
    reference = tight["plant.q"][late][::4]
    errors = []
    for step in (0.004, 0.002, 0.001):
        run = cosim.run(cosim.load(figure2_yaml, {"simulation.step": step,
                                                  "simulation.error_estimate": "none"}))
        stride = int(round(0.004 / step))
        samples = run["plant.q"][run.time >= 5.0 - 1e-9][::stride]
        errors.append(np.max(np.abs(samples - reference)))
    for coarse, fine in zip(errors, errors[1:]):
        assert 8.0 < coarse / fine < 40.0, errors


def test_held_inputs_are_first_order(figure2_yaml, monolithic):
    """coupling: jacobi holds the control and actuator inputs over each step: halving h
    roughly halves the error (compared after 5 s on a common 2 ms grid; at 4 ms the
    sampled loop with the thin boundary layer phi = 0.1 is near its limit)."""
    late = monolithic.time >= 5.0
    reference = monolithic["plant.q"][late][::2]
    errors = []
    for step in (0.002, 0.001, 0.0005):
        run = cosim.run(cosim.load(figure2_yaml, {"simulation.step": step,
                                                  "simulation.coupling": "jacobi"}))
        stride = int(round(0.002 / step))
        samples = run["plant.q"][run.time >= 5.0 - 1e-9][::stride]
        errors.append(np.max(np.abs(samples - reference)))
    assert errors[0] > errors[1] > errors[2]
    for coarse, fine in zip(errors, errors[1:]):
        assert 1.5 < coarse / fine < 3.0, errors
