"""``cosim analyze``: linear analysis of a block, and of the loop opened at the actuator.

    cosim analyze diagrams/figure2.yaml --block actuator --out runs/analysis
    cosim analyze diagrams/figure2.yaml --block plant --at 1.0
    cosim analyze diagrams/figure2.yaml --block plant --state plant=0.1,0,0,0 \\
        --input plant.tau=0,0 --input plant.d=0,0
    cosim analyze diagrams/figure2.yaml --loop --pm 45 --out runs/analysis
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim.cli.common import EXIT_OK, add_set_option, overrides
from cosim.core.errors import UsageError


def _numbers(text: str, what: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"{what}: expected comma-separated numbers, got '{text}'") \
            from None


def _assignments(values: list[str] | None, what: str) -> dict[str, list[float]]:
    result = {}
    for text in values or []:
        if "=" not in text:
            raise UsageError(f"{what} expects NAME=v1,v2,..., got '{text}'")
        name, numbers = text.split("=", 1)
        result[name.strip()] = _numbers(numbers, f"{what} {name.strip()}")
    return result


def _operating_point(args: argparse.Namespace, diagram):
    from cosim.analysis.linearize import OperatingPoint, operating_point_at

    given = args.state or args.input or args.time is not None
    if args.at is not None and given:
        raise UsageError("give either --at T or --time/--state/--input, not both")
    if args.at is not None:
        return operating_point_at(diagram, args.at)
    if given:
        t = diagram.settings.t_start if args.time is None else args.time
        return OperatingPoint(t=t, states=_assignments(args.state, "--state"),
                              inputs=_assignments(args.input, "--input"))
    return None


def _block(args: argparse.Namespace, diagram, out: Path) -> None:
    from cosim.analysis.lti import analyze_block, desired_frequencies
    from cosim.analysis.report import write_block_report

    point = _operating_point(args, diagram)
    frequencies = args.freq or desired_frequencies(diagram) or [1.0]
    if any(not w > 0 for w in frequencies):
        raise UsageError(f"--freq: frequencies must be > 0 rad/s, got {frequencies}")
    report, channels = analyze_block(diagram, args.block, point, frequencies)
    folder = out if not args.loop else out / args.block
    write_block_report(report, channels, frequencies, folder)
    for ch in report["channels"][:4]:
        poles = ", ".join(f"{re:.6g}" + (f"{im:+.6g}j" if im else "") for re, im in ch["poles"])
        print(f"{args.block}: {ch['input']} -> {ch['output']}: poles {poles or 'none'}; DC gain "
              f"{_show(ch['dc_gain'])}; bandwidth {_show(ch['bandwidth_rad_s'])} rad/s")
    if len(report["channels"]) > 4:
        print(f"  ... {len(report['channels']) - 4} more channels in the report")
    print(f"report in {folder}/ (report.md, report.json, bode.png, step.png)")


def _show(value) -> str:
    return "-" if value is None else f"{value:.6g}"


def _loop(args: argparse.Namespace, diagram, out: Path) -> None:
    from cosim.analysis.report import write_loop_report
    from cosim.paper.loop_study import DEFAULT_CUTOFFS, DEFAULT_PHIS, LoopStudySettings, study_loop

    settings = LoopStudySettings(
        actuator=args.actuator, phis=args.phi or DEFAULT_PHIS,
        cutoffs=args.cutoff or DEFAULT_CUTOFFS, target_pm_deg=args.pm,
        frozen_times=args.times, check=not args.no_check, check_t_end=args.check_time)
    report = study_loop(diagram, settings, progress=lambda text: print(
        f"  {text}", file=sys.stderr, flush=True))
    paths = write_loop_report(report, out)
    for row in report["smallest_cutoff"]["with_step_delay"]:
        print(f"phi = {row['phi']:g}: smallest actuator cut-off for PM >= {args.pm:g} deg: "
              f"{_show(row['target_pm_rad_s'])} rad/s (stable from {_show(row['stable_rad_s'])}"
              f"; with one step of delay)")
    agree = sum(c["agrees"] for c in report["checks"])
    if report["checks"]:
        print(f"simulation checks: {agree} of {len(report['checks'])} agree with the prediction")
    print(f"loop report in {out}/ ({', '.join(p.name for p in paths)})")


def command_analyze(args: argparse.Namespace) -> int:
    """cosim analyze DIAGRAM (--block NAME [--at T | --state/--input] | --loop)"""
    from cosim.loading.loader import load_diagram

    if not args.block and not args.loop:
        raise UsageError("cosim analyze: say what to analyse: --block NAME and/or --loop")
    if args.loop and not args.block and (args.at is not None or args.state or args.input):
        raise UsageError("--at/--state/--input apply to --block; the loop is "
                                "linearised about the desired trajectory")
    diagram = load_diagram(args.diagram, overrides(args.set))
    out = Path(args.out)
    if args.block:
        _block(args, diagram, out)
    if args.loop:
        _loop(args, diagram, out)
    return EXIT_OK


def register(subparsers) -> None:
    """Add ``analyze`` to the ``cosim`` command."""
    parser = subparsers.add_parser(
        "analyze", help="linear analysis: a block (poles, Bode, step, ZOH) or the loop's margins")
    parser.add_argument("diagram", help="the YAML diagram file")
    parser.add_argument("--block", help="block to analyse (linear, or linearised with --at)")
    parser.add_argument("--at", type=float, metavar="T",
                        help="linearise at the state a run reaches at time T (s)")
    parser.add_argument("--time", type=float, metavar="T",
                        help="time (s) of a given operating point (with --state/--input)")
    parser.add_argument("--state", action="append", metavar="BLOCK=v1,v2,...",
                        help="state of a block at the operating point (default: initial)")
    parser.add_argument("--input", action="append", metavar="BLOCK.PORT=v1,...",
                        help="input of the block at the operating point (default: as wired)")
    parser.add_argument("--freq", type=float, nargs="+", metavar="W",
                        help="frequencies (rad/s) for gain and phase (default: trajectory's)")
    parser.add_argument("--loop", action="store_true",
                        help="margins of the loop opened at the actuator input vs phi, cut-off")
    parser.add_argument("--actuator", default="actuator", help="actuator block (default actuator)")
    parser.add_argument("--phi", type=float, nargs="+", help="boundary layers to study")
    parser.add_argument("--cutoff", type=float, nargs="+", help="actuator cut-offs (rad/s)")
    parser.add_argument("--pm", type=float, default=45.0,
                        help="phase margin (deg) the smallest bandwidth must keep (default 45)")
    parser.add_argument("--times", type=int, default=8,
                        help="frozen times over one trajectory period (default 8)")
    parser.add_argument("--no-check", action="store_true", help="skip the simulation checks")
    parser.add_argument("--check-time", type=float, default=10.0,
                        help="length (s) of each simulation check (default 10)")
    add_set_option(parser, "override a value: <block>.<param>=V or simulation.<key>=V")
    parser.add_argument("--out", default="runs/analysis", help="output folder")
    parser.set_defaults(handler=command_analyze)
