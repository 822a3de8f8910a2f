"""The hybrid part of the block contract: discrete state, zero crossings, events, resets.

A block is *hybrid* when it declares any of

- a discrete state ``self.initial_discrete_state`` (a non-empty list of floats set in
  ``configure``). Then, and only then, every equation method takes the discrete state
  ``d`` as one more argument after ``u``: ``outputs(m, t, x, u, d)``,
  ``derivatives(m, t, x, u, d)``, ``zero_crossings(m, t, x, u, d)``,
  ``on_event(m, t, x, u, d, event)``; ``update(m, t, x, u, d)`` always takes it;
- sample instants with ``update``: ``self.sample_time`` (s, > 0) and
  ``self.sample_offset`` (s, 0 <= offset < sample_time) set in ``configure`` (or, if the
  block leaves ``sample_time`` None, the diagram entry's ``sample_time`` option). At each
  instant t_k = offset + k T the master evaluates the outputs, then sets
  ``d = update(m, t_k, x, u(t_k), d)``;
- zero crossings, ``self.add_zero_crossing(name, direction)`` in ``configure`` and
  ``zero_crossings(m, t, x, u[, d])`` returning one value per declared crossing, in order;
  an event when a value changes sign in its direction (a value that stays at 0 is none);
- time events, ``next_time_event(t)``: the next switch time (s) after t, or None;
- ``on_event(m, t, x, u[, d], event)``, called at each of the block's events with the
  crossing's name, or ``TIME_EVENT`` for a time event; it returns a ``Reset`` or None
  (nothing changes);
- ``watches_input_jumps = True`` (a class attribute, for a block with ``history_events``):
  at every point with events or sample instants the master also calls
  ``on_event(..., BEFORE_EVENTS)`` with the inputs just before them and
  ``on_event(..., AFTER_EVENTS)`` with the inputs just after them (after every reset and
  held output of that point, before the block's own history sample there), each
  returning a Reset of ``d`` (and ``stop``) recorded as no event: how a transport delay
  sees the jumps of its input.

The checks here run when a block is built (``Block._check_configured``); a mistake is a
``BlockDefinitionError``. docs/blocks.md section "Hybrid blocks" has the worked example.
"""
from __future__ import annotations

import functools
import inspect
import math
from dataclasses import dataclass
from typing import Any, Sequence

from cosim.core.errors import BlockDefinitionError

#: a cosim.core.block.Block (not imported: block.py imports this module)
Block = Any

#: the directions a zero crossing may have: its value going from < 0 to >= 0 (rising),
#: from > 0 to <= 0 (falling), or either
DIRECTIONS = ("rising", "falling", "either")
#: the ``event`` argument of ``on_event`` at a block's time event (a reserved crossing name)
TIME_EVENT = "time"
#: ``on_event``'s ``event`` just before and just after the events and instants of a point,
#: for a block with ``watches_input_jumps`` (reserved names, recorded as no event)
BEFORE_EVENTS = "before_events"
AFTER_EVENTS = "after_events"
#: the names no zero crossing may have
RESERVED_EVENTS = (TIME_EVENT, BEFORE_EVENTS, AFTER_EVENTS)
#: the equation methods that take ``d`` after ``u`` when a block has a discrete state,
#: with their number of arguments (after self) without it
EQUATION_ARITY = {"outputs": 4, "derivatives": 4, "zero_crossings": 4, "on_event": 5}


@dataclass(frozen=True)
class Reset:
    """What an event changes: ``on_event`` returns one (or None: nothing changes).

    x: the new continuous state (one float per state), None = unchanged;
    d: the new discrete state, None = unchanged;
    stop: end the run cleanly at the event's time (status "stopped", exit status 0);
    reason: why it stops, for the summary and the console (default: the block and event).
    """

    x: Sequence[float] | None = None
    d: Sequence[float] | None = None
    stop: bool = False
    reason: str = ""


@dataclass(frozen=True)
class ZeroCrossing:
    """One declared zero crossing: its name (``on_event``'s ``event``) and direction."""

    name: str
    direction: str = "either"


def new_zero_crossing(where: str, declared: Sequence[ZeroCrossing], name: str,
                      direction: str) -> ZeroCrossing:
    """A checked ZeroCrossing for ``Block.add_zero_crossing``; BlockDefinitionError if not."""
    if not isinstance(name, str) or not name.isidentifier():
        raise BlockDefinitionError(f"{where}: zero crossing name {name!r} must be an "
                                   f"identifier")
    if name in RESERVED_EVENTS:
        raise BlockDefinitionError(f"{where}: zero crossing name '{name}' is reserved "
                                   f"(on_event's event for a time event or a point's "
                                   f"inputs)")
    if any(c.name == name for c in declared):
        raise BlockDefinitionError(f"{where}: zero crossing '{name}' declared twice")
    if direction not in DIRECTIONS:
        raise BlockDefinitionError(f"{where}: zero crossing '{name}' has direction "
                                   f"{direction!r} (expected one of: {', '.join(DIRECTIONS)})")
    return ZeroCrossing(name, direction)


def overrides(block: Block, method: str) -> bool:
    """Whether the block's class writes ``method`` itself (not Block's default)."""
    return _class_overrides(type(block), method)


@functools.lru_cache(maxsize=4096)
def _class_overrides(cls: type, method: str) -> bool:
    """``overrides`` per class, kept: ``is_hybrid`` asks it five times per block, and a
    run asks ``is_hybrid`` several times per block (8 % of a 3000-block build's Python)."""
    base = next(k for k in cls.__mro__
                if k.__name__ == "Block" and k.__module__ == "cosim.core.block")
    return getattr(cls, method) is not getattr(base, method)


