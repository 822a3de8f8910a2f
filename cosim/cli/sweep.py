"""``cosim sweep`` (run a parameter grid or a Monte Carlo study on Dask) and
``cosim sweep-plot`` (plot a metric from a sweep's table).

    cosim sweep diagrams/figure2.yaml --grid vsc.phi=0.05,0.1,0.5,1,5,10 \\
        --grid actuator.cutoff=20,50,100,200 --out runs/sweep --plot max_abs_error_after_5s
    cosim sweep diagrams/figure2.yaml --sample 500 --uniform plant.m1=0.5,1.5 \\
        --uniform plant.m2=0.5,1.5 --seed 1 --out runs/mc
    cosim sweep-plot runs/sweep max_abs_error_after_5s --x vsc.phi --y actuator.cutoff

Exit status 0 when every case has a row (whatever their status), 2 for bad arguments.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim.cli.common import (
    EXIT_OK,
    add_force_option,
    add_replace_option,
    add_set_option,
    overrides,
    say,
)


def register(subparsers) -> None:
    """Add the ``sweep`` and ``sweep-plot`` subcommands."""
    sweep = subparsers.add_parser("sweep", help="run a parameter grid or Monte Carlo study "
                                                "on Dask, one table of metrics per case")
    sweep.add_argument("diagram", help="the YAML diagram file")
    sweep.add_argument("--grid", action="append", default=[], metavar="PATH=V1,V2,...",
                       help="sweep PATH over these values (cartesian product of all --grid)")
    sweep.add_argument("--sample", type=int, metavar="N", help="draw N random cases")
    sweep.add_argument("--uniform", action="append", default=[], metavar="PATH=LO,HI",
                       help="with --sample: PATH uniform on [LO, HI)")
    sweep.add_argument("--normal", action="append", default=[], metavar="PATH=MEAN,SD",
                       help="with --sample: PATH normal with MEAN and SD")
    sweep.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    add_set_option(sweep, "override a value in every case, as in cosim run")
    sweep.add_argument("--out", help="output folder (default runs/<diagram name>-sweep)")
    sweep.add_argument("--resume", action="store_true",
                       help="run only the cases missing from the folder's table")
    add_force_option(sweep)
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on this existing Dask scheduler (e.g. tcp://host:8786)")
    sweep.add_argument("--timeout", type=float, default=10.0, metavar="SECONDS",
                       help="give up connecting to --scheduler after this long (default 10)")
    where.add_argument("--workers", type=int,
                       help="worker processes of the local cluster (default: one per core)")
    sweep.add_argument("--dashboard", action="store_true",
                       help="serve the local cluster's Dask dashboard (on 127.0.0.1 only; "
                            "off by default)")
    sweep.add_argument("--batch", type=int, metavar="N",
                       help="run the cases N at a time in one compiled loop per task "
                            "(run_batch, metrics only; each case its own status)")
    sweep.add_argument("--plot", action="append", default=[], metavar="METRIC",
                       help="after the sweep, plot METRIC (a column like rms_error[0], or a "
                            "metric name for the max over its elements)")
    sweep.set_defaults(handler=command_sweep)

    plot = subparsers.add_parser("sweep-plot", help="plot a metric from a sweep's table")
    plot.add_argument("folder", help="the sweep's output folder")
    plot.add_argument("metric", help="a column like rms_error[0], or a metric name")
    plot.add_argument("--x", help="swept parameter on the x axis (default: the first; with "
                                  "neither --x nor --y, a heat map over the first two)")
    plot.add_argument("--y", help="second parameter: a heat map over x and y")
    plot.add_argument("--out", help="image file (default FOLDER/sweep_<metric>.png)")
    add_replace_option(plot)
    plot.set_defaults(handler=command_sweep_plot)


def command_sweep(args: argparse.Namespace) -> int:
    """Run the sweep, print its counts and any plots asked for."""
    from cosim.core.errors import SweepError
    from cosim.sweep.cases import SweepPlan, parse_grid, parse_pair
    from cosim.sweep.runner import run_sweep

    if args.workers is not None and args.workers < 1:
        raise SweepError(f"--workers must be >= 1, got {args.workers}")
    if args.batch is not None and args.batch < 1:
        raise SweepError(f"--batch must be >= 1, got {args.batch}")
    if not args.timeout > 0:
        raise SweepError(f"--timeout must be > 0, got {args.timeout:g}")
    plan = SweepPlan(grid=[parse_grid(g) for g in args.grid],
                     uniform=[parse_pair(u, "--uniform") for u in args.uniform],
                     normal=[parse_pair(n, "--normal") for n in args.normal],
                     samples=args.sample, seed=args.seed)
    out = Path(args.out) if args.out else Path("runs") / f"{Path(args.diagram).stem}-sweep"
    if args.plot:
        from cosim.loading.loader import load_diagram
        from cosim.sweep.plots import check_metric_name
        names = list(load_diagram(args.diagram, overrides(args.set)).metrics)
        for metric in args.plot:
            check_metric_name(metric, names)
    try:
        summary = run_sweep(args.diagram, plan, out, overrides(args.set), resume=args.resume,
                            force=args.force, scheduler=args.scheduler, workers=args.workers,
                            timeout_s=args.timeout, dashboard=args.dashboard,
                            batch=args.batch)
    except KeyboardInterrupt:
        print(f"cosim: sweep interrupted; finished cases are in {out}/results.csv, "
              f"--resume runs the rest", file=sys.stderr)
        raise
    earlier = f" ({summary.kept} from an earlier run)" if summary.kept else ""
    say(args, f"{summary.cases} cases{earlier}: {summary.ok} ok, {summary.diverged} diverged, "
          f"{summary.failed} failed; {summary.wall_s:.1f} s; table {summary.table}")
    for metric in args.plot:
        say(args, f"plot {_plot(out, metric, None, None, None, force=True)}")
    return EXIT_OK


def command_sweep_plot(args: argparse.Namespace) -> int:
    """Plot a metric from an existing sweep folder."""
    image = _plot(Path(args.folder), args.metric, args.x, args.y, args.out, args.force)
    say(args, f"plot {image}")
    return EXIT_OK


def _plot(folder: Path, metric: str, x: str | None, y: str | None, image: str | None,
          force: bool = False) -> Path:
    """Plot ``metric`` of the sweep in ``folder`` into ``image`` (the output policy: an
    existing file only with ``force``, written atomically)."""
    import json

    from cosim.core.errors import SweepError
    from cosim.output.folder import check_output_file, write_atomic
    from cosim.sweep.plots import plot_heatmap, plot_metric
    from cosim.sweep.runner import PLAN_NAME, TABLE_NAME
    from cosim.sweep.table import read_table

    table, plan = folder / TABLE_NAME, folder / PLAN_NAME
    if not table.exists() or not plan.exists():
        raise SweepError(f"{folder}: no sweep here (expected {TABLE_NAME} and {PLAN_NAME})")
    described = json.loads(plan.read_text())["plan"]
    swept, grid = _swept(described), [p for p, _ in described["grid"]]
    _, rows = read_table(table)
    if x is None and y is None:                 # default: a heat map when two are swept
        x, y = swept[0], (swept[1] if len(swept) > 1 else None)
    x = x or swept[0]
    path = check_output_file(Path(image) if image else folder / f"sweep_{_file_name(metric)}.png",
                             force, "--out" if image else "the plot")
    if y:
        return write_atomic(path, lambda temporary: plot_heatmap(rows, metric, x, y, temporary,
                                                                 swept, grid))
    return write_atomic(path, lambda temporary: plot_metric(rows, metric, x, temporary, swept))


def _swept(plan: dict) -> list[str]:
    return [p for p, _ in plan["grid"]] + [u[0] for u in plan["uniform"]] + \
           [n[0] for n in plan["normal"]]


def _file_name(metric: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in metric).strip("_")
