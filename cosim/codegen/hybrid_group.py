"""The hybrid part of a group model: discrete states, updates, zero crossings and resets.

For a group with hybrid blocks (``cosim.core.hybrid``) ``group_model`` adds a
``HybridGroup`` (``GroupModel.hybrid``; None for a group without any), its expressions over
the group-level symbols of ``cosim.codegen.group_model`` and one more:

    Symbol("d", (k,)) the k-th discrete state of the group (block discrete states
                      concatenated, in the group's order)

``updates`` are each discrete block's next discrete state at its sample instants;
``crossings`` every declared zero crossing, in order (an FMU's event indicators);
``events`` each block's Reset per event (crossing name or ``TIME_EVENT``; x and d None
and stop 0 where on_event returns None). Outputs and derivatives of the group read ``d`` where a block's do.
What an exporter does with them (event indicators, clocks, doStep's event handling) is its
business; an engine's semantics are ``cosim.solvers.hybrid``'s.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from cosim.codegen.hybrid_tracing import TracedHybridBlock
from cosim.codegen.symbolic import Expr, Symbol, constant, symbol


@dataclass
class DiscreteUpdate:
    """One discrete block's update: its d at ``offset`` (``size`` elements) becomes
    ``exprs`` at its instants t_j = offset_s + j period_s (``sample_time``, s)."""

    block: str
    offset: int
    size: int
    exprs: list[Expr]
    period_s: float | None           # None: the block's diagram entry gives it
    offset_s: float = 0.0


@dataclass
class GroupCrossing:
    """One zero crossing of the group: its block, name, direction and value."""

    block: str
    name: str
    direction: str
    expr: Expr


@dataclass
class GroupReset:
    """A block's Reset at one of its events, over the group's symbols."""

    block: str
    event: str
    x_offset: int
    x: list[Expr] | None             # the block's new continuous state, None = unchanged
    d_offset: int
    d: list[Expr] | None             # its new discrete state, None = unchanged
    stop: Expr                       # != 0: the run stops
    reason: str = ""


@dataclass
class HeldOutputs:
    """A discrete block's outputs (all ports, flat) as evaluated at its instants, held in
    ``Symbol("yh", (offset + k,))`` between them (the rest of the group reads those)."""

    block: str
    offset: int
    exprs: list[Expr]


@dataclass
class HybridGroup:
    """What a group's hybrid blocks add to its model (module docstring)."""

    discrete_names: list[str]                     # "<block>.discrete[k]"
    discrete_start: list[float]
    updates: list[DiscreteUpdate] = field(default_factory=list)
    crossings: list[GroupCrossing] = field(default_factory=list)
    events: list[GroupReset] = field(default_factory=list)
    history_blocks: list[str] = field(default_factory=list)      # their time events store
    #                                   history, recorded as no event (Block.history_events)
    time_event_blocks: list[str] = field(default_factory=list)   # next_time_event, called
    held: list[HeldOutputs] = field(default_factory=list)        # discrete blocks' outputs

    @property
    def held_size(self) -> int:
        return sum(len(h.exprs) for h in self.held)


def hybrid_expressions(traced) -> list[Expr]:
    """Every expression of a traced block's hybrid part (for the parameters it uses)."""
    if not isinstance(traced, TracedHybridBlock):
        return []
    exprs = list(traced.update or []) + list(traced.zero_crossings)
    for reset in traced.events.values():
        if reset is not None:
            exprs += list(reset.x or []) + list(reset.d or []) + [reset.stop]
    return exprs


def discrete_offsets(wiring, members: list[int]) -> dict[int, int]:
    """The first index of each member block's discrete state in the group's d."""
    offsets, offset = {}, 0
    for i in members:
        offsets[i] = offset
        offset += wiring.blocks[i].discrete_size
    return offsets


def discrete_mapping(block, offset: int) -> dict[Symbol, Expr]:
    """Block-local discrete symbols -> the group's ``d`` symbols."""
    return {Symbol("discrete", (k,)): symbol("d", offset + k)
            for k in range(block.discrete_size)}


def compose_hybrid(wiring, members: list[int], traced: dict, offsets: dict[int, int],
                   state_offset: dict[int, int], local) -> HybridGroup | None:
    """The group's HybridGroup, or None if no member is hybrid. ``local(i, exprs)``
    substitutes block i's symbols (parameters, states, inputs, d) by the group's."""
    hybrid = [i for i in members if isinstance(traced[i], TracedHybridBlock)]
    if not hybrid:
        return None
    names, start = [], []
    for i in members:
        block = wiring.blocks[i]
        names += [f"{block.name}.discrete[{k}]" for k in range(block.discrete_size)]
        start += [float(v) for v in block.initial_discrete_state]
    group = HybridGroup(names, start)
    for i in hybrid:
        block, item = wiring.blocks[i], traced[i]
        if item.update is not None:
            period = None if block.sample_time is None else float(block.sample_time)
            group.updates.append(DiscreteUpdate(block.name, offsets[i], block.discrete_size,
                                                local(i, item.update), period,
                                                float(block.sample_offset)))
        for name, direction, expr in zip(item.crossing_names, item.directions,
                                         local(i, item.zero_crossings)):
            group.crossings.append(GroupCrossing(block.name, name, direction, expr))
        for name, reset in item.events.items():
            if reset is None:
                group.events.append(GroupReset(block.name, name, state_offset[i], None,
                                               offsets[i], None, constant(0.0)))
                continue
            group.events.append(GroupReset(
                block.name, name, state_offset[i],
                None if reset.x is None else local(i, reset.x), offsets[i],
                None if reset.d is None else local(i, reset.d),
                local(i, [reset.stop])[0], reset.reason))
        if block.has_time_events:
            group.time_event_blocks.append(block.name)
            if block.history_events:
                group.history_blocks.append(block.name)
    return group
