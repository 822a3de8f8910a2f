"""Ensembles in C: many cases of one diagram structure advanced together in one loop.

The diagram is compiled once (``cosim.solvers.compiled``: the same model, the same
functions, the same flags), with a second loop beside the single run's: at each
communication step it goes over the cases of the batch, each with its own parameter
vector (the tunable parameters, then the values derived from them), its own state and its
own status. A case whose state leaves the divergence bound (or becomes NaN) stops there
alone; the others go on. Each case does exactly the single run's operations in the same
order, so its numbers are the single run's bit for bit.

Only the columns asked for are recorded (``columns``: all the recorded signals' elements
for full results, or just those the metrics read), so a large ensemble keeps a few
signals per case rather than every output.
"""
from __future__ import annotations

import ctypes
import time as clock
from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np

from cosim.codegen.group_model import GroupModel, group_model
from cosim.codegen.symbolic import (
    NotFolded,
    Symbol,
    constant,
    float_function,
    substitute,
    symbols_in,
)
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import ExportError
from cosim.solvers.batch_loop_source import BATCH_COMMON, BATCH_LOOP, memo_loop_source
from cosim.solvers.compiled import (
    LOOP_SOURCE,
    build_library,
    parameter_vector,
    signals_held,
    step_from_outputs_source,
    with_derived_parameters,
    without_parameter_values,
)

#: the metric operations the batch loop accumulates, in its codes' order
METRIC_OPS = ("max_abs", "rms", "mean", "mean_abs", "max", "min", "final")


class BatchOut(ctypes.Structure):
    """``batch_out_t``: what the batch loop records and accumulates."""

    _fields_ = [("n_steps", ctypes.c_long), ("n_columns", ctypes.c_long),
                ("n_elements", ctypes.c_long), ("columns", ctypes.c_void_p),
                ("records", ctypes.c_void_p), ("windows", ctypes.c_void_p),
                ("element_column", ctypes.c_void_p), ("element_metric", ctypes.c_void_p),
                ("element_op", ctypes.c_void_p), ("acc", ctypes.c_void_p),
                ("count", ctypes.c_void_p)]


@dataclass
class BatchModel:
    """A diagram compiled for batches: its model (parameters with their derived slots),
    the library's batch loop, and where each block's tunable parameters go in ``p``."""

    model: GroupModel
    base: np.ndarray                         # the base diagram's parameter vector
    library: ctypes.CDLL
    slots: dict[tuple[str, str], list[tuple[int, int | None]]]   # (block, param) -> slots
    n_base: int                              # slots before the derived ones
    reads: list[set[int]]                    # the slots each derived one is computed from
    derive: list                             # each derived slot's float_function of p

    def vector(self, tunable: Mapping[str, Mapping[str, object]]) -> np.ndarray:
        """The parameter vector of a case whose blocks' tunable parameters are
        ``tunable[block][param]`` (the others as in the base diagram); the derived slots
        computed by the same folding as a single run's (the same numbers)."""
        p = self.base.copy()
        changed = set()
        for block, values in tunable.items():
            for name, value in values.items():
                for k, e in self.slots.get((block, name), ()):
                    p[k] = float(value[e] if e is not None else value)
                    changed.add(k)
        derived = [k for k in range(self.n_base, len(self.model.params))
                   if self.reads[k - self.n_base] & changed]    # the others: as the base's
        if derived:
            try:                  # on floats: substitute's folding without its expressions
                for k in derived:
                    p[k] = self.derive[k - self.n_base](p)
            except NotFolded:     # substitute's own answer (its error) for what won't fold
                read = set().union(*(self.reads[k - self.n_base] for k in derived))
                mapping = {Symbol("p", (k,)): constant(float(p[k]))
                           for k in read if k < self.n_base}
                for k in derived:
                    p[k] = float(substitute(self.model.params[k].derived, mapping).value)
        return p

    def initial_state(self, p: np.ndarray) -> np.ndarray:
        """A case's initial state from its parameter vector."""
        x = np.zeros(max(len(self.model.states), 1))
        pointer = ctypes.POINTER(ctypes.c_double)
        self.library.cosim_initial_state(p.ctypes.data_as(pointer), x.ctypes.data_as(pointer))
        return x


