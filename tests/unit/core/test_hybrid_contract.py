"""The hybrid block contract (cosim.core.hybrid): discrete state, zero crossings, time
events, update, on_event and Reset; each mistake a BlockDefinitionError when a block is built."""
from __future__ import annotations

import pytest

from cosim.core.block import TIME_EVENT, Block, Param, Reset, ZeroCrossing
from cosim.core.errors import BlockDefinitionError



class Ball(Block):
    """The issue's bouncing ball: continuous state, one falling crossing, a reset."""

    type_name = "test_ball"
    params = (Param("g", "float", default=9.81), Param("e", "float", default=0.8),
              Param("h0", "float", default=10.0))

    def configure(self):
        self.add_output("h", 1, "m", depends_on=[])
        self.add_output("v", 1, "m/s", depends_on=[])
        self.initial_state = [self.p.h0, 0.0]
        self.add_zero_crossing("impact", direction="falling")

    def outputs(self, m, t, x, u):
        return [[x[0]], [x[1]]]

    def derivatives(self, m, t, x, u):
        return [x[1], -self.p.g]

    def zero_crossings(self, m, t, x, u):
        return [x[0]]

    def on_event(self, m, t, x, u, event):
        return Reset(x=[0.0, -self.p.e * x[1]])


class Delay(Block):
    """A unit delay at 10 ms: a true discrete block, outputs read d."""

    type_name = "test_delay"

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=[])
        self.initial_discrete_state = [0.0]
        self.sample_time = 0.01

    def outputs(self, m, t, x, u, d):
        return [[d[0]]]

    def update(self, m, t, x, u, d):
        return [u[0][0]]


class Switch(Block):
    """A step held in d: a time event at 0.25 s sets it (on_event with TIME_EVENT)."""

    type_name = "test_switch"

    def configure(self):
        self.add_output("y", 1, depends_on=[])
        self.initial_discrete_state = [0.0]

    def outputs(self, m, t, x, u, d):
        return [[d[0]]]

    def next_time_event(self, t):
        return 0.25 if t < 0.25 else None

    def on_event(self, m, t, x, u, d, event):
        return Reset(d=[1.0]) if event == TIME_EVENT else None


def test_the_issues_ball_is_a_valid_hybrid_block_without_discrete_state():
    ball = Ball("ball")
    assert ball.is_hybrid and not ball.has_discrete_state and ball.discrete_size == 0
    assert ball.zero_crossing_list == [ZeroCrossing("impact", "falling")]
    assert ball.call_zero_crossings(None, 0.0, [10.0, 0.0], []) == [10.0]
    reset = ball.call_on_event(None, 1.4, [0.0, -14.0], [], (), "impact")
    assert reset.x == [0.0, pytest.approx(11.2)] and reset.d is None and not reset.stop


def test_a_discrete_block_takes_d_in_every_equation():
    delay = Delay("z")
    assert delay.has_discrete_state and delay.has_update and delay.sample_time == 0.01
    assert delay.call_outputs(None, 0.0, [], [[3.0]], [2.0]) == [[2.0]]
    assert delay.update(None, 0.0, [], [[3.0]], [2.0]) == [3.0]


def test_time_events_call_on_event_with_the_reserved_name():
    switch = Switch("s")
    assert switch.has_time_events and switch.next_time_event(0.0) == 0.25
    assert switch.call_on_event(None, 0.25, [], [], [0.0], TIME_EVENT).d == [1.0]


def test_reset_leaves_everything_unchanged_by_default():
    assert Reset() == Reset(x=None, d=None, stop=False, reason="")


def test_ordinary_blocks_are_not_hybrid():
    class Gain(Block):
        type_name = "test_gain"

        def configure(self):
            self.add_input("u", 1)
            self.add_output("y", 1, depends_on=["u"])

        def outputs(self, m, t, x, u):
            return [[2.0 * u[0][0]]]
    gain = Gain("k")
    assert not gain.is_hybrid and gain.call_outputs(None, 0.0, [], [[1.5]]) == [[3.0]]


def _subclass(base, **methods):
    return type("Variant", (base,), {"type_name": "variant", **methods})


@pytest.mark.parametrize("direction", ["up", "", None])
def test_a_direction_must_be_rising_falling_or_either(direction):
    def configure(self):
        Ball.configure(self)
        self.zero_crossing_list.clear()
        self.add_zero_crossing("impact", direction=direction)
    with pytest.raises(BlockDefinitionError, match="direction.*expected one of: rising, "
                                                   "falling, either"):
        _subclass(Ball, configure=configure)("b")


