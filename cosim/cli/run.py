"""``cosim run DIAGRAM [--out DIR] [--set PATH=VALUE ...] [--engine NAME]``: run a diagram
and write its results, summary and plots, and ``run.log`` (every log message of the run,
the FMUs' own included)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim.cli.common import (
    EXIT_DIVERGED,
    EXIT_FAILED,
    EXIT_OK,
    add_set_option,
    is_quiet,
    overrides,
    say,
)


def command_run(args: argparse.Namespace) -> int:
    """Run the diagram; exit 3 if it diverged, 4 if it failed midway (results still written)."""
    from cosim.loading.loader import load_diagram
    from cosim.output.progress import ProgressBar
    from cosim.output.runlog import run_log
    from cosim.output.writer import write_outputs
    from cosim.solvers.run import run

    values = overrides(args.set)
    if args.engine:
        values["simulation.engine"] = args.engine
    diagram = load_diagram(args.diagram, values)
    progress = ProgressBar("running") if sys.stderr.isatty() and not is_quiet(args) else None
    out = Path(args.out) if args.out else Path("runs") / Path(args.diagram).stem
    with run_log(out):
        results = run(diagram, progress=progress)
        write_outputs(results, diagram, out)
    say(args, describe(results.summary, out))
    status = results.summary["status"]
    if status == "diverged":
        print(f"cosim: diverged: {results.summary.get('message', '')}", file=sys.stderr)
        return EXIT_DIVERGED
    if status == "failed":
        print(f"cosim: failed: {results.summary.get('message', '')}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def describe(summary: dict, out: Path) -> str:
    """The lines ``cosim run`` prints: status, steps, engine, metrics, where the results are."""
    lines = [f"{summary['status']}: t_end = {summary['t_end']:g} s, {summary['steps']} steps of "
             f"{summary['step']:g} s ({summary['solver']}, {summary['engine']} engine), "
             f"{summary['wall_time_s']:.3f} s wall", f"  coupling: {summary['coupling']}; "
             f"{accuracy(summary)}"]
    for name, values in summary.get("metrics", {}).items():
        shown = "n/a" if values is None else ", ".join(f"{v:.4g}" for v in values)
        lines.append(f"  {name}: {shown}")
    lines.append(f"results in {out}/")
    return "\n".join(lines)


def accuracy(summary: dict) -> str:
    """How accurate the run is, in one phrase, from its error estimate."""
    estimate = summary.get("error_estimate")
    if summary["solver"] == "monolithic":
        return summary["method"]
    if not estimate:
        return "no error estimate (simulation.error_estimate: none)"
    if estimate.get("max_abs_error") is None:
        return f"no error estimate: {estimate.get('why', '')}"
    signals = estimate.get("signals", {})
    worst = max(signals, key=signals.get) if signals else None
    text = (f"estimated error {estimate['max_abs_error']:.2g}"
            + (f" (largest in {worst})" if worst else "") + " by step halving")
    return text if estimate["reliable"] else text + ", UNRELIABLE: " + estimate["why"]


def register(subparsers) -> None:
    """Add the run subcommand."""
    parser = subparsers.add_parser("run", help="run a diagram and write results and plots")
    parser.add_argument("diagram", help="the YAML diagram file")
    parser.add_argument("--out", help="output folder (default runs/<diagram name>)")
    add_set_option(parser)
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument("--engine", choices=("generated", "interpreted", "compiled"),
                        help="the co-simulation engine (same as simulation.engine)")
    engine.add_argument("--compiled", action="store_const", const="compiled", dest="engine",
                        help="short for --engine compiled")
    parser.set_defaults(handler=command_run)
