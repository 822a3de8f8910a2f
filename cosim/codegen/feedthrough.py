"""Declared feedthrough against the inputs a block's traced equations actually read.

A block declares, per output, which inputs it feeds through (``depends_on``); the
schedule is built from those declarations. An output whose equations read an input it
did not declare is evaluated before that input is known: the interpreted engine silently
uses the input's value from the step before (a hidden delay), the generated engines cannot
be built. Declaring an input that is never read is harmless but may make a loop look
algebraic where it is not.
"""
from __future__ import annotations

from dataclasses import dataclass

from cosim.codegen.symbolic import TracedBlock, symbols_in, trace_block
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


def check_declared_feedthrough(wiring, file: str | None = None) -> list[FeedthroughMismatch]:
    """Compare every traceable block's declarations with its equations.

    Raises BlockDefinitionError for an output that reads an undeclared input; returns the
    outputs that declare inputs they never read (notes). Blocks that cannot be traced
    (FMUs: their feedthrough comes from their model description) are skipped.
    """
    notes = []
    for block in wiring.blocks:
        try:
            traced = trace_block(block, parameters_as_symbols=False)
        except (TracingError, NotImplementedError):
            continue
        for mismatch in feedthrough_mismatches(traced):
            if mismatch.undeclared:
                raise BlockDefinitionError(str(mismatch), file=file)
            notes.append(mismatch)
    return notes
