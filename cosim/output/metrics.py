"""Summary metrics of a run, as a diagram's ``metrics:`` section asks for them.

    metrics:
      max_abs_error_after_5s: {signal: reference.qbar, op: max_abs, from: 5}
      rms_error:              {signal: reference.qbar, op: rms}
      final_p_hat:            {signal: estimator.p_hat, op: final}

Each metric is a list with one value per element of the signal, over the samples with
``from`` <= t <= ``to`` (default: the whole run).
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np

from cosim.core.errors import DiagramError

OPERATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "max_abs": lambda v: np.max(np.abs(v), axis=0),
    "rms": lambda v: np.sqrt(np.mean(v * v, axis=0)),
    "mean": lambda v: np.mean(v, axis=0),
    "mean_abs": lambda v: np.mean(np.abs(v), axis=0),
    "max": lambda v: np.max(v, axis=0),
    "min": lambda v: np.min(v, axis=0),
    "final": lambda v: v[-1],
}


def check_metrics(entries: Any, diagram) -> dict[str, dict[str, Any]]:
    """Validate the ``metrics`` section against the diagram's outputs."""
    from cosim.core.diagram import resolve_output

    if not isinstance(entries, dict):
        raise DiagramError("metrics: expected a mapping of metric names to {signal, op}")
    checked = {}
    for name, spec in entries.items():
        if not isinstance(spec, dict) or "signal" not in spec or "op" not in spec:
            raise DiagramError(f"metrics: '{name}' needs a 'signal' and an 'op'")
        unknown = set(spec) - {"signal", "op", "from", "to"}
        if unknown:
            raise DiagramError(f"metrics: '{name}' has unknown key(s) {', '.join(sorted(unknown))}")
        if spec["op"] not in OPERATIONS:
            raise DiagramError(f"metrics: '{name}': op must be one of "
                               f"{', '.join(OPERATIONS)}, got {spec['op']!r}")
        try:
            resolve_output(diagram, spec["signal"])
        except DiagramError as error:
            raise DiagramError(f"metrics: '{name}': {error.message}") from None
        checked[name] = {"signal": spec["signal"], "op": spec["op"],
                         "from": float(spec.get("from", -np.inf)),
                         "to": float(spec.get("to", np.inf))}
    return checked


def metric_windows(metrics: dict[str, dict[str, Any]], time: np.ndarray) -> dict[str, np.ndarray]:
    """Each metric's samples on the grid ``time`` (s): a mask with ``from`` <= t <= ``to``."""
    return {name: (time >= spec["from"] - 1e-12) & (time <= spec["to"] + 1e-12)
            for name, spec in metrics.items()}


def compute_metrics(metrics: dict[str, dict[str, Any]], results,
                    windows: dict[str, np.ndarray] | None = None) -> dict[str, list[float] | None]:
    """Evaluate each metric on ``results``; None where no sample lies in the window.
    ``windows``: ``metric_windows`` of ``results.time``, when the caller has them (a batch
    of runs on one grid)."""
    windows = windows if windows is not None else metric_windows(metrics, results.time)
    values: dict[str, list[float] | None] = {}
    for name, spec in metrics.items():
        window = windows[name]
        samples = np.asarray(results[spec["signal"]])[window]
        if samples.ndim == 1:
            samples = samples[:, None]
        values[name] = None if len(samples) == 0 else \
            [float(v) for v in OPERATIONS[spec["op"]](samples)]
    return values
