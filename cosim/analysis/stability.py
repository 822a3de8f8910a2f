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
not the co-simulation's doing. ``largest_stable_step`` searches the step by doubling and
bisection (it assumes one boundary between stable and unstable steps); with sampled blocks
only steps that divide every sample time are possible, T_base / N (T_base the largest step
dividing them all), and the search is over N.

Co-simulation FMUs hold their state inside the FMU: each is identified at the step, from the
operating point, by its state saved and restored (``cosim.analysis.cs_fmu_map``: a
realisation of its step map from its Markov parameters) and replaced by that realisation in
a copy of the diagram, whose state the map then includes. With the continuous coupling the
map's state also holds each FMU's extrapolation history (the ``extrapolation`` order's past
inputs and outputs at the previous communication points: order 0 none, 1 one point, 2
two), so the map is that of the extrapolation the diagram uses. An FMU diagram has no
linearised model to compare with (a CS FMU has no equations): the verdict is then against
1; so is a diagram with blocks sampled at several rates (no multirate sampled-data model is
built), whose map spans the hyperperiod. Model-exchange FMUs are refused.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from cosim.analysis.cs_fmu_map import SteppedSurrogate, check_identifiable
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
    model_radius: float | None      # of the linearised diagram's exact flow, per step
    verdict: str                    # stable | unstable | marginal
    #: the co-simulation FMUs identified: (name, order of the realisation, relative fit)
    identified: list = dataclasses.field(default_factory=list)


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


def _check(diagram: Diagram, point: OperatingPoint | None) -> None:
    if diagram.settings.solver != "cosim":
        raise LinearizationError(f"the stability predictor linearises the co-simulation "
                                 f"master; solver: {diagram.settings.solver} has none")
    if diagram.settings.step_control is not None:
        raise LinearizationError("the stability predictor needs a fixed step "
                                 "(simulation.step_control is set)")
    for name, block in diagram.blocks.items():
        if block.self_stepping and block.joins_continuous_system:
            raise LinearizationError(f"block '{name}' ({block.type_name}) is a "
                                     f"model-exchange FMU: the predictor does not perturb "
                                     f"the states it joins to the continuous system")
        if block.self_stepping:
            if not hasattr(block, "fmu"):
                raise LinearizationError(f"block '{name}' ({block.type_name}) steps itself "
                                         f"and is not an FMU: its state cannot be saved")
            check_identifiable(block)
            if point is not None and (point.t != diagram.settings.t_start or point.states):
                raise LinearizationError(f"block '{name}' is a co-simulation FMU: the "
                                         f"predictor identifies it at t_start from its "
                                         f"initial state only")


def _stack(states: list[list[float]]) -> np.ndarray:
    return np.array([v for x in states for v in x], dtype=float)


def _unstack(z: np.ndarray, template: list[list[float]]) -> list[list[float]]:
    out, start = [], 0
    for x in template:
        out.append([float(v) for v in z[start:start + len(x)]])
        start += len(x)
    return out


@dataclass
class _Layout:
    """How the map's state vector is cut: the native states (one list per block), then per
    identified FMU its realisation's state z, then (continuous coupling) its extrapolation
    history: ``order`` past output points, then ``order`` past input points, newest first."""

    template: list[list[float]]
    surrogates: list[tuple[int, "SteppedSurrogate", int]]      # (index, block, order)

    def pack(self, x: list[list[float]], zs: list[np.ndarray], histories: list) -> np.ndarray:
        parts = [_stack(x)] + [np.asarray(z, dtype=float) for z in zs]
        for ys, us in histories:
            parts += [np.asarray(v, dtype=float) for v in (*ys, *us)]
        return np.concatenate(parts) if parts else np.zeros(0)

    def unpack(self, vector: np.ndarray):
        x = _unstack(vector, self.template)
        start = sum(len(v) for v in self.template)
        zs, histories = [], []
        for _, block, _ in self.surrogates:
            n = block.state_dimension
            zs.append(vector[start:start + n])
            start += n
        for _, block, order in self.surrogates:
            n_y, n_u = len(block.realisation.y0), len(block.realisation.u0)
            ys = [vector[start + j * n_y:start + (j + 1) * n_y] for j in range(order)]
            start += order * n_y
            us = [vector[start + j * n_u:start + (j + 1) * n_u] for j in range(order)]
            start += order * n_u
            histories.append((ys, us))
        return x, zs, histories

    def initial(self) -> np.ndarray:
        zs = [np.zeros(b.state_dimension) for _, b, _ in self.surrogates]
        histories = [([b.realisation.y0] * order, [b.realisation.u0] * order)
                     for _, b, order in self.surrogates]
        return self.pack(self.template, zs, histories)


