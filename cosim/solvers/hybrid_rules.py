"""Which engine runs a diagram with hybrid blocks, and what cannot run one (checked before
any work, by ``cosim.solvers.run.choose_engine``; docs/master.md, "Hybrid diagrams")."""
from __future__ import annotations

from cosim.codegen.contract import trace_blocks
from cosim.codegen.symbolic import TracedBlock
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import DiagramError
from cosim.solvers.discrete import sample_period_problem


def hybrid_engine(diagram: Diagram, wiring: Wiring,
                  traced: list[TracedBlock | str] | None = None) -> tuple[str, str] | None:
    """For a diagram with hybrid blocks (``cosim.core.hybrid``): (engine, reason), the
    generated engine where every block traces (``cosim.solvers.generated_hybrid``), else
    the interpreted one (or the monolithic solver, or the compiled engine, if asked for:
    ``cosim.solvers.compiled_hybrid``), or a DiagramError
    (before any work) for what cannot run them; None for a diagram without any.
    ``traced`` is ``trace_blocks(wiring)`` when the caller has it already."""
    hybrid = [(n, b) for n, b in zip(wiring.names, wiring.blocks) if b.is_hybrid]
    if not hybrid:
        return None
    settings = diagram.settings
    name, block = hybrid[0]

    def refuse(what: str, instead: str) -> DiagramError:
        return DiagramError(f"{what}, but block '{name}' ({block.type_name}) is hybrid "
                            f"(discrete state, zero crossings or time events): {instead}",
                            file=diagram.file, line=block.source_line)
    if settings.solver == "monolithic" and settings.method == "adams":
        raise refuse("method adams (odeint) has no dense output for the event search",
                     "use method: LSODA, BDF, Radau, RK45 or DOP853")
    if settings.engine == "compiled" and settings.solver == "cosim":
        if settings.coupling != "continuous":
            raise refuse(f"simulation: engine: compiled runs coupling: continuous only with "
                         f"hybrid blocks (coupling {settings.coupling} runs on the interpreted "
                         f"hybrid master)", "use engine: interpreted, or leave engine unset")
        if settings.step_control is not None:
            raise refuse("simulation: engine: compiled runs a fixed step with hybrid blocks "
                         "(step_control runs on the Python hybrid master)",
                         "use engine: generated or interpreted, or a fixed step")
    for other, b in zip(wiring.names, wiring.blocks):
        if b.self_stepping and settings.solver == "monolithic":
            raise DiagramError(f"block '{other}' steps itself (an FMU) and block '{name}' is "
                               f"hybrid: the monolithic solver integrates native blocks only",
                               file=diagram.file, line=b.source_line)
        if b.has_update:
            problem = sample_period_problem(diagram, other, b)
            if problem is not None:
                raise DiagramError(problem, file=diagram.file, line=b.source_line)
    for loop in wiring.loops:
        held = [i for i in loop.blocks if wiring.blocks[i].has_update
                and not wiring.blocks[i].state_size]
        if held:
            other = wiring.names[held[0]]
            raise DiagramError(f"the algebraic {loop.description} contains block '{other}' "
                               f"({wiring.blocks[held[0]].type_name}), a discrete block whose "
                               f"outputs are held between its instants: the loop solver "
                               f"solves a loop at every evaluation (give the loop a "
                               f"unit_delay, or make the block's output not depend on its "
                               f"input)", file=diagram.file,
                               line=wiring.blocks[held[0]].source_line)
    if settings.coupling in ("jacobi", "gauss-seidel") and settings.solver == "cosim":
        coupling = settings.coupling
        for other, b in zip(wiring.names, wiring.blocks):
            if b.joins_continuous_system or (b.self_stepping and coupling == "gauss-seidel"):
                kind = "model-exchange FMUs" if b.joins_continuous_system else "FMUs"
                where = ("coupling: continuous only" if b.joins_continuous_system
                         else "coupling: continuous or jacobi")
                raise DiagramError(f"block '{other}' is an FMU and block '{name}' is hybrid: "
                                   f"the hybrid master runs {kind} on {where}",
                                   file=diagram.file, line=b.source_line)
        if settings.engine == "generated":
            raise refuse(f"coupling {coupling} runs on the interpreted engine with hybrid "
                         f"blocks", "use engine: interpreted, or leave engine unset")
        how = "in sequence" if coupling == "gauss-seidel" else ""
        return ("interpreted", f"coupling {coupling} with hybrid block(s) "
                               f"{', '.join(repr(n) for n, _ in hybrid[:3])}: the hybrid "
                               f"master with held inputs{' ' + how if how else ''} "
                               f"(interpreted)")
    names = ", ".join(f"'{n}'" for n, _ in hybrid[:3]) + (", ..." if len(hybrid) > 3 else "")
    if settings.solver == "monolithic":
        return ("monolithic", f"solver monolithic: scipy {settings.method} (solve_ivp) "
                              f"between the events and instants of hybrid block(s) {names}")
    if settings.engine == "compiled":
        return _compiled(diagram, wiring, traced, names)
    return _generated_or_interpreted(diagram, wiring, traced, names)


