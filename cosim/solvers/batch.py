"""A batch of cases of one diagram structure run together: one Results per case.

``run_compiled_batch`` takes a checked diagram (the batch's structure and settings) and,
per case, the tunable parameters of the blocks that case changes; it runs them all in the
compiled batch loop (``cosim.solvers.compiled_batch``) and gives each case the Results a
single run of it gives (the same signals, status, failure and metrics; no error estimate:
a batch does not run the coarser runs the estimate needs). With ``metrics_only`` only the
signals the diagram's metrics read are recorded, the metrics computed per case, and the
traces dropped: what a large ensemble keeps.
"""
from __future__ import annotations

import math
from typing import Callable, Mapping, Sequence

import numpy as np

from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import DivergenceError
from cosim.output.metrics import compute_metrics, metric_windows
from cosim.output.results import Results
from cosim.solvers.compiled import state_per_block
from cosim.solvers.compiled_batch import (
    METRIC_OPS,
    BatchModel,
    BatchRun,
    MetricElements,
    batch_model,
    run_batch_loop,
)
from cosim.solvers.continuous import locate_step_failure
from cosim.solvers.raw import RawRun, divergence_message, recorded_steps
from cosim.solvers.run import EngineChoice, recorded_outputs, results_of_run

#: the summary's error_estimate entry of a case run in a batch
NOT_ESTIMATED = {"reliable": False, "max_abs_error": None,
                 "why": "not estimated in a batch run (run the case alone for it)"}

#: per case: {block name: {tunable parameter: value}} for the blocks it changes
CaseParameters = Mapping[str, Mapping[str, object]]


def metric_signals(diagram: Diagram) -> list[str]:
    """The signals the diagram's metrics read, each once, in the metrics' order."""
    names: list[str] = []
    for spec in diagram.metrics.values():
        if spec["signal"] not in names:
            names.append(spec["signal"])
    return names


def run_compiled_batch(diagram: Diagram, wiring: Wiring, cases: Sequence[CaseParameters],
                       metrics_only: bool = False,
                       case_diagram: Callable[[int], Diagram] | None = None,
                       compiled: BatchModel | None = None) -> list[Results]:
    """Run ``cases`` (each the tunable parameters it changes) in one compiled loop.

    ``metrics_only``: no signal recorded; the metrics accumulated in the loop over the
    rows a single run records (``compiled_batch.BATCH_COMMON``: numpy's order, so the
    same numbers as ``cosim.output.metrics``). ``case_diagram(c)`` builds case c's own
    diagram, used only to name the block that failed when a case's step gives NaN.
    Raises ExportError if a block cannot be generated, KeyboardInterrupt if Ctrl-C came
    while the loop ran."""
    compiled = compiled or batch_model(diagram, wiring)
    settings = diagram.settings
    grid = recorded_steps(settings.steps, settings.steps, settings.record_every)
    time = settings.t_start + settings.step * grid
    windows = metric_windows(diagram.metrics, time)
    outputs = {slot.name: k for k, slot in enumerate(compiled.model.outputs)}
    elements = _metric_elements(diagram, wiring, outputs, grid, windows) \
        if metrics_only else None
    names = elements[2] if elements else diagram.signal_names()
    recorded = recorded_outputs(diagram, wiring, names)
    columns, widths = _columns(wiring, recorded, outputs)
    vectors = [compiled.vector(case) for case in cases]
    runs, interrupt = run_batch_loop(compiled, diagram, vectors, columns,
                                     elements[0] if elements else None)
    if interrupt:
        raise interrupt[0]
    choice = EngineChoice("compiled", f"a batch of {len(cases)} cases in one compiled loop")
    template: Results | None = None       # the first case that reached t_end
    results = []
    for c, run in enumerate(runs):
        metrics = _accumulated(diagram, elements[1], run, names, widths, grid)  \
            if elements else None
        if template is not None and run.bad_state < 0 and run.last == settings.steps:
            case = _like(template, run, grid, time, widths, names, windows, diagram,
                         metrics)
        else:
            raw = _raw_run(diagram, compiled, run, widths,
                           (lambda c=c: case_diagram(c)) if case_diagram else None)
            case = results_of_run(diagram, wiring, raw, names, recorded, choice,
                            metrics=not metrics_only)
            if metrics_only:
                case.summary["metrics"] = metrics if raw.time else {}
                case.time, case.signals = np.empty(0), {}
            case.summary["error_estimate"] = dict(NOT_ESTIMATED)
            if template is None and raw.status == "ok" and run.last == settings.steps:
                template = case
        results.append(case)
    return results


def _columns(wiring: Wiring, recorded, outputs: dict[str, int]) -> tuple[list[int], list[int]]:
    """The model output columns of the recorded signals, and each signal's width."""
    columns, widths = [], []
    for b, p, elements in recorded:
        block = wiring.blocks[b]
        port = block.output_ports[p]
        indices = range(*elements.indices(port.size))
        columns += [outputs[f"{block.name}.{port.name}[{e}]"] for e in indices]
        widths.append(len(indices))
    return columns, widths


