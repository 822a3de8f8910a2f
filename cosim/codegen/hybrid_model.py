"""The hybrid part of an exported group (``GroupModel.hybrid``): discrete states, sample
instants, time events, zero crossings and the resets of ``on_event``, as group-level
expressions for ``cosim.codegen.hybrid_emitter`` (and ``runtime/cosim_hybrid.c``, the
hybrid master in C).

Group-level symbols beside those of ``cosim.codegen.group_model``:

    Symbol("d", (k,))   the k-th discrete state of the group (block discrete states
                        concatenated)
    Symbol("yh", (k,))  the k-th held output element: the outputs of the discrete blocks
                        (those with ``update``), evaluated at their instants and held

Time events: ``next_time_event(t)`` is a function of time alone (and of parameters fixed
at export), so its chain from the diagram's t_start (t1 = f(t_start), t2 = f(t1), ...) is
tabulated at export up to the diagram's t_end (``MAX_TIME_EVENTS`` at most).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

from cosim.codegen.symbolic import (
    SYMBOLIC_MATH,
    Expr,
    Symbol,
    TracedBlock,
    as_expr,
    symbol,
    tunable_parameters,
)
from cosim.core.block import TIME_EVENT, Reset
from cosim.core.errors import ExportError, TracingError

#: more time events than this before the diagram's t_end are refused at export
MAX_TIME_EVENTS = 100_000
DIRECTION_CODES = {"rising": 1, "falling": -1, "either": 0}


@dataclass
class TracedReset:
    """One event's Reset traced: new state and discrete state (block-local Exprs, or None:
    unchanged), and whether it stops the run."""

    x: list[Expr] | None
    d: list[Expr] | None
    stop: bool


@dataclass
class TracedHybrid(TracedBlock):
    """A hybrid block's equations: TracedBlock's (over ``discrete`` (k,) too), its crossings,
    its update and the Reset of each of its events (crossing names, and ``TIME_EVENT``)."""

    crossings: list[Expr] = field(default_factory=list)
    update: list[Expr] = field(default_factory=list)
    resets: dict[str, TracedReset] = field(default_factory=dict)


@dataclass
class HybridEvent:
    """An event of the group: a crossing's (``direction``, ``crossing`` its group-level
    expression) or a block's time event (``times``: its tabulated instants, s)."""

    block: int                     # index of the block among the group's members
    block_name: str
    name: str
    x_offset: int
    x: list[Expr] | None           # the block's new state, group-level (None: unchanged)
    d_offset: int
    d: list[Expr] | None
    stop: bool
    direction: str = "either"
    crossing: Expr | None = None
    times: list[float] = field(default_factory=list)


@dataclass
class HybridClock:
    """A discrete block's sample instants t0 + offset + j period (s), its update and the
    group-level expressions of its held outputs (in ``yh`` from ``held_offset``)."""

    block: int
    block_name: str
    period: float
    offset: float
    d_offset: int
    update: list[Expr]
    held_offset: int
    held: list[Expr]


@dataclass
class HybridParts:
    """Everything an exported hybrid model adds to a GroupModel (module docstring)."""

    discrete_start: list[float]
    crossings: list[HybridEvent]          # one event per crossing, in order
    timed: list[HybridEvent]              # one per block with time events
    clocks: list[HybridClock]             # in evaluation order
    held_size: int
    block_names: list[str]
    event_tolerance: float
    max_event_iterations: int
    min_event_interval: float

    @property
    def events(self) -> list[HybridEvent]:
        return self.crossings + self.timed


def trace_hybrid(block, parameters_as_symbols: bool = True) -> TracedHybrid:
    """A hybrid block's equations traced (``d`` as Symbols ``discrete`` (k,)).

    Stands in for the tracing of update/zero_crossings/on_event in cosim.codegen (branch
    hybrid-engines) until it is merged: the same calls as ``trace_block``, with ``d``."""
    tunable = tunable_parameters(block)
    saved = block.p
    values = dict(vars(saved))
    if parameters_as_symbols:
        for name, value in tunable.items():
            values[name] = ([symbol("param", name, i) for i in range(len(value))]
                            if isinstance(value, list) else symbol("param", name))
    t = symbol("time")
    x = [symbol("state", i) for i in range(block.state_size)]
    u = [[symbol("input", port, i) for i in range(p.size)]
         for port, p in enumerate(block.input_ports)]
    d = [symbol("discrete", k) for k in range(block.discrete_size)]
    m = SYMBOLIC_MATH
    block.p = SimpleNamespace(**values)
    try:
        outputs = [[as_expr(v) for v in port] for port in block.call_outputs(m, t, x, u, d)]
        derivatives = ([as_expr(v) for v in block.call_derivatives(m, t, x, u, d)]
                       if block.state_size else [])
        crossings = ([as_expr(v) for v in block.call_zero_crossings(m, t, x, u, d)]
                     if block.zero_crossing_list else [])
        update = [as_expr(v) for v in block.update(m, t, x, u, d)] if block.has_update else []
        names = [c.name for c in block.zero_crossing_list]
        if block.has_time_events:
            names.append(TIME_EVENT)
        resets = {name: _traced_reset(block, block.call_on_event(m, t, x, u, d, name))
                  for name in names}
    except TracingError as error:
        raise TracingError(f"block '{block.name}' ({block.type_name}): {error.message}") from None
    except TypeError as error:
        raise TracingError(f"block '{block.name}' ({block.type_name}): its equations apply "
                           f"something other than arithmetic and the m.* namespace to a "
                           f"signal ({error}); write it with m.abs, m.sin, ...") from None
    finally:
        block.p = saved
    return TracedHybrid(block, outputs, derivatives, tunable, crossings, update, resets)


def _traced_reset(block, reset: Any) -> TracedReset:
    if reset is None:
        return TracedReset(None, None, False)
    if not isinstance(reset, Reset):
        raise TracingError(f"on_event returned {type(reset).__name__} (expected a Reset or "
                           f"None)")
    if not isinstance(reset.stop, bool):
        raise TracingError("Reset(stop=...) depends on a signal; it must be True or False")
    return TracedReset(None if reset.x is None else [as_expr(v) for v in reset.x],
                       None if reset.d is None else [as_expr(v) for v in reset.d],
                       reset.stop)


def time_event_table(block, t_start: float, t_end: float) -> list[float]:
    """The chain of ``block.next_time_event`` from t_start up to t_end (s)."""
    times: list[float] = []
    t = t_start
    while len(times) <= MAX_TIME_EVENTS:
        value = block.next_time_event(t)
        if value is None:
            return times
        value = float(value)
        if not value > t:
            raise ExportError(f"block '{block.name}': next_time_event({t:.12g}) returned "
                              f"{value!r}, not a time after t")
        if value > t_end:
            return times + [value]
        times.append(value)
        t = value
    raise ExportError(f"block '{block.name}': more than {MAX_TIME_EVENTS} time events before "
                      f"t_end = {t_end:g} s cannot be tabulated in an FMU")


def discrete_symbol_map(offset: int, size: int) -> dict[Symbol, Expr]:
    """Block-local ``discrete`` (k,) -> group-level ``d`` (offset + k)."""
    return {Symbol("discrete", (k,)): symbol("d", offset + k) for k in range(size)}