def _compiled(diagram: Diagram, wiring: Wiring, traced: list | None,
              names: str) -> tuple[str, str]:
    """The compiled engine (``cosim.solvers.compiled_hybrid``) where every block traces,
    no algebraic loop is to be solved and no block is a continuous block sampled by its
    entry's ``sample_time`` option, else a DiagramError naming the block."""
    traced = trace_blocks(wiring) if traced is None else traced
    why = next((item for item in traced if isinstance(item, str)), None)
    if why is None and wiring.loops:
        why = f"the diagram has the algebraic {wiring.loops[0].description}"
    if why is None:
        sampled = next((n for n, b in zip(wiring.names, wiring.blocks)
                        if diagram.options_of(n).sampled and not b.has_update), None)
        if sampled is not None:
            why = (f"block '{sampled}' is a continuous block sampled by its entry's "
                   f"sample_time option, which the hybrid master in C does not hold")
    if why is None:
        both = next((n for n, b in zip(wiring.names, wiring.blocks)
                     if b.has_update and b.state_size), None)
        if both is not None:
            why = (f"block '{both}' has update and a continuous state, which the hybrid "
                   f"master in C (it holds a discrete block's outputs) does not run")
    if why is not None:
        block = next((b for n, b in zip(wiring.names, wiring.blocks)
                      if f"'{n}'" in why), None)
        raise DiagramError(f"simulation: engine: compiled runs a hybrid diagram in C from "
                           f"every block's equations, but {why} (use engine: generated or "
                           f"interpreted, or leave engine unset)", file=diagram.file,
                           line=block.source_line if block is not None else None)
    return ("compiled", f"hybrid block(s) {names}: asked for by simulation.engine (the "
                        f"hybrid master in C, the exported FMUs' own)")


def _generated_or_interpreted(diagram: Diagram, wiring: Wiring, traced: list | None,
                              names: str) -> tuple[str, str]:
    """Generated where every block of a hybrid diagram traces, else interpreted (or a
    DiagramError if the generated engine was asked for)."""
    asked = diagram.settings.engine
    if asked == "interpreted":
        return ("interpreted", "asked for by simulation.engine")
    traced = trace_blocks(wiring) if traced is None else traced
    why = next((item for item in traced if isinstance(item, str)), None)
    if why is None and wiring.loops:
        why = f"the diagram has the algebraic {wiring.loops[0].description}"
    if why is None:
        return ("generated", f"hybrid block(s) {names}: every block's equations trace (the "
                             f"hybrid master with generated equations)")
    if asked == "generated":
        raise DiagramError(f"simulation: engine: generated needs every block's equations, "
                           f"but {why} (use engine: interpreted, or leave engine unset)",
                           file=diagram.file)
    return ("interpreted", f"hybrid block(s) {names}: {why}, so the interpreted engine runs "
                           f"the diagram")
