"""The co-simulation stability predictor: the master's one-step map, linearised.

Over one communication step the master maps every block's state x_k to x_k+1 (with the
step h, the coupling, the substeps and the sampled blocks of the diagram's settings). About
the operating point this map is x_k+1 = Phi x_k + ...; ``Phi`` is built by central
differences on the master's own step, run from perturbed states:

* coupling ``continuous``: ``cosim.solvers.continuous.ContinuousMaster`` (``evaluate`` then
  ``step``), the object the continuous master runs; with sampled blocks the map is taken
  over one period N = T/h of the sampled blocks from a sample instant (their held outputs
  are then recomputed from the states), and its spectral radius is reported per step,
  rho(Phi_N)^(1/N);
* couplings ``jacobi`` and ``gauss-seidel``: one step of the held-input master of
  ``cosim.solvers.interpreted`` (outputs at t_k in evaluation order, then every stateful
  block advanced with its inputs held; Gauss-Seidel re-evaluating each block's outputs at
  t_k+1 as it goes), on the plan the interpreted engine builds.

The verdict is about what the master adds: rho(Phi) is compared with max(1, rho of the exact
flow of the linearised diagram over the same time, ``model_radius``: exp(h max Re(poles)),
or the sampled-data model's poles). ``unstable``: the master's map grows where the model
does not, or faster; ``marginal``: within ``MARGINAL`` of the bound (an integrator, an
undamped mode); ``stable``: below. The model's own radius is reported beside it: a
frozen-time linearisation of a transient can grow by itself (figure2 at t = 0), which is
not the co-simulation's doing. ``largest_stable_step`` searches the step by doubling and bisection (it
assumes one boundary between stable and unstable steps). Blocks that step themselves
(FMUs) hold their state inside the FMU and their extrapolation history in the master: the
predictor refuses them.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from cosim.analysis.linearize import RELATIVE_STEP, OperatingPoint, central_jacobian
from cosim.core.block_options import whole_multiple
from cosim.core.diagram import Diagram
from cosim.core.errors import LinearizationError
from cosim.core.mathops import FLOAT_MATH

#: |rho - 1| below this is "marginal"
MARGINAL = 1e-6
#: relative width the largest stable step is bisected to
BISECTION = 1e-3


@dataclass
class StepMap:
    """The linearised one-step map of the master at one step size."""

    step_s: float
    steps: int                      # communication steps the map spans (a sample period)
    phi: np.ndarray
    spectral_radius: float          # per communication step
    model_radius: float             # of the linearised diagram's exact flow, per step
    verdict: str                    # stable | unstable | marginal


def _period(diagram: Diagram) -> int:
    """Communication steps in one common period of the sampled blocks (1 if none)."""
    periods = [1]
    for name, options in diagram.options.items():
        if options.sampled:
            if options.sample_offset:
                raise LinearizationError(f"block '{name}': the stability predictor starts its "
                                         f"map at a sample instant of every sampled block; a "
                                         f"sample_offset is not supported")
            periods.append(whole_multiple(options.sample_time, diagram.settings.step) or 1)
    return int(np.lcm.reduce(periods))


def _check(diagram: Diagram) -> None:
    if diagram.settings.solver != "cosim":
        raise LinearizationError(f"the stability predictor linearises the co-simulation "
                                 f"master; solver: {diagram.settings.solver} has none")
    if diagram.settings.step_control is not None:
        raise LinearizationError("the stability predictor needs a fixed step "
                                 "(simulation.step_control is set)")
    for name, block in diagram.blocks.items():
        if block.self_stepping:
            raise LinearizationError(f"block '{name}' ({block.type_name}) steps itself: its "
                                     f"state lives in the FMU, which the predictor cannot "
                                     f"perturb")


def _stack(states: list[list[float]]) -> np.ndarray:
    return np.array([v for x in states for v in x], dtype=float)


def _unstack(z: np.ndarray, template: list[list[float]]) -> list[list[float]]:
    out, start = [], 0
    for x in template:
        out.append([float(v) for v in z[start:start + len(x)]])
        start += len(x)
    return out


def _continuous_map(diagram: Diagram, wiring, k0: int, n: int, template):
    from cosim.solvers.continuous import ContinuousMaster

    def advance(z: np.ndarray) -> np.ndarray:
        master = ContinuousMaster(diagram, wiring)
        master.x[:] = _unstack(z, template)
        for k in range(k0, k0 + n):
            master.evaluate(k, every_block=(k == k0))
            master.step(k)
        return _stack(master.x)
    return advance


def _held_map(diagram: Diagram, wiring, k0: int, n: int, template):
    from cosim.solvers.plan import build_plan, evaluate_step, evaluation_steps, initial_buffers

    settings = diagram.settings
    h, gauss_seidel = settings.step, settings.coupling == "gauss-seidel"
    plan = build_plan(wiring, h, settings.substeps)
    steps = evaluation_steps(wiring, plan)
    steppers = [(i, step, plan.outputs[i], plan.sources[i]) for i, step in plan.steppers]
    m = FLOAT_MATH

    def advance(z: np.ndarray) -> np.ndarray:
        _, values, inputs = initial_buffers(wiring.blocks)
        x = _unstack(z, template)
        for k in range(k0, k0 + n):
            t = settings.t_start + k * h
            for i, out, src in steps:
                evaluate_step(i, out, src, m, t, x, values, inputs)
            for i, step, out, src in steppers:
                u = inputs[i] = [values[b][p][e] for b, p, e in src]
                x[i] = step(t, x[i], u)
                if gauss_seidel:
                    values[i] = out(m, t + h, x[i], u)
        return _stack(x)
    return advance


def step_map(diagram: Diagram, point: OperatingPoint | None = None,
             step: float | None = None) -> StepMap:
    """Phi of the master at ``step`` (default the diagram's), about ``point`` (default
    t_start and the initial states); see the module doc."""
    _check(diagram)
    if step is not None:
        settings = dataclasses.replace(diagram.settings, step=float(step),
                                       t_end=diagram.settings.t_start + 2 * float(step))
        diagram = dataclasses.replace(diagram, settings=settings)
    wiring = diagram.check()
    point = point or OperatingPoint(t=diagram.settings.t_start)
    h = diagram.settings.step
    n = _period(diagram)
    k0 = int(round((point.t - diagram.settings.t_start) / h))
    template = [list(map(float, point.states.get(name, block.initial_state)))
                for name, block in zip(wiring.names, wiring.blocks)]
    make = _continuous_map if diagram.settings.coupling == "continuous" else _held_map
    advance = make(diagram, wiring, k0, n, template)
    z0 = _stack(template)
    if not z0.size:
        raise LinearizationError("the diagram has no state: its one-step map is empty")
    try:
        with np.errstate(all="ignore"):
            phi = central_jacobian(advance, z0, RELATIVE_STEP * np.maximum(1.0, np.abs(z0)))
    except (ArithmeticError, ValueError) as error:
        raise LinearizationError(f"the master's step failed while perturbing the states "
                                 f"({type(error).__name__}: {error})") from None
    model = model_radius(diagram, point)
    if not np.all(np.isfinite(phi)):
        return StepMap(h, n, phi, float("inf"), model, "unstable")
    rho = float(np.max(np.abs(np.linalg.eigvals(phi)))) ** (1.0 / n)
    return StepMap(h, n, phi, rho, model, verdict(rho, model))


def model_radius(diagram: Diagram, point: OperatingPoint) -> float:
    """Spectral radius per communication step of the exact flow of the linearised diagram
    (``cosim.analysis.model.linear_model``, sampled-data if blocks are sampled)."""
    from cosim.analysis.model import linear_model

    first = next(f"{name}.{block.output_ports[0].name}" for name, block in
                 diagram.blocks.items() if block.output_ports)
    system = linear_model(diagram, [], [first], [], point).system
    if not system.nstates:
        return 0.0
    poles = np.linalg.eigvals(np.asarray(system.A))
    h = diagram.settings.step
    if system.isdtime(strict=True):
        return float(np.max(np.abs(poles))) ** (h / system.dt)
    return float(np.exp(h * np.max(np.real(poles))))


def verdict(rho: float, model: float = 0.0) -> str:
    """stable, marginal or unstable: the master's radius per step against max(1, the
    model's)."""
    bound = max(1.0, model)
    if abs(rho - bound) <= MARGINAL:
        return "marginal"
    return "stable" if rho < bound else "unstable"


