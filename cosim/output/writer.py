"""Writing what a run produced: results.csv, summary.json and, when asked, the diagram's
plots.

Each file is written to a temporary name in the folder and then renamed, so an
interrupted or concurrent writer never leaves half a file (``cosim.output.folder``).
matplotlib is imported only when plots are written."""
from __future__ import annotations

from pathlib import Path

from cosim.core.diagram import Diagram
from cosim.output.csv_metadata import metadata_path, write_metadata
from cosim.output.folder import check_writable_folder, write_atomic
from cosim.output.results import Results

#: significant digits of results.csv written by ``cosim run`` (``--precision``): enough for
#: plots and comparisons at 1e-6 relative, half the size of 12; 17 writes it exactly
RUN_PRECISION = 6


def write_outputs(results: Results, diagram: Diagram, folder: str | Path, plots: bool = True,
                  precision: int = RUN_PRECISION) -> list[Path]:
    """Write results.csv (values with ``precision`` significant digits; 17 exact), its
    units in results.csv-metadata.json (``cosim.output.csv_metadata``), summary.json and, if ``plots``, the diagram's plots into ``folder``; return the paths
    written. The summary is written last: a folder with a summary.json is complete."""
    folder = Path(folder)
    check_writable_folder(folder, "write_outputs:")     # OutputError, not an OSError
    folder.mkdir(parents=True, exist_ok=True)
    results.summary["csv_precision"] = precision
    written = [write_atomic(folder / "results.csv",
                            lambda path: results.write_csv(path, precision))]
    names, _ = results.columns()
    written.append(write_atomic(metadata_path(folder / "results.csv"),
                                lambda path: write_metadata(path, "results.csv", names,
                                                            results.units)))
    if "events" in results.summary:                 # a hybrid run: its events, even none
        written.append(write_atomic(folder / "events.csv", results.write_events))
    if plots and diagram.plots and len(results.time) > 1:
        from cosim.output.plots import write_plots      # matplotlib: only now
        written += write_plots(diagram.plots, results, folder)
    written.append(write_atomic(folder / "summary.json", results.write_summary))
    return written
