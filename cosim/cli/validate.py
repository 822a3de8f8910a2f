"""``cosim validate DIAGRAM [--set PATH=VALUE ...]``: check a diagram without running it.

First pass: the file as written against the JSON schema of the format (``cosim schema``:
the types, parameters, kinds, ranges and settings editors see), so the schema and the
loader cannot drift apart; then the loader's own checks (wiring, sizes, loops, overrides).

Prints the blocks, connections and states, the evaluation order, the algebraic loops
solved by Newton iteration (``simulation.algebraic_loops: solve``), which engine a run
would use and why. A block whose traced equations read an input it does not declare as fed
through (a wrong schedule waiting to happen), or return other sizes than it declares, is
exit 2; an input declared but never read is a note.

``--stability``: the co-simulation stability predictor (``cosim.analysis.stability``): the
spectral radius of the master's one-step map at t_start, the verdict and the largest stable
step; on a diagram that switches, the modes the map is linearised in (local).
"""
from __future__ import annotations

import argparse

from cosim.cli.common import EXIT_OK, add_set_option, fmu_blocks, native_code_note, overrides, say


def command_validate(args: argparse.Namespace) -> int:
    """Load and check the diagram; exit 2 if it is wrong."""
    from cosim.core.errors import UsageError
    from cosim.loading.conformance import check_against_schema
    from cosim.loading.loader import load_diagram
    from cosim.loading.yamlsource import load_yaml
    from cosim.solvers.run import check_before_run

    values = overrides(args.set)
    if getattr(args, "at", None) is not None and not getattr(args, "stability", False):
        raise UsageError("--at T applies to --stability")
    if not str(args.diagram).lower().endswith(".ssp"):     # an SSP is checked as it is read
        check_against_schema(*load_yaml(args.diagram))
    diagram = load_diagram(args.diagram, values)
    wiring = diagram.check()
    _check_units(diagram)
    choice, notes = check_before_run(diagram, wiring)
    if args.strict:
        _refuse_invalid_fmus(diagram, wiring)
    order = _order(wiring)
    say(args, f"{args.diagram}: ok: {len(wiring.blocks)} blocks, {len(diagram.connections)} "
          f"connections, {_states(wiring)}; evaluation order: {order}")
    for line in _loop_lines(wiring):
        say(args, line)
    say(args, f"solver: {diagram.settings.solver}; engine: {choice.engine} ({choice.reason})")
    for note in notes:
        say(args, f"note: {note}")
    if getattr(args, "stability", False):
        _stability(args, diagram)
    fmus = fmu_blocks(diagram)
    if fmus:
        say(args, f"note: {native_code_note(fmus)}")
        if args.load:
            _load_binaries(diagram, fmus)
            say(args, f"the FMUs' shared libraries load ({len(fmus)} checked)")
        else:
            say(args, "note: their libraries were not loaded; --load checks that they load")
    return EXIT_OK


def _refuse_invalid_fmus(diagram, wiring) -> None:
    """--strict: an FMU whose modelDescription.xml does not validate is an error (a run
    warns and goes on), naming the file, the block's line and the first problem."""
    from cosim.core.errors import FmuError

    for name, block in zip(wiring.names, wiring.blocks):
        problems = getattr(getattr(block, "fmu", None), "problems", None)
        if problems:
            more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
            raise FmuError(f"block '{name}': FMU {block.fmu.path}: invalid "
                           f"modelDescription.xml (--strict): {problems[0]}{more}",
                           file=diagram.file, line=getattr(block, "source_line", None))


def _check_units(diagram) -> None:
    """Every unit of the native blocks is one pint reads (a run checks only those it
    compares); the error has the line of the block's entry."""
    from cosim.core.errors import CosimError
    from cosim.core.units import check_readable

    for block in diagram.blocks.values():
        try:
            check_readable([block])
        except CosimError as error:
            raise error.located(diagram.file, block.source_line)


def _operating_point(args: argparse.Namespace, diagram):
    """--at T: the point at T (FMU and hybrid diagrams: the predictor runs the master there
    itself; others: the states a run reaches), else None (t_start)."""
    from cosim.analysis.linearize import OperatingPoint, operating_point_at
    from cosim.core.errors import UsageError

    if args.at is None:
        return None
    settings = diagram.settings
    if not settings.t_start <= args.at <= settings.t_end:
        raise UsageError(f"--at {args.at:g}: outside the run [{settings.t_start:g}, "
                         f"{settings.t_end:g}] s")
    if any(b.self_stepping or b.is_hybrid for b in diagram.blocks.values()) or any(
            o.sampled and o.sample_offset for o in diagram.options.values()):
        return OperatingPoint(t=args.at)
    return operating_point_at(diagram, args.at)