def batch_model(diagram: Diagram, wiring: Wiring) -> BatchModel:
    """Compile (or find in the cache) the diagram's model with its batch loop; raises
    ExportError if a block cannot be generated."""
    settings = diagram.settings
    step = 1.0 if settings.coupling == "continuous" else settings.step
    try:
        model = group_model(wiring, range(len(wiring.blocks)), step, settings.substeps)
    except ExportError as error:
        raise ExportError(error.message.replace("cannot export", "cannot run compiled", 1)
                          + " (use engine: generated)") from None
    n_base = len(model.params)
    model = with_derived_parameters(replace(model, coupling=settings.coupling))
    batch_loop = BATCH_COMMON + (memo_loop_source(model) if model.coupling == "continuous"
                                 else BATCH_LOOP)
    loop = LOOP_SOURCE.replace("STEP_FROM_OUTPUTS", step_from_outputs_source(model)) + batch_loop
    library = ctypes.CDLL(str(build_library(without_parameter_values(model), loop)))
    slots: dict[tuple[str, str], list[tuple[int, int | None]]] = {}
    for k, slot in enumerate(model.params[:n_base]):
        slots.setdefault((slot.block, slot.param), []).append((k, slot.index))
    pointer, longs = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_long)
    run = library.cosim_run_batch
    run.restype = ctypes.c_long
    run.argtypes = [pointer, ctypes.c_long, ctypes.c_long, ctypes.c_double, ctypes.c_double,
                    ctypes.c_long, ctypes.c_double, pointer, pointer, ctypes.POINTER(BatchOut),
                    ctypes.POINTER(ctypes.c_int), longs]
    reads = [{symbol.index[0] for symbol in symbols_in([slot.derived]) if symbol.kind == "p"}
             for slot in model.params[n_base:]]
    derive = [_derived_function(slot.derived, n_base) for slot in model.params[n_base:]]
    return BatchModel(model, parameter_vector(model), library, slots, n_base, reads, derive)


def _derived_function(derived, n_base: int):
    """A derived slot's value from the parameter vector (``float_function``), or one
    raising NotFolded (then ``substitute`` answers) where its equation reads other symbols
    than the base slots (``substitute`` is given only those)."""
    read = symbols_in([derived])
    try:
        if any(s.kind != "p" or s.index[0] >= n_base for s in read):
            raise NotFolded("not a function of the base slots")
        return float_function(derived)
    except NotFolded:
        def not_folded(p):
            raise NotFolded("not a function of the parameter slots")
        return not_folded


@dataclass
class BatchRun:
    """What the batch loop hands back for one case: its records (steps x columns, up to
    ``last``), its metrics' accumulators and sample counts (one per metric element), its
    end state, the state before its last step, and which state element left the bound
    (-1: none)."""

    records: np.ndarray
    acc: np.ndarray
    count: np.ndarray
    last: int
    bad_state: int
    x: np.ndarray
    x_before: np.ndarray
    wall_time_s: float


@dataclass
class MetricElements:
    """The metric elements the loop accumulates: each one's output column, metric (its
    row of ``windows``) and operation (METRIC_OPS); ``windows[m, k]``: step k is a
    recorded row inside metric m's window."""

    columns: list[int]
    metrics: list[int]
    ops: list[int]
    windows: np.ndarray


def run_batch_loop(compiled: BatchModel, diagram: Diagram, vectors: Sequence[np.ndarray],
                   columns: Sequence[int], metrics: MetricElements | None = None
                   ) -> tuple[list[BatchRun], list[BaseException]]:
    """Advance every case (one parameter vector each) over the whole run in one C loop,
    recording the model outputs ``columns`` at every step and accumulating ``metrics``;
    returns each case's ``BatchRun`` and a Ctrl-C or SIGTERM that came while C ran (the
    loop finishes)."""
    settings = diagram.settings
    n_cases, n_steps = len(vectors), settings.steps
    P = np.ascontiguousarray(np.stack(vectors))
    X = np.ascontiguousarray(np.stack([compiled.initial_state(p) for p in vectors]))
    X_before = np.zeros_like(X)
    records = np.zeros((n_cases, n_steps + 1, len(columns)) if columns else (1, 1, 1))
    cols = np.asarray(list(columns) or [0], dtype=np.int_)
    metrics = metrics or MetricElements([], [], [], np.zeros((1, n_steps + 1), np.int8))
    n_elements = len(metrics.columns)
    element = [np.asarray(v or [0], dtype=np.int_)
               for v in (metrics.columns, metrics.metrics, metrics.ops)]
    windows = np.ascontiguousarray(metrics.windows, dtype=np.int8)
    acc = np.zeros((n_cases, max(n_elements, 1)))
    count = np.zeros((n_cases, max(n_elements, 1)), dtype=np.int_)
    out = BatchOut(n_steps, len(columns), n_elements, cols.ctypes.data, records.ctypes.data,
                   windows.ctypes.data, element[0].ctypes.data, element[1].ctypes.data,
                   element[2].ctypes.data, acc.ctypes.data, count.ctypes.data)
    bad = np.full(n_cases, -1, dtype=np.intc)
    last = np.full(n_cases, -1, dtype=np.int_)
    pointer, longs = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_long)
    started = clock.perf_counter()
    with signals_held() as interrupt:
        compiled.library.cosim_run_batch(
            P.ctypes.data_as(pointer), P.shape[1], n_cases, settings.t_start, settings.step,
            n_steps, settings.divergence_bound, X.ctypes.data_as(pointer),
            X_before.ctypes.data_as(pointer), ctypes.byref(out),
            bad.ctypes.data_as(ctypes.POINTER(ctypes.c_int)), last.ctypes.data_as(longs))
    wall = (clock.perf_counter() - started) / max(n_cases, 1)
    runs = [BatchRun(records[c] if columns else records[0, :0], acc[c, :n_elements],
                     count[c, :n_elements], int(last[c]), int(bad[c]), X[c], X_before[c],
                     wall) for c in range(n_cases)]
    return runs, interrupt
