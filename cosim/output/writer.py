"""Writing what a run produced: results.csv, summary.json and the diagram's plots.

Each file is written to a temporary name in the folder and then renamed, so an
interrupted or concurrent writer never leaves half a file (``cosim.output.folder``)."""
from __future__ import annotations

from pathlib import Path

from cosim.core.diagram import Diagram
from cosim.output.folder import check_writable_folder, write_atomic
from cosim.output.plots import write_plots
from cosim.output.results import Results


def write_outputs(results: Results, diagram: Diagram, folder: str | Path) -> list[Path]:
    """Write results.csv, summary.json and the diagram's plots into ``folder``; return the
    paths written. The summary is written last: a folder with a summary.json is complete."""
    folder = Path(folder)
    check_writable_folder(folder, "write_outputs:")     # OutputError, not an OSError
    folder.mkdir(parents=True, exist_ok=True)
    written = [write_atomic(folder / "results.csv", results.write_csv)]
    if "events" in results.summary:                 # a hybrid run: its events, even none
        written.append(write_atomic(folder / "events.csv", results.write_events))
    if len(results.time) > 1:
        written += write_plots(diagram.plots, results, folder)
    written.append(write_atomic(folder / "summary.json", results.write_summary))
    return written
