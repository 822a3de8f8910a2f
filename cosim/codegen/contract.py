"""What a block's traced equations must agree with: its declared ports, state and feedthrough.

A block declares its output ports (sizes), its state size and, per output, which inputs it
feeds through (``depends_on``); the schedule is built from those declarations. Tracing the
equations shows what they really do, so before any run (``cosim.run``) and in
``cosim validate`` each traceable block is checked:

- ``outputs`` must return one list per output port, each of the port's size, and
  ``derivatives`` one value per state (else the engines disagree or fail obscurely); a
  hybrid block's ``update``, ``zero_crossings`` and ``Reset``s likewise;
- an output whose equations read an input it did not declare is evaluated before that
  input is known: the interpreted engine would silently use the input's value from the
  step before (a hidden delay), the generated engines cannot be built. That is an error;
- declaring an input that is never read is harmless but may make a loop look algebraic
  where it is not: a note.

Blocks that cannot be traced (FMUs: their feedthrough comes from their model description)
are skipped; ``trace_blocks`` says why each one cannot be. Hybrid blocks are traced with their
update, zero crossings and resets (``cosim.codegen.hybrid_tracing``); one that does not trace
still has its outputs traced with the discrete state as symbols, for the feedthrough check
alone (``hybrid_feedthrough``; skipped if they branch in Python).
"""
from __future__ import annotations

from dataclasses import dataclass

from cosim.codegen.hybrid_tracing import TracedHybridBlock, hybrid_size_problems, trace_equations
from cosim.codegen.symbolic import (
    SYMBOLIC_MATH,
    TracedBlock,
    as_expr,
    symbol,
    symbols_in,
)
from cosim.core.errors import BlockDefinitionError, TracingError


@dataclass(frozen=True)
class FeedthroughMismatch:
    """One output of one block whose declaration differs from what its equations read."""

    block: str
    block_type: str
    output: str
    undeclared: tuple[str, ...]     # inputs read but not declared: an error
    unread: tuple[str, ...]         # inputs declared but not read: a note

    def __str__(self) -> str:
        parts = []
        if self.undeclared:
            parts.append(f"reads {', '.join(self.undeclared)} but does not declare "
                         f"{'it' if len(self.undeclared) == 1 else 'them'} in depends_on")
        if self.unread:
            parts.append(f"declares depends_on {', '.join(self.unread)} but never reads "
                         f"{'it' if len(self.unread) == 1 else 'them'}")
        return (f"block '{self.block}' ({self.block_type}): output '{self.output}' "
                + "; ".join(parts))


def trace_blocks(wiring) -> list[TracedBlock | str]:
    """Each block of the wiring traced (parameters as numbers), or why it cannot be; kept
    on the wiring (``Wiring.traced``: a wiring is made by each ``Diagram.check``, so its
    blocks' parameters are those of the run), so that a run's checks, its generated loop
    and its error estimate's order trace each block once. Shared: not to be changed."""
    kept = getattr(wiring, "traced", None)
    if kept is not None:
        return kept
    traced: list[TracedBlock | str] = []
    for block in wiring.blocks:
        try:
            traced.append(trace_equations(block, parameters_as_symbols=False))
        except TracingError as error:
            traced.append(error.message)
        except NotImplementedError:
            traced.append(f"block '{block.name}' ({block.type_name}) has no equations to trace")
    if hasattr(wiring, "traced"):
        wiring.traced = traced
    return traced


def feedthrough_mismatches(traced: TracedBlock) -> list[FeedthroughMismatch]:
    """Every output of a traced block whose declared feedthrough differs from its reads."""
    block = traced.block
    found = []
    for port, exprs in zip(block.output_ports, traced.outputs):
        read = {block.input_ports[s.index[0]].name for s in symbols_in(exprs)
                if s.kind == "input"}
        declared = set(block.feedthrough.get(port.name, ()))
        undeclared, unread = sorted(read - declared), sorted(declared - read)
        if undeclared or unread:
            found.append(FeedthroughMismatch(block.name, block.type_name, port.name,
                                             tuple(undeclared), tuple(unread)))
    return found


def size_problems(traced: TracedBlock) -> list[str]:
    """What the traced equations return against what the block declares, as messages."""
    block = traced.block
    where = f"block '{block.name}' ({block.type_name})"
    if len(traced.outputs) != len(block.output_ports):
        return [f"{where}: outputs() returns {len(traced.outputs)} port(s), the block "
                f"declares {len(block.output_ports)}"]
    problems = [f"{where}: outputs() returns {len(values)} value(s) for port '{port.name}', "
                f"which has size {port.size}"
                for port, values in zip(block.output_ports, traced.outputs)
                if len(values) != port.size]
    if len(traced.derivatives) != block.state_size:
        problems.append(f"{where}: derivatives() returns {len(traced.derivatives)} value(s) "
                        f"for a state of size {block.state_size}")
    if isinstance(traced, TracedHybridBlock):
        problems += hybrid_size_problems(traced)
    return problems


def check_traced_blocks(traced: list[TracedBlock | str],
                        file: str | None = None) -> list[FeedthroughMismatch]:
    """Raise BlockDefinitionError for a size mismatch or an undeclared read; return the
    notes (inputs declared but never read). Untraceable blocks (reasons) are skipped."""
    notes = []
    for item in traced:
        if isinstance(item, str):
            continue
        problems = size_problems(item)
        if problems:
            raise BlockDefinitionError(problems[0], file=file)
        for mismatch in feedthrough_mismatches(item):
            if mismatch.undeclared:
                raise BlockDefinitionError(str(mismatch), file=file)
            notes.append(mismatch)
    return notes


def hybrid_feedthrough(block) -> list[FeedthroughMismatch] | None:
    """A hybrid block's outputs traced with its discrete state d as symbols (kind
    ``discrete``), their reads against its declared feedthrough; None if its outputs do not
    trace (a Python branch on a value: then nothing can be checked)."""
    t = symbol("time")
    x = [symbol("state", i) for i in range(block.state_size)]
    u = [[symbol("input", port, i) for i in range(p.size)]
         for port, p in enumerate(block.input_ports)]
    d = [symbol("discrete", i) for i in range(block.discrete_size)]
    try:
        outputs = [[as_expr(v) for v in port]
                   for port in block.call_outputs(SYMBOLIC_MATH, t, x, u, d)]
    except Exception:               # noqa: BLE001 (whatever untraceable Python raises)
        return None
    return feedthrough_mismatches(TracedBlock(block, outputs, [], {}))


def check_hybrid_feedthrough(wiring, file: str | None = None) -> list[FeedthroughMismatch]:
    """BlockDefinitionError for a hybrid block's output reading an input it does not declare
    (it would be evaluated before that input is known); returns the notes."""
    notes = []
    for block in wiring.blocks:
        if not block.is_hybrid:
            continue
        for mismatch in hybrid_feedthrough(block) or []:
            if mismatch.undeclared:
                raise BlockDefinitionError(str(mismatch), file=file)
            notes.append(mismatch)
    return notes
