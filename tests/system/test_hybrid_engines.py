"""Hybrid diagrams on the generated and compiled engines agree with the interpreted engine
(issue 22): the bouncing ball, the thermostat, the discrete PI, the step at 0.2503 s, a
stop, a saturating integrator, the Zeno end; same rows (two per event), same events, same
errors. The compiled engine runs them with the exported FMUs' hybrid master in C
(cosim.solvers.compiled_hybrid); what it cannot run is a DiagramError before any work."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import cosim
from cosim.core.errors import DiagramError
from cosim.solvers.run import choose_engine

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from hybrid_blocks import (  # noqa: E402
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
from hybrid_traceable_blocks import CountingBall, Cosine, HysteresisRelay, Saturating  # noqa: E402


def ball(**settings):
    return diagram(CountingBall("ball", **settings.pop("ball", {})), **settings)


def thermostat(relay=HysteresisRelay, t_end=6.0):
    return diagram(Room("room"), relay("relay"),
                   connections=[("room.temperature", "relay.u"), ("relay.y", "room.q")],
                   t_end=t_end)


def discrete_pi():
    return diagram(FirstOrder("plant"), DiscretePI("pi"),
                   connections=[("pi.u", "plant.u"), ("plant.y", "pi.y")], t_end=1.0)


def step_integral():
    return diagram(Step("step"), Integrator("integral"),
                   connections=[("step.y", "integral.u")], t_end=0.5)


def saturating():
    return diagram(Cosine("wave"), Saturating("sat"),
                   connections=[("wave.y", "sat.u")], t_end=3.0)


#: the engines that run hybrid diagrams besides the interpreted one (compiled: C compiler)
ENGINES = ["generated", pytest.param("compiled", marks=pytest.mark.needs_cc)]


def run(make, engine):
    d = make()
    d.settings.engine = engine
    return cosim.run(d)


def assert_agree(a, b, tolerance=1e-10):
    assert a.summary["status"] == b.summary["status"]
    assert a.time.shape == b.time.shape
    np.testing.assert_allclose(a.time, b.time, rtol=0, atol=tolerance)
    assert set(a.signals) == set(b.signals)
    for name in a.signals:
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=tolerance, err_msg=name)
    assert [e[1:] for e in a.events] == [e[1:] for e in b.events]
    np.testing.assert_allclose([e[0] for e in a.events], [e[0] for e in b.events],
                               rtol=0, atol=tolerance)


EXAMPLES = {"ball": lambda: ball(t_end=11.5), "thermostat": thermostat, "pi": discrete_pi,
            "step": step_integral, "stop": lambda: ball(ball={"stop_at": 3.0}, t_end=6.0),
            "saturating": saturating}


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("example", sorted(EXAMPLES))
def test_the_engine_agrees_with_the_interpreted_one(example, engine):
    make = EXAMPLES[example]
    assert choose_engine(make(), make().check()).engine == "generated"
    other, interpreted = run(make, engine), run(make, "interpreted")
    assert other.summary["engine"] == engine
    assert interpreted.summary["engine"] == "interpreted"
    assert_agree(other, interpreted)
    assert other.events or example == "pi"
    if example == "stop":
        assert other.summary["status"] == "stopped" and len(other.events) == 3
        assert other.summary["stop_reason"] == interpreted.summary["stop_reason"]


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
def test_the_ball_impacts_are_the_analytic_ones(engine):
    results = run(lambda: ball(t_end=11.5), engine)
    times = [e[0] for e in results.events]
    expected = impact_times(n=10)
    assert len(times) >= 10
    assert max(abs(a - b) for a, b in zip(times[:10], expected)) < 1e-9
    # the counting ball and the interpreted engine's own test ball give the same rows
    other = cosim.run(diagram(BouncingBall("ball"), t_end=11.5))
    np.testing.assert_allclose(results["ball.h"], other["ball.h"], rtol=0, atol=1e-10)
    assert results.time.shape == other.time.shape


@pytest.mark.parametrize("engine", ENGINES)
def test_a_stop_ends_the_run_cleanly_at_the_third_impact(engine):
    results = run(lambda: ball(ball={"stop_at": 3.0}, t_end=6.0), engine)
    assert results.summary["status"] == "stopped"
    assert "the ball's last impact" in results.summary["message"] or \
        "the ball's last impact" in str(results.summary)
    assert len(results.events) == 3
    assert abs(results.time[-1] - impact_times(n=3)[-1]) < 1e-9


@pytest.mark.parametrize("engine", ENGINES)
def test_the_step_at_0_2503_is_seen_exactly(engine):
    results = run(step_integral, engine)
    assert results.events[0][0] == 0.2503
    assert abs(results["integral.y"][-1, 0] - (0.5 - 0.2503)) < 1e-12


@pytest.mark.parametrize("engine", ENGINES)
def test_the_discrete_pi_is_the_difference_equation(engine):
    results = run(discrete_pi, engine)
    t, u, y = results.time, results["pi.u"][:, 0], results["plant.y"][:, 0]
    integral = 0.0
    for k in range(0, 101):
        j = int(np.flatnonzero(np.isclose(t, k * 0.01, rtol=0, atol=1e-12))[0])
        e = 1.0 - y[j]
        assert u[j] == 0.8 * e + integral
        integral = integral + 3.0 * 0.01 * e


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
def test_the_zeno_end_is_the_same_error_on_every_engine(engine):
    make = lambda: ball(t_end=14.0)   # noqa: E731 - the impacts accumulate at 12.85 s
    generated, interpreted = run(make, engine), run(make, "interpreted")
    assert generated.summary["status"] == "failed"
    assert abs(generated.summary["failed_at"] - 12.8506) < 1e-4
    assert generated.summary["message"] == interpreted.summary["message"]
    assert "ball" in generated.summary["message"]
    assert_agree(generated, interpreted)


def test_a_block_that_does_not_trace_keeps_the_diagram_interpreted():
    d = thermostat(Relay)
    choice = choose_engine(d, d.check())
    assert choice.engine == "interpreted" and "m.where" in choice.reason
    d.settings.engine = "generated"
    with pytest.raises(DiagramError, match="engine: generated needs every block"):
        choose_engine(d, d.check())


@pytest.mark.parametrize("engine", ENGINES)
def test_the_thermostat_switches_at_the_analytic_times(engine):
    results = run(thermostat, engine)
    # T' = (10 - T)/2 + 10 q: heating to 21 from 15, cooling to 19, heating to 21, ...
    times, t, temperature, heating = [], 0.0, 15.0, True
    while t < 6.0:
        end = 30.0 if heating else 10.0   # the equilibria: Ta + k tau q
        target = 21.0 if heating else 19.0
        t += 2.0 * math.log((temperature - end) / (target - end))
        times.append(t)
        temperature, heating = target, not heating
    got = [e[0] for e in results.events]
    assert len(got) == len([x for x in times if x < 6.0])
    assert max(abs(a - b) for a, b in zip(got, times)) < 1e-9


def test_the_compiled_engine_refuses_a_hybrid_block_that_does_not_trace_before_any_work():
    d = thermostat(Relay)
    d.settings.engine = "compiled"
    with pytest.raises(DiagramError, match="engine: compiled runs a hybrid diagram in C from "
                                           "every block's equations, but .*relay"):
        choose_engine(d, d.check())


def test_the_compiled_engine_refuses_a_block_sampled_by_its_entry_before_any_work():
    from cosim.core.block_options import BlockOptions
    d = diagram(FirstOrder("plant"), DiscretePI("pi"), FirstOrder("sensor", tau=0.02),
                connections=[("pi.u", "plant.u"), ("plant.y", "sensor.u"),
                             ("sensor.y", "pi.y")], t_end=0.5)
    d.options["sensor"] = BlockOptions(sample_time=0.005)
    d.settings.engine = "compiled"
    with pytest.raises(DiagramError, match="block 'sensor' is a continuous block sampled"):
        choose_engine(d, d.check())


class Pole(Integrator):
    """x' = 1 / (t - 0.5): a ZeroDivisionError at t = 0.5 s (an RK4 stage lands there)."""

    type_name = "test_pole"

    def derivatives(self, m, t, x, u):
        return [1.0 / (t - 0.5)]


