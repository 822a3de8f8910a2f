"""Numerical linearisation against hand-derived Jacobians and exact linear models."""
from __future__ import annotations

import math

import control
import numpy as np
import pytest

import cosim
from blocks.paper.arm import TwoLinkArm
from cosim.analysis.linearize import OperatingPoint, linearize, linearize_block, operating_point_at
from cosim.analysis.lti import linear_system
from cosim.core.errors import DiagramError, LinearizationError

FIGURE2 = "diagrams/figure2.yaml"


def arm_jacobian(m1, m2, l, g, q, w, tau, d):
    """d(q', q'')/d(q, q', tau, d) of (6.1), derived by hand from the paper's D, H, G:

    q'' = D^-1 r with r = tau + d - H q' - G, so d q''/dz = D^-1 (dr/dz - dD/dz q'').
    """
    q1, q2 = q
    w1, w2 = w
    ml2 = m2 * l * l
    gl = g * l
    s1, s2, c2 = math.sin(q1), math.sin(q2), math.cos(q2)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    D = np.array([[m1 * l * l / 3 + 4 / 3 * ml2 + ml2 * c2, ml2 / 3 + ml2 * c2 / 2],
                  [ml2 / 3 + ml2 * c2 / 2, ml2 / 3]])
    H = np.array([[-ml2 * s2 * w2, -ml2 * s2 * w2 / 2], [ml2 * s2 * w1 / 2, 0.0]])
    G = np.array([m1 * gl * math.cos(q1) / 2 + m2 * gl * c12 / 2 + m2 * gl * math.cos(q1),
                  m2 * gl * c12 / 2])
    r = np.array(tau) + np.array(d) - H @ np.array(w) - G
    acc = np.linalg.solve(D, r)
    dD_dq2 = np.array([[-ml2 * s2, -ml2 * s2 / 2], [-ml2 * s2 / 2, 0.0]])
    # dr/dq1 = -dG/dq1; dr/dq2 = -d(H q')/dq2 - dG/dq2
    dr_dq1 = np.array([m1 * gl * s1 / 2 + m2 * gl * s12 / 2 + m2 * gl * s1, m2 * gl * s12 / 2])
    dr_dq2 = np.array([ml2 * c2 * w2 * w1 + ml2 * c2 * w2 * w2 / 2 + m2 * gl * s12 / 2,
                       -ml2 * c2 * w1 * w1 / 2 + m2 * gl * s12 / 2])
    # H q' = (-ml2 s2 w2 w1 - ml2 s2 w2^2 / 2, ml2 s2 w1^2 / 2)
    dr_dw1 = np.array([ml2 * s2 * w2, -ml2 * s2 * w1])
    dr_dw2 = np.array([ml2 * s2 * w1 + ml2 * s2 * w2, 0.0])
    Dinv = np.linalg.inv(D)
    columns = [Dinv @ dr_dq1, Dinv @ (dr_dq2 - dD_dq2 @ acc), Dinv @ dr_dw1, Dinv @ dr_dw2]
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2:, :] = np.column_stack(columns)
    B = np.zeros((4, 4))
    B[2:, :2] = Dinv
    B[2:, 2:] = Dinv
    return A, B


