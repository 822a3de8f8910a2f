"""``cosim analyze``: linear models of any diagram between named signals, loops opened and
their margins, a block on its own, and the paper's loop study.

    cosim analyze pid.yaml --input ref.y --output plant.y            # closed loop r -> y
    cosim analyze pid.yaml --loop-at pid.y                           # L(s), margins, Ms
    cosim analyze pid.yaml --input pid.y --output plant.y --open-at pid.y --trim
    cosim analyze diagrams/figure2.yaml --output plant.q --at 1.0    # poles at t = 1 s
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
from cosim.core.errors import CosimError, UsageError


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


def _point_inputs(args: argparse.Namespace) -> list[str]:
    """The --input values that set an operating point's input (BLOCK.PORT=v1,...)."""
    return [v for v in args.input or [] if "=" in v]


def _signal_inputs(args: argparse.Namespace) -> list[str]:
    """The --input values that name a signal (an input of the linear model)."""
    return [v for v in args.input or [] if "=" not in v]


def _operating_point(args: argparse.Namespace, diagram):
    from cosim.analysis.linearize import OperatingPoint, operating_point_at

    given = args.state or _point_inputs(args) or args.time is not None
    if args.at is not None and given:
        raise UsageError("give either --at T or --time/--state/--input, not both")
    if args.trim and (given or args.at is not None):
        raise UsageError("give either --trim or --at T / --time/--state, not both")
    if args.trim:
        from cosim.analysis.trim import trim
        return trim(diagram, args.time)
    if args.at is not None:
        return operating_point_at(diagram, args.at)
    if given:
        t = diagram.settings.t_start if args.time is None else args.time
        return OperatingPoint(t=t, states=_assignments(args.state, "--state"),
                              inputs=_assignments(_point_inputs(args), "--input"))
    return None


def _where(args: argparse.Namespace) -> str:
    if args.trim:
        return "trimmed (dx/dt = 0)"
    if args.at is not None:
        return f"the state a run reaches at t = {args.at:g} s"
    if args.state or args.time is not None:
        return "given (--time/--state)"
    return "initial state at t_start"


def _signals(args: argparse.Namespace, diagram, out: Path) -> None:
    """The linear model between --input and --output signals, and/or the loop at
    --loop-at."""
    from cosim.analysis.linearize import OperatingPoint
    from cosim.analysis.loop import loop_report
    from cosim.analysis.model import linear_model
    from cosim.analysis.signal_report import model_report, write_signal_report

    if _point_inputs(args):
        raise UsageError(f"--input {_point_inputs(args)[0]}: an operating point's input "
                         f"applies to --block; for a linear model name a signal "
                         f"(--input block.port)")
    point = _operating_point(args, diagram) or OperatingPoint(t=diagram.settings.t_start)
    outputs = args.output or ([args.loop_at] if args.loop_at else [])
    model = linear_model(diagram, _signal_inputs(args), outputs, args.open_at or [], point)
    loop, loops = (None, [])
    if args.loop_at:
        loop, loops = loop_report(diagram, args.loop_at, point, args.open_at or [])
    report = model_report(model, point, _where(args))
    paths = write_signal_report(report, model, loop, loops, out)
    kind = f"discrete-time, T = {model.sample_time:g} s" if model.sample_time else "continuous"
    print(f"linear model ({kind}): {len(model.inputs)} input(s), {len(model.outputs)} "
          f"output(s), {model.system.nstates} state(s); stable: "
          f"{'yes' if report['stable'] else 'no'}")
    for note in model.notes:
        print(f"note: {note}")
    for element in (loop or {}).get("elements", []):
        print(f"loop at {element['signal']} (L = -T): PM {_show(element['phase_margin_deg'])} "
              f"deg at {_show(element['gain_crossover_rad_s'])} rad/s, GM "
              f"{_show(element['gain_margin_db'])} dB at "
              f"{_show(element['phase_crossover_rad_s'])} rad/s, delay margin "
              f"{_show(element['delay_margin_s'])} s, Ms {_show(element['sensitivity_peak_ms'])}")
    print(f"report in {out}/ ({', '.join(p.name for p in paths)})")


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
    """cosim analyze DIAGRAM (--output SIGNAL ... | --loop-at SIGNAL | --block NAME | --loop)"""
    from cosim.loading.loader import load_diagram

    by_signal = bool(args.output or args.loop_at or _signal_inputs(args) or args.open_at)
    if not args.block and not args.loop and not by_signal:
        raise UsageError("cosim analyze: say what to analyse: --output SIGNAL (with --input/"
                         "--open-at), --loop-at SIGNAL, --block NAME or --loop")
    if by_signal and (args.block or args.loop):
        raise UsageError("--input/--output/--open-at/--loop-at analyse signals; --block and "
                         "--loop are separate analyses: give one kind")
    if by_signal and not (args.output or args.loop_at):
        raise UsageError("name the output signal(s): --output block.port (or --loop-at)")
    if args.trim and (args.block or args.loop):
        raise UsageError("--trim applies to --input/--output/--loop-at")
    if args.loop and not args.block and (args.at is not None or args.state or args.input):
        raise UsageError("--at/--state/--input apply to --block; the loop is "
                                "linearised about the desired trajectory")
    diagram = load_diagram(args.diagram, overrides(args.set))
    out = Path(args.out)
    if by_signal:
        try:
            _signals(args, diagram, out)
        except CosimError as error:          # a bad signal: the message names the file
            raise error.located(diagram.file, None)
    if args.block:
        _block(args, diagram, out)
    if args.loop:
        _loop(args, diagram, out)
    return EXIT_OK


def register(subparsers) -> None:
    """Add ``analyze`` to the ``cosim`` command."""
    parser = subparsers.add_parser(
        "analyze", help="linear analysis: the model between signals, loop margins, a block")
    parser.add_argument("diagram", help="the YAML diagram file")
    parser.add_argument("--output", action="append", metavar="SIGNAL",
                        help="output of the linear model: block.port[i] or block.port")
    parser.add_argument("--open-at", action="append", metavar="SIGNAL",
                        help="open the loop at this signal (its readers see only what is "
                             "injected there)")
    parser.add_argument("--loop-at", metavar="SIGNAL",
                        help="loop transfer L = -T at this signal (closed loop 1/(1+L)): "
                             "gain, phase and delay margins, crossovers, Ms")
    parser.add_argument("--trim", action="store_true",
                        help="linearise at a steady state (dx/dt = 0, at --time or t_start)")
    parser.add_argument("--block", help="block to analyse (linear, or linearised with --at)")
    parser.add_argument("--at", type=float, metavar="T",
                        help="linearise at the state a run reaches at time T (s)")
    parser.add_argument("--time", type=float, metavar="T",
                        help="time (s) of a given operating point (with --state/--input)")
    parser.add_argument("--state", action="append", metavar="BLOCK=v1,v2,...",
                        help="state of a block at the operating point (default: initial)")
    parser.add_argument("--input", action="append", metavar="SIGNAL | BLOCK.PORT=v1,...",
                        help="input of the linear model (a signal, injected there); with "
                             "--block, BLOCK.PORT=v1,... sets an input of the operating point")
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
