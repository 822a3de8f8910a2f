"""``cosim run DIAGRAM [--out DIR] [--set PATH=VALUE ...] [--engine NAME] [--plots]
[--precision N|exact] [--format csv.gz|csv|parquet]``: run a diagram and write its results
(results.csv.gz by default) and summary, its plots when
asked (``--plots``; ``cosim plot`` draws any signal afterwards), and ``run.log`` (every log
message of the run, the FMUs' own included)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim.cli.common import (
    EXIT_DIVERGED,
    EXIT_FAILED,
    EXIT_OK,
    add_force_option,
    add_set_option,
    fmu_blocks,
    interrupted_status,
    interrupts_held,
    is_quiet,
    native_code_note,
    overrides,
    say,
)

#: results.csv's digits by default and exactly (``cosim.output.writer.RUN_PRECISION``,
#: ``cosim.output.results.EXACT_PRECISION``; repeated so that ``--help`` imports neither;
#: tests/unit/cli/test_run_outputs.py checks they agree)
RUN_PRECISION = 6
EXACT_PRECISION = 17
#: the results table's formats, the default first (``cosim.output.tables``; checked alike)
TABLE_FORMATS = ("csv.gz", "csv", "parquet")


def command_run(args: argparse.Namespace) -> int:
    """Run the diagram; exit 3 if it diverged, 4 if it failed midway, 130/143 if SIGINT or
    SIGTERM stopped it (the results up to then are written in each case)."""
    from cosim.loading.loader import load_diagram
    from cosim.output.folder import OutputFolder
    from cosim.output.progress import ProgressBar
    from cosim.output.runlog import run_log
    from cosim.output.writer import write_outputs
    from cosim.solvers.run import check_result_size, run

    from cosim.output.tables import check_format
    check_format(args.format)                                # parquet needs pyarrow
    values = overrides(args.set)
    if args.engine:
        values["simulation.engine"] = args.engine
    diagram = load_diagram(args.diagram, values)
    out = Path(args.out) if args.out else Path("runs") / Path(args.diagram).stem
    progress = ProgressBar("running") if sys.stderr.isatty() and not is_quiet(args) else None
    check_result_size(diagram)                               # before --out is made
    with OutputFolder(out, force=args.force) as folder:     # checked before the run
        with run_log(out) as log:
            folder.adopt(log)                                # this run's, from the start
            results = run(diagram, progress=progress)
        with interrupts_held():                              # the files, whole
            written = write_outputs(results, diagram, out, plots=args.plots,
                                    precision=args.precision, table_format=args.format)
            folder.record(written)
    say(args, describe(results.summary, out, [Path(p).name for p in written]))
    foreign = [b for b in fmu_blocks(diagram) if b.fmu.description.generationTool != "cosim"]
    if foreign:
        say(args, f"note: {native_code_note(foreign)}")
    return exit_status(results.summary, out)


def exit_status(summary: dict, out: Path | None = None) -> int:
    """The exit status of a run by its summary, with the message on stderr for a run that
    did not end ok (the block, the time; for an interrupt, the signal, the time it came and
    where the results up to then are)."""
    status = summary["status"]
    if status == "ok":
        return EXIT_OK
    if status == "stopped":                  # a block asked to end the run: a normal end
        print(f"cosim: stopped: {summary.get('stop_reason', '')}", file=sys.stderr)
        return EXIT_OK
    if status == "interrupted":
        signal = summary.get("signal", "SIGINT")
        at = summary.get("failed_at")
        when = f" at t = {at:.6g} s" if at is not None else ""
        saved = f"; the results up to t = {summary['t_end']:g} s are saved in {out}/" \
            if out is not None else ""
        print(f"cosim: interrupted by {signal}{when}{saved}", file=sys.stderr)
        return interrupted_status(signal)
    print(f"cosim: {status}: {summary.get('message', '')}", file=sys.stderr)
    return EXIT_DIVERGED if status == "diverged" else EXIT_FAILED


def describe(summary: dict, out: Path, written: list[str] | None = None) -> str:
    """The lines ``cosim run`` prints: status, steps, engine, metrics, where the results are
    (for a run that did not end ok: up to when, and which files)."""
    status = summary["status"]
    stopped = summary.get("failed_at")
    stopped = summary["t_end"] if stopped is None else stopped
    head = f"{status}: t_end = {summary['t_end']:g} s" if status == "ok" else \
        f"{status} at t = {stopped:.6g} s (results up to t = {summary['t_end']:g} s)"
    lines = [f"{head}, {summary['steps']} steps of "
             f"{summary['step']:g} s ({summary['solver']}, {summary['engine']} engine), "
             f"{summary['wall_time_s']:.3f} s wall", f"  coupling: {summary['coupling']}; "
             f"{accuracy(summary)}"]
    for name, values in summary.get("metrics", {}).items():
        shown = "n/a" if values is None else ", ".join(f"{v:.4g}" for v in values)
        lines.append(f"  {name}: {shown}")
    if status == "ok" or not written:
        lines.append(f"results in {out}/")
    else:
        lines.append(f"saved in {out}/: {', '.join(sorted(written))}")
    return "\n".join(lines)


def accuracy(summary: dict) -> str:
    """How accurate the run is, in one phrase, from its error estimate."""
    estimate = summary.get("error_estimate")
    if summary["solver"] == "monolithic":
        return summary["method"]
    if not estimate and summary["status"] != "ok":
        return f"no error estimate (the run was {summary['status']} before its end)"
    if not estimate:
        return "no error estimate (simulation.error_estimate: none)"
    if estimate.get("max_abs_error") is None:
        return f"no error estimate: {estimate.get('why', '')}"
    signals = estimate.get("signals", {})
    worst = max(signals, key=signals.get) if signals else None
    text = (f"estimated error {estimate['max_abs_error']:.2g}"
            + (f" (largest in {worst})" if worst else "") + f" by {_method_name(estimate)}")
    return text if estimate["reliable"] else text + ", UNRELIABLE: " + estimate["why"]


def _method_name(estimate: dict) -> str:
    """How the estimate was made, in a few words (its ``method``'s first words)."""
    method = estimate.get("method", "")
    if method.startswith("richardson"):
        return f"Richardson extrapolation from the run at 2h (order {estimate.get('order')})"
    if method.startswith("observed"):
        return "Richardson extrapolation from runs at 2h and 8h (the order observed)"
    return method.split(":")[0] or "another run"


def register(subparsers) -> None:
    """Add the run subcommand."""
    parser = subparsers.add_parser("run", help="run a diagram and write its results (plots with --plots)")
    parser.add_argument("diagram", help="the YAML diagram file")
    parser.add_argument("--out", help="output folder (default runs/<diagram name>)")
    add_force_option(parser)
    add_set_option(parser)
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument("--engine", choices=("generated", "interpreted", "compiled"),
                        help="the co-simulation engine (same as simulation.engine)")
    engine.add_argument("--compiled", action="store_const", const="compiled", dest="engine",
                        help="short for --engine compiled")
    parser.add_argument("--plots", action="store_true",
                        help="also draw the diagram's plots (its plots: section) into the "
                             "folder (matplotlib; off by default, `cosim plot` draws any "
                             "signal later)")
    parser.add_argument("--precision", type=precision, default=RUN_PRECISION,
                        metavar="N|exact",
                        help=f"significant digits of the results table (default "
                             f"{RUN_PRECISION}; 'exact' or 17: every number as computed, read "
                             f"back bit for bit; parquet always stores every bit)")
    parser.add_argument("--format", choices=TABLE_FORMATS, default=TABLE_FORMATS[0],
                        help="the results table: results.csv.gz (default: gzip'd CSV, "
                             "pandas and numpy read it as it is), results.csv, or "
                             "results.parquet (pyarrow; the fastest to write)")
    parser.set_defaults(handler=command_run)


def precision(text: str) -> int:
    """``--precision``'s value: 1..17 significant digits, or ``exact`` (17)."""
    if text == "exact":
        return EXACT_PRECISION
    try:
        digits = int(text)
    except ValueError:
        digits = 0
    if not 1 <= digits <= EXACT_PRECISION:
        raise argparse.ArgumentTypeError(f"expected 1..{EXACT_PRECISION} significant digits "
                                         f"or 'exact', not '{text}'")
    return digits
