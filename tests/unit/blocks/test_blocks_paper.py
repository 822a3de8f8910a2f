"""The paper's blocks against equations written out independently in this test."""
from __future__ import annotations

import math

import numpy as np
import pytest

import blocks
from cosim.core.mathops import FLOAT_MATH as m

RNG = np.random.default_rng(7)


def arm_matrices(q, qdot, m1=1.0, m2=1.0, l=1.0, g=9.81):
    """D, H, G of (6.1), written out from paper-notes.md."""
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    D = np.array([[m1 * l**2 / 3 + 4 / 3 * m2 * l**2 + m2 * l**2 * c2,
                   m2 * l**2 / 3 + m2 * l**2 * c2 / 2],
                  [m2 * l**2 / 3 + m2 * l**2 * c2 / 2, m2 * l**2 / 3]])
    H = np.array([[-m2 * l**2 * s2 * qdot[1], -m2 * l**2 * s2 * qdot[1] / 2],
                  [m2 * l**2 * s2 * qdot[0] / 2, 0.0]])
    G = np.array([m1 * g * l * math.cos(q[0]) / 2 + m2 * g * l * math.cos(q[0] + q[1]) / 2
                  + m2 * g * l * math.cos(q[0]), m2 * g * l * math.cos(q[0] + q[1]) / 2])
    return D, H, G


@pytest.mark.parametrize("trial", range(5))
def test_arm_acceleration_solves_the_equation_of_motion(trial):
    m1, m2, l = RNG.uniform(0.5, 2.0, 3)
    arm = blocks.TwoLinkArm("plant", m1=m1, m2=m2, length=l)
    q, qdot, tau, d = (RNG.uniform(-2, 2, 2) for _ in range(4))
    derivative = arm.derivatives(m, 0.0, [*q, *qdot], [list(tau), list(d)])
    D, H, G = arm_matrices(q, qdot, m1, m2, l)
    qddot = np.array(derivative[2:])
    assert np.allclose(derivative[:2], qdot, rtol=0, atol=0)
    assert np.allclose(D @ qddot + H @ qdot + G, tau + d, rtol=0, atol=1e-11)


@pytest.mark.parametrize("trial", range(5))
def test_regressor_times_true_masses_is_the_model_torque(trial):
    m1, m2 = RNG.uniform(0.5, 2.0, 2)
    law = blocks.AdaptiveLaw("adaptive_law")
    q, qdot, qr_dot, qr_ddot = (RNG.uniform(-2, 2, 2) for _ in range(4))
    tau, y = law.outputs(m, 0.0, [], [list(q), list(qdot), list(qr_dot), list(qr_ddot), [m1, m2]])
    D, H, G = arm_matrices(q, qdot, m1, m2)
    expected = D @ qr_ddot + H @ qr_dot + G
    assert np.allclose(tau, expected, rtol=0, atol=1e-11)
    assert np.allclose(np.reshape(y, (2, 2)) @ [m1, m2], expected, rtol=0, atol=1e-11)


def test_reference_variables():
    ref = blocks.ReferenceGenerator("reference", lam=[20.0, 15.0])
    q, qdot, qd, qd_dot, qd_ddot = ([0.1, 0.2], [0.3, -0.4], [0.0, 0.5], [1.0, 0.0], [0.2, 0.1])
    qbar, qr_dot, qr_ddot, s = ref.outputs(m, 0.0, [], [q, qdot, qd, qd_dot, qd_ddot])
    assert qbar == pytest.approx([0.1, -0.3])
    assert qr_dot == pytest.approx([1.0 - 20 * 0.1, 0.0 + 15 * 0.3])
    assert qr_ddot == pytest.approx([0.2 - 20 * (0.3 - 1.0), 0.1 - 15 * (-0.4 - 0.0)])
    # S = qbar' + Lambda qbar
    assert s == pytest.approx([(0.3 - 1.0) + 20 * 0.1, (-0.4 - 0.0) + 15 * -0.3])


def test_trajectory_derivatives_are_exact():
    traj = blocks.SinusoidTrajectory("trajectory", amplitudes=[[1.0, 0.1], [0.1, 0.1]],
                                     frequencies=[[1.0, 3.0], [2.0, 4.0]])
    for t in (0.0, 0.7, 3.1):
        qd, qd_dot, qd_ddot = traj.outputs(m, t, [], [])
        assert qd[0] == pytest.approx(math.sin(t) + 0.1 * math.sin(3 * t), abs=1e-15)
        assert qd[1] == pytest.approx(0.1 * math.sin(2 * t) + 0.1 * math.sin(4 * t), abs=1e-15)
        assert qd_dot[0] == pytest.approx(math.cos(t) + 0.3 * math.cos(3 * t), abs=1e-15)
        assert qd_ddot[1] == pytest.approx(-0.4 * math.sin(2 * t) - 1.6 * math.sin(4 * t),
                                           abs=1e-15)


def test_disturbance_forms():
    assert blocks.Disturbance("d").outputs(m, 1.0, [], [])[0] == [1.0, 1.0]   # 2/(1+t)
    assert blocks.Disturbance("d", form="constant", amplitude=0.5).outputs(m, 9, [], [])[0] \
        == [0.5, 0.5]
    step = blocks.Disturbance("d", form="step", start=1.0, amplitude=3.0, size=1)
    assert step.outputs(m, 0.5, [], [])[0] == [0.0]
    assert step.outputs(m, 1.0, [], [])[0] == [3.0]


@pytest.mark.parametrize("mode, s, expected", [
    ("sat", [0.05, -0.5], [-2.0 * 0.5, 2.0]),
    ("sgn", [0.05, -0.5], [-2.0, 2.0]),
    ("none", [0.05, -0.5], [0.0, 0.0]),
])
def test_switching_term(mode, s, expected):
    vsc = blocks.SwitchingTerm("vsc", mode=mode, d0=[2.0, 2.0], phi=[0.1, 0.1])
    assert vsc.outputs(m, 0.0, [], [s])[0] == pytest.approx(expected)
    assert vsc.feedthrough["tau"] == (() if mode == "none" else ("s",))


@pytest.mark.parametrize("p_hat, sigma", [(1.0, 0.0), (1.1, 0.0), (1.65, 2.5), (2.2, 5.0),
                                          (-3.0, 5.0), (-1.65, 2.5)])
def test_switching_sigma_is_piecewise_as_6_10(p_hat, sigma):
    estimator = blocks.GradientEstimator("estimator", sigma0=5.0, m0=1.1)
    assert estimator.sigma_of(m, p_hat) == pytest.approx(sigma)


def test_estimator_gradient_law():
    estimator = blocks.GradientEstimator("estimator", gamma_inv=[2.3, 2.3], sigma="off")
    y, s = [1.0, 2.0, 0.0, 3.0], [0.5, -1.0]
    # Y^T S = (1*0.5 + 0*-1, 2*0.5 + 3*-1) = (0.5, -2)
    assert estimator.derivatives(m, 0.0, [0.8, 1.2], [y, s]) == pytest.approx([-1.15, 4.6])


def test_controller_never_reads_the_plant_masses():
    """The estimate and the true masses are separate parameters of separate blocks."""
    names = {p.name for p in blocks.AdaptiveLaw.params} | {p.name for p in
                                                           blocks.GradientEstimator.params}
    assert not {"m1", "m2"} & names