@pytest.mark.parametrize("name, match", [("impact", "declared twice"),
                                         ("time", "reserved"), ("2x", "identifier")])
def test_crossing_names_are_unique_identifiers_and_not_time(name, match):
    def configure(self):
        Ball.configure(self)
        self.add_zero_crossing(name)
    with pytest.raises(BlockDefinitionError, match=match):
        _subclass(Ball, configure=configure)("b")


def test_a_declared_crossing_needs_zero_crossings():
    cls = type("NoValues", (Ball,), {"type_name": "nv",
                                     "zero_crossings": Block.zero_crossings})
    with pytest.raises(BlockDefinitionError, match="must implement zero_crossings"):
        cls("b")


def test_zero_crossings_without_a_declaration_is_refused():
    def configure(self):
        Ball.configure(self)
        self.zero_crossing_list.clear()
    cls = _subclass(Ball, configure=configure, on_event=Block.on_event)
    with pytest.raises(BlockDefinitionError, match="no crossing is declared"):
        cls("b")


def test_on_event_that_can_never_be_called_is_refused():
    def configure(self):
        Ball.configure(self)
        self.zero_crossing_list.clear()
    cls = _subclass(Ball, configure=configure, zero_crossings=Block.zero_crossings)
    with pytest.raises(BlockDefinitionError, match="on_event is never called"):
        cls("b")


def test_update_needs_a_discrete_state():
    def configure(self):
        Delay.configure(self)
        self.initial_discrete_state = []
    with pytest.raises(BlockDefinitionError, match="update needs a discrete state"):
        _subclass(Delay, configure=configure, outputs=lambda self, m, t, x, u: [[0.0]])("z")


def test_a_discrete_state_that_never_changes_is_refused():
    cls = _subclass(Delay, update=Block.update)
    with pytest.raises(BlockDefinitionError, match="never changes"):
        cls("z")


def test_with_a_discrete_state_every_equation_takes_d():
    cls = _subclass(Delay, outputs=lambda self, m, t, x, u: [[0.0]])
    with pytest.raises(BlockDefinitionError, match=r"outputs must take \(m, t, x, u, d\): "
                                                   r"the block has a discrete state"):
        cls("z")


def test_without_a_discrete_state_no_equation_takes_d():
    cls = _subclass(Ball, on_event=lambda self, m, t, x, u, d, event: None)
    with pytest.raises(BlockDefinitionError, match=r"on_event must take \(m, t, x, u, "
                                                   r"event\): the block has no discrete"):
        cls("b")


@pytest.mark.parametrize("period, offset, match", [
    (0.0, 0.0, "sample_time must be a finite number > 0"),
    (float("inf"), 0.0, "sample_time must be a finite number > 0"),
    (0.01, 0.01, "sample_offset must be >= 0 and less than"),
    (0.01, -1e-3, "sample_offset must be >= 0 and less than"),
    (None, 1e-3, "sample_offset needs a sample_time"),
])
def test_sample_time_and_offset_are_checked(period, offset, match):
    def configure(self):
        Delay.configure(self)
        self.sample_time, self.sample_offset = period, offset
    with pytest.raises(BlockDefinitionError, match=match):
        _subclass(Delay, configure=configure)("z")


def test_a_sample_time_without_update_is_refused():
    def configure(self):
        Switch.configure(self)
        self.sample_time = 0.01
    with pytest.raises(BlockDefinitionError, match="sample_time is for blocks with update"):
        _subclass(Switch, configure=configure)("s")


def test_the_discrete_state_must_be_numbers():
    def configure(self):
        Delay.configure(self)
        self.initial_discrete_state = [True]
    with pytest.raises(BlockDefinitionError, match="initial_discrete_state must be a list"):
        _subclass(Delay, configure=configure)("z")


def test_a_discrete_block_has_no_linear_model():
    cls = _subclass(Delay, linear_model=lambda self: ([[0.0]], [[0.0]], [[0.0]], [[0.0]]))
    with pytest.raises(BlockDefinitionError, match="cannot have a linear_model"):
        cls("z")


def test_a_self_stepping_block_cannot_be_hybrid():
    cls = _subclass(Switch, self_stepping=True, advance=lambda self, t, h, u: None)
    with pytest.raises(BlockDefinitionError, match="self_stepping block handles its own"):
        cls("s")
