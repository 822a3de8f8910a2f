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

from cosim.analysis.cs_fmu_map import check_identifiable, identified_diagram
from cosim.analysis.linearize import RELATIVE_STEP, OperatingPoint, central_jacobian
from cosim.analysis.master_maps import MapLayout, continuous_map, held_map
from cosim.analysis.step_search import (
    BISECTION,  # noqa: F401  (the search's resolution, re-exported)
    base_period,
    largest_divisor_step,
    search_step,
)
from cosim.core.block_options import whole_multiple
from cosim.core.diagram import Diagram
from cosim.core.errors import LinearizationError

#: |rho - 1| below this is "marginal"
MARGINAL = 1e-6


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
    diagram, identified = identified_diagram(diagram)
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
    layout = MapLayout(template, surrogates)
    make = continuous_map if continuous else held_map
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
    def stable(h: float) -> bool:
        return step_map(diagram, point, h).verdict != "unstable"

    base = base_period(diagram)
    if base is not None:
        return largest_divisor_step(stable, base, diagram.settings.step)
    largest = largest or (diagram.settings.t_end - diagram.settings.t_start)
    return search_step(stable, diagram.settings.step, largest)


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
                                "(T_base / N)" if base_period(diagram) is not None
                                else "doubling then bisection to 0.1 %")
        except LinearizationError as error:
            report["search"] = error.message
    return report
