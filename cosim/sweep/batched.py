"""A sweep's cases N at a time (``cosim sweep --batch N``): each Dask task runs a batch of
cases together with ``cosim.run_batch`` (one compiled loop, metrics only) and gives one
row per case, the rows the case-by-case sweep (``runner.run_case``) writes.
"""
from __future__ import annotations

import time
from typing import Any, Mapping

from cosim.core.errors import CosimError
from cosim.sweep.table import SweepTable


def worker_name() -> str:
    """The Dask worker's address running this case ("" outside a worker)."""
    try:
        from distributed import get_worker
        return get_worker().address
    except (ImportError, ValueError):
        return ""


def run_batch_rows(diagram: str, overrides: Mapping[str, Any], indices: list[int],
                   values: list[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Load and run a batch of cases together (in a worker: ``cosim.run_batch``, metrics
    only); one row per case, each with its own status. A batch that raises gives every
    one of its cases a failed row with the message."""
    from cosim.loading.batch import run_batch

    started = time.perf_counter()
    try:
        results = run_batch(diagram, values, overrides, metrics_only=True,
                            batch_size=len(values))
    except Exception as error:  # every outcome is a row: the batch's cases fail with it
        message = str(error) if isinstance(error, CosimError) \
            else f"{type(error).__name__}: {error}"
        return [{"case": i, "status": "failed", "at_s": None, **v, "message": message,
                 "wall_s": None, "worker": worker_name()} for i, v in zip(indices, values)]
    wall = round((time.perf_counter() - started) / max(len(values), 1), 6)
    rows = []
    loaded = None
    for i, v, case in zip(indices, values, results):
        summary = case.summary
        row: dict[str, Any] = {"case": i, "status": summary["status"],
                               "at_s": summary.get("failed_at"),
                               "message": summary.get("message", ""), **v}
        if summary["status"] == "ok":
            for name, cells in summary["metrics"].items():
                row.update({f"{name}[{k}]": c for k, c in enumerate(cells or [])})
        else:
            loaded = loaded or _metric_sizes(diagram, overrides)
            for name, size in loaded.items():
                row.update({f"{name}[{k}]": None for k in range(size)})
        row["wall_s"] = wall          # the batch's wall time shared by its cases
        row["worker"] = worker_name()
        rows.append(row)
    return rows


def _metric_sizes(diagram: str, overrides: Mapping[str, Any]) -> dict[str, int]:
    """How many elements each metric of the diagram has (its signal's width)."""
    from cosim.core.diagram import resolve_output
    from cosim.loading.loader import load_diagram

    loaded = load_diagram(diagram, overrides)
    sizes = {}
    for name, spec in loaded.metrics.items():
        block, port, elements = resolve_output(loaded, spec["signal"])
        own = loaded.blocks[block]
        size = own.output_ports[own.output_index(port)].size
        sizes[name] = len(range(*elements.indices(size)))
    return sizes


def run_batches(client, diagram: str, fixed: dict, cases: list[dict], todo: list[int],
                 batch: int, table: SweepTable, progress: Any) -> None:
    """The cases ``todo`` in tasks of ``batch`` cases each (``run_batch_rows``), each row
    added to ``table`` and counted by ``progress`` (a ``runner.SweepProgress``)."""
    from distributed import as_completed

    chunks = [todo[k:k + batch] for k in range(0, len(todo), batch)]
    futures = {client.submit(run_batch_rows, diagram, fixed, chunk,
                             [cases[i] for i in chunk], pure=False): chunk
               for chunk in chunks}
    try:
        for future in as_completed(futures):
            for row in _rows_of(future, futures[future], cases):
                table.add(row)
                progress.update(row["status"])
    finally:
        client.cancel(list(futures))


def _rows_of(future, chunk: list[int], cases: list[dict]) -> list[dict[str, Any]]:
    """The batch's rows, or failed rows when the task itself was lost (worker died)."""
    try:
        return future.result()
    except Exception as error:
        return [{"case": i, "status": "failed", "at_s": None, **cases[i],
                 "message": f"task lost: {type(error).__name__}: {error}", "wall_s": None}
                for i in chunk]
