"""Two-link kinematics: forward and inverse positions, Jacobian, J', and the blocks' checks.

References: the inverse and forward maps against each other (1e-12: both are a few
correctly rounded operations on O(1) numbers), the Jacobian and its time derivative against
central finite differences (step 1e-6: truncation ~1e-12, rounding ~1e-10, so 1e-8).
"""
from __future__ import annotations

import math
import random

import pytest

from blocks.paper.kinematics import (
    ForwardKinematics,
    InverseKinematics,
    SingularPathError,
    UnreachablePointError,
    determinant,
    forward_position,
    inverse_position,
    jacobian,
    jacobian_dot,
)
from cosim.codegen.symbolic import trace_block
from cosim.core.errors import ParameterError, SimulationError
from cosim.core.mathops import FLOAT_MATH as m

LINKS = [(1.0, 1.0), (1.2, 0.7)]
FD_STEP = 1e-6
FD_TOL = 1e-8


def reachable_points(l1: float, l2: float, count: int = 200) -> list[tuple[float, float]]:
    """Points spread over the annulus, kept 2 % of its width off both rims."""
    rng = random.Random(9)
    inner, outer = abs(l1 - l2), l1 + l2
    margin = 0.02 * (outer - inner)
    points = []
    for _ in range(count):
        r = rng.uniform(inner + margin, outer - margin)
        a = rng.uniform(-math.pi, math.pi)
        points.append((r * math.cos(a), r * math.sin(a)))
    return points


@pytest.mark.parametrize("l1, l2", LINKS)
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_forward_of_inverse_returns_the_point(l1, l2, sign):
    worst = 0.0
    for point in reachable_points(l1, l2):
        q = inverse_position(m, l1, l2, point, sign)
        assert sign * q[1] > 0.0                     # the elbow asked for
        x = forward_position(m, l1, l2, q)
        worst = max(worst, abs(x[0] - point[0]), abs(x[1] - point[1]))
    assert worst < 1e-12


@pytest.mark.parametrize("l1, l2", LINKS)
def test_inverse_of_forward_returns_the_angles(l1, l2):
    rng = random.Random(3)
    for _ in range(200):
        q = [rng.uniform(-3.0, 3.0), rng.uniform(0.05, math.pi - 0.05)]
        for sign in (1.0, -1.0):
            angles = [q[0], sign * q[1]]
            back = inverse_position(m, l1, l2, forward_position(m, l1, l2, angles), sign)
            assert back == pytest.approx(angles, abs=1e-12)


def test_forward_position_by_hand():
    x = forward_position(m, 1.0, 1.0, [math.pi / 2, -math.pi / 2])
    assert x == pytest.approx([1.0, 1.0], abs=1e-15)


def random_configurations(count: int = 50) -> list[tuple[list, list]]:
    rng = random.Random(5)
    return [([rng.uniform(-3, 3), rng.uniform(-3, 3)], [rng.uniform(-2, 2), rng.uniform(-2, 2)])
            for _ in range(count)]


@pytest.mark.parametrize("l1, l2", LINKS)
def test_jacobian_against_finite_differences(l1, l2):
    for q, _ in random_configurations():
        jac = jacobian(m, l1, l2, q)
        for j in range(2):
            up, down = list(q), list(q)
            up[j] += FD_STEP
            down[j] -= FD_STEP
            xu, xd = forward_position(m, l1, l2, up), forward_position(m, l1, l2, down)
            for i in range(2):
                assert jac[i][j] == pytest.approx((xu[i] - xd[i]) / (2 * FD_STEP), abs=FD_TOL)
        assert determinant(jac) == pytest.approx(l1 * l2 * math.sin(q[1]), abs=1e-14)


@pytest.mark.parametrize("l1, l2", LINKS)
def test_jacobian_dot_against_finite_differences(l1, l2):
    for q, qdot in random_configurations():
        jdot = jacobian_dot(m, l1, l2, q, qdot)
        ahead = jacobian(m, l1, l2, [a + FD_STEP * w for a, w in zip(q, qdot)])
        behind = jacobian(m, l1, l2, [a - FD_STEP * w for a, w in zip(q, qdot)])
        for i in range(2):
            for j in range(2):
                assert jdot[i][j] == pytest.approx(
                    (ahead[i][j] - behind[i][j]) / (2 * FD_STEP), abs=FD_TOL)


# -- the blocks ---------------------------------------------------------------------------
def ik_outputs(block: InverseKinematics, point, t: float = 0.0):
    return block.outputs(m, t, [], [list(point), [0.1, -0.2], [0.0, 0.3]])


