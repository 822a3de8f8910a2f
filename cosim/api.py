"""The Python API's two entry points that span layers: ``load`` and ``run``.

``cosim.load`` takes a path (or a mapping already parsed from YAML) and ``cosim.run`` a
Diagram or a path, so a script can write ``cosim.run("diagrams/figure2.yaml")``. Every
error either raises is a ``cosim`` error type (``CosimError`` and its subclasses); a
failure midway is a status in the results' summary, as on the command line.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from cosim.core.diagram import Diagram
from cosim.core.errors import DiagramError
from cosim.loading.loader import build_diagram, load_diagram
from cosim.loading.yamlsource import LineMap
from cosim.output.results import Results
from cosim.solvers.raw import Progress
from cosim.solvers.run import run as run_diagram


def load(source: str | Path | Mapping[str, Any],
         overrides: Mapping[str, Any] | None = None) -> Diagram:
    """A checked Diagram from a YAML file's path, or from a mapping with the same sections
    (``blocks``, ``connections``, ...); ``overrides`` as with ``--set``."""
    if isinstance(source, (str, Path)):
        return load_diagram(source, overrides)
    if isinstance(source, Mapping):
        return build_diagram(dict(source), LineMap("<mapping>", {}), Path("."), overrides)
    raise DiagramError(f"cosim.load expects the path of a YAML diagram or a mapping of its "
                       f"sections, got {type(source).__name__}")


def run(diagram: Diagram | str | Path, overrides: Mapping[str, Any] | None = None,
        progress: Progress | None = None) -> Results:
    """Run a Diagram, or the diagram file at a path (with ``overrides``, as ``--set``).

    The settings are checked at every call (also after changes made in code); a block
    raising midway, a divergence or Ctrl-C end the run with ``summary["status"]``
    ``failed``, ``diverged`` or ``interrupted`` and the results computed until then."""
    if isinstance(diagram, (str, Path)):
        diagram = load(diagram, overrides)
    elif not isinstance(diagram, Diagram):
        raise DiagramError(f"cosim.run expects a Diagram or the path of a YAML diagram, "
                           f"got {type(diagram).__name__}")
    elif overrides:
        raise DiagramError("cosim.run: overrides apply to a diagram file; for a Diagram, "
                           "change diagram.settings or its blocks before the run")
    return run_diagram(diagram, progress=progress)


def run_batch(diagram: Diagram | str | Path, cases: Sequence[Mapping[str, Any]],
              overrides: Mapping[str, Any] | None = None, *, metrics_only: bool = False,
              batch_size: int = 64, engine: str | None = None) -> list[Results]:
    """One Results per case, in order: ``cases`` a list of overrides as ``--set`` takes
    them (``[{"plant.m2": 1.2}, {"plant.m2": 0.8}]``), each run as ``cosim.run`` would
    (without the error estimate). Cases changing only tunable block parameters run
    together in one compiled loop, ``batch_size`` at a time (each its own status: a
    diverging case stops alone); elsewhere, or with ``engine="generated"``, one at a
    time. ``metrics_only``: summaries and metrics, no traces (for large ensembles)."""
    from cosim.loading.batch import run_batch as run_cases
    return run_cases(diagram, cases, overrides, metrics_only=metrics_only,
                     batch_size=batch_size, engine=engine)
