"""Is the continuous system stiff for RK4 at the diagram's step?

An estimate from the eigenvalues of the right-hand side's Jacobian (forward differences,
one evaluation per state): a decaying mode (Re lambda < 0) whose lambda dt lies outside
RK4's stability region shrunk by ``MARGIN`` (dt the RK4 step: the communication step over
``substeps``) makes fixed-step RK4 unstable or, near the boundary, far from the mode's
true decay (Robertson's kinetics: lambda dt = -2.2 at 1 ms, inside the region, but RK4's
factor 0.42 per step against exp(-2.2) = 0.11). The master warns once
(``stiffness_warning``) and names ``simulation.method: bdf``; it does not switch by
itself (the numbers of a run do not depend on an estimate).
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

#: lambda dt counts as stiff when lambda dt / MARGIN is outside RK4's stability region
MARGIN = 0.75
#: above this many states the estimate is skipped (n + 1 evaluations of the system per check)
MAX_STATES = 100


def rk4_stable(z: complex) -> bool:
    """Whether z = lambda dt lies in RK4's region of absolute stability."""
    return abs(1 + z + z * z / 2 + z ** 3 / 6 + z ** 4 / 24) <= 1.0


def jacobian(f: Callable[[float, list[float]], Sequence[float]], t: float,
             x: Sequence[float]) -> np.ndarray:
    """df/dx at (t, x) by forward differences (step sqrt(eps) max(1, |x_j|))."""
    x0 = [float(v) for v in x]
    f0 = np.asarray(f(t, list(x0)), dtype=float)
    columns = []
    for j, xj in enumerate(x0):
        delta = 1.5e-8 * max(1.0, abs(xj))
        moved = list(x0)
        moved[j] = xj + delta
        columns.append((np.asarray(f(t, moved), dtype=float) - f0) / delta)
    return np.column_stack(columns) if columns else np.zeros((0, 0))


def stiff_mode(f: Callable[[float, list[float]], Sequence[float]], t: float,
               x: Sequence[float], dt: float) -> complex | None:
    """The fastest decaying eigenvalue (1/s) that RK4 at step dt (s) does not follow
    (``MARGIN``), or None (also for more than ``MAX_STATES`` states, or a Jacobian that is
    not finite)."""
    if not 0 < len(x) <= MAX_STATES:
        return None
    matrix = jacobian(f, t, x)
    if not np.all(np.isfinite(matrix)):
        return None
    worst = None
    for value in np.linalg.eigvals(matrix):
        if value.real < 0 and not rk4_stable(value * dt / MARGIN):
            if worst is None or abs(value) > abs(worst):
                worst = complex(value)
    return worst


def stiffness_warning(mode: complex, t: float, dt: float, what: str) -> str:
    """The warning for a stiff ``mode`` found at t (s) with RK4 step dt (s)."""
    shown = f"{mode.real:.4g}" if abs(mode.imag) < 1e-9 * abs(mode) else f"{mode:.4g}"
    limit = 2.785 * MARGIN / abs(mode)
    return (f"{what} is stiff for RK4 at the step {dt:g} s: at t = {t:g} s an eigenvalue "
            f"{shown} 1/s gives |lambda| dt = {abs(mode) * dt:.3g} (RK4 needs it below about "
            f"{2.785 * MARGIN:.2g}); use simulation.method: bdf (or radau), or a step below "
            f"{limit:.3g} s")
