"""``cosim plot RUN_FOLDER SIGNAL... [-o OUT.png] [--from T] [--to T] [--log]
[--overlay OTHER_RUN ...]`` and ``cosim plot --diff RUN_A RUN_B SIGNAL...``: any recorded
signal of finished runs, drawn from their folders without running again."""
from __future__ import annotations

import argparse
from pathlib import Path

from cosim.cli.common import EXIT_OK, add_replace_option, say
from cosim.core.errors import RunFolderError, UsageError

FORMATS = ("png", "svg", "pdf")


def _runs_and_signals(args: argparse.Namespace) -> tuple[list[str], list[str]]:
    """The run folders and the signals the arguments name."""
    if args.diff:
        folders, signals = list(args.diff), list(args.items)
    else:
        folders, signals = [args.items[0]] + list(args.overlay or []), list(args.items[1:])
        if args.overlay is None and len(args.items) < 2:
            raise UsageError("cosim plot: expected RUN_FOLDER SIGNAL... (e.g. cosim plot "
                             "runs/figure2 reference.qbar)")
    if not signals:
        raise UsageError("cosim plot: name at least one signal, like reference.qbar or "
                         "plant.q[0]")
    return folders, signals


def _output(args: argparse.Namespace, folders: list[str], signals: list[str]) -> Path:
    """``-o``, or ``<first run folder>/plot-<signals>.png``; checked before any work."""
    if args.output:
        path = Path(args.output)
    else:
        stem = "-".join(s.replace("[", "_").replace("]", "").replace(":", "-")
                        for s in signals)
        path = Path(folders[0]) / f"{'diff' if args.diff else 'plot'}-{stem}.png"
    if path.suffix.lstrip(".").lower() not in FORMATS:
        raise UsageError(f"cosim plot: -o {path}: expected a .png, .svg or .pdf file")
    if not path.parent.is_dir():
        raise UsageError(f"cosim plot: -o {path}: no folder {path.parent}")
    from cosim.output.folder import check_output_file
    check_output_file(path, args.force)    # the output policy: before any work
    return path


def command_plot(args: argparse.Namespace) -> int:
    """Read the runs, check the signals and the window, draw."""
    from cosim.output.folder import write_atomic
    from cosim.output.viewer import plot_runs, read_runs

    folders, signals = _runs_and_signals(args)
    if args.t_from is not None and args.t_to is not None and args.t_from >= args.t_to:
        raise UsageError(f"cosim plot: --from {args.t_from:g} must be less than "
                         f"--to {args.t_to:g}")
    from cosim.output.tables import TABLE_FILES
    for folder in folders:
        if not any((Path(folder) / name).is_file() for name in TABLE_FILES.values()):
            raise RunFolderError(f"{folder}: not a run folder (no results.csv, .csv.gz or "
                                 f".parquet; cosim run --out {folder} makes one)")
    path = _output(args, folders, signals)
    runs = read_runs(folders)
    write_atomic(path, lambda temporary: plot_runs(runs, signals, temporary, t_from=args.t_from,
                                                   t_to=args.t_to, log=args.log,
                                                   diff=bool(args.diff)))
    say(args, f"plot {path}")
    return EXIT_OK


def register(subparsers) -> None:
    """Add the plot subcommand."""
    parser = subparsers.add_parser(
        "plot", help="plot recorded signals of finished runs (no new run)",
        description="cosim plot RUN_FOLDER SIGNAL... | cosim plot --diff RUN_A RUN_B SIGNAL...")
    parser.add_argument("items", nargs="+", metavar="RUN_FOLDER|SIGNAL",
                        help="the run folder (not with --diff), then signals: block.port, "
                             "block.port[i], block.port[a:b]")
    parser.add_argument("-o", "--output", help="the picture: .png, .svg or .pdf "
                                               "(default RUN_FOLDER/plot-<signals>.png)")
    parser.add_argument("--from", dest="t_from", type=float, metavar="T",
                        help="start at t = T s")
    parser.add_argument("--to", dest="t_to", type=float, metavar="T", help="end at t = T s")
    parser.add_argument("--log", action="store_true",
                        help="the magnitude |value| on a logarithmic axis")
    parser.add_argument("--overlay", action="append", metavar="OTHER_RUN",
                        help="draw the same signals of another run over these (repeatable)")
    parser.add_argument("--diff", nargs=2, metavar=("RUN_A", "RUN_B"),
                        help="draw run A minus run B (then every positional is a signal)")
    add_replace_option(parser)
    parser.set_defaults(handler=command_plot)