def _metric_elements(diagram: Diagram, wiring: Wiring, outputs: dict[str, int],
                     grid: np.ndarray, windows: dict[str, np.ndarray]
                     ) -> tuple[MetricElements, dict[str, tuple[int, int]], list[str]]:
    """What the loop accumulates for the diagram's metrics (one element per signal
    element), each metric's elements (start, stop) among them, and the signals to record
    instead: a sum over a signal of one element is numpy's pairwise sum (over a column
    of several, a sum in time order, as the loop does), so those metrics are computed
    from their recorded column by ``cosim.output.metrics`` itself."""
    names = list(diagram.metrics)
    mask = np.zeros((max(len(names), 1), diagram.settings.steps + 1), dtype=np.int8)
    columns, owners, ops, spans, kept = [], [], [], {}, []
    for m, name in enumerate(names):
        spec = diagram.metrics[name]
        mine, _ = _columns(wiring, recorded_outputs(diagram, wiring, [spec["signal"]]), outputs)
        if len(mine) == 1 and spec["op"] in ("rms", "mean", "mean_abs"):
            if spec["signal"] not in kept:
                kept.append(spec["signal"])
            continue
        spans[name] = (len(columns), len(columns) + len(mine))
        columns += mine
        owners += [m] * len(mine)
        ops += [METRIC_OPS.index(spec["op"])] * len(mine)
        mask[m, grid] = windows[name]
    return MetricElements(columns, owners, ops, mask), spans, kept


def _accumulated(diagram: Diagram, spans: dict[str, tuple[int, int]], run: BatchRun,
                 names: list[str], widths: list[int], grid: np.ndarray
                 ) -> dict[str, list[float] | None]:
    """A case's metrics, in the diagram's order: from the loop's accumulators (None where
    no sample lies in the window; a mean the sum over the count, an rms its square root:
    numpy's operations), or by ``compute_metrics`` on the recorded ``names``."""
    values: dict[str, list[float] | None] = {}
    if names:
        settings = diagram.settings
        steps = grid if run.last == settings.steps and len(run.records) == len(grid) \
            else recorded_steps(run.last, settings.steps, settings.record_every)
        rows = run.records[steps] if len(steps) != len(run.records) else run.records
        edges = np.cumsum([0] + widths)
        recorded = Results(time=settings.t_start + settings.step * steps,
                           signals={n: rows[:, edges[i]:edges[i + 1]]
                                    for i, n in enumerate(names)})
        values = compute_metrics({k: v for k, v in diagram.metrics.items()
                                  if k not in spans}, recorded)
    for name, (start, stop) in spans.items():
        count = int(run.count[start]) if stop > start else 0
        if count == 0:
            values[name] = None
            continue
        op = diagram.metrics[name]["op"]
        acc = [float(v) for v in run.acc[start:stop]]
        if op in ("mean", "mean_abs"):
            acc = [v / count for v in acc]
        elif op == "rms":
            acc = [math.sqrt(v / count) for v in acc]
        values[name] = acc
    return {name: values[name] for name in diagram.metrics}


def _like(template: Results, run: BatchRun, grid: np.ndarray, time: np.ndarray,
          widths: list[int], names: list[str], windows: dict[str, np.ndarray],
          diagram: Diagram, metrics: dict | None) -> Results:
    """The Results of a case that reached t_end like ``template`` did: its summary but for
    its own metrics and wall time (the same functions on the same grid as ``_results``,
    or the loop's ``metrics``)."""
    if metrics is not None:
        case = Results(time=np.empty(0), signals={})
    else:
        rows = run.records if len(grid) == len(run.records) else run.records[grid]
        edges = np.cumsum([0] + widths)
        case = Results(time=time, signals={name: rows[:, edges[i]:edges[i + 1]]
                                           for i, name in enumerate(names)})
        metrics = compute_metrics(diagram.metrics, case, windows)
    case.units = template.units
    case.summary = {**template.summary, "wall_time_s": round(run.wall_time_s, 6),
                    "error_estimate": dict(NOT_ESTIMATED), "metrics": metrics}
    return case


def _raw_run(diagram: Diagram, compiled: BatchModel, run: BatchRun, widths: list[int],
             case_diagram: Callable[[], Diagram] | None) -> RawRun:
    """One case's RawRun, as ``simulate_compiled`` makes it from the single loop."""
    settings = diagram.settings
    steps = recorded_steps(run.last, settings.steps, settings.record_every)
    raw = RawRun(time=list(settings.t_start + settings.step * steps), records=[],
                 wall_time_s=run.wall_time_s, signals=[])
    if widths:
        rows = run.records[steps]
        edges = np.cumsum([0] + widths)
        raw.signals = [rows[:, edges[i]:edges[i + 1]] for i in range(len(widths))]
    if run.bad_state >= 0:
        t = settings.t_start + run.last * settings.step
        failure = None
        if case_diagram is not None:
            own = case_diagram()
            own_wiring = own.check()
            failure = locate_step_failure(own, own_wiring,
                                          state_per_block(run.x_before, compiled.model,
                                                     own_wiring), run.last)
        if failure is not None:
            raw.status, raw.error = "failed", failure
        else:
            raw.status = "diverged"
            raw.error = DivergenceError(divergence_message(list(run.x),
                                                           settings.divergence_bound),
                                        block=compiled.model.states[run.bad_state].block,
                                        time=t + settings.step)
    raw.message = str(raw.error) if raw.error is not None else ""
    return raw
