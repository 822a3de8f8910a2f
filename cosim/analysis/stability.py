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

The verdict is about what the master adds: rho(Phi) is compared with max(1, the radius of
the exact system over the same span, ``model_radius``): exp(h max Re(poles)) of the
linearised diagram or its sampled-data model's poles (one rate, no switching blocks), else
the exact map over the same hyperperiod (``EXACT_MAP``: the continuous coupling with
``REFERENCE_SUBSTEPS`` times the substeps, sampled blocks at their instants).
``unstable``: the master's map grows where the exact system does not, or faster;
``marginal``: within ``MARGINAL`` of the bound (an integrator, an undamped mode);
``stable``: below. The exact radius is reported beside it: a frozen-time linearisation of
a transient can grow by itself (figure2 at t = 0), which is not the co-simulation's doing.
``largest_stable_step`` searches the step (``cosim.analysis.step_search``).

Hybrid diagrams (switching blocks, discrete states, time events, transport delays) and
sample offsets: the map is the hybrid master's (``cosim.analysis.hybrid_map``), each
switching block linearised in its mode at the operating point (stated, with the prediction
said to be local: ``cosim.analysis.operating_modes``); the map spans the hyperperiod of the
sampled blocks, discrete clocks and recurring time events (``cosim.analysis.map_period``).

Co-simulation FMUs hold their state inside the FMU: each is identified at the step, from the
operating point, by its state saved and restored (``cosim.analysis.cs_fmu_map``: a
realisation of its step map from its Markov parameters) and replaced by that realisation in
a copy of the diagram, whose state the map then includes. With the continuous coupling the
map's state also holds each FMU's extrapolation history (the ``extrapolation`` order's past
inputs and outputs at the previous communication points: order 0 none, 1 one point, 2
two), so the map is that of the extrapolation the diagram uses. An FMU diagram has no
linearised model to compare with (a CS FMU has no equations): the verdict is then against
1. At an operating time T (``OperatingPoint(t=T)`` without states; ``--at T``) the master
first runs the real FMUs from t_start to T and identifies each from its state there. CS
FMUs in hybrid diagrams are refused.

Model-exchange FMUs are replaced by their linearisation at the operating point (their
directional derivatives, else finite differences; ``cosim.analysis.me_fmu_map``), a native
block the master integrates by its own method; the verdict is against the linearised
diagram's exact flow as for native diagrams.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from cosim.analysis.cs_fmu_map import check_identifiable, identified_diagram
from cosim.analysis.linearize import RELATIVE_STEP, OperatingPoint, central_jacobian
from cosim.analysis.map_period import map_steps, periods
from cosim.analysis.master_maps import MapLayout, continuous_map, held_map
from cosim.analysis.me_fmu_map import is_model_exchange, linearised_diagram
from cosim.analysis.step_search import (
    BISECTION,  # noqa: F401  (the search's resolution, re-exported)
    base_period,
    largest_divisor_step,
    largest_multiple_step,
    period_tick,
    search_step,
)
from cosim.core.diagram import Diagram
from cosim.core.errors import LinearizationError

#: |rho - 1| below this is "marginal"
MARGINAL = 1e-6


@dataclass
class StepMap:
    """The linearised one-step map of the master at one step size."""

    step_s: float
    steps: int                      # communication steps the map spans (a hyperperiod)
    phi: np.ndarray
    spectral_radius: float          # per communication step
    model_radius: float | None      # of the exact system over the same span, per step
    verdict: str                    # stable | unstable | marginal
    #: the co-simulation FMUs identified: (name, order of the realisation, relative fit)
    identified: list = dataclasses.field(default_factory=list)
    #: what ``model_radius`` is the radius of ("" when there is none: against 1)
    compared_with: str = ""
    #: hybrid diagrams: each switching block's mode at the point, the smallest |crossing|,
    #: the discrete-state entries held at their values (label, value), the nominal map's
    #: events (time, block, kind, name) and the map's state labels
    modes: list = dataclasses.field(default_factory=list)
    distance: float = float("inf")
    held: list = dataclasses.field(default_factory=list)
    events: list = dataclasses.field(default_factory=list)
    labels: list = dataclasses.field(default_factory=list)
    #: the model-exchange FMUs linearised at the point: (name, how: directional
    #: derivatives | finite differences)
    linearised: list = dataclasses.field(default_factory=list)


#: the exact reference map of hybrid, multirate and offset diagrams: the continuous
#: coupling with this many RK4 substeps per substep of the diagram
REFERENCE_SUBSTEPS = 16
LINEAR_MODEL = "the linearised diagram's exact flow"
#: hybrid maps with more entries than this and clocks are not searched (the cost)
SEARCH_ENTRIES = 64
EXACT_MAP = (f"the exact map over the same span (continuous coupling, RK4 with "
             f"{REFERENCE_SUBSTEPS} x substeps, sampled blocks at their instants)")


