"""Running a sweep's cases on Dask (dask.distributed) and collecting them in one table.

    plan = SweepPlan(grid=[("vsc.phi", [0.1, 1, 10])])
    summary = run_sweep("diagrams/figure2.yaml", plan, "runs/sweep",
                        fixed={"simulation.t_end": 5})

Each case is ``cosim.load(diagram, fixed + case)`` then ``cosim.run`` inside a worker
process, so every worker builds its own blocks (an FMU block loads its own FMU instance).
By default a ``LocalCluster`` is started for the sweep (one single-threaded worker process
per core) and closed when the sweep ends, also on an error or Ctrl-C; ``scheduler=ADDRESS``
uses an existing cluster whose workers can import cosim and read the diagram's files at the
same paths. A case that raises, diverges or fails is a row with its status, never the end
of the sweep.
"""
from __future__ import annotations

import contextlib
import json
import logging
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Mapping

from cosim.core.errors import CosimError, SweepError
from cosim.output.folder import OutputFolder
from cosim.sweep.batched import run_batches, worker_name
from cosim.sweep.cases import SweepPlan, check_paths
from cosim.sweep.table import FIXED_COLUMNS, SweepTable, read_table

TABLE_NAME = "results.csv"
#: the only interface a local cluster listens on
LOCAL_HOST = "127.0.0.1"
LOG = logging.getLogger(__name__)
PLAN_NAME = "sweep.json"


@dataclass
class SweepSummary:
    """Counts of a finished (or resumed) sweep; ``table`` is the CSV path."""

    cases: int
    ok: int
    diverged: int
    failed: int
    kept: int            # rows already in the table from an earlier, interrupted run
    wall_s: float
    table: Path


def run_case(diagram: str, overrides: Mapping[str, Any], case: int,
             values: Mapping[str, Any]) -> dict[str, Any]:
    """Load and run one case (in a worker); every outcome is a row, nothing raises."""
    from cosim.loading.loader import load_diagram
    from cosim.solvers.run import run

    started = time.perf_counter()
    row: dict[str, Any] = {"case": case, "status": "failed", "at_s": None, "message": ""}
    row.update(values)
    try:
        loaded = load_diagram(diagram, {**overrides, **values})
        results = run(loaded)
    except CosimError as error:
        row["message"] = str(error)
    except Exception as error:  # a bug or a library error is this case's failure, not the sweep's
        row["message"] = f"{type(error).__name__}: {error}"
    else:
        summary = results.summary
        row["status"] = summary["status"]
        row["at_s"] = summary.get("failed_at")
        row["message"] = summary.get("message", "")
        row.update(_metric_cells(loaded, results, summary["status"] == "ok"))
    row["wall_s"] = round(time.perf_counter() - started, 6)
    row["worker"] = worker_name()
    return row