def _takes(function, count: int) -> bool:
    """Whether ``function`` (bound) can be called with ``count`` positional arguments.
    A method's answer is kept per class function (a block's check then costs nothing
    the second time: run_batch builds a block per case)."""
    if inspect.ismethod(function):
        return _function_takes(function.__func__, count + 1)
    return _binds(function, count)


@functools.lru_cache(maxsize=4096)
def _function_takes(function, count: int) -> bool:
    """``_binds`` of a class's function (its first argument the instance), kept."""
    return _binds(function, count)


def _binds(function, count: int) -> bool:
    """Whether ``function`` can be called with ``count`` positional arguments."""
    try:
        inspect.signature(function).bind(*range(count))
    except TypeError:
        return False
    except ValueError:                               # no signature (a builtin): trust it
        return True
    return True


def check_hybrid(block: Block, where: str) -> None:
    """The hybrid declarations of a configured block must be consistent (module docstring)."""
    d = block.initial_discrete_state
    if not isinstance(d, list) or not all(isinstance(v, (int, float)) and
                                          not isinstance(v, bool) and math.isfinite(v)
                                          for v in d):
        raise BlockDefinitionError(f"{where}: initial_discrete_state must be a list of finite "
                                   f"numbers, got {d!r}")
    if block.self_stepping and block.is_hybrid:
        raise BlockDefinitionError(f"{where}: a self_stepping block handles its own events "
                                   f"and discrete states (no update, zero crossings, "
                                   f"on_event, next_time_event or discrete state)")
    _check_methods(block, where)
    _check_sample_time(block, where)
    _check_signatures(block, where)


def _check_methods(block: Block, where: str) -> None:
    """Each declaration has the method it needs, and each method something to serve."""
    has_d = block.has_discrete_state
    if block.zero_crossing_list and not overrides(block, "zero_crossings"):
        raise BlockDefinitionError(f"{where}: a block that declares zero crossings must "
                                   f"implement zero_crossings(m, t, x, u{', d' if has_d else ''})")
    if overrides(block, "zero_crossings") and not block.zero_crossing_list:
        raise BlockDefinitionError(f"{where}: zero_crossings is implemented but no crossing "
                                   f"is declared (add_zero_crossing in configure)")
    if overrides(block, "update") and not has_d:
        raise BlockDefinitionError(f"{where}: update needs a discrete state (set "
                                   f"initial_discrete_state in configure)")
    if overrides(block, "on_event") and not block.zero_crossing_list \
            and not block.has_time_events:
        raise BlockDefinitionError(f"{where}: on_event is never called: declare a zero "
                                   f"crossing (add_zero_crossing) or implement "
                                   f"next_time_event")
    if block.watches_input_jumps and not (block.history_events and has_d):
        raise BlockDefinitionError(f"{where}: watches_input_jumps is for a history block "
                                   f"(history_events, with a discrete state)")
    if has_d and not (overrides(block, "update") or overrides(block, "on_event")):
        raise BlockDefinitionError(f"{where}: its discrete state never changes: implement "
                                   f"update (with a sample_time) or on_event")
    if has_d and block.linear_model() is not None:
        raise BlockDefinitionError(f"{where}: a block with a discrete state cannot have a "
                                   f"linear_model (that is for continuous LTI blocks)")


def _check_sample_time(block: Block, where: str) -> None:
    """sample_time and sample_offset, if set, are a valid period and phase, for update."""
    period, offset = block.sample_time, block.sample_offset
    if period is None:
        if offset != 0.0:
            raise BlockDefinitionError(f"{where}: sample_offset needs a sample_time")
        return
    if not overrides(block, "update"):
        raise BlockDefinitionError(f"{where}: a sample_time is for blocks with update(m, t, "
                                   f"x, u, d) (a continuous block is sampled by its "
                                   f"diagram entry's sample_time option)")
    if isinstance(period, bool) or not isinstance(period, (int, float)) \
            or not math.isfinite(period) or period <= 0:
        raise BlockDefinitionError(f"{where}: sample_time must be a finite number > 0 (s), "
                                   f"got {period!r}")
    if isinstance(offset, bool) or not isinstance(offset, (int, float)) \
            or not 0 <= offset < period:
        raise BlockDefinitionError(f"{where}: sample_offset must be >= 0 and less than the "
                                   f"sample_time (s), got {offset!r}")


def _check_signatures(block: Block, where: str) -> None:
    """With a discrete state every equation takes d after u; without it, none does."""
    has_d = block.has_discrete_state
    for method, arity in EQUATION_ARITY.items():
        if not overrides(block, method):
            continue
        count = arity + 1 if has_d else arity
        if not _takes(getattr(block, method), count):
            args = "m, t, x, u" + (", d" if has_d else "") + (", event" if method == "on_event"
                                                               else "")
            why = ("the block has a discrete state" if has_d
                   else "the block has no discrete state (initial_discrete_state is empty)")
            raise BlockDefinitionError(f"{where}: {method} must take ({args}): {why}")
    if overrides(block, "update") and not _takes(block.update, 5):
        raise BlockDefinitionError(f"{where}: update must take (m, t, x, u, d)")
    if block.has_time_events and not _takes(block.next_time_event, 1):
        raise BlockDefinitionError(f"{where}: next_time_event must take (t)")
