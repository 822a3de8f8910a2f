"""How far a run is from the exact solution of its diagram: an estimate from coarser runs.

``simulation.error_estimate: richardson`` (the default) repeats the run at 2h (same
coupling, engine and blocks): half the run's work. Per recorded signal, with D_1 the
largest difference |y_h - y_2h| on the 2h grid, a scheme of order p has y_2h - y_h =
e (2^p - 1), so the run's error is e = D_1 / (2^p - 1), with p the order the diagram's
structure and the run give (``expected_order``): RK4 over the continuous system 4; 2 where
a block's traced equations have a kink (``m.sat``, ``clip``, ``abs``, ``min``/``max``,
``sgn``, ``where``, ``floor``/``ceil``/``round``) that the run crossed (its branch changed
between recorded rows, ``cosim.solvers.kinks``): RK4 loses its order at each crossing; on
figure2, whose controller saturates, the order between h and 2h is 1.6 to 3.2 per signal,
and 2 puts every signal's estimate within 0.67 .. 2.7x of the true error, where 4 would
be 7x under it on torque.y; a kink never crossed (``abs(x + 10)``, ``|x| < 1``) leaves
order 4); a co-simulation FMU with extrapolation of order q min(q + 1, 2); held inputs
(Jacobi, Gauss-Seidel) 1. tests/system/test_error_estimate.py holds the
measured factors.

``observed`` (the default before 2026-12-24) also repeats the run at 8h: 0.5 + 0.125 =
0.625 of the run's work. With d_1 = max|y_h - y_2h| and d_3 = max|y_2h - y_8h| (both on the
8h grid),

    d_3 / d_1 = (8^p - 2^p) / (2^p - 1) = 2^p (2^p + 1),

which gives the order actually observed, p_obs (kept within 1 .. the structure's order,
that order where d_1 is 0); then e = D_1 / (2^p_obs - 1). On figure2 it is within 0.36 ..
2.85x of the true error. Where the 8h run cannot be made (its step does not divide the
run, or it fails or diverges) the structure's order is used, and the entry says so.

``halving`` repeats the run at h/2 instead (twice the run's work; the factor 2^p/(2^p-1) is
1.07 for p = 4 and 2 for p = 1, so it hardly depends on the order reached: the more robust
and expensive choice), and is what richardson falls back to when 2h does not divide the
run. With step control the run is repeated at a tenth of the tolerance.

The estimate is flagged unreliable where a coarser run ends earlier than the run (a
failure or divergence that the step decides), or where the difference is a tenth of the
signal's size or more (no convergent regime then), and is missing where the other run
cannot be made (an FMU whose fixed internal step does not fit). The monolithic solver has
no such estimate: its error is set by rtol and atol.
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
from cosim.solvers.kinks import KINKED_FUNCTIONS, kinks_crossed

#: a difference this large against the signal's size means no convergent regime
UNRELIABLE_FRACTION = 0.1

#: (diagram) -> Results of a run with the diagram's settings, without an estimate
Runner = Callable[[Diagram], Results]


#: the order assumed where the equations have a kink the run crossed (RK4 over equations
#: with one reaches about order 2: module docstring; ``KINKED_FUNCTIONS`` lists them)
KINKED_ORDER = 2


def expected_order(diagram: Diagram, wiring: Wiring, results: Results | None = None) -> int:
    """The order in h the coupling and method should give for this diagram: RK4 over the
    continuous system 4, 2 where a traced equation has a kink (``KINKED_FUNCTIONS``) that
    the run ``results`` crossed (``kinks_crossed``; any kink without ``results``), a
    co-simulation FMU with extrapolation of order q min(q + 1, 2) (measured in
    tests/system/test_convergence_orders.py), held inputs (Jacobi, Gauss-Seidel) 1."""
    if diagram.settings.coupling != "continuous":
        return 1
    kinked = has_kinks(wiring) if results is None else bool(kinks_crossed(wiring, results))
    orders = [KINKED_ORDER if kinked else 4]
    for name, block in zip(wiring.names, wiring.blocks):
        if block.self_stepping and not block.joins_continuous_system:   # a CS FMU
            q = diagram.options_of(name).extrapolation
            # the FMU holds the one input it is given over its step: order 2 at most
            orders.append(min((DEFAULT_EXTRAPOLATION if q is None else q) + 1, 2))
    return min(orders)


def has_kinks(wiring: Wiring) -> bool:
    """Whether a block's traced outputs or derivatives apply a ``KINKED_FUNCTIONS``
    function to a signal (blocks that do not trace, FMUs, are taken as smooth)."""
    from cosim.codegen.contract import trace_blocks
    from cosim.codegen.symbolic import nodes_in_order
    for traced in trace_blocks(wiring):
        if isinstance(traced, str):
            continue
        roots = [e for port in traced.outputs for e in port] + list(traced.derivatives)
        if any(node.op in KINKED_FUNCTIONS for node in nodes_in_order(roots)):
            return True
    return False


def estimate_error(diagram: Diagram, wiring: Wiring, results: Results,
                   run_again: Runner) -> dict:
    """The error estimate of ``results`` (the run at h) for the summary: per recorded
    signal the estimated largest error over the run, and the largest of them."""
    settings = diagram.settings
    order = expected_order(diagram, wiring, results)
    if settings.step_control is not None:
        return _tolerance_tenth(diagram, results, run_again, order)
    if settings.error_estimate == "halving" or settings.steps % 2:
        return _halving(diagram, results, run_again, order)
    if settings.error_estimate == "observed":
        return _observed(diagram, results, run_again, order)
    return _richardson(diagram, results, run_again, order)


#: how far (a fraction of the step) a row's time may be from a communication point and
#: still be that point (times are t0 + k h, computed from k, so the slack is rounding only)
GRID_SLACK = 1e-9


def _with_step(diagram: Diagram, factor: float) -> Diagram:
    """The diagram with its step multiplied by ``factor``, recording every point. A block
    that samples its input history (a transport delay's ``history_step``) samples at its
    own period times ``factor`` too, whatever that period is: its samples are time events
    that cut the steps of both runs, so with the period kept the other run is cut back to
    the same segments (with ``history_step`` < step, the run itself: the estimate was 0.0
    while the error was 7e-11), and the interpolation error, which scales with the
    period, would not be seen; a ParameterError (a CosimError) if the delay is then
    shorter than the period."""
    other = copy.copy(diagram)
    step = diagram.settings.step
    other.settings = replace(diagram.settings, step=step * factor, record_every=1)
    other.estimating = True        # no stiffness warning about the estimate's own steps
    followers = [name for name, block in diagram.blocks.items()
                 if getattr(block, "history_events", False)
                 and getattr(block.p, "history_step", None) is not None]
    if followers:
        other.blocks = dict(diagram.blocks)          # the run's own blocks stay as they are
        for name in followers:
            other.set(f"{name}.history_step", diagram.blocks[name].p.history_step * factor)
    return other


def _run(other: Diagram, run_again: Runner) -> Results:
    """The other run (CosimError if it cannot be made)."""
    other.check()
    return run_again(other)


def _on_grid(results: Results, other: Results, step: float, t0: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """Which rows of ``results`` and of ``other`` fall on the same communication points
    (the points as step numbers of ``step`` from ``t0``)."""
    own_points, own_rows = _grid_rows(results.time, step, t0)
    other_points, other_rows = _grid_rows(other.time, step, t0)
    _, mine, yours = np.intersect1d(own_points, other_points, assume_unique=True,
                                    return_indices=True)
    return own_rows[mine], other_rows[yours]


def _grid_rows(times, step: float, t0: float) -> tuple[np.ndarray, np.ndarray]:
    """The communication points (step numbers of ``step`` from ``t0``) that rows of
    ``times`` fall on, each once, and the row of each: rows off the grid (a hybrid run's
    events) are left out, and of the two rows at an event on a point the one after it."""
    times = np.asarray(times, dtype=float)
    numbers = np.rint((times - t0) / step)
    rows = np.flatnonzero(np.abs(times - (t0 + numbers * step)) <= GRID_SLACK * step)
    points = numbers[rows].astype(np.int64)[::-1]          # the last row of a point first
    unique, first = np.unique(points, return_index=True)
    return unique, rows[::-1][first]


def _cannot(entry: dict, what: str, error: CosimError) -> dict:
    entry.update(reliable=False, max_abs_error=None,
                 why=f"the run at {what} cannot be made: {error.message}")
    return entry


def _differences(results: Results, other: Results, step: float, t0: float
                 ) -> tuple[dict[str, float], dict[str, float], bool, float]:
    """Per signal max |y - y_other| on the common points and the signal's size there; and
    whether ``other`` covered the run to its end, and the last time compared."""
    mine, yours = _on_grid(results, other, step, t0)
    if not len(results.time):                     # the run stopped before its first point
        return {name: 0.0 for name in results.signals}, \
            {name: 0.0 for name in results.signals}, True, t0
    # covered: the other run reaches the run's last point on the grid (a hybrid run may
    # end off it, at the event that stopped it)
    covered = len(mine) > 0 and mine[-1] == _grid_rows(results.time, step, t0)[1][-1]
    differences, sizes = {}, {}
    for name in results.signals:
        own = np.asarray(results[name])[mine]
        theirs = np.asarray(other[name])[yours]
        differences[name] = float(np.max(np.abs(own - theirs))) if len(mine) else 0.0
        sizes[name] = float(np.max(np.abs(own))) if len(mine) else 0.0
    last = float(results.time[mine[-1]]) if len(mine) else float(results.time[0])
    return differences, sizes, covered, last


def _finish(entry: dict, signals: dict[str, float], differences: dict[str, float],
            sizes: dict[str, float], covered: bool, last: float) -> dict:
    reliable = covered and all(not (d >= UNRELIABLE_FRACTION * sizes[name] and d > 0)
                               for name, d in differences.items())
    entry.update(max_abs_error=max(signals.values(), default=0.0), reliable=reliable,
                 compared_until=last, signals=signals)
    if not reliable:
        entry["why"] = ("the other run ended earlier, or differs from the run by a tenth "
                        "of a signal's size or more: the step decides the outcome")
    return entry


def _entry_and_run_at_2h(diagram: Diagram, run_again: Runner, order: int, method: str
                         ) -> tuple[dict, Results | None, float]:
    """The summary entry of an estimate from the run at 2h (``method``, the coupling,
    ``order``), that run (None, the entry saying why, where it cannot be made), and the
    clock reading (s) before it."""
    entry: dict = {"method": method, "coupling": diagram.settings.coupling, "order": order}
    started = clock.perf_counter()
    try:
        return entry, _run(_with_step(diagram, 2.0), run_again), started
    except CosimError as error:
        return _cannot(entry, "2h", error), None, started


def _richardson(diagram: Diagram, results: Results, run_again: Runner, order: int) -> dict:
    """From the run at 2h, with the structure's order (module docstring)."""
    settings = diagram.settings
    factor = 1.0 / (2.0 ** order - 1.0)
    entry, double, started = _entry_and_run_at_2h(
        diagram, run_again, order, f"richardson: the run at 2h, error = {factor:.3g} "
                                   f"max|y_h - y_2h| (order {order}: 1/(2^p - 1))")
    if double is None:
        return entry
    entry["wall_time_s"] = round(clock.perf_counter() - started, 6)
    differences, sizes, covered, last = _differences(results, double, settings.step,
                                                     settings.t_start)
    signals = {name: factor * d for name, d in differences.items()}
    return _finish(entry, signals, differences, sizes, covered, last)


def _observed(diagram: Diagram, results: Results, run_again: Runner, order: int) -> dict:
    """From runs at 2h and 8h, the order observed per signal (module docstring)."""
    settings = diagram.settings
    h, t0 = settings.step, settings.t_start
    entry, double, started = _entry_and_run_at_2h(
        diagram, run_again, order, f"observed: runs at 2h and 8h, error = max|y_h - y_2h| / "
                                   f"(2^p - 1), p the order observed per signal (1..{order})")
    if double is None:
        return entry
    eighth = None
    why_not = None
    if settings.steps % 8 == 0 and len(results.time) >= 2:
        try:
            eighth = _run(_with_step(diagram, 8.0), run_again)
        except CosimError as error:
            why_not = error.message
        else:
            if eighth.status != "ok":
                why_not, eighth = f"it ended {eighth.status}", None
    else:
        why_not = "8h does not divide the run"
    entry["wall_time_s"] = round(clock.perf_counter() - started, 6)
    differences, sizes, covered, last = _differences(results, double, h, t0)
    orders = {name: float(order) for name in results.signals}
    if eighth is not None:
        fine, coarse = _three_way(results, double, eighth, h, t0)
        orders = {name: observed_order(fine[name], coarse[name], order)
                  for name in results.signals}
        entry["observed_orders"] = orders
    else:
        entry["why_order"] = f"no run at 8h ({why_not}): order {order} assumed"
    signals = {name: d / (2.0 ** orders[name] - 1.0) for name, d in differences.items()}
    return _finish(entry, signals, differences, sizes, covered, last)


def _three_way(results: Results, double: Results, eighth: Results, h: float, t0: float
               ) -> tuple[dict[str, float], dict[str, float]]:
    """Per signal max|y_h - y_2h| and max|y_2h - y_8h| on the points the three runs share."""
    steps = [np.rint((np.asarray(run.time) - t0) / h).astype(np.int64)
             for run in (results, double, eighth)]
    common = np.intersect1d(np.intersect1d(steps[0], steps[1]), steps[2])
    rows = [np.searchsorted(k, common) for k in steps]
    fine, coarse = {}, {}
    for name in results.signals:
        y1, y2, y8 = (np.asarray(run[name])[r] for run, r in zip((results, double, eighth),
                                                                  rows))
        fine[name] = float(np.max(np.abs(y1 - y2))) if len(common) else 0.0
        coarse[name] = float(np.max(np.abs(y2 - y8))) if len(common) else 0.0
    return fine, coarse


def observed_order(fine: float, coarse: float, order: int) -> float:
    """The order p with coarse / fine = 2^p (2^p + 1) (fine = max|y_h - y_2h|, coarse =
    max|y_2h - y_8h|), kept within 1 .. ``order``; ``order`` where fine is 0."""
    if not fine > 0 or not np.isfinite(coarse):
        return float(order)
    ratio = coarse / fine
    power = (-1.0 + np.sqrt(1.0 + 4.0 * ratio)) / 2.0           # 2^p
    if not power > 0:
        return 1.0
    return float(min(max(np.log2(power), 1.0), float(order)))


def _halving(diagram: Diagram, results: Results, run_again: Runner, order: int) -> dict:
    """The run repeated at h/2: error = 2^p / (2^p - 1) max|y_h - y_h/2|."""
    settings = diagram.settings
    factor = 2.0 ** order / (2.0 ** order - 1.0)
    entry: dict = {"method": f"step halving: the run repeated at h/2, error = {factor:.3g} "
                             f"max|y_h - y_h/2| (order {order})",
                   "coupling": settings.coupling, "order": order}
    if settings.error_estimate != "halving":
        entry["why_method"] = "2h does not divide the run"
    finer = copy.copy(diagram)
    finer.settings = replace(settings, step=settings.step / 2.0,     # recorded on the
                             record_every=2 * settings.record_every)  # run's own grid
    return _repeat(entry, finer, results, run_again, factor, settings.step)


def _tolerance_tenth(diagram: Diagram, results: Results, run_again: Runner, order: int
                     ) -> dict:
    """Step control: the run repeated at a tenth of the tolerance. A local error tolerance
    tol gives a global error ~ tol^(p/(p+1)): a tenth of it divides the error by
    10^(p/(p+1))."""
    settings = diagram.settings
    ratio = 10.0 ** (-order / (order + 1.0))
    factor = 1.0 / (1.0 - ratio)
    tolerance = settings.step_control.tolerance
    entry: dict = {"method": f"tolerance tenth: the run repeated at step_control tolerance "
                             f"{tolerance / 10:g}, error = {factor:.3g} max|y - y_tight| "
                             f"(order {order})",
                   "coupling": settings.coupling, "order": order}
    tighter = copy.copy(diagram)
    tighter.settings = replace(settings, step_control=replace(settings.step_control,
                                                              tolerance=tolerance / 10))
    return _repeat(entry, tighter, results, run_again, factor, settings.step)


def _repeat(entry: dict, other: Diagram, results: Results, run_again: Runner, factor: float,
            step: float) -> dict:
    """The other run on the run's own grid: error = factor max|y - y_other|."""
    started = clock.perf_counter()
    try:
        again = _run(other, run_again)
    except CosimError as error:
        return _cannot(entry, "h/2" if "halving" in entry["method"] else "a tenth of the "
                       "tolerance", error)
    entry["wall_time_s"] = round(clock.perf_counter() - started, 6)
    differences, sizes, covered, last = _differences(results, again, step,
                                                     other.settings.t_start)
    signals = {name: factor * d for name, d in differences.items()}
    return _finish(entry, signals, differences, sizes, covered, last)
