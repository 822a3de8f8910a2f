"""Which engine runs a diagram with hybrid blocks, and what cannot run one (checked before
any work, by ``cosim.solvers.run.choose_engine``; docs/master.md, "Hybrid diagrams")."""
from __future__ import annotations

from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import DiagramError
from cosim.solvers.discrete import sample_period_problem


def hybrid_engine(diagram: Diagram, wiring: Wiring) -> tuple[str, str] | None:
    """For a diagram with hybrid blocks (``cosim.core.hybrid``): (engine, reason), the
    interpreted engine, the only one of the master's that runs their events and discrete
    states yet (or the monolithic solver, if asked for), or a DiagramError (before any
    work) for what cannot run them; None for a diagram without any."""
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
    if settings.engine in ("generated", "compiled") and settings.solver == "cosim":
        raise refuse(f"simulation: engine: {settings.engine} does not run hybrid blocks yet",
                     "use engine: interpreted, or leave engine unset")
    if settings.coupling != "continuous" and settings.solver == "cosim":
        raise refuse(f"coupling {settings.coupling} holds inputs over a step",
                     "use coupling: continuous")
    if settings.step_control is not None:
        raise refuse("step_control does not cut its steps at events yet",
                     "use a fixed step")
    for other, b in zip(wiring.names, wiring.blocks):
        if b.self_stepping:
            raise DiagramError(f"block '{other}' is an FMU and block '{name}' is hybrid: the "
                               f"hybrid master does not run FMUs yet", file=diagram.file,
                               line=b.source_line)
        if b.has_update:
            problem = sample_period_problem(diagram, other, b)
            if problem is not None:
                raise DiagramError(problem, file=diagram.file, line=b.source_line)
            if b.state_size:
                raise DiagramError(f"block '{other}' ({b.type_name}) has update and a "
                                   f"continuous state; the master runs discrete blocks "
                                   f"without one", file=diagram.file, line=b.source_line)
    for loop in wiring.loops:
        if any(wiring.blocks[i].is_hybrid for i in loop.blocks):
            raise refuse(f"the algebraic {loop.description} contains a hybrid block",
                         "break the loop")
    names = ", ".join(f"'{n}'" for n, _ in hybrid[:3]) + (", ..." if len(hybrid) > 3 else "")
    if settings.solver == "monolithic":
        return ("monolithic", f"solver monolithic: scipy {settings.method} (solve_ivp) "
                              f"between the events and instants of hybrid block(s) {names}")
    return ("interpreted", f"hybrid block(s) {names}: only the interpreted engine runs events "
                           f"and discrete states yet")