def test_inverse_block_gives_the_hand_back():
    block = InverseKinematics("ik", l1=1.2, l2=0.7, elbow="up")
    qd, qd_dot, _ = ik_outputs(block, (0.9, 0.8))
    assert qd[1] < 0.0
    assert forward_position(m, 1.2, 0.7, qd) == pytest.approx([0.9, 0.8], abs=1e-12)
    jac = jacobian(m, 1.2, 0.7, qd)
    velocity = [jac[i][0] * qd_dot[0] + jac[i][1] * qd_dot[1] for i in range(2)]
    assert velocity == pytest.approx([0.1, -0.2], abs=1e-12)


@pytest.mark.parametrize("point, links", [((2.5, 0.0), (1.0, 1.0)),     # beyond the reach
                                          ((0.2, 0.1), (1.0, 0.5))])    # inside the hole
def test_unreachable_point_is_reported_with_time_and_point(point, links):
    block = InverseKinematics("ik", l1=links[0], l2=links[1])
    with pytest.raises(UnreachablePointError) as caught:
        ik_outputs(block, point, t=1.5)
    error = caught.value
    assert isinstance(error, SimulationError)
    assert error.block == "ik" and error.time == 1.5
    text = str(error)
    assert text.startswith("block 'ik', t = 1.5 s: desired point ")
    assert f"({point[0]:g}, {point[1]:g}) m is out of reach" in text
    assert f"not in [{abs(links[0] - links[1]):g}, {sum(links):g}] m" in text


@pytest.mark.parametrize("point", [(1.99999, 0.0),      # stretched out: sin q2 = 0.0063
                                   (0.0, 0.005)])       # folded: sin q2 = 0.005
def test_point_near_a_singularity_is_reported(point):
    block = InverseKinematics("ik", min_det=0.01)
    with pytest.raises(SingularPathError) as caught:
        ik_outputs(block, point, t=0.25)
    assert caught.value.block == "ik" and caught.value.time == 0.25
    assert "too near a singularity: |det J| = " in str(caught.value)
    assert "< min_det = 0.01 m2" in str(caught.value)


def test_singularity_bound_is_the_stated_one():
    # |det J| = l1 l2 |sin q2|: just above the bound passes, just below fails
    for sine, passes in ((0.0101, True), (0.0099, False)):
        q = [0.3, math.asin(sine)]
        point = forward_position(m, 1.0, 1.0, q)
        block = InverseKinematics("ik", min_det=0.01)
        if passes:
            assert ik_outputs(block, point)[0] == pytest.approx(q, abs=1e-9)
        else:
            with pytest.raises(SingularPathError):
                ik_outputs(block, point)
    # min_det = 0 accepts a point that near the singularity
    point = forward_position(m, 1.0, 1.0, [0.3, 1e-3])
    assert ik_outputs(InverseKinematics("ik", min_det=0.0), point)[0][1] == \
        pytest.approx(1e-3, rel=1e-6)


def test_blocks_trace_without_the_checks():
    traced = trace_block(InverseKinematics("ik"))
    assert [len(port) for port in traced.outputs] == [2, 2, 2]
    assert traced.outputs[0][0].op == "where"             # q_d carries the guard
    assert set(traced.parameters) == {"l1", "l2", "min_det"}
    assert [len(p) for p in trace_block(ForwardKinematics("fk")).outputs] == [2]


def test_forward_block():
    block = ForwardKinematics("fk", l1=0.5, l2=2.0)
    assert block.outputs(m, 0.0, [], [[0.0, math.pi / 2]])[0] == pytest.approx([0.5, 2.0])
    assert block.feedthrough == {"x": ("q",)}


@pytest.mark.parametrize("params, name", [({"l1": 0.0}, "l1"), ({"l2": -1.0}, "l2"),
                                          ({"elbow": "left"}, "elbow"),
                                          ({"min_det": -0.1}, "min_det")])
def test_bad_parameters(params, name):
    with pytest.raises(ParameterError) as caught:
        InverseKinematics("ik", **params)
    assert caught.value.parameter == name


def test_bad_elbow_on_the_command_line(write_yaml, cli):
    path = write_yaml("""
        blocks:
          path: {type: cartesian_trajectory}
          inverse: {type: inverse_kinematics, elbow: sideways}
        connections:
          - [path.xd, inverse.xd]
          - [path.xd_dot, inverse.xd_dot]
          - [path.xd_ddot, inverse.xd_ddot]
        """)
    code, out, err = cli("validate", path)
    assert code == 2 and out == ""
    assert err.count("\n") == 1
    assert err.startswith(f"cosim: error: {path}:3: block 'inverse': parameter 'elbow' must be "
                          f"one of down, up, got 'sideways'")
