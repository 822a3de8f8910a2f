"""The ``cosim`` command.

Exit status: 0 ok, 2 bad input (a one-line message, never a traceback), 3 the run
diverged, 4 the run failed midway (results up to the failure are still written).
Each subcommand lives in its own function; errors are turned into messages only here.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Callable

from .errors import CosimError

EXIT_OK, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_FAILED = 0, 2, 3, 4


class UsageError(CosimError):
    """The command line itself is wrong."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse prints usage and exits 2; keep it one line
        raise UsageError(f"{self.prog}: {message}")


def _overrides(values: list[str] | None) -> dict:
    from .loader import parse_override
    return dict(parse_override(v) for v in values or [])


def command_run(args: argparse.Namespace) -> int:
    """cosim run DIAGRAM [--out DIR] [--set PATH=VALUE ...]"""
    from .loader import load_diagram
    from .progress import ProgressBar
    from .run import run, write_outputs

    overrides = _overrides(args.set)
    if args.compiled:
        overrides["simulation.compiled"] = True
    diagram = load_diagram(args.diagram, overrides)
    progress = ProgressBar("running") if sys.stderr.isatty() else None   # not into logs
    results = run(diagram, progress=progress)
    out = Path(args.out) if args.out else Path("runs") / Path(args.diagram).stem
    write_outputs(results, diagram, out)
    print(_describe(results.summary, out))
    status = results.summary["status"]
    if status == "diverged":
        print(f"cosim: diverged: {results.summary.get('message', '')}", file=sys.stderr)
        return EXIT_DIVERGED
    if status == "failed":
        print(f"cosim: failed: {results.summary.get('message', '')}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _describe(summary: dict, out: Path) -> str:
    lines = [f"{summary['status']}: t_end = {summary['t_end']:g} s, {summary['steps']} steps of "
             f"{summary['step']:g} s ({summary['solver']}), {summary['wall_time_s']:.3f} s wall"]
    for name, values in summary.get("metrics", {}).items():
        shown = "n/a" if values is None else ", ".join(f"{v:.4g}" for v in values)
        lines.append(f"  {name}: {shown}")
    lines.append(f"results in {out}/")
    return "\n".join(lines)


def command_validate(args: argparse.Namespace) -> int:
    """cosim validate DIAGRAM: load and check a diagram without running it."""
    from .loader import load_diagram

    diagram = load_diagram(args.diagram, _overrides(args.set))
    wiring = diagram.check()
    order = " -> ".join(wiring.names[i] for i in wiring.schedule)
    states = sum(b.state_size for b in wiring.blocks)
    print(f"{args.diagram}: ok: {len(wiring.blocks)} blocks, {len(diagram.connections)} "
          f"connections, {states} states; evaluation order: {order}")
    return EXIT_OK


def command_blocks(args: argparse.Namespace) -> int:
    """cosim blocks: list the block library with ports and parameters."""
    import blocks
    from .block import REQUIRED

    for name, cls in sorted(blocks.LIBRARY.items()):
        print(f"{name}: {cls.doc}")
        for p in cls.params:
            default = "" if p.default is None or p.default is REQUIRED \
                else f" = {json.dumps(p.default)}"
            unit = f" [{p.unit}]" if p.unit else ""
            print(f"    {p.name} ({p.kind}){unit}{default}  {p.doc}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = _Parser(prog="cosim", description="Block-diagram co-simulation with FMU export.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = commands.add_parser("run", help="run a diagram and write results and plots")
    run.add_argument("diagram", help="the YAML diagram file")
    run.add_argument("--out", help="output folder (default runs/<diagram name>)")
    run.add_argument("--set", action="append", metavar="PATH=VALUE",
                     help="override a value: <block>.<param>=V or simulation.<key>=V")
    run.add_argument("--compiled", action="store_true", help="run the loop in generated C")
    run.set_defaults(handler=command_run)

    validate = commands.add_parser("validate", help="check a diagram without running it")
    validate.add_argument("diagram")
    validate.add_argument("--set", action="append", metavar="PATH=VALUE")
    validate.set_defaults(handler=command_validate)

    listing = commands.add_parser("blocks", help="list the block library")
    listing.set_defaults(handler=command_blocks)

    for register in _extra_commands():
        register(commands)
    return parser


def _extra_commands() -> list[Callable]:
    """Subcommands defined in their own modules, each with a ``register(subparsers)``."""
    import importlib

    registers = []
    for module in EXTRA_COMMAND_MODULES:
        registers.append(importlib.import_module(module).register)
    return registers


#: modules that add a subcommand (each defines ``register(subparsers)``)
EXTRA_COMMAND_MODULES: list[str] = ["cosim.cli_export", "cosim.cli_inspect", "cosim.cli_sweep",
                                   "cosim.cli_reproduce", "cosim.cli_analyze"]


def main(argv: list[str] | None = None) -> int:
    """Run the cosim command; return its exit status (errors become one line on stderr)."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return args.handler(args)
    except CosimError as error:
        print(f"cosim: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:          # output piped into head, less, ...
        sys.stderr.close()
        return EXIT_OK
    except KeyboardInterrupt:
        print("cosim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