def _metric_cells(diagram, results, finished: bool) -> dict[str, float | None]:
    """``name[i]`` per element; empty (None) for a window without samples or an unfinished run."""
    import numpy as np

    cells: dict[str, float | None] = {}
    for name, spec in diagram.metrics.items():
        values = results.summary["metrics"].get(name) if finished else None
        if values is None:
            size = np.asarray(results[spec["signal"]]).reshape(len(results.time), -1).shape[1]
            values = [None] * size
        cells.update({f"{name}[{i}]": v for i, v in enumerate(values)})
    return cells


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None,
                timeout_s: float = 10.0, dashboard: bool = False) -> Iterator[Any]:
    """A dask.distributed Client on ``scheduler`` (given up after ``timeout_s``), or on a
    LocalCluster started (and always closed) here: ``workers`` processes (default: one per
    core), one thread each, every one of them listening on 127.0.0.1 only (the scheduler
    runs whatever it is sent: never reachable from another machine), and the dashboard
    (also on 127.0.0.1) only with ``dashboard``."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=f"{timeout_s}s")
        except (OSError, TimeoutError, ValueError, TypeError) as error:   # ValueError: not
            raise SweepError(f"--scheduler {scheduler}: cannot connect ({error})") \
                from None                                              # an address
        with client:
            yield client
        return
    count = workers or os.cpu_count() or 1
    if count < 1:
        raise SweepError(f"--workers must be >= 1, got {count}")
    with _workers_ignore_ctrl_c():
        # the scheduler's HTTP server (health, metrics; the dashboard only if asked) on a
        # free port of 127.0.0.1, not on 8787 of every interface
        cluster = LocalCluster(n_workers=count, threads_per_worker=1, processes=True,
                               host=LOCAL_HOST, silence_logs=logging.CRITICAL,
                               dashboard_address=f"{LOCAL_HOST}:0",
                               scheduler_kwargs={"dashboard": dashboard})
    with cluster, Client(cluster) as client:
        if dashboard:
            LOG.warning("the sweep's dashboard: %s (this machine only)",
                        client.dashboard_link)
        yield client


@contextlib.contextmanager
def _workers_ignore_ctrl_c() -> Iterator[None]:
    """Ignore SIGINT while worker processes start: they inherit it, so Ctrl-C (sent to the
    whole process group) stops only this process, which then closes the cluster in order."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def run_sweep(diagram: str | Path, plan: SweepPlan, out: str | Path,
              fixed: Mapping[str, Any] | None = None, *, resume: bool = False,
              force: bool = False, scheduler: str | None = None, workers: int | None = None,
              timeout_s: float = 10.0, progress: "SweepProgress | None" = None,
              dashboard: bool = False, batch: int | None = None) -> SweepSummary:
    """Run every case of ``plan`` (only the missing ones with ``resume``) into out/results.csv.

    ``batch``: each Dask task runs that many cases together (``run_batch_rows``: one
    compiled loop, metrics only) instead of one.

    Nothing is written before the arguments and ``out`` are checked and the cluster is up;
    then ``out`` is claimed (``cosim.output.folder``: locked against a concurrent run,
    refused if it holds files, unless ``resume`` this same sweep or ``force`` a new one
    over an earlier one)."""
    diagram = str(Path(diagram).resolve())
    fixed = dict(fixed or {})
    _check_arguments(diagram, plan, fixed)
    cases = plan.cases()
    out = Path(out)
    record = json.loads(json.dumps({"diagram": diagram, "set": fixed, "plan": plan.describe(),
                                    "cases": cases}, default=str))
    resuming = _check_folder(out, record, resume, force)
    claim = OutputFolder(out, force=force,
                         allow_existing=_resumed_files(out) if resuming else ())
    claim.check()
    done = {int(r["case"]) for r in read_table(out / TABLE_NAME)[1]} \
        if resuming and (out / TABLE_NAME).exists() else set()
    todo = [i for i in range(len(cases)) if i not in done]
    progress = progress or SweepProgress(len(cases))
    started = time.perf_counter()
    with contextlib.ExitStack() as stack:
        client = stack.enter_context(dask_client(scheduler, workers, timeout_s, dashboard)) \
            if todo else None
        stack.enter_context(claim)
        if force and not resuming:
            for name in (TABLE_NAME, PLAN_NAME):
                (out / name).unlink(missing_ok=True)
        claim.record([out / TABLE_NAME, out / PLAN_NAME])
        table = _open_table(out, record, FIXED_COLUMNS + plan.swept, resuming)
        progress.start(table.rows)
        try:
            if client is not None and batch:
                run_batches(client, diagram, fixed, cases, todo, batch, table, progress)
            elif client is not None:
                _run_cases(client, diagram, fixed, cases, todo, table, progress)
        finally:
            table.finish()
            progress.close()
    counts = {s: sum(r["status"] == s for r in table.rows) for s in ("ok", "diverged", "failed")}
    return SweepSummary(cases=len(cases), kept=len(cases) - len(todo),
                        wall_s=time.perf_counter() - started, table=table.path, **counts)


def _check_arguments(diagram: str, plan: SweepPlan, fixed: Mapping[str, Any]) -> None:
    """Bad arguments are errors before any cluster starts: the --set values must load, and
    so must each value of each --grid (with the others as --set leaves them) and each end
    of each --uniform and the mean and extreme draws of each --normal, validated as in the
    YAML."""
    from cosim.loading.loader import load_diagram

    both = sorted(set(plan.swept) & set(fixed))
    if both:
        raise SweepError(f"'{both[0]}' is both swept and --set")
    check_paths(diagram, plan.swept)
    load_diagram(diagram, fixed)
    for option, path, value in _values_to_check(plan):
        try:
            load_diagram(diagram, {**fixed, path: value})
        except CosimError as error:
            raise SweepError(f"{option} {path}={value!r}: {error}") from None