def largest_stable_step(diagram: Diagram, point: OperatingPoint | None = None,
                        largest: float | None = None) -> float | None:
    """The largest step (s) at which the map is not unstable, by doubling from the
    diagram's step (up to ``largest``, default t_end - t_start) or halving (down to 1e-6 of
    it), then bisection to BISECTION; None when every step tried is unstable."""
    h0 = diagram.settings.step
    largest = largest or (diagram.settings.t_end - diagram.settings.t_start)
    if any(o.sampled for o in diagram.options.values()):
        raise LinearizationError("the largest stable step is not searched for a diagram with "
                                 "sampled blocks (their sample times fix the step's multiples)")

    def stable(h: float) -> bool:
        return step_map(diagram, point, h).verdict != "unstable"

    if stable(h0):
        low, high = h0, None
        while high is None:
            if low * 2 > largest:
                return largest if stable(largest) else _bisect(stable, low, largest)
            if stable(low * 2):
                low *= 2
            else:
                high = low * 2
        return _bisect(stable, low, high)
    high = h0
    while high > h0 * 1e-6:
        if stable(high / 2):
            return _bisect(stable, high / 2, high)
        high /= 2
    return None


def _bisect(stable, low: float, high: float) -> float:
    while high - low > BISECTION * low:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if stable(middle) else (low, middle)
    return low


def stability_report(diagram: Diagram, point: OperatingPoint | None = None,
                     search: bool = True) -> dict:
    """Spectral radius, verdict, the largest eigenvalues and the largest stable step."""
    found = step_map(diagram, point)
    eigenvalues = sorted(np.linalg.eigvals(found.phi), key=abs, reverse=True)[:6]
    report = {"step_s": found.step_s, "coupling": diagram.settings.coupling,
              "map_steps": found.steps, "spectral_radius": found.spectral_radius,
              "model_spectral_radius": found.model_radius, "verdict": found.verdict,
              "largest_eigenvalues": [[float(e.real), float(e.imag)] for e in eigenvalues],
              "largest_stable_step_s": None, "search": None}
    if search:
        try:
            report["largest_stable_step_s"] = largest_stable_step(diagram, point)
            report["search"] = "doubling then bisection to 0.1 %"
        except LinearizationError as error:
            report["search"] = error.message
    return report
