"""Writing what a run produced: results.csv, summary.json and the diagram's plots."""
from __future__ import annotations

from pathlib import Path

from cosim.core.diagram import Diagram
from cosim.output.plots import write_plots
from cosim.output.results import Results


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
