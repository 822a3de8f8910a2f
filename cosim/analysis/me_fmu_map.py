"""Model-exchange FMUs in the stability predictor (``cosim.analysis.stability``): each is
replaced by its linearisation at the operating point, a native block the master integrates
by its own method.

A model-exchange FMU's states are integrated by the master (on the continuous coupling they
join its RK4; on the held-input couplings the FMU block runs RK4 with its ``substeps``), but
the predictor's map is taken on copies of the master run from perturbed states, and an
FMU's states live in its instance. So, as for co-simulation FMUs (``cs_fmu_map``), the FMU
is replaced in a copy of the diagram: by ``LinearisedFmu``, the affine model about the
point (x0, u0),

    dx/dt = f0 + A (x - x0) + B (u - u0),    y = y0 + C (x - x0) + D (u - u0),

with (A, B, C, D) from the FMU's directional derivatives when it provides them (FMI 2
``providesDirectionalDerivative``, FMI 3 ``providesDirectionalDerivatives``;
``cosim.analysis.fmu_jacobian``), else central finite differences on its derivatives and
outputs (``cosim.analysis.jacobians``); which one is reported per FMU. The master then
integrates it like any native block (RK4 with the diagram's substeps; the surrogate has no
``linear_model()``, so the held-input master does not advance it by its zero-order hold,
as it does not the FMU). The map's Jacobian about the point is then that of the master
with the FMU (its linearisation is all the map's Jacobian sees of it).

Refused with the reason: an FMU with event indicators (its mode could change inside the
map), one integrated by bdf/radau (it steps itself by scipy's methods, not the master's),
one on a held-input coupling whose ``substeps`` differ from the diagram's (the surrogate
would be integrated with another step than the FMU), and, on the held-input couplings, an
operating point at another time than t_start that does not give the FMU's state. On the
continuous coupling such a point is reached by running the master with the FMUs joined
(``linearised_diagram``'s ``run_settings``).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from cosim.core.block import Block
from cosim.core.errors import LinearizationError
from cosim.core.mathops import FLOAT_MATH


def is_model_exchange(block) -> bool:
    """Whether the block is an imported model-exchange FMU."""
    from cosim.fmi.importer.model_exchange import ModelExchangeFmu
    return isinstance(block, ModelExchangeFmu)


def check_linearisable(diagram, block, point) -> None:
    """A LinearizationError unless the ME FMU block can be replaced by its linearisation
    (module doc)."""
    name = f"block '{block.name}' (a model-exchange FMU)"
    if block.p.integrator != "rk4":
        raise LinearizationError(f"{name} is integrated by {block.p.integrator}, not the "
                                 f"master's RK4: the predictor does not model its steps")
    if block.has_state_events:
        raise LinearizationError(f"{name} has event indicators: the predictor linearises "
                                 f"model-exchange FMUs without state events")
    if diagram.settings.coupling != "continuous" and block.p.substeps != \
            diagram.settings.substeps:
        raise LinearizationError(f"{name} runs RK4 with substeps {block.p.substeps}, the "
                                 f"diagram {diagram.settings.substeps}: the predictor "
                                 f"integrates it with the diagram's (make them equal)")
    if diagram.options_of(block.name).sampled:
        raise LinearizationError(f"{name} is sampled: the predictor does not linearise a "
                                 f"sampled FMU")
    if point is not None and point.t != diagram.settings.t_start \
            and block.name not in point.states and diagram.settings.coupling != "continuous":
        raise LinearizationError(f"{name}: the operating point at t = {point.t:g} s does "
                                 f"not give its state, and on {diagram.settings.coupling} "
                                 f"the FMU integrates it itself (the predictor runs it to T "
                                 f"on the continuous coupling only)")


@dataclass
class AffineModel:
    """The FMU's linearisation about (x0, u0): derivatives f0, outputs y0 there."""

    x0: np.ndarray
    u0: np.ndarray
    f0: np.ndarray
    y0: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    how: str                    # directional derivatives | finite differences


