"""Tracing hybrid blocks (cosim.codegen.hybrid_tracing) and their part of a group model
(cosim.codegen.hybrid_group): update, zero crossings and on_event's Resets as expressions
that compute what the block's own methods compute."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

from cosim.codegen.contract import check_traced_blocks, trace_blocks
from cosim.codegen.derivative import compile_expressions
from cosim.codegen.group_model import group_model
from cosim.codegen.hybrid_tracing import TracedHybridBlock, trace_equations as trace_block
from cosim.codegen.symbolic import Symbol, symbol, symbols_in
from cosim.core.block import TIME_EVENT, Block, Param, Reset
from cosim.core.diagram import Diagram
from cosim.core.errors import BlockDefinitionError, TracingError
from cosim.core.mathops import FLOAT_MATH

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from hybrid_blocks import BouncingBall, DiscretePI, FirstOrder, Relay, Step  # noqa: E402


class CountingBall(Block):
    """The bouncing ball with its impacts counted in d, stopping at impact ``stop_at``
    (written with m.where: traceable)."""

    type_name = "test_counting_ball"
    params = (Param("g", "float", default=9.81), Param("e", "float", default=0.8),
              Param("h0", "float", default=10.0), Param("stop_at", "float", default=3.0))

    def configure(self):
        self.add_output("h", 1, depends_on=[])
        self.initial_state = [self.p.h0, 0.0]
        self.initial_discrete_state = [0.0]
        self.add_zero_crossing("impact", direction="falling")

    def outputs(self, m, t, x, u, d):
        return [[x[0]]]

    def derivatives(self, m, t, x, u, d):
        return [x[1], -self.p.g]

    def zero_crossings(self, m, t, x, u, d):
        return [x[0]]

    def on_event(self, m, t, x, u, d, event):
        return Reset(x=[0.0, -self.p.e * x[1]], d=[d[0] + 1.0],
                     stop=m.where(d[0] + 1.5 - self.p.stop_at, 1.0, 0.0), reason="enough")


class WrongUpdate(DiscretePI):
    type_name = "test_wrong_update"

    def update(self, m, t, x, u, d):
        return [d[0], d[0]]


def evaluate(exprs, arguments, values):
    return list(compile_expressions(exprs, arguments)(*values))


def test_a_discrete_block_traces_its_outputs_and_update_over_d():
    pi = DiscretePI("pi")
    traced = trace_block(pi, parameters_as_symbols=False)
    assert isinstance(traced, TracedHybridBlock)
    assert traced.discrete_start == [0.0]
    arguments = [Symbol("input", (0, 0)), Symbol("discrete", (0,))]
    for y, i in ((0.3, 0.1), (1.7, -0.4)):
        assert evaluate(traced.update, arguments, [y, i]) == pi.update(FLOAT_MATH, 0.0, [],
                                                                       [[y]], [i])
        assert evaluate(traced.outputs[0], arguments, [y, i]) == \
            pi.outputs(FLOAT_MATH, 0.0, [], [[y]], [i])[0]


def test_crossings_and_the_reset_of_each_event_are_traced():
    ball = CountingBall("ball")
    traced = trace_block(ball)
    assert traced.zero_crossings[0].key == symbol("state", 0).key
    assert traced.directions == ["falling"] and traced.crossing_names == ["impact"]
    reset = traced.events["impact"]
    arguments = [Symbol("state", (1,)), Symbol("discrete", (0,)), Symbol("param", ("e",)),
                 Symbol("param", ("stop_at",))]
    assert evaluate(reset.x, arguments, [-5.0, 0.0, 0.8, 3.0]) == [0.0, 4.0]
    assert evaluate(reset.d, arguments, [-5.0, 1.0, 0.8, 3.0]) == [2.0]
    assert evaluate([reset.stop], arguments, [-5.0, 1.0, 0.8, 3.0]) == [0.0]
    assert evaluate([reset.stop], arguments, [-5.0, 2.0, 0.8, 3.0]) == [1.0]
    assert reset.reason == "enough"


def test_a_time_event_is_traced_and_a_none_reset_stays_none():
    class Quiet(Step):
        type_name = "test_quiet_step"

        def on_event(self, m, t, x, u, d, event):
            return None

    traced = trace_block(Step("step", final=2.5), parameters_as_symbols=False)
    assert list(traced.events) == [TIME_EVENT]
    reset = traced.events[TIME_EVENT]
    assert reset.x is None and [e.value for e in reset.d] == [2.5]
    assert reset.stop.op == "const" and reset.stop.value == 0.0
    assert trace_block(Quiet("q")).events == {TIME_EVENT: None}


def test_a_python_branch_on_d_is_a_tracing_error_not_a_wrong_trace():
    with pytest.raises(TracingError, match="m.where"):
        trace_block(Relay("relay"))
    with pytest.raises(TracingError):
        bool(symbol("discrete", 0) == 1.0)


def test_python_state_kept_in_the_block_cannot_be_traced_and_is_restored():
    ball = BouncingBall("ball")
    with pytest.raises(TracingError, match="impacts"):
        trace_block(ball)
    assert ball.impacts == 0
    reasons = trace_blocks(Diagram().add(ball).check())
    assert isinstance(reasons[0], str) and "impacts" in reasons[0]


def test_an_update_of_the_wrong_size_is_found_before_a_run():
    d = Diagram()
    d.add(WrongUpdate("pi"), FirstOrder("plant"))
    d.connect("pi.u", "plant.u")
    d.connect("plant.y", "pi.y")
    with pytest.raises(BlockDefinitionError, match="update\\(\\) returns 2 value"):
        check_traced_blocks(trace_blocks(d.check()))


def test_the_group_model_holds_the_hybrid_part_over_group_symbols():
    d = Diagram()
    d.add(FirstOrder("plant"), DiscretePI("pi"), CountingBall("ball"))
    d.connect("pi.u", "plant.u")
    d.connect("plant.y", "pi.y")
    w = d.check()
    model = group_model(w, list(range(len(w.blocks))), 1e-3, 1)
    hybrid = model.hybrid
    assert sorted(hybrid.discrete_names) == ["ball.discrete[0]", "pi.discrete[0]"]
    assert len(hybrid.discrete_start) == 2
    (update,) = hybrid.updates
    assert update.block == "pi" and update.period_s == 0.01 and update.size == 1
    used = symbols_in(update.exprs)
    assert Symbol("d", (update.offset,)) in used
    assert any(s.kind == "x" for s in used)          # the PI reads the plant's state
    assert not any(s.kind in ("input", "state", "discrete", "param") for s in used)
    assert [(c.block, c.name, c.direction) for c in hybrid.crossings] == \
        [("ball", "impact", "falling")]
    (reset,) = hybrid.events
    assert reset.block == "ball" and reset.event == "impact" and len(reset.x) == 2
    assert {s.kind for s in symbols_in(reset.x + reset.d + [reset.stop])} <= {"x", "d", "p"}
    ball_d = next(k for k, n in enumerate(hybrid.discrete_names) if n.startswith("ball"))
    assert reset.d_offset == ball_d
    # the PI's output is held between its instants (the master's semantics): the group
    # reads it as yh, evaluated from d at the instants
    pi_y = model.output_exprs[[o.name for o in model.outputs].index("pi.u[0]")]
    (held,) = hybrid.held
    assert held.block == "pi" and pi_y.key == ("sym", Symbol("yh", (held.offset,)))
    assert Symbol("d", (update.offset,)) in symbols_in(held.exprs)
    assert "ball.e" in [p.name for p in model.params]   # used only by the reset: exposed


def test_a_group_without_hybrid_blocks_has_none():
    d = Diagram()
    d.add(FirstOrder("plant"), FirstOrder("lag"))
    d.connect("plant.y", "lag.u")
    d.connect("lag.y", "plant.u")
    w = d.check()
    assert group_model(w, [0, 1], 1e-3, 1).hybrid is None


def test_an_on_event_that_fails_on_symbols_is_untraceable_not_a_crash():
    class Lookup(Step):
        type_name = "test_lookup_step"
        levels = (0.0, 1.0)

        def on_event(self, m, t, x, u, d, event):
            return Reset(d=[self.levels[d[0]]])        # indexing with a signal

    with pytest.raises(TracingError, match="could not be traced|arithmetic"):
        trace_block(Lookup("lookup"))