def _stability(args: argparse.Namespace, diagram) -> None:
    """Print the stability predictor's verdict (cosim.analysis.stability)."""
    from cosim.analysis.stability import stability_report
    from cosim.core.errors import UsageError

    stepped = [b.name for b in fmu_blocks(diagram)
               if b.self_stepping and not b.joins_continuous_system]
    if stepped and not args.load:
        raise UsageError(f"--stability steps the co-simulation FMU(s) {', '.join(stepped)} "
                         f"to identify them, which runs their native code: add --load")
    joined = [b.name for b in fmu_blocks(diagram) if b.name not in stepped]
    if joined and not args.load:
        raise UsageError(f"--stability linearises the model-exchange FMU(s) "
                         f"{', '.join(joined)} at the operating point, which runs their "
                         f"native code: add --load")
    report = stability_report(diagram, _operating_point(args, diagram))
    largest = report["largest_stable_step_s"]
    model = report["model_spectral_radius"]
    say(args, f"stability (h = {report['step_s']:g} s, coupling {report['coupling']}"
              + (f", map over {report['map_steps']} steps" if report["map_steps"] > 1 else "")
              + f"): spectral radius of the master's one-step map "
              f"{report['spectral_radius']:.9g} "
              + (f"({report['compared_with']}: {model:.9g}); " if model is not None else
                 "(against 1: no linearised model of the diagram to compare with); ")
              + "".join(f"FMU '{f['block']}' identified by its state get/set: order "
                        f"{f['order']}, fit {f['fit']:.1e}; " for f in report["identified_fmus"])
              + "".join(f"FMU '{f['block']}' linearised by its {f['jacobians']}; "
                        for f in report["linearised_fmus"])
              + f"{report['verdict']}; largest stable step "
              + (f"{largest:.4g} s" if largest is not None else f"- ({report['search']})"))
    if report["local"]:
        say(args, f"stability: {report['local']}")


def _load_binaries(diagram, fmus: list) -> None:
    """Load (and free) each FMU's shared library; an FmuError names the block's line."""
    from cosim.core.errors import FmuError
    from cosim.fmi.importer.block import check_binary_loads

    for block in fmus:
        try:
            check_binary_loads(block.fmu, block.interface, block.name)
        except FmuError as error:
            raise error.located(diagram.file, block.source_line)


def _states(wiring) -> str:
    """``8 states``, or ``6 states (4 of them inside FMUs)``: an FMU's continuous states
    (its model description's derivatives) count though the FMU keeps them itself."""
    native = sum(b.state_size for b in wiring.blocks)
    inside = sum(len(b.fmu.description.derivatives) for b in wiring.blocks
                 if getattr(b, "fmu", None) is not None and not b.state_size)
    total = native + inside
    return f"{total} state{'' if total == 1 else 's'}" + (
        f" ({inside} of them inside FMUs)" if inside else "")


def _order(wiring) -> str:
    """The evaluation order, each algebraic loop group in brackets: a -> [b, c] -> d."""
    starts = {loop.position: loop for loop in wiring.loops}
    entries, position = [], 0
    while position < len(wiring.schedule):
        loop = starts.get(position)
        if loop is None:
            entries.append(wiring.names[wiring.schedule[position]])
            position += 1
        else:
            entries.append("[" + ", ".join(wiring.names[i] for i in loop.blocks) + "]")
            position += len(loop.blocks)
    return " -> ".join(entries)


def _loop_lines(wiring) -> list[str]:
    """One line per algebraic loop group: its blocks and ports, and how its Jacobian is had."""
    from cosim.solvers.algebraic import loop_solvers
    from cosim.solvers.plan import build_plan

    plan = build_plan(wiring, None,     # blocks with a discrete state read their initial one
                      discrete=[list(b.initial_discrete_state) for b in wiring.blocks])
    how = {"traced": "Jacobian from the traced equations",
           "differences": "Jacobian by finite differences (a block does not trace)"}
    return [f"algebraic loop {k}: {solver.description}: solved by Newton iteration, "
            f"{how[solver.jacobian_kind]}"
            for k, solver in enumerate(loop_solvers(wiring, plan.outputs, plan.sources)
                                       .values(), start=1)]


def register(subparsers) -> None:
    """Add the validate subcommand."""
    parser = subparsers.add_parser("validate", help="check a diagram without running it")
    parser.add_argument("diagram", help="the YAML diagram file")
    add_set_option(parser)
    parser.add_argument("--strict", action="store_true",
                        help="refuse FMUs whose modelDescription.xml does not validate "
                             "(a run warns and goes on, as fmpy does)")
    parser.add_argument("--stability", action="store_true",
                        help="predict the co-simulation's stability: the master's one-step "
                             "map linearised at t_start (or --at), its spectral radius, the "
                             "largest stable step")
    parser.add_argument("--at", type=float, metavar="T",
                        help="with --stability: linearise at time T (s), the state the "
                             "master's run with the diagram's blocks and FMUs reaches there")
    loading = parser.add_mutually_exclusive_group()
    loading.add_argument("--load", action="store_true",
                         help="also load each FMU's shared library (runs its native code)")
    loading.add_argument("--no-load", dest="load", action="store_false",
                         help="read FMUs without loading their libraries (the default)")
    parser.set_defaults(handler=command_validate)