@pytest.mark.parametrize("engine", ENGINES)
def test_a_failure_midway_names_the_same_block_and_time_on_every_engine(engine):
    make = lambda: diagram(Step("step"), Pole("pole"),   # noqa: E731
                           connections=[("step.y", "pole.u")], t_end=1.0)
    generated, interpreted = run(make, engine), run(make, "interpreted")
    assert generated.summary["status"] == interpreted.summary["status"] == "failed"
    assert generated.summary["message"] == interpreted.summary["message"]
    assert "pole" in generated.summary["message"]
    assert_agree(generated, interpreted)


def test_a_block_sampled_by_its_entry_runs_the_same_on_both_engines():
    from cosim.core.block_options import BlockOptions

    def make():
        d = diagram(FirstOrder("plant"), DiscretePI("pi"), FirstOrder("sensor", tau=0.02),
                    connections=[("pi.u", "plant.u"), ("plant.y", "sensor.u"),
                                 ("sensor.y", "pi.y")], t_end=0.5)
        d.options["sensor"] = BlockOptions(sample_time=0.005)   # held, stepped every 5 ms
        return d
    assert choose_engine(make(), make().check()).engine == "generated"
    assert_agree(run(make, "generated"), run(make, "interpreted"))


@pytest.mark.parametrize("engine", ENGINES)
def test_an_event_iteration_that_never_settles_is_the_same_error_on_every_engine(engine):
    from hybrid_blocks import Toggle
    from hybrid_traceable_blocks import TracedToggle
    make = lambda: diagram(TracedToggle("toggle"), t_end=0.1)   # noqa: E731
    generated, interpreted = run(make, engine), run(make, "interpreted")
    assert generated.summary["engine"] == engine
    assert generated.summary["status"] == "failed"
    assert "max_event_iterations" in generated.summary["message"]
    assert "toggle" in generated.summary["message"]
    assert generated.summary["message"] == interpreted.summary["message"]
    assert_agree(generated, interpreted)
    python = cosim.run(diagram(Toggle("toggle"), t_end=0.1))      # the untraceable original
    assert python.summary["message"] == generated.summary["message"]