def _values_to_check(plan: SweepPlan) -> list[tuple[str, str, Any]]:
    """(option, path, value): every distinct grid value, the ends of a uniform range, the
    mean of a normal distribution and the smallest and largest of its draws. A parameter's
    valid values are a range (its minimum and maximum), so a uniform draw between valid
    ends, and a normal draw between its valid extremes, is valid: every case's values are
    checked with a few loads of the diagram, not one per case."""
    checks: list[tuple[str, str, Any]] = []
    for path, values in plan.grid:
        distinct: list[Any] = []
        for value in values:
            if value not in distinct:
                distinct.append(value)
        checks += [("--grid", path, v) for v in distinct]
    checks += [("--uniform", path, v) for path, lo, hi in plan.uniform for v in (lo, hi)]
    checks += [("--normal", path, mean) for path, mean, _ in plan.normal]
    draws = plan.draws() if plan.normal else []
    for path, _, _ in plan.normal:
        values = [draw[path] for draw in draws]
        checks += [("--normal", path, v) for v in sorted({min(values), max(values)})]
    return checks


def _check_folder(out: Path, record: dict, resume: bool, force: bool = False) -> bool:
    """Whether ``out`` holds this same sweep to resume; raises if it holds another one
    (unless ``force``: then it is replaced)."""
    plan_path = out / PLAN_NAME
    if resume and plan_path.exists():
        if json.loads(plan_path.read_text()) != record:
            raise SweepError(f"--resume: {out} holds a different sweep (other diagram, "
                             f"--set or cases); use another --out, or --force to replace it")
        return True
    if not resume and not force and (plan_path.exists() or (out / TABLE_NAME).exists()):
        raise SweepError(f"{out} already holds a sweep; add --resume to finish it, --force "
                         f"to replace it, or choose another --out")
    return False


def _resumed_files(out: Path) -> list[str]:
    """The files a resumed sweep finds in its folder: its table, plan and plots."""
    return [TABLE_NAME, PLAN_NAME] + [p.name for p in out.glob("sweep_*.png")]


def _open_table(out: Path, record: dict, columns: list[str], resuming: bool) -> SweepTable:
    if resuming:
        return SweepTable.resume(out / TABLE_NAME, columns)
    out.mkdir(parents=True, exist_ok=True)
    (out / PLAN_NAME).write_text(json.dumps(record, indent=1) + "\n")
    return SweepTable(out / TABLE_NAME, columns)


def _run_cases(client, diagram: str, fixed: dict, cases: list[dict], todo: list[int],
               table: SweepTable, progress: "SweepProgress") -> None:
    from distributed import as_completed

    futures = {client.submit(run_case, diagram, fixed, i, cases[i], pure=False): i
               for i in todo}
    try:
        for future in as_completed(futures):
            row = _row_of(future, futures[future], cases)
            table.add(row)
            progress.update(row["status"])
    finally:
        client.cancel(list(futures))


def _row_of(future, case: int, cases: list[dict]) -> dict[str, Any]:
    """The case's row, or a failed row when the task itself was lost (worker died)."""
    try:
        return future.result()
    except Exception as error:
        return {"case": case, "status": "failed", "at_s": None, **cases[case],
                "message": f"task lost: {type(error).__name__}: {error}", "wall_s": None}


class SweepProgress:
    """A one-line progress bar on stderr: cases done, failed, diverged, remaining."""

    def __init__(self, total: int, stream=None, width: int = 30, every_s: float = 0.2):
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.every_s = every_s
        self.counts = {"ok": 0, "diverged": 0, "failed": 0}
        self.started = time.perf_counter()
        self.drawn = -1.0

    def start(self, rows: list[dict[str, str]]) -> None:
        for row in rows:
            self.counts[row["status"]] = self.counts.get(row["status"], 0) + 1
        self.started = time.perf_counter()
        self.drawn = self.started
        self._draw(self.started)

    def update(self, status: str) -> None:
        self.counts[status] = self.counts.get(status, 0) + 1
        now = time.perf_counter()
        if now - self.drawn >= self.every_s or self.done == self.total:
            self.drawn = now
            self._draw(now)

    @property
    def done(self) -> int:
        return sum(self.counts.values())

    def _draw(self, now: float) -> None:
        filled = int(round(self.width * self.done / max(self.total, 1)))
        bar = "#" * filled + "-" * (self.width - filled)
        c = self.counts
        self.stream.write(f"\rsweep [{bar}] {self.done}/{self.total} done, {c['failed']} failed, "
                          f"{c['diverged']} diverged, {self.total - self.done} remaining, "
                          f"{now - self.started:.1f} s")
        self.stream.flush()

    def close(self) -> None:
        if self.drawn >= 0:
            self.stream.write("\n")
            self.stream.flush()
