"""The hybrid master's checks while it runs: what a block's hybrid methods return, each a
failure naming the block and time with the results up to there kept."""
from __future__ import annotations

import pytest

import cosim
from cosim.core.block import Reset
from tests.hybrid_blocks import BouncingBall, DiscretePI, FirstOrder, Step, diagram


def run_ball(**methods):
    cls = type("Variant", (BouncingBall,), {"type_name": "variant", **methods})
    return cosim.run(diagram(cls("ball"), t_end=2.0))


# The equations branch in Python on a signal (x[1] < 0, t >= 0), so they do not trace and
# the checks before the run cannot see the sizes: the master's own checks while it runs do.
@pytest.mark.parametrize("on_event, words", [
    (lambda self, m, t, x, u, event: Reset(x=[0.0]) if x[1] < 0 else None,
     r"Reset\(x=...\) of event 'impact' has 1 value\(s\), for a state of 2"),
    (lambda self, m, t, x, u, event: [0.0, 1.0], "on_event returned list"),
])
def test_a_bad_reset_fails_naming_the_block_at_the_event(on_event, words):
    results = run_ball(on_event=on_event)
    summary = results.summary
    assert summary["status"] == "failed" and summary["block"] == "ball"
    assert summary["failed_at"] == pytest.approx(1.4278431229, abs=1e-9)
    assert pytest.importorskip("re").search(words, summary["message"])
    assert len(results.time) > 1000                       # the rows up to there


def test_a_traceable_bad_reset_is_refused_before_the_run():
    from cosim.core.errors import BlockDefinitionError
    with pytest.raises(BlockDefinitionError, match=r"Reset\(x=...\) of event 'impact' has 1 "
                                                   r"value\(s\), for a state of size 2"):
        run_ball(on_event=lambda self, m, t, x, u, event: Reset(x=[0.0]))


def test_zero_crossings_of_the_wrong_length_fail():
    results = run_ball(zero_crossings=lambda self, m, t, x, u: [x[0], x[1]])
    assert results.summary["status"] == "failed"
    assert "returned 2 value(s), but the block declares 1" in results.summary["message"]


def test_a_time_event_not_after_t_fails():
    cls = type("Stuck", (Step,), {"type_name": "stuck", "next_time_event": lambda self, t: t})
    results = cosim.run(diagram(cls("s"), t_end=0.1))
    assert results.summary["status"] == "failed" and results.summary["block"] == "s"
    assert "not a time after t" in results.summary["message"]


def test_an_update_of_the_wrong_length_fails():
    cls = type("Long", (DiscretePI,), {"type_name": "long",
                                       "update": lambda self, m, t, x, u, d:
                                       [0.0, 0.0] if t >= 0 else [0.0]})
    results = cosim.run(diagram(FirstOrder("plant"), cls("pi"),
                                connections=[("plant.y", "pi.y"), ("pi.u", "plant.u")],
                                t_end=0.1))
    assert results.summary["status"] == "failed" and results.summary["block"] == "pi"
    assert "update returned 2 value(s) for a discrete state of 1" in results.summary["message"]


def test_a_hybrid_run_without_events_gives_the_continuous_masters_numbers():
    """A ball that never lands: the hybrid master's grid steps are the continuous
    master's, bit for bit."""
    from tests.hybrid_blocks import Integrator
    hybrid = cosim.run(diagram(BouncingBall("ball", h0=1e3), t_end=1.0))
    assert hybrid.events == [] and hybrid.summary["engine"] == "interpreted"

    class Falling(Integrator):
        type_name = "falling"

        def configure(self):
            self.add_output("h", 1, depends_on=[])
            self.add_output("v", 1, depends_on=[])
            self.initial_state = [1e3, 0.0]

        def outputs(self, m, t, x, u):
            return [[x[0]], [x[1]]]

        def derivatives(self, m, t, x, u):
            return [x[1], -9.81]
    plain = cosim.run(diagram(Falling("ball"), t_end=1.0, engine="interpreted"))
    assert (hybrid["ball.h[0]"] == plain["ball.h[0]"]).all()
    assert (hybrid.time == plain.time).all()