def _check(diagram: Diagram, point: OperatingPoint | None) -> None:
    if diagram.settings.solver != "cosim":
        raise LinearizationError(f"the stability predictor linearises the co-simulation "
                                 f"master; solver: {diagram.settings.solver} has none")
    if diagram.settings.step_control is not None:
        raise LinearizationError("the stability predictor needs a fixed step "
                                 "(simulation.step_control is set)")
    hybrid = _on_hybrid_master(diagram)
    for name, block in diagram.blocks.items():
        if is_model_exchange(block):
            continue                     # linearised at the point (me_fmu_map)
        if block.self_stepping:
            if not hasattr(block, "fmu"):
                raise LinearizationError(f"block '{name}' ({block.type_name}) steps itself "
                                         f"and is not an FMU: its state cannot be saved")
            if hybrid:
                raise LinearizationError(f"block '{name}' is a co-simulation FMU in a "
                                         f"diagram with hybrid blocks or sample offsets: "
                                         f"the predictor does not identify FMUs there")
            check_identifiable(block)
            if point is not None and point.states:
                raise LinearizationError(f"block '{name}' is a co-simulation FMU: its state "
                                         f"cannot be given; give the operating point as a "
                                         f"time (OperatingPoint(t=T), --at T): the master "
                                         f"runs the FMUs there")


def _on_hybrid_master(diagram: Diagram) -> bool:
    """Whether the map is taken on the hybrid master: hybrid blocks, or sample offsets
    (the held outputs of blocks between their instants are then part of the state)."""
    return any(b.is_hybrid for b in diagram.blocks.values()) or any(
        o.sampled and o.sample_offset for o in diagram.options.values())


def _jacobian(function, z0: np.ndarray) -> np.ndarray:
    try:
        with np.errstate(all="ignore"):
            return central_jacobian(function, z0, RELATIVE_STEP * np.maximum(1.0, np.abs(z0)))
    except (ArithmeticError, ValueError) as error:
        raise LinearizationError(f"the master's step failed while perturbing the states "
                                 f"({type(error).__name__}: {error})") from None


def _radius(phi: np.ndarray, n: int) -> float:
    if not phi.size:
        return 0.0
    if not np.all(np.isfinite(phi)):
        return float("inf")
    return float(np.max(np.abs(np.linalg.eigvals(phi)))) ** (1.0 / n)


