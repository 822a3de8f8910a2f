"""Hybrid diagrams on the monolithic solver (scipy's solve_ivp between the points where
something jumps, the master's events and instants): the reference agrees with the master."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from tests.hybrid_blocks import (
    BouncingBall,
    DiscretePI,
    FirstOrder,
    Integrator,
    Relay,
    Room,
    Step,
    diagram,
    impact_times,
)
from tests.system.test_hybrid_thermostat import analytic_switches


@pytest.mark.slow
def test_the_ball_on_scipy_bounces_at_the_analytic_times():
    results = cosim.run(diagram(BouncingBall("ball"), t_end=6.0, solver="monolithic"))
    assert results.summary["engine"] == "monolithic" and "solve_ivp" in \
        results.summary["engine_reason"]
    times = [t for t, _, _, _ in results.events]
    assert len(times) == 3
    assert np.max(np.abs(np.array(times) - impact_times(n=3))) < 1e-9   # h is quadratic


@pytest.mark.parametrize("method, bound", [("LSODA", 1e-6), ("DOP853", 1e-8)])
def test_the_thermostat_on_scipy_switches_at_the_analytic_times(method, bound):
    """To scipy's tolerance (rtol 1e-8 on the state, 20 degC: 2e-7 degC, at a slope of
    4.5 degC/s 4e-8 s; measured: LSODA 4e-8 s off at the first switch, DOP853 3e-9 s)."""
    results = cosim.run(diagram(Room("room"), Relay("relay"),
                                connections=[("room.temperature", "relay.u"),
                                             ("relay.y", "room.q")],
                                t_end=3.0, solver="monolithic", method=method))
    times = [t for t, _, _, _ in results.events]
    expected = [t for t in analytic_switches(20) if t < 3.0]
    assert len(times) == len(expected)
    assert np.max(np.abs(np.array(times) - expected)) < bound


def test_the_discrete_loop_and_a_time_event_on_scipy_match_the_master():
    def run(solver):
        return cosim.run(diagram(FirstOrder("plant"), DiscretePI("pi"), Step("s", at=0.2503),
                                 Integrator("i"),
                                 connections=[("plant.y", "pi.y"), ("pi.u", "plant.u"),
                                              ("s.y", "i.u")],
                                 t_end=0.5, solver=solver, method="DOP853"))
    master, scipy = run("cosim"), run("monolithic")
    assert master.events == scipy.events
    assert np.array_equal(master.time, scipy.time)
    assert np.max(np.abs(master["plant.y[0]"] - scipy["plant.y[0]"])) < 1e-8
    assert abs(scipy["i.y[0]"][-1] - (0.5 - 0.2503)) < 1e-12
