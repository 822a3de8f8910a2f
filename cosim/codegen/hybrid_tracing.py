"""Tracing the hybrid part of a block (``cosim.core.hybrid``) into expressions.

A hybrid block's equations are traced like the others (``symbolic.trace_block``), with one
more leaf kind, ``Symbol("discrete", (k,))`` for the k-th element of its discrete state d:

- ``outputs`` and ``derivatives`` (taking d after u when the block has a discrete state);
- ``update``: the next discrete state, one expression per element of d;
- ``zero_crossings``: one expression per declared crossing;
- ``on_event``, once per event the block can have (each declared crossing's name, and
  ``TIME_EVENT`` if it has time events): the ``Reset`` it returns as expressions
  (``TracedReset``: x and d, None = unchanged; ``stop`` an expression, stop when != 0),
  or None if it returns None for that event.

``next_time_event(t)`` is not traced: it computes times, not signals; engines call it.

A mode (relay on/off) is an element of d; equations branch on it with ``m.where``. A Python
branch on a signal (``if d[0] == 1.0``) cannot be traced and says so. An ``on_event`` that
keeps Python state in the block (``self.count += 1``) cannot be traced either: generated
code would not see it (keep it in d); the block's attributes are restored after tracing.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

from cosim.codegen.symbolic import (
    SYMBOLIC_MATH,
    Expr,
    TracedBlock,
    as_expr,
    constant,
    symbol,
    trace_block,
    tunable_parameters,
)
from cosim.core.errors import TracingError
from cosim.core.hybrid import AFTER_EVENTS, BEFORE_EVENTS, TIME_EVENT, Reset


@dataclass
class TracedReset:
    """What ``on_event`` returns for one event, as expressions of the block's symbols."""

    event: str
    x: list[Expr] | None            # the new continuous state, None = unchanged
    d: list[Expr] | None            # the new discrete state, None = unchanged
    stop: Expr                      # the run stops where this is != 0
    reason: str = ""


@dataclass
class TracedHybridBlock(TracedBlock):
    """A hybrid block's equations as expressions (module docstring); ``outputs``,
    ``derivatives`` and ``parameters`` as on ``TracedBlock``, over Symbols ``time``,
    ``state``, ``input``, ``param`` and ``discrete`` (k,)."""

    discrete_start: list[float] = field(default_factory=list)
    update: list[Expr] | None = None                  # None: the block has no update
    zero_crossings: list[Expr] = field(default_factory=list)
    directions: list[str] = field(default_factory=list)
    crossing_names: list[str] = field(default_factory=list)
    events: dict[str, TracedReset | None] = field(default_factory=dict)

    @property
    def event_names(self) -> list[str]:
        """The events on_event is traced for: crossings' names, then TIME_EVENT."""
        return list(self.events)


def trace_equations(block, parameters_as_symbols: bool = True) -> TracedBlock:
    """Any block's equations traced: ``trace_hybrid_block`` for a hybrid block, else
    ``symbolic.trace_block``."""
    if block.is_hybrid:
        return trace_hybrid_block(block, parameters_as_symbols)
    return trace_block(block, parameters_as_symbols)


def event_names(block) -> list[str]:
    """The events a hybrid block can have: its crossings' names, TIME_EVENT, and
    BEFORE_EVENTS and AFTER_EVENTS for a block that watches its inputs' jumps."""
    names = [c.name for c in block.zero_crossing_list]
    if block.has_time_events:
        names.append(TIME_EVENT)
    if block.watches_input_jumps:
        names += [BEFORE_EVENTS, AFTER_EVENTS]
    return names