@pytest.mark.parametrize("x, tau, d", [
    ([0.3, -0.7, 1.1, -0.4], [2.0, -1.5], [0.4, 0.1]),
    ([-1.2, 2.1, -0.6, 2.5], [-3.0, 0.5], [0.0, 0.0]),
])
def test_arm_linearisation_matches_hand_derived_jacobian(x, tau, d):
    arm = TwoLinkArm("arm", m1=1.3, m2=0.7, length=1.2, g=9.81)
    system = linearize_block(arm, 0.0, x, [tau, d])
    A, B = arm_jacobian(1.3, 0.7, 1.2, 9.81, x[:2], x[2:], tau, d)
    # central differences with h ~ 6e-6: truncation ~1e-10, rounding ~1e-10 here
    np.testing.assert_allclose(system.A, A, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(system.B, B, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(system.C, np.eye(4), atol=1e-9)
    np.testing.assert_allclose(system.D, 0.0, atol=1e-9)
    assert system.input_labels == ["arm/tau[0]", "arm/tau[1]", "arm/d[0]", "arm/d[1]"]


def test_linear_block_linearises_to_its_own_model():
    diagram = cosim.load(FIGURE2)
    actuator = diagram.blocks["actuator"]
    system = linearize(diagram, ["actuator"], point=OperatingPoint(
        t=0.3, states={"actuator": [0.2, -0.1]}))
    for mine, exact in zip((system.A, system.B, system.C, system.D), actuator.matrices):
        np.testing.assert_allclose(mine, exact, rtol=1e-9, atol=1e-9)


def test_group_of_one_block_equals_block_linearisation_with_given_inputs():
    diagram = cosim.load(FIGURE2)
    x = [0.2, 0.1, -0.3, 0.5]
    point = OperatingPoint(t=0.0, states={"plant": x},
                           inputs={"plant.tau": [1.0, -2.0], "plant.d": [0.5, 0.5]})
    group = linearize(diagram, ["plant"], point=point)
    alone = linearize_block(diagram.blocks["plant"], 0.0, x, [[1.0, -2.0], [0.5, 0.5]])
    np.testing.assert_array_equal(group.A, alone.A)
    np.testing.assert_array_equal(group.B, alone.B)


def test_cut_loop_equals_actuator_in_series_with_the_rest():
    diagram = cosim.load(FIGURE2)
    point = OperatingPoint(t=0.5, states={"plant": [0.4, 0.1, 0.9, 0.3],
                                          "actuator": [0.0, 0.0],
                                          "estimator": [1.0, 1.0]})
    opened = linearize(diagram, point=point, frozen=["estimator"], cut=["actuator.u"])
    assert opened.input_labels == ["actuator/u[0]", "actuator/u[1]"]
    assert opened.output_labels == ["torque/y[0]", "torque/y[1]"]
    rest = linearize(diagram, [n for n in diagram.blocks if n != "actuator"], point=point,
                     frozen=["estimator"], outputs=["torque.y"])
    tau_only = control.ss(rest.A, np.asarray(rest.B)[:, :2], rest.C, np.asarray(rest.D)[:, :2])
    assert rest.input_labels[:2] == ["plant/tau[0]", "plant/tau[1]"]
    series = control.series(linear_system(diagram.blocks["actuator"]), tau_only)
    for w in (0.5, 5.0, 50.0, 500.0):
        np.testing.assert_allclose(opened(1j * w), series(1j * w), rtol=1e-6, atol=1e-9)


def test_closed_loop_has_no_inputs_and_all_free_states():
    diagram = cosim.load(FIGURE2)
    closed = linearize(diagram, point=OperatingPoint(t=0.0), frozen=["estimator"],
                       outputs=["plant.q"])
    assert closed.nstates == 6 and closed.ninputs == 0
    assert closed.state_labels[:2] == ["actuator/x[0]", "actuator/x[1]"]


def test_operating_point_at_is_the_state_a_run_reaches():
    overrides = {"simulation.t_end": 0.2}
    diagram = cosim.load(FIGURE2, overrides)
    point = operating_point_at(diagram, 0.2)
    assert point.t == pytest.approx(0.2, abs=1e-12)
    diagram.record = ["plant.q", "plant.qdot", "estimator.p_hat"]
    results = cosim.run(diagram)
    expected = list(results["plant.q"][-1]) + list(results["plant.qdot"][-1])
    np.testing.assert_allclose(point.states["plant"], expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(point.states["estimator"], results["estimator.p_hat"][-1],
                               rtol=1e-12, atol=1e-12)
    assert "outputs" not in vars(diagram.blocks["plant"])   # the recording hook is gone


def test_operating_point_at_start_is_the_initial_state():
    diagram = cosim.load(FIGURE2)
    point = operating_point_at(diagram, 0.0)
    assert point.states["estimator"] == [0.8, 1.2]


@pytest.mark.parametrize("call, message", [
    (lambda d: linearize(d, ["nope"]), "unknown block 'nope'"),
    (lambda d: linearize(d, ["plant"], point=OperatingPoint(states={"plant": [0.0]})),
     "block 'plant' has 4 state(s), got 1"),
    (lambda d: linearize(d, ["plant"], point=OperatingPoint(inputs={"reference.q": [0, 0]})),
     "input reference.q is not an input of the model"),
    (lambda d: linearize(d, cut=["plant.q"]), "expected a whole input port of 'plant'"),
    (lambda d: operating_point_at(d, -1.0), "before the start time"),
])
def test_bad_requests_are_clear_errors(call, message):
    diagram = cosim.load(FIGURE2)
    with pytest.raises((LinearizationError, DiagramError), match=message.replace("(", r"\(")
                       .replace(")", r"\)")):
        call(diagram)
