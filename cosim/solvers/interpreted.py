"""The fixed-step co-simulation master on the interpreted engine.

The default coupling (continuous) is ``cosim.solvers.continuous``, which this engine runs
from there; the held-input couplings are here. At each communication point
t_k = t_start + k h (computed from k, never accumulated):
1. evaluate every block's outputs in the evaluation order, each with its inputs gathered
   from the outputs it is wired to;
2. record the outputs;
3. advance every stateful block from t_k to t_k+1 with its inputs held (Jacobi), or in evaluation order, each seeing the new outputs of those advanced before
   it (Gauss-Seidel). Native blocks are integrated by classic RK4 with ``substeps`` steps,
   linear blocks exactly by their zero-order-hold discretisation, and blocks that step
   themselves (FMUs) by their own ``advance``.

Everything the loop needs (bound methods, source indices, steppers) is built once by
``cosim.solvers.plan.build_plan``; the loop does no name look-ups and allocates only the
small output lists.
"""
from __future__ import annotations

import time as clock

from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import DivergenceError, SimulationError, StoppedInsideStep
from cosim.core.mathops import FLOAT_MATH
from cosim.solvers.continuous import simulate_continuous
from cosim.solvers.plan import build_plan, evaluate_step, evaluation_steps, initial_buffers
from cosim.solvers.raw import Progress, RawRun, divergence_message


def simulate_interpreted(diagram: Diagram, wiring: Wiring,
                         recorded: list[tuple[int, int, slice]] | None = None,
                         progress: Progress | None = None) -> RawRun:
    """Run the diagram on the fixed-step master; never raises for a failure midway.

    Records every output (``recorded`` is the engines' common signature; the results pick
    the recorded signals from the full records)."""
    settings = diagram.settings
    if any(block.is_hybrid for block in wiring.blocks):
        from cosim.solvers.hybrid import simulate_hybrid
        if settings.coupling == "jacobi":
            from cosim.solvers.hybrid_jacobi import JacobiHybridMaster
            return simulate_hybrid(diagram, wiring, recorded, progress,
                                   master=JacobiHybridMaster)
        if settings.coupling == "gauss-seidel":
            from cosim.solvers.hybrid_gauss_seidel import GaussSeidelHybridMaster
            return simulate_hybrid(diagram, wiring, recorded, progress,
                                   master=GaussSeidelHybridMaster)
        return simulate_hybrid(diagram, wiring, recorded, progress)
    if settings.step_control is not None:
        from cosim.solvers.step_control import simulate_step_controlled
        return simulate_step_controlled(diagram, wiring, recorded, progress)
    if settings.coupling == "continuous":
        return simulate_continuous(diagram, wiring, recorded, progress)
    h, n_steps, t_start = settings.step, settings.steps, settings.t_start
    bound = settings.divergence_bound
    every = settings.record_every
    gauss_seidel = settings.coupling == "gauss-seidel"
    plan = build_plan(wiring, h, settings.substeps)
    blocks = wiring.blocks
    m = FLOAT_MATH
    steps = evaluation_steps(wiring, plan)
    steppers = [(i, step, plan.outputs[i], plan.sources[i]) for i, step in plan.steppers]
    checked = plan.checked
    x, values, inputs = initial_buffers(blocks)
    times: list[float] = []
    records: list[list] = []
    stride = max(1, n_steps // 100)
    started = clock.perf_counter()
    i, t = -1, t_start
    current = [-1]                # the block being stepped (for a failure's message)
    run = RawRun(time=times, records=records)
    try:
        for k in range(n_steps + 1):
            t = t_start + k * h
            for i, out, src in steps:
                evaluate_step(i, out, src, m, t, x, values, inputs)
            if k % every == 0 or k == n_steps:
                times.append(t)
                records.append(values[:])
            if k == n_steps:
                break
            before = (x[:], values[:])
            try:
                _advance(steppers, gauss_seidel, t, t_start + (k + 1) * h, x, values,
                         inputs, current)
            except StoppedInsideStep as stop:     # a last, shorter step to the FMU's time
                x[:], values[:] = before
                short = build_plan(wiring, stop.at - t, settings.substeps)
                _advance([(j, step, short.outputs[j], short.sources[j])
                          for j, step in short.steppers], gauss_seidel, t, stop.at, x,
                         values, inputs, current)
                current[0] = -1
                for i, out, src in steps:
                    evaluate_step(i, out, src, m, stop.at, x, values, inputs)
                times.append(stop.at)
                records.append(values[:])
                raise
            current[0] = -1
            for i in checked:
                xi = x[i]
                total = sum(xi)
                if not (max(xi) < bound and min(xi) > -bound and total == total):
                    raise DivergenceError(divergence_message(xi, bound),
                                          block=wiring.names[i], time=t + h)
            if progress is not None and k % stride == 0:
                progress(k / n_steps)
    except (Exception, KeyboardInterrupt) as error:    # a block raised, or Ctrl-C / SIGTERM
        i = current[0] if current[0] >= 0 else i          # a stepper, or the block evaluated
        name = wiring.names[i] if i >= 0 else None
        run.stopped_by(error, lambda e: SimulationError(f"{type(e).__name__}: {e}",
                                                        block=name, time=t), time=t)
    del times[len(records):]      # an interrupt between the two appends: the pairs only
    return run.finish(started, progress)


def _advance(steppers, gauss_seidel: bool, t: float, t_next: float, x, values, inputs,
             current: list[int]) -> None:
    """Each stepper from t to t_next (s): Jacobi (inputs at t) or Gauss-Seidel (each
    block's outputs at t_next before the next block's step); ``current[0]`` the block
    being stepped."""
    m = FLOAT_MATH
    for i, step, out, src in steppers:
        current[0] = i
        u = inputs[i] = [values[b][p][e] for b, p, e in src]
        x[i] = step(t, x[i], u)
        if gauss_seidel:
            values[i] = out(m, t_next, x[i], u)