def trace_hybrid_block(block, parameters_as_symbols: bool = True) -> TracedHybridBlock:
    """Trace every equation of a hybrid block (module docstring) into expressions."""
    where = f"block '{block.name}' ({block.type_name})"
    if block.self_stepping:
        raise TracingError(f"block '{block.name}' steps itself (an FMU) and has no "
                           f"equations to generate")
    tunable = tunable_parameters(block)
    saved_p, attributes = block.p, dict(vars(block))
    pictures = {name: _picture(v) for name, v in attributes.items()
                if isinstance(v, (list, dict))}
    values = dict(vars(saved_p))
    if parameters_as_symbols:
        for name, value in tunable.items():
            values[name] = ([symbol("param", name, i) for i in range(len(value))]
                            if isinstance(value, list) else symbol("param", name))
    m, t = SYMBOLIC_MATH, symbol("time")
    x = [symbol("state", i) for i in range(block.state_size)]
    u = [[symbol("input", port, i) for i in range(p.size)]
         for port, p in enumerate(block.input_ports)]
    d = [symbol("discrete", k) for k in range(block.discrete_size)]
    block.p = SimpleNamespace(**values)
    try:
        traced = TracedHybridBlock(
            block,
            outputs=[[as_expr(v) for v in port] for port in block.call_outputs(m, t, x, u, d)],
            derivatives=([as_expr(v) for v in block.call_derivatives(m, t, x, u, d)]
                         if block.state_size else []),
            parameters=tunable,
            discrete_start=[float(v) for v in block.initial_discrete_state],
            update=([as_expr(v) for v in block.update(m, t, x, u, d)]
                    if block.has_update else None),
            zero_crossings=([as_expr(v) for v in block.call_zero_crossings(m, t, x, u, d)]
                            if block.zero_crossing_list else []),
            directions=[c.direction for c in block.zero_crossing_list],
            crossing_names=[c.name for c in block.zero_crossing_list])
        for name in event_names(block):
            traced.events[name] = _traced_reset(name, block.call_on_event(m, t, x, u, d, name))
        changed = _changed_attributes(attributes, pictures, vars(block))
        if changed:
            raise TracingError(f"its equations change the block's own attribute(s) "
                               f"{', '.join(changed)} (Python state generated code cannot "
                               f"keep; keep it in the discrete state d)")
    except TracingError as error:
        raise TracingError(f"{where}: {error.message}") from None
    except TypeError as error:     # e.g. builtin abs() or a numpy function on a signal
        raise TracingError(f"{where}: its equations apply something other than arithmetic "
                           f"and the m.* namespace to a signal ({error}); write it with "
                           f"m.abs, m.sin, m.where, ...") from None
    except Exception as error:     # whatever Python code on symbols raised: not traceable
        raise TracingError(f"{where}: its equations could not be traced ({type(error).__name__}"
                           f": {error})") from None
    finally:
        _restore(block, attributes)
        block.p = saved_p
    return traced


def _traced_reset(event: str, reset: Any) -> TracedReset | None:
    """A Reset of symbols as expressions; TracingError if on_event returned something else."""
    if reset is None:
        return None
    if not isinstance(reset, Reset):
        raise TracingError(f"on_event returned {type(reset).__name__} for event '{event}' "
                           f"(expected a Reset or None)")
    stop = reset.stop
    if isinstance(stop, bool):
        stop = constant(1.0 if stop else 0.0)
    if not isinstance(reset.reason, str):
        raise TracingError(f"the Reset of event '{event}' has a reason that is not a string")
    return TracedReset(event,
                       None if reset.x is None else [as_expr(v) for v in reset.x],
                       None if reset.d is None else [as_expr(v) for v in reset.d],
                       as_expr(stop), reset.reason)


def _changed_attributes(before: dict, pictures: dict, after: dict) -> list[str]:
    """The block attributes (other than ``p``) tracing rebound, added or mutated in place
    (``pictures``: ``_picture`` of each list or dict attribute before)."""
    changed = []
    for name in sorted(set(before) | set(after)):
        if name == "p":
            continue
        old, new = before.get(name, _MISSING), after.get(name, _MISSING)
        if old is not new or (name in pictures and _picture(new) != pictures[name]):
            changed.append(name)
    return changed


_MISSING = object()


def _picture(value: Any) -> Any:
    """A shallow picture of a list or dict: the identities of its items."""
    if isinstance(value, list):
        return [id(v) for v in value]
    return {k: id(v) for k, v in value.items()}


def _restore(block, attributes: dict) -> None:
    """Put the block's attributes back as they were before tracing."""
    for name in list(vars(block)):
        if name not in attributes:
            delattr(block, name)
    for name, value in attributes.items():
        setattr(block, name, value)


def hybrid_size_problems(traced: TracedHybridBlock) -> list[str]:
    """What update, zero_crossings and the Resets return against the block's sizes."""
    block = traced.block
    where = f"block '{block.name}' ({block.type_name})"
    problems = []
    if traced.update is not None and len(traced.update) != block.discrete_size:
        problems.append(f"{where}: update() returns {len(traced.update)} value(s) for a "
                        f"discrete state of size {block.discrete_size}")
    if len(traced.zero_crossings) != len(block.zero_crossing_list):
        problems.append(f"{where}: zero_crossings() returns {len(traced.zero_crossings)} "
                        f"value(s), the block declares {len(block.zero_crossing_list)} "
                        f"crossing(s)")
    for name, reset in traced.events.items():
        if reset is None:
            continue
        for kind, new, size in (("x", reset.x, block.state_size),
                                ("d", reset.d, block.discrete_size)):
            if new is not None and len(new) != size:
                problems.append(f"{where}: the Reset({kind}=...) of event '{name}' has "
                                f"{len(new)} value(s), for a state of size {size}")
    return problems
