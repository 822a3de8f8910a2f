"""How far a run is from the exact solution of its diagram: an estimate by step halving.

The run is repeated at h/2 (same coupling, same engine, same blocks). On the run's own grid,
with d = max |y_h - y_h/2| per recorded signal, a scheme of order p has
y_h - y = e and y_h/2 - y = e / 2^p, so the run's error is e = d 2^p / (2^p - 1).

Why halving and not a coarser run (Richardson from 2h and 4h, cheaper): the factor
2^p / (2^p - 1) is 1.07 for p = 4 and 2 for p = 1, so the estimate hardly depends on the
order actually reached. That matters here: a kink in the equations (sat, clip), a held
input or an extrapolated FMU lowers the order, and at 2h or 4h the paper's start-up
transient is outside RK4's asymptotic range (measured on figure2: observed orders of 1 to
3 between 1, 2 and 4 ms), where a coarse-run estimate is off by 5x or more. The price is
the h/2 run: twice the run's own work. ``simulation.error_estimate: none`` skips it.

The order used is the one the scheme should reach (``expected_order``); if the true order
is lower the estimate is low by at most a factor 2 (p = 1 assumed 4). It is flagged
unreliable where the h/2 run ends earlier than the run (a failure or divergence that the
step decides), or where the difference is a tenth of the signal's size or more (no
convergent regime then), and is missing where the h/2 run cannot be made (an FMU whose
fixed internal step h/2 does not fit). The monolithic solver has no such estimate: its
error is set by rtol and atol.
"""
from __future__ import annotations

import copy
import time as clock
from dataclasses import replace
from typing import Callable

import numpy as np

from cosim.core.block_options import DEFAULT_EXTRAPOLATION
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import CosimError
from cosim.output.results import Results

#: a difference this large against the signal's size means no convergent regime
UNRELIABLE_FRACTION = 0.1

#: (diagram) -> Results of a run with the diagram's settings, without an estimate
Runner = Callable[[Diagram], Results]


def expected_order(diagram: Diagram, wiring: Wiring) -> int:
    """The order in h the coupling and method should give for this diagram: RK4 over the
    continuous system 4, a co-simulation FMU with extrapolation of order q min(q + 1, 2)
    (measured in tests/system/test_convergence_orders.py), held inputs (Jacobi,
    Gauss-Seidel) 1."""
    if diagram.settings.coupling != "continuous":
        return 1
    orders = [4]
    for name, block in zip(wiring.names, wiring.blocks):
        if block.self_stepping and not block.joins_continuous_system:   # a CS FMU
            q = diagram.options_of(name).extrapolation
            # the FMU holds the one input it is given over its step: order 2 at most
            orders.append(min((DEFAULT_EXTRAPOLATION if q is None else q) + 1, 2))
    return min(orders)


def estimate_error(diagram: Diagram, wiring: Wiring, results: Results,
                   run_again: Runner) -> dict:
    """The error estimate of ``results`` (the run at h) for the summary: per recorded
    signal the estimated largest error over the run, and the largest of them."""
    settings = diagram.settings
    order = expected_order(diagram, wiring)
    finer = copy.copy(diagram)
    if settings.step_control is None:
        factor = 2.0 ** order / (2.0 ** order - 1.0)
        method = (f"step halving: the run repeated at h/2, error = {factor:.3g} "
                  f"max|y_h - y_h/2| (order {order})")
        finer.settings = replace(settings, step=settings.step / 2.0,     # recorded on the
                                 record_every=2 * settings.record_every)  # run's own grid
        stride = 1
    else:
        # a local error tolerance tol gives a global error ~ tol^(p/(p+1)): a tenth of it
        # divides the error by 10^(p/(p+1))
        ratio = 10.0 ** (-order / (order + 1.0))
        factor = 1.0 / (1.0 - ratio)
        tolerance = settings.step_control.tolerance
        method = (f"tolerance tenth: the run repeated at step_control tolerance "
                  f"{tolerance / 10:g}, error = {factor:.3g} max|y - y_tight| (order {order})")
        finer.settings = replace(settings, step_control=replace(settings.step_control,
                                                                tolerance=tolerance / 10))
        stride = 1
    entry: dict = {"method": method, "coupling": settings.coupling, "order": order}
    started = clock.perf_counter()
    try:
        finer.check()
        half = run_again(finer)
    except CosimError as error:
        entry.update(reliable=False, max_abs_error=None,
                     why=f"the run at h/2 cannot be made: {error.message}")
        return entry
    entry["wall_time_s"] = round(clock.perf_counter() - started, 6)
    if "events" in results.summary:      # a hybrid run: rows at events are not on the grid
        own_rows, finer_rows = _common_rows(results.time, half.time)
        n = len(own_rows)
        on_grid = [t for t in results.time
                   if settings.t_start + round((t - settings.t_start) / settings.step)
                   * settings.step == t]
        reliable = bool(half.summary.get("status") == results.summary.get("status")) \
            and len(set(on_grid) - {float(t) for t in half.time}) == 0
    else:
        n = min(len(results.time), (len(half.time) + stride - 1) // stride)
        reliable = n == len(results.time)
        own_rows, finer_rows = slice(0, n), slice(0, stride * n, stride)
    signals = {}
    for name in results.signals:
        own = np.asarray(results[name])[own_rows][:n]
        finer_run = np.asarray(half[name])[finer_rows][:n]   # on the run's grid
        difference = float(np.max(np.abs(own - finer_run))) if n else 0.0
        size = float(np.max(np.abs(own))) if n else 0.0
        signals[name] = factor * difference
        if not difference < UNRELIABLE_FRACTION * size and difference > 0:
            reliable = False
    entry.update(max_abs_error=max(signals.values(), default=0.0), reliable=reliable,
                 compared_until=float(results.time[own_rows][n - 1]) if n
                 else settings.t_start,
                 signals=signals)
    if not reliable:
        entry["why"] = ("the run at h/2 ended earlier, or differs from the run by a tenth "
                        "of a signal's size or more: the step decides the outcome")
    return entry


def _common_rows(own: np.ndarray, finer: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows of two hybrid runs at the times both have (the grid, and time events that
    land on the same number), the row after any event at that time: a step is never
    judged across an event (located events differ by the event tolerance, so their rows
    are not compared)."""
    def last_rows(time: np.ndarray) -> dict[float, int]:
        return {float(t): i for i, t in enumerate(time)}
    mine, theirs = last_rows(np.asarray(own)), last_rows(np.asarray(finer))
    common = [t for t in mine if t in theirs]
    return (np.array([mine[t] for t in common], dtype=int),
            np.array([theirs[t] for t in common], dtype=int))