def _continuous_map(diagram: Diagram, wiring, k0: int, n: int, layout: _Layout):
    from cosim.solvers.continuous import ContinuousMaster

    h, t_start = diagram.settings.step, diagram.settings.t_start

    def advance(z: np.ndarray) -> np.ndarray:
        master = ContinuousMaster(diagram, wiring)
        x, zs, histories = layout.unpack(z)
        master.x[:] = x
        stepped = {sb.index: sb for sb in master.stepped}
        for (i, block, order), z_i, (ys, us) in zip(layout.surrogates, zs, histories):
            block.z = np.array(z_i, dtype=float)
            for j in reversed(range(order)):            # oldest first
                t_j = t_start + (k0 - j - 1) * h
                stepped[i].outputs.push(t_j, [float(v) for v in ys[j]])
                stepped[i].inputs.push(t_j, [float(v) for v in us[j]])
        for k in range(k0, k0 + n):
            master.evaluate(k, every_block=(k == k0))
            master.step(k)
        new_histories = [(stepped[i].outputs.values[:order], stepped[i].inputs.values[:order])
                         for i, _, order in layout.surrogates]
        return layout.pack(master.x, [b.z for _, b, _ in layout.surrogates], new_histories)
    return advance


def _held_map(diagram: Diagram, wiring, k0: int, n: int, layout: _Layout):
    from cosim.solvers.plan import build_plan, evaluate_step, evaluation_steps, initial_buffers

    settings = diagram.settings
    h, gauss_seidel = settings.step, settings.coupling == "gauss-seidel"
    plan = build_plan(wiring, h, settings.substeps)
    steps = evaluation_steps(wiring, plan)
    steppers = [(i, step, plan.outputs[i], plan.sources[i]) for i, step in plan.steppers]
    m = FLOAT_MATH

    def advance(z: np.ndarray) -> np.ndarray:
        _, values, inputs = initial_buffers(wiring.blocks)
        x, zs, _ = layout.unpack(z)
        for (_, block, _), z_i in zip(layout.surrogates, zs):
            block.z = np.array(z_i, dtype=float)
        for k in range(k0, k0 + n):
            t = settings.t_start + k * h
            for i, out, src in steps:
                evaluate_step(i, out, src, m, t, x, values, inputs)
            for i, step, out, src in steppers:
                u = inputs[i] = [values[b][p][e] for b, p, e in src]
                x[i] = step(t, x[i], u)
                if gauss_seidel:
                    values[i] = out(m, t + h, x[i], u)
        return layout.pack(x, [b.z for _, b, _ in layout.surrogates], [])
    return advance


def _identified(diagram: Diagram) -> tuple[Diagram, list[tuple[str, int, float]]]:
    """The diagram with each co-simulation FMU replaced by its identified step map at the
    diagram's step (``cosim.analysis.cs_fmu_map``), and per FMU (name, order, fit)."""
    from cosim.analysis.cs_fmu_map import identify
    from cosim.analysis.evaluation import Evaluator

    fmus = [b for b in diagram.blocks.values() if b.self_stepping]
    if not fmus:
        return diagram, []
    settings = diagram.settings
    wiring = diagram.check()
    replaced, identified = dict(diagram.blocks), []
    try:
        for block in fmus:
            block.start(settings.t_start, settings.step)
        _, inputs = Evaluator(wiring).evaluate(settings.t_start, [
            list(map(float, b.initial_state)) for b in wiring.blocks])
        for block in fmus:
            i = wiring.names.index(block.name)
            u0 = np.array([e for port in inputs[i] for e in port], dtype=float)
            realisation = identify(block, settings.t_start, settings.step, u0)
            replaced[block.name] = SteppedSurrogate(block, realisation)
            identified.append((block.name, realisation.F.shape[0], realisation.fit))
    finally:
        for block in fmus:
            block.stop()
    return dataclasses.replace(diagram, blocks=replaced), identified


