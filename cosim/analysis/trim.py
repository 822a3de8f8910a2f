"""A steady state of a diagram: ``cosim analyze --trim``.

Solves dx/dt = 0 for every block's continuous state at time t (s), with the sources as
they are at t (the inputs given), by ``scipy.optimize.root`` (hybrid Powell) started from
the initial states. A sampled block's state is trimmed to dx/dt = 0 with its inputs held,
which is also the fixed point of its zero-order-hold step. Algebraic loops are solved at
every evaluation, as the master solves them (``cosim.analysis.evaluation``). Converged means the solver says
so and every |dx/dt| <= TOLERANCE (1 + |x|); otherwise a ``LinearizationError`` says how
far it got.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import root

from cosim.analysis.evaluation import Evaluator
from cosim.analysis.linearize import OperatingPoint
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import LinearizationError
from cosim.core.mathops import FLOAT_MATH

#: largest |dx/dt| accepted, relative to 1 + |x|
TOLERANCE = 1e-9


def _derivatives(wiring: Wiring, t: float, x: np.ndarray,
                 evaluator: Evaluator | None = None) -> np.ndarray:
    blocks = wiring.blocks
    states, start = [], 0
    for block in blocks:
        states.append([float(v) for v in x[start:start + block.state_size]])
        start += block.state_size
    if evaluator is not None:                     # algebraic loops: solved at (t, x)
        values, inputs = evaluator.evaluate(t, states)
        dx = []
        for i in wiring.stateful:
            dx += [float(v) for v in blocks[i].derivatives(FLOAT_MATH, t, states[i], inputs[i])]
        return np.array(dx, dtype=float)
    values = [[[0.0] * p.size for p in b.output_ports] for b in blocks]
    for i in wiring.schedule:
        u = [values[s.block][s.port][s.elements] for s in wiring.sources[i]]
        values[i] = blocks[i].outputs(FLOAT_MATH, t, states[i], u)
    dx = []
    for i in wiring.stateful:
        u = [values[s.block][s.port][s.elements] for s in wiring.sources[i]]
        dx += [float(v) for v in blocks[i].derivatives(FLOAT_MATH, t, states[i], u)]
    return np.array(dx, dtype=float)


def trim(diagram: Diagram, t: float | None = None) -> OperatingPoint:
    """The operating point where every dx/dt = 0 at time ``t`` (default t_start)."""
    wiring = diagram.check()
    evaluator = Evaluator(wiring) if wiring.loops else None
    for block in wiring.blocks:
        if block.self_stepping and not block.joins_continuous_system:
            raise LinearizationError(f"--trim: block '{block.name}' steps itself (a "
                                     f"co-simulation FMU); its state cannot be trimmed")
    t = diagram.settings.t_start if t is None else float(t)
    x0 = np.array([v for b in wiring.blocks for v in b.initial_state], dtype=float)
    if not x0.size:
        return OperatingPoint(t=t)
    try:
        solution = root(lambda x: _derivatives(wiring, t, x, evaluator), x0, method="hybr")
    except LinearizationError as error:                 # a loop not solved on the way
        raise LinearizationError(f"--trim did not converge: {error.message}") from None
    except (ArithmeticError, ValueError) as error:
        raise LinearizationError(f"--trim did not converge: evaluating dx/dt failed "
                                 f"({type(error).__name__}: {error})") from None
    x = solution.x
    residual = np.abs(_derivatives(wiring, t, x, evaluator))
    worst = int(np.argmax(residual / (1.0 + np.abs(x))))
    if not solution.success or residual[worst] > TOLERANCE * (1.0 + abs(x[worst])):
        raise LinearizationError(f"--trim did not converge: largest |dx/dt| "
                                 f"{residual[worst]:.3g} (state {_state_name(wiring, worst)}) "
                                 f"after {solution.nfev} evaluations ({' '.join(str(solution.message).split())})")
    states, start = {}, 0
    for name, block in zip(wiring.names, wiring.blocks):
        states[name] = [float(v) for v in x[start:start + block.state_size]]
        start += block.state_size
    return OperatingPoint(t=t, states=states)


def _state_name(wiring: Wiring, k: int) -> str:
    for name, block in zip(wiring.names, wiring.blocks):
        if k < block.state_size:
            return f"{name}/x[{k}]"
        k -= block.state_size
    return "?"
