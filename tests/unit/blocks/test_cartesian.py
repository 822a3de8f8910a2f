"""Cartesian paths, their joint references, and the circle diagram.

References: each path's derivatives against central finite differences (step 1e-5:
truncation ~1e-10 times the third derivative, rounding ~1e-11; tolerance 1e-7), the
sinusoid form against the joint-space ``sinusoid_trajectory`` block, failure times against
the path's geometry computed here with numpy, and the circle run against the monolithic
scipy solve (LSODA, rtol 1e-8).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import cosim
from blocks.paper.cartesian import CartesianTrajectory
from blocks.paper.kinematics import InverseKinematics, inverse_position
from blocks.paper.trajectories import SinusoidTrajectory
from cosim.core.errors import ParameterError
from cosim.core.mathops import FLOAT_MATH as m

FD_STEP = 1e-5
FD_TOL = 1e-7
SHAPES = [dict(shape="circle", centre=[1.0, 0.6], radius=0.3, omega=1.3, phase=0.4),
          dict(shape="line", start=[1.0, 0.5], end=[0.4, 1.1], duration=2.0, t0=0.5),
          dict(shape="sinusoids", amplitudes=[[0.2, 0.05], [0.1, 0.03]],
               frequencies=[[1.0, 3.0], [2.0, 5.0]], phases=[[0.0, 0.3], [1.0, 0.0]],
               offset=[1.0, 0.4])]
TIMES = [0.3, 0.9, 1.7, 2.2, 3.1]         # the line moves over 0.5..2.5 s


def central_difference(f, t: float, port: int) -> list[float]:
    ahead, behind = f(t + FD_STEP)[port], f(t - FD_STEP)[port]
    return [(a - b) / (2 * FD_STEP) for a, b in zip(ahead, behind)]


@pytest.mark.parametrize("params", SHAPES, ids=lambda p: p["shape"])
def test_path_derivatives_against_finite_differences(params):
    block = CartesianTrajectory("path", **params)
    f = lambda t: block.outputs(m, t, [], [])     # noqa: E731
    for t in TIMES:
        _, velocity, acceleration = f(t)
        assert velocity == pytest.approx(central_difference(f, t, 0), abs=FD_TOL)
        assert acceleration == pytest.approx(central_difference(f, t, 1), abs=FD_TOL)


def test_circle_geometry():
    block = CartesianTrajectory("path", centre=[1.0, 0.6], radius=0.3, omega=-2.0, phase=1.0)
    for t in TIMES:
        xd, v, a = block.outputs(m, t, [], [])
        assert math.hypot(xd[0] - 1.0, xd[1] - 0.6) == pytest.approx(0.3, abs=1e-15)
        assert math.hypot(*v) == pytest.approx(0.6, abs=1e-15)       # r |omega|
        assert math.hypot(*a) == pytest.approx(1.2, abs=1e-14)       # r omega^2
    assert block.outputs(m, 0.0, [], [])[0] == pytest.approx(
        [1.0 + 0.3 * math.cos(1.0), 0.6 + 0.3 * math.sin(1.0)], abs=1e-15)


def test_line_goes_rest_to_rest():
    block = CartesianTrajectory("path", **SHAPES[1])
    before, after = block.outputs(m, 0.2, [], []), block.outputs(m, 2.8, [], [])
    assert before == [[1.0, 0.5], [0.0, 0.0], [0.0, 0.0]]
    assert after[0] == pytest.approx([0.4, 1.1], abs=1e-15)
    assert after[1:] == [[0.0, 0.0], [0.0, 0.0]]
    middle = block.outputs(m, 1.5, [], [])
    assert middle[0] == pytest.approx([0.7, 0.8], abs=1e-15)         # s(1/2) = 1/2
    distance = math.hypot(0.6, 0.6)
    assert math.hypot(*middle[1]) == pytest.approx(1.875 * distance / 2.0, abs=1e-14)
    assert middle[2] == pytest.approx([0.0, 0.0], abs=1e-14)
    # speed and acceleration are continuous at both ends of the motion
    for edge in (0.5, 2.5):
        for port in (1, 2):
            assert block.outputs(m, edge + 1e-9, [], [])[port] == pytest.approx(
                [0.0, 0.0], abs=1e-6)


def test_sinusoids_match_the_joint_space_source():
    params = SHAPES[2]
    cartesian = CartesianTrajectory("path", **params)
    joint = SinusoidTrajectory("traj", amplitudes=params["amplitudes"],
                               frequencies=params["frequencies"], phases=params["phases"],
                               offset=params["offset"])
    for t in TIMES:
        assert cartesian.outputs(m, t, [], []) == joint.outputs(m, t, [], [])


@pytest.mark.parametrize("params", SHAPES, ids=lambda p: p["shape"])
@pytest.mark.parametrize("elbow", ["down", "up"])
def test_joint_references_against_finite_differences(params, elbow):
    path = CartesianTrajectory("path", **params)
    inverse = InverseKinematics("inverse", elbow=elbow)
    f = lambda t: inverse.outputs(m, t, [], path.outputs(m, t, [], []))   # noqa: E731
    for t in TIMES:
        qd, qd_dot, qd_ddot = f(t)
        assert qd_dot == pytest.approx(central_difference(f, t, 0), abs=FD_TOL)
        assert qd_ddot == pytest.approx(central_difference(f, t, 1), abs=FD_TOL)


@pytest.mark.parametrize("params, name", [
    ({"radius": 0.0}, "radius"), ({"duration": -1.0}, "duration"),
    ({"centre": [1.0, 2.0, 3.0]}, "centre"), ({"amplitudes": [[0.1], [0.1], [0.1]]}, "amplitudes"),
    ({"frequencies": [[1.0, 2.0], [1.0]]}, "frequencies"), ({"shape": "spiral"}, "shape")])
def test_bad_parameters(params, name):
    with pytest.raises(ParameterError) as caught:
        CartesianTrajectory("path", **params)
    assert caught.value.parameter == name


# -- the circle diagram -------------------------------------------------------------------
@pytest.fixture(scope="module")
def circle(diagrams_dir):
    """The circle diagram, diagrams/cartesian-circle.yaml."""
    return diagrams_dir / "cartesian-circle.yaml"


def test_circle_run_tracks(circle):
    results = cosim.run(cosim.load(circle))
    summary = results.summary
    assert summary["status"] == "ok" and summary["engine"] == "generated"
    window = results.time >= 5.0 - 1e-12
    error = results["cartesian_error.y"][window]
    assert np.allclose(error, (results["hand.x"] - results["path.xd"])[window], atol=1e-15)
    # measured 0.85 mm (x) and 0.17 mm (y) on the 0.3 m circle: sub-millimetre tracking
    assert np.max(np.abs(error), axis=0) == pytest.approx(
        summary["metrics"]["max_abs_cartesian_error_5_20s"], abs=1e-15)
    assert np.all(np.max(np.abs(error), axis=0) < 1e-3)
    # the desired path stays on the circle and away from the singularities (|sin q2| >= 0.78)
    xd = results["path.xd"]
    assert np.allclose(np.hypot(xd[:, 0] - 1.0, xd[:, 1] - 0.6), 0.3, atol=1e-12)
    assert np.min(np.abs(np.sin(results["inverse.qd"][:, 1]))) > 0.78


def test_circle_cosimulation_agrees_with_the_monolithic_solve(circle):
    settings = {"simulation.t_end": 1.0}
    cosimulated = cosim.run(cosim.load(circle, settings))
    reference = cosim.run(cosim.load(circle, {**settings, "simulation.solver": "monolithic"}))
    difference = np.abs(cosimulated["hand.x"] - reference["hand.x"])
    # measured: 0.26 mm during the start transient (the 1 ms hold), 0.04 mm after 0.5 s
    assert np.max(difference) < 5e-4
    assert np.max(difference[cosimulated.time >= 0.5]) < 1e-4


def out_of_reach_circle() -> dict:
    """The circle through (0.9, 0) about (1.5, 0), radius 0.6: it leaves the reach r = 2."""
    start = inverse_position(m, 1.0, 1.0, (0.9, 0.0), 1.0)
    return {"path.centre": [1.5, 0.0], "path.radius": 0.6, "path.phase": math.pi,
            "plant.q0": start, "inverse.min_det": 0.0, "simulation.t_end": 3.0}


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_unreachable_point_stops_the_run_with_time_and_point(circle, engine):
    # r^2 = 2.25 + 0.36 - 1.8 cos t reaches 4 at t* = acos(-1.39 / 1.8) = 2.45313 s; the
    # continuous master evaluates the path at RK4's stage times t_k, t_k + h/2 and t_k + h,
    # so the first point beyond the reach is the stage at 2.4535 s, in the step from 2.453 s
    crossing = math.acos(-1.39 / 1.8)
    h = 1e-3
    first_beyond = math.ceil(crossing / (h / 2)) * (h / 2)
    last_completed = math.floor(crossing / h) * h
    results = cosim.run(cosim.load(circle, {**out_of_reach_circle(), "simulation.engine": engine}))
    summary = results.summary
    assert summary["engine"] == engine
    assert summary["status"] == "failed"
    assert summary["block"] == "inverse"
    assert summary["failed_at"] == pytest.approx(first_beyond, abs=1e-9)
    assert summary["message"].startswith(f"block 'inverse', t = {first_beyond:g} s: desired "
                                         f"point (")
    assert "is out of reach: its distance 2.0001" in summary["message"]
    assert results.time[-1] == pytest.approx(last_completed, abs=1e-9)     # results kept
    assert len(results["plant.q"]) == len(results.time) == round(last_completed / h) + 1
    assert np.all(np.isfinite(results["inverse.qd"]))


def test_unreachable_point_on_the_command_line(circle, cli, tmp_path):
    args = []
    for key, value in out_of_reach_circle().items():
        args += ["--set", f"{key}={value}"]
    code, out, err = cli("run", circle, "--out", tmp_path / "run", "--plots", *args)
    assert code == 4
    assert err.count("\n") == 1
    assert err.startswith("cosim: failed: block 'inverse', t = 2.4535 s: desired point "
                          "(1.96348, -0.381039) m is out of reach")
    table = np.loadtxt(tmp_path / "run" / "results.csv.gz", delimiter=",", skiprows=1)
    assert table[-1, 0] == pytest.approx(2.453)
    assert (tmp_path / "run" / "path.png").exists()


SINGULAR_LINE = """
    simulation: {t_end: 3.0, step: 0.01}
    blocks:
      path: {type: cartesian_trajectory, shape: line, start: [1.0, 0.5], end: [1.99999, 0.0],
             duration: 2.0}
      inverse: {type: inverse_kinematics, min_det: 0.01}
    connections:
      - [path.xd, inverse.xd]
      - [path.xd_dot, inverse.xd_dot]
      - [path.xd_ddot, inverse.xd_ddot]
    """


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_path_into_a_singularity_stops_the_run(write_yaml, engine):
    # the line ends at r = 1.99999 m, where |sin q2| = 0.0063 < 0.01; find the first grid
    # point below the bound from the geometry, independently of the blocks
    t = np.arange(301) * 0.01
    tau = np.clip((t - 0.0) / 2.0, 0.0, 1.0)
    s = tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)
    x, y = 1.0 + s * 0.99999, 0.5 - s * 0.5
    c2 = (x * x + y * y - 2.0) / 2.0
    first = t[np.argmax(np.sqrt(1.0 - c2 * c2) < 0.01)]
    assert 1.0 < first < 2.0
    diagram = cosim.load(write_yaml(SINGULAR_LINE), {"simulation.engine": engine})
    results = cosim.run(diagram)
    summary = results.summary
    assert summary["status"] == "failed" and summary["block"] == "inverse"
    assert summary["failed_at"] == pytest.approx(first, abs=1e-9)
    assert "is too near a singularity: |det J| = " in summary["message"]
    assert results.time[-1] == pytest.approx(first - 0.01, abs=1e-9)


def test_singularity_bound_zero_lets_the_line_through(write_yaml):
    diagram = cosim.load(write_yaml(SINGULAR_LINE), {"inverse.min_det": 0.0})
    assert cosim.run(diagram).summary["status"] == "ok"