def step_map(diagram: Diagram, point: OperatingPoint | None = None,
             step: float | None = None) -> StepMap:
    """Phi of the master at ``step`` (default the diagram's), about ``point`` (default
    t_start and the initial states); see the module doc."""
    _check(diagram, point)
    if step is not None:
        settings = dataclasses.replace(diagram.settings, step=float(step),
                                       t_end=diagram.settings.t_start + 2 * float(step))
        diagram = dataclasses.replace(diagram, settings=settings)
    original = diagram
    diagram, identified = _identified(diagram)
    wiring = diagram.check()
    point = point or OperatingPoint(t=diagram.settings.t_start)
    h = diagram.settings.step
    n = _period(diagram)
    k0 = int(round((point.t - diagram.settings.t_start) / h))
    template = [list(map(float, point.states.get(name, block.initial_state)))
                for name, block in zip(wiring.names, wiring.blocks)]
    continuous = diagram.settings.coupling == "continuous"
    roles = None
    if continuous:
        from cosim.solvers.plan import block_roles
        roles = block_roles(diagram, wiring)
    surrogates = [(i, block, roles.extrapolation[i] if continuous else 0)
                  for i, block in enumerate(wiring.blocks) if block.self_stepping]
    layout = _Layout(template, surrogates)
    make = _continuous_map if continuous else _held_map
    advance = make(diagram, wiring, k0, n, layout)
    z0 = layout.initial()
    if not z0.size:
        raise LinearizationError("the diagram has no state: its one-step map is empty")
    try:
        with np.errstate(all="ignore"):
            phi = central_jacobian(advance, z0, RELATIVE_STEP * np.maximum(1.0, np.abs(z0)))
    except (ArithmeticError, ValueError) as error:
        raise LinearizationError(f"the master's step failed while perturbing the states "
                                 f"({type(error).__name__}: {error})") from None
    several_rates = len({o.sample_time for o in diagram.options.values() if o.sampled}) > 1
    model = None if identified or several_rates else model_radius(original, point)
    if not np.all(np.isfinite(phi)):
        return StepMap(h, n, phi, float("inf"), model, "unstable", identified)
    rho = float(np.max(np.abs(np.linalg.eigvals(phi)))) ** (1.0 / n)
    return StepMap(h, n, phi, rho, model, verdict(rho, model), identified)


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


def verdict(rho: float, model: float | None = 0.0) -> str:
    """stable, marginal or unstable: the master's radius per step against max(1, the
    model's) (against 1 when there is no model: ``None``)."""
    bound = max(1.0, model or 0.0)
    if abs(rho - bound) <= MARGINAL:
        return "marginal"
    return "stable" if rho < bound else "unstable"


def largest_stable_step(diagram: Diagram, point: OperatingPoint | None = None,
                        largest: float | None = None) -> float | None:
    """The largest step (s) at which the map is not unstable, by doubling from the
    diagram's step (up to ``largest``, default t_end - t_start) or halving (down to 1e-6 of
    it), then bisection to BISECTION; None when every step tried is unstable. With sampled
    blocks: the largest T_base / N (``sampled_steps``)."""
    h0 = diagram.settings.step

    def stable(h: float) -> bool:
        return step_map(diagram, point, h).verdict != "unstable"

    base = _base_period(diagram)
    if base is not None:
        return _largest_divisor_step(stable, base, h0)
    largest = largest or (diagram.settings.t_end - diagram.settings.t_start)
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


def _base_period(diagram: Diagram) -> float | None:
    """The largest step that divides every sample time (s): the diagram's step times the
    greatest common divisor of the sample times in steps; None without sampled blocks."""
    h0 = diagram.settings.step
    periods = [whole_multiple(o.sample_time, h0) for o in diagram.options.values()
               if o.sampled]
    if not periods:
        return None
    return h0 * int(np.gcd.reduce([int(p) for p in periods]))


#: the largest N tried for a step T_base / N
MAX_DIVISOR = 1 << 16


def _largest_divisor_step(stable, base: float, h0: float) -> float | None:
    """The largest stable base / N, N = 1, 2, ...: doubling N until stable, then bisection
    over the integers between (one boundary assumed, as for the step itself)."""
    if stable(base):
        return base
    low = 1                                  # unstable at base / low
    high = 2
    while not stable(base / high):
        low, high = high, high * 2
        if high > MAX_DIVISOR:
            return None
    while high - low > 1:                    # unstable at low, stable at high
        middle = (low + high) // 2
        low, high = (low, middle) if stable(base / middle) else (middle, high)
    return base / high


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
              "identified_fmus": [{"block": name, "order": order, "fit": fit}
                                  for name, order, fit in found.identified],
              "largest_stable_step_s": None, "search": None}
    if search:
        try:
            report["largest_stable_step_s"] = largest_stable_step(diagram, point)
            report["search"] = ("the largest stable step dividing the sample times "
                                "(T_base / N)" if _base_period(diagram) is not None
                                else "doubling then bisection to 0.1 %")
        except LinearizationError as error:
            report["search"] = error.message
    return report