class LinearisedFmu(Block):
    """The affine model in the FMU's place (module doc), with the FMU's ports and
    feedthrough and the state at the point as its initial state."""

    type_name = "fmu"

    def __init__(self, original, model: AffineModel):
        self._original, self.model = original, model
        super().__init__(original.name)

    def configure(self) -> None:
        for port in self._original.input_ports:
            self.add_input(port.name, port.size, port.unit)
        for port in self._original.output_ports:
            self.add_output(port.name, port.size, port.unit,
                            depends_on=self._original.feedthrough.get(port.name, ()))
        self.initial_state = [float(v) for v in self.model.x0]

    def _deviations(self, x, u) -> tuple[np.ndarray, np.ndarray]:
        flat = np.array([e for port in u for e in port], dtype=float)
        return np.asarray(x, dtype=float) - self.model.x0, flat - self.model.u0

    def derivatives(self, m, t, x, u):
        r = self.model
        dx, du = self._deviations(x, u)
        return [float(v) for v in r.f0 + r.A @ dx + r.B @ du]

    def outputs(self, m, t, x, u):
        r = self.model
        dx, du = self._deviations(x, u)
        flat = r.y0 + r.C @ dx + r.D @ du
        out, start = [], 0
        for port in self.output_ports:
            out.append([float(v) for v in flat[start:start + port.size]])
            start += port.size
        return out


def _affine(block, t: float, x: list[float], u: list[list[float]]) -> AffineModel:
    from cosim.analysis.jacobians import block_jacobian

    jacobian = block_jacobian(block, t, x, u)
    f0 = np.asarray(block.derivatives(FLOAT_MATH, t, list(x), u), dtype=float)
    y0 = np.array([v for port in block.outputs(FLOAT_MATH, t, list(x), u) for v in port],
                  dtype=float)
    u0 = np.array([v for port in u for v in port], dtype=float)
    return AffineModel(np.asarray(x, dtype=float), u0, f0, y0, *(
        np.asarray(M, dtype=float).reshape(shape) for M, shape in (
            (jacobian.A, (len(x), len(x))), (jacobian.B, (len(x), u0.size)),
            (jacobian.C, (y0.size, len(x))), (jacobian.D, (y0.size, u0.size)))),
        jacobian.how)


def linearised_diagram(diagram, point=None, run_settings=None):
    """The diagram with each model-exchange FMU replaced by its linearisation at the
    operating point (``LinearisedFmu``), per FMU (name, how its Jacobians were had), and
    the operating point. A point at T > t_start that does not give the FMUs' states
    (continuous coupling): the master first runs the diagram, the FMUs joined to it, from
    t_start to T with ``run_settings`` (the diagram's own; ``cs_fmu_map.run_to``), and the
    point returned holds every block's state there."""
    from cosim.analysis.interconnect import block_inputs, operating_values
    from cosim.analysis.linearize import OperatingPoint
    from cosim.analysis.model import started

    fmus = [b for b in diagram.blocks.values() if is_model_exchange(b)]
    if not fmus:
        return diagram, [], point
    for block in fmus:
        check_linearisable(diagram, block, point)
    point = point or OperatingPoint(t=diagram.settings.t_start)
    replaced, how = dict(diagram.blocks), []
    with started(diagram):
        wiring = diagram.check()
        if point.t > diagram.settings.t_start and any(b.name not in point.states
                                                      for b in fmus):
            point = _run_point(diagram, wiring, point, run_settings or diagram.settings)
        states, values = operating_values(wiring, point)
        for block in fmus:
            i = wiring.names.index(block.name)
            u = block_inputs(wiring, point, values, i)
            model = _affine(block, point.t, list(map(float, states[i])), u)
            replaced[block.name] = LinearisedFmu(block, model)
            how.append((block.name, model.how))
    return dataclasses.replace(diagram, blocks=replaced), how, point


def _run_point(diagram, wiring, point, run):
    """The point at ``point.t`` with every block's state the master's run (continuous
    coupling, the FMUs joined, ``run``'s step) reaches there."""
    from cosim.analysis.cs_fmu_map import run_to

    k_run = int(round((point.t - run.t_start) / run.step))
    settings = dataclasses.replace(run, t_end=run.t_start + (k_run + 2) * run.step)
    states = run_to(dataclasses.replace(diagram, settings=settings), wiring, k_run)
    return dataclasses.replace(point, t=run.t_start + k_run * run.step,
                               states=dict(zip(wiring.names, states)))
