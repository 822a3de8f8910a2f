"""Running a diagram with the solver its settings name, and writing what a run produced."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .diagram import Diagram, resolve_output
from .loopgen import simulate_generated
from .master import Progress, RawRun, simulate
from .symbolic import TracingError
from .metrics import compute_metrics
from .monolithic import simulate_monolithic
from .plots import write_plots
from .results import Results, assemble


def run(diagram: Diagram, progress: Progress | None = None) -> Results:
    """Run ``diagram`` and return its results; a failure midway is a status, not a raise.

    ``results.summary["status"]`` is ``ok``, ``diverged`` or ``failed``; the results hold
    every communication point computed before it stopped.
    """
    wiring = diagram.check()
    settings = diagram.settings
    names = diagram.signal_names()
    recorded = _recorded(diagram, wiring, names)
    loop = settings.solver
    if settings.solver == "monolithic":
        raw = simulate_monolithic(diagram, wiring, progress)
    elif settings.compiled:
        from .compiled import simulate_compiled
        raw = simulate_compiled(diagram, wiring, recorded, progress)
        loop = "compiled"
    else:
        raw, loop = _cosimulate(diagram, wiring, recorded, progress)
    return _results(diagram, wiring, raw, names, recorded, loop)


def _cosimulate(diagram: Diagram, wiring, recorded, progress) -> tuple[RawRun, str]:
    """The generated loop where every block can be traced, else the interpreted one."""
    settings = diagram.settings
    if settings.loop == "generated" and settings.coupling == "jacobi":
        try:
            return simulate_generated(diagram, wiring, recorded, progress), "generated"
        except TracingError as error:
            reason = error.message
        return simulate(diagram, wiring, progress), f"interpreted ({reason})"
    return simulate(diagram, wiring, progress), "interpreted"


def _recorded(diagram: Diagram, wiring, names: list[str]) -> list[tuple[int, int, slice]]:
    index = {name: i for i, name in enumerate(wiring.names)}
    recorded = []
    for name in names:
        block, port, elements = resolve_output(diagram, name)
        recorded.append((index[block], wiring.blocks[index[block]].output_index(port), elements))
    return recorded


def _results(diagram: Diagram, wiring, raw: RawRun, names: list[str], recorded,
             loop: str) -> Results:
    if raw.signals is not None:
        results = Results(time=np.asarray(raw.time, dtype=float),
                          signals=dict(zip(names, raw.signals)))
    else:
        results = assemble(names, raw.time, wiring, raw.records, recorded)
    settings = diagram.settings
    summary = {
        "status": raw.status,
        "solver": settings.solver,
        "loop": loop,
        "t_end": float(raw.time[-1]) if len(raw.time) else settings.t_start,
        "steps": max(len(raw.time) - 1, 0),
        "step": settings.step,
        "wall_time_s": round(raw.wall_time_s, 6),
    }
    if raw.error is not None:
        summary["message"] = raw.message
        summary["block"] = getattr(raw.error, "block", None)
        summary["failed_at"] = getattr(raw.error, "time", None)
    summary["metrics"] = compute_metrics(diagram.metrics, results) if raw.time else {}
    results.summary = summary
    return results


def write_outputs(results: Results, diagram: Diagram, folder: str | Path) -> list[Path]:
    """Write results.csv, summary.json and the diagram's plots into ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    results.write_csv(folder / "results.csv")
    results.write_summary(folder / "summary.json")
    written = [folder / "results.csv", folder / "summary.json"]
    if len(results.time) > 1:
        written += write_plots(diagram.plots, results, folder)
    return written
