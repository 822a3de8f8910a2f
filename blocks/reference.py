"""The library's reference page, docs/library.md, generated from the block classes.

One section per category of ``blocks.CATEGORIES`` (then the paper's blocks), one entry per
type: its doc line, equations (the class's ``equations``), parameters with kind, unit and
default, its ports (read from a block built from the class's ``example`` parameters), its
events (zero crossings, time events, discrete state, declared on that block, and the
class's ``events`` note) and the example as YAML. ``python -m blocks.reference`` prints
the page; tests/unit/blocks/test_library_reference.py checks that docs/library.md is it.
"""
from __future__ import annotations

import json
from typing import Any

from cosim.core.block import REQUIRED, Block

HEADER = """# The block library

Generated from the block classes by `python -m blocks.reference > docs/library.md` (a test
checks that this page is up to date). Every type here is a YAML `type`; `cosim blocks`
lists them with their parameters and where each comes from. Element-wise blocks work on
vectors (`size`); a block whose parameters leave its width open (no `size` written, scalar
parameters) takes the width of the signal connected to it (a `gain` with `k: 2.0` fed 3
elements has 3). Inputs are `u` or `u1`..`un`, the output `y`, unless said. Units in
brackets; a parameter without a default is required. Angles in rad, frequencies in rad/s
unless said (chirp: Hz). How to write a block of your own: docs/blocks.md.

Blocks whose entry lists events (zero crossings, time events, a discrete state) run on the
hybrid master (docs/master.md, "Hybrid diagrams"), on the interpreted, the generated and
the compiled engine alike (their equations trace; tests/system/test_library_engines.py
runs each type on all three and checks the same rows and events to 1e-10), and export to
FMUs, Co-Simulation and Model Exchange (tests/unit/fmi/test_fmu_export_library.py runs a
representative set in fmpy against the master's numbers, FMI 2 and 3). `white_noise` draws
from the math namespace's counter-based `normal` (its entry gives the algorithm), so it too
gives the same numbers, bit for bit, on every engine and in FMUs.
"""
TITLES = {"sources": "Sources", "math": "Math (static)", "continuous": "Continuous",
          "discrete": "Discrete", "nonlinear": "Nonlinear", "sinks": "Sinks"}


def _value(value: Any) -> str:
    return json.dumps(value) if value is not None else ""


def _default(param) -> str:
    if param.default is REQUIRED:
        return "required"
    if param.default is None:
        return "not given"
    return f"`{_value(param.default)}`"


def _parameters(cls: type[Block]) -> list[str]:
    if not cls.params:
        return ["Parameters: none.", ""]
    rows = ["| parameter | kind | unit | default | meaning |", "|---|---|---|---|---|"]
    for p in cls.params:
        kind = p.kind + (f" ({', '.join(map(str, p.choices))})" if p.choices else "")
        if p.describe_range():
            kind += f", {p.describe_range()}"
        rows.append(f"| `{p.name}` | {kind} | {p.unit} | {_default(p)} | {p.doc} |")
    return rows + [""]


def _ports(block: Block) -> list[str]:
    lines = []
    for port in block.input_ports:
        unit = f" [{port.unit}]" if port.unit else ""
        lines.append(f"input `{port.name}` ({port.size}){unit}")
    for port in block.output_ports:
        unit = f" [{port.unit}]" if port.unit else ""
        reads = block.feedthrough.get(port.name) or ()
        through = f", fed through from {', '.join(reads)}" if reads else ", no feedthrough"
        lines.append(f"output `{port.name}` ({port.size}){unit}{through}")
    return [f"Ports (for the example): {'; '.join(lines) or 'none'}.", ""]


def _events(cls: type[Block], block: Block) -> list[str]:
    parts = []
    if block.zero_crossing_list:
        parts.append("zero crossings " + ", ".join(f"`{z.name}` ({z.direction})"
                                                    for z in block.zero_crossing_list))
    if block.has_time_events:
        parts.append("time events (next_time_event)")
    if block.initial_discrete_state:
        parts.append(f"discrete state of {len(block.initial_discrete_state)}")
    if block.sample_time is not None:
        parts.append("updates at sample_time (+ sample_offset)")
    note = getattr(cls, "events", "")
    text = "; ".join(parts) if parts else "none"
    return [f"Events: {text}." + (f" {note}" if note else ""), ""]


def _example(cls: type[Block]) -> list[str]:
    example = getattr(cls, "example", {})
    fields = ", ".join([f"type: {cls.type_name}"] +
                       [f"{k}: {_value(v)}" for k, v in example.items()])
    return ["```yaml", f"{cls.type_name}1: {{{fields}}}", "```", ""]


def block_section(cls: type[Block]) -> list[str]:
    """The reference entry of one block class."""
    block = cls(f"{cls.type_name}1", **getattr(cls, "example", {}))
    lines = [f"### `{cls.type_name}`", "", cls.doc, ""]
    equations = getattr(cls, "equations", "")
    if equations:
        lines += ["Equations: " + equations, ""]
    return (lines + _parameters(cls) + _ports(block) + _events(cls, block) +
            (_example(cls) if hasattr(cls, "example") else []))


def library_reference() -> str:
    """The whole page (Markdown)."""
    import blocks
    lines = [HEADER]
    for category, classes in blocks.CATEGORIES.items():
        lines += [f"## {TITLES.get(category, category)}", ""]
        lines += [f"Types: {', '.join(f'`{c.type_name}`' for c in classes)}.", ""]
        for cls in classes:
            lines += block_section(cls)
    lines += ["## The paper's blocks (blocks/paper/)", "",
              "The application of Chen & Papavassilopoulos (1990); parameters: "
              "`cosim blocks`.", ""]
    lines += [f"- `{cls.type_name}`: {cls.doc}" for cls in blocks.PAPER_BLOCKS]
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":
    print(library_reference(), end="")