def step_map(diagram: Diagram, point: OperatingPoint | None = None,
             step: float | None = None, verdict_only: bool = False) -> StepMap:
    """Phi of the master at ``step`` (default the diagram's), about ``point`` (default
    t_start and the initial states); see the module doc. ``verdict_only``: the exact
    reference map (hybrid, multirate) is not computed when the master's radius is below
    1 - MARGINAL (stable whatever it is; ``model_radius`` is then None)."""
    _check(diagram, point)
    given = diagram.settings
    if step is not None:
        t_start, h = diagram.settings.t_start, float(step)
        ahead = 0 if point is None else max(0, int(round((point.t - t_start) / h)))
        settings = dataclasses.replace(diagram.settings, step=h,
                                       t_end=t_start + (ahead + 2) * h)
        diagram = dataclasses.replace(diagram, settings=settings)
    point = point or OperatingPoint(t=diagram.settings.t_start)
    h = diagram.settings.step
    n = map_steps(diagram)
    k0 = int(round((point.t - diagram.settings.t_start) / h))
    with_fmus = diagram
    diagram, linearised, point = linearised_diagram(diagram, point, given)
    if _on_hybrid_master(diagram):
        found = _hybrid_step_map(diagram, point, k0, n, verdict_only)
        return dataclasses.replace(found, linearised=linearised)
    original = diagram
    k_run = 0 if point.t <= given.t_start else int(round((point.t - given.t_start)
                                                          / given.step))
    diagram, identified, reached = identified_diagram(diagram, k_run, given)
    wiring = diagram.check()
    template = reached if reached is not None else [
        list(map(float, point.states.get(name, block.initial_state)))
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
    phi = _jacobian(advance, z0)
    several_rates = len({o.sample_time for o in diagram.options.values() if o.sampled}) > 1
    if identified:
        model, compared = None, ""
    elif several_rates:
        model, compared = None, EXACT_MAP
        if not (verdict_only and _radius(phi, n) < 1.0 - MARGINAL):
            model = _exact_map_radius(original, point, k0, n)
    else:
        model, compared = model_radius(with_fmus, point), LINEAR_MODEL
    rho = _radius(phi, n)
    return StepMap(h, n, phi, rho, model, verdict(rho, model), identified, compared,
                   linearised=linearised)


def _hybrid_step_map(diagram: Diagram, point: OperatingPoint, k0: int, n: int,
                     verdict_only: bool = False) -> StepMap:
    """The map on the hybrid master (``cosim.analysis.hybrid_map``), against the exact
    map over the same span."""
    from cosim.analysis.hybrid_map import hybrid_phi

    found = hybrid_phi(diagram, k0, n, point.states, _jacobian)
    if not found.kept:
        raise LinearizationError("the diagram has no state: its one-step map is empty")
    rho = _radius(found.phi, n)
    model = None
    if not (verdict_only and rho < 1.0 - MARGINAL):
        model = _exact_map_radius(diagram, point, k0, n, found.start)
    return StepMap(diagram.settings.step, n, found.phi, rho, model, verdict(rho, model),
                   [], EXACT_MAP, found.modes, found.distance,
                   [(e.label(), v) for e, v in found.held],
                   found.events,
                   [e.label() for e in found.kept])


def _exact_map_radius(diagram: Diagram, point: OperatingPoint, k0: int, n: int,
                      start: dict | None = None) -> float:
    """Radius per step of the exact map over the same n steps: the continuous coupling,
    REFERENCE_SUBSTEPS times the substeps, on the hybrid master (EXACT_MAP)."""
    from cosim.analysis.hybrid_map import hybrid_phi

    settings = dataclasses.replace(diagram.settings, coupling="continuous",
                                   substeps=diagram.settings.substeps * REFERENCE_SUBSTEPS)
    exact = dataclasses.replace(diagram, settings=settings)
    return _radius(hybrid_phi(exact, k0, n, point.states, _jacobian, start).phi, n)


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
        return step_map(diagram, point, h, verdict_only=True).verdict != "unstable"

    base = base_period(diagram)
    if base is not None:
        return largest_divisor_step(stable, base, diagram.settings.step)
    largest = largest or (diagram.settings.t_end - diagram.settings.t_start)
    tick = _clock_tick(diagram)
    if tick is not None:
        return largest_multiple_step(stable, tick, largest)
    return search_step(stable, diagram.settings.step, largest)


def _clock_tick(diagram: Diagram) -> float | None:
    """The discrete clocks' and recurring time events' common tick (s), or None."""
    found = periods(diagram)
    return period_tick([p for _, p, _ in found] + [o for _, _, o in found]) if found \
        else None


def search_kind(diagram: Diagram) -> str:
    """How ``largest_stable_step`` searches the diagram's step (for the report)."""
    if base_period(diagram) is not None:
        return "the largest stable step dividing the sample times (T_base / N)"
    if _clock_tick(diagram) is not None:
        return (f"the largest stable multiple M T or divisor T / N of the clocks' common "
                f"period T = {_clock_tick(diagram):g} s")
    return "doubling then bisection to 0.1 %"


def _local_statement(found: StepMap) -> str | None:
    """What the prediction is valid for, when the diagram switches (None if it cannot)."""
    if not (found.modes or found.held or found.events):
        return None
    text = ("local: the map is linearised in the modes at the operating point"
            + (f" ({'; '.join(found.modes)})" if found.modes else "")
            + (f", with {', '.join(f'{k} = {v:g}' for k, v in found.held)} held" if found.held
               else "")
            + "; it holds while no mode changes")
    if found.events:
        text += (f"; {len(found.events)} event(s) inside the map's span (first: "
                 f"{found.events[0][1]} {found.events[0][3]} at t = {found.events[0][0]:g} s): "
                 f"the map crosses a mode change")
    return text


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
              "linearised_fmus": [{"block": name, "jacobians": how}
                                  for name, how in found.linearised],
              "largest_stable_step_s": None, "search": None,
              "compared_with": found.compared_with or "1 (no model of the diagram)",
              "modes": found.modes, "nearest_crossing": (None if found.distance == float("inf")
                                                         else found.distance),
              "held": [{"entry": label, "value": value} for label, value in found.held],
              "events_in_map": [list(e) for e in found.events],
              "local": _local_statement(found)}
    if search and len(found.labels) > SEARCH_ENTRIES and _clock_tick(diagram) is not None:
        report["search"] = (f"not searched: the map has {len(found.labels)} entries and "
                            f"every step is cut at the clocks' period "
                            f"{_clock_tick(diagram):g} s (each larger step costs as many "
                            f"segments); step_map(diagram, step=h) judges one step")
    elif search:
        try:
            report["largest_stable_step_s"] = largest_stable_step(diagram, point)
            report["search"] = search_kind(diagram)
        except LinearizationError as error:
            report["search"] = error.message
    return report
