"""A discrete PI controller (10 ms) on a continuous first-order plant (step 1 ms), and
sample instants that are not multiples of the step, on the hybrid master: on the default
engine and on the compiled one (the hybrid master in C)."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from tests.hybrid_blocks import DiscretePI, FirstOrder, Sampler, Step, diagram

KP, KI, T = 0.8, 3.0, 0.01

#: the engine left unset (generated) and the compiled one (C compiler)
ENGINES = [None, pytest.param("compiled", marks=pytest.mark.needs_cc)]


def on(engine, d):
    d.settings.engine = engine
    results = cosim.run(d)
    assert engine is None or results.summary["engine"] == engine
    return results


def loop(period=T, offset=0.0, t_end=1.0, engine=None):
    return on(engine, diagram(FirstOrder("plant"), DiscretePI("pi", period=period,
                                                              offset=offset),
                              connections=[("plant.y", "pi.y"), ("pi.u", "plant.u")],
                              t_end=t_end))


def hand_controller(y_at_instants):
    """u_k from the difference equation computed here, from the plant's y_k."""
    integral, u = 0.0, []
    for y in y_at_instants:
        e = 1.0 - y
        u.append(KP * e + integral)
        integral = integral + KI * T * e
    return np.array(u)


@pytest.mark.parametrize("engine", ENGINES)
def test_the_controller_outputs_are_the_difference_equation_and_held_between(engine):
    results = loop(engine=engine)
    instants = np.arange(0, len(results.time), 10)
    y, u = results["plant.y[0]"], results["pi.u[0]"]
    assert np.max(np.abs(u[instants] - hand_controller(y[instants]))) <= 1e-14
    held = u[np.arange(len(u))// 10 * 10]
    assert np.array_equal(u, held)


@pytest.mark.slow                       # importing python-control takes seconds
@pytest.mark.parametrize("engine", ENGINES)
def test_the_closed_loop_matches_python_controls_zoh_sampled_data_result(engine):
    control = pytest.importorskip("control")
    results = loop(engine=engine)
    plant = control.c2d(control.ss(-2.0, 4.0, 1.0, 0.0), T, method="zoh")
    ad, bd = float(plant.A[0, 0]), float(plant.B[0, 0])
    x, integral, expected = 0.0, 0.0, []
    for _ in range(101):
        expected.append(x)
        e = 1.0 - x
        u = KP * e + integral
        integral += KI * T * e
        x = ad * x + bd * u
    measured = results["plant.y[0]"][::10]
    assert np.max(np.abs(measured - np.array(expected))) < 1e-10


@pytest.mark.parametrize("engine", ENGINES)
def test_instants_off_the_grid_are_landed_on(engine):
    """A 0.3 ms controller with a 0.1 ms phase in a 1 ms diagram: its output changes
    between grid points; on the grid it is the difference equation's value of the last
    instant before (instants t_j = 0.1 ms + j 0.3 ms)."""
    results = loop(period=3e-4, offset=1e-4, t_end=0.01, engine=engine)
    assert results.summary["status"] == "ok" and len(results.time) == 11
    u = results["pi.u[0]"]
    assert len(set(np.round(np.diff(u[1:]), 15))) > 1       # changes between grid points
    assert u[0] == pytest.approx(KP * 1.0)                   # before the first instant


@pytest.mark.parametrize("engine", ENGINES)
def test_two_clocks_share_a_diagram(engine):
    fast, slow = Sampler("fast", period=1e-3 / 3.0), Sampler("slow", period=1.0 / 30.0)
    results = on(engine, diagram(Step("s", at=0.05), fast, slow,
                                 connections=[("s.y", "fast.u"), ("s.y", "slow.u")],
                                 t_end=0.1))
    assert results.summary["status"] == "ok"
    t = results.time
    slow_y = results["slow.y[0]"]
    assert np.all(slow_y[t < 2.0 / 30.0 - 1e-12] == 0.0) and slow_y[-1] == 1.0


@pytest.mark.parametrize("engine", ENGINES)
def test_a_sampler_at_a_time_event_reads_the_value_after_the_switch(engine):
    """The step's time and a sample instant coincide (0.25 s): the time event is applied
    first, so the sampler reads the final value there."""
    results = on(engine, diagram(Step("s", at=0.25), Sampler("z", period=0.01),
                                 connections=[("s.y", "z.u")], t_end=0.3))
    rows = np.where(results.time == 0.25)[0]
    assert len(rows) == 2
    assert list(results["s.y[0]"][rows]) == [0.0, 1.0]
    assert list(results["z.y[0]"][rows]) == [0.0, 1.0]
