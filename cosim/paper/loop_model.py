"""The paper's loop, linearised about the desired trajectory and opened at the actuator.

For a diagram shaped like Figure 2 (a ``reference`` block, the plant feeding its ``q`` and
``qdot``, ``estimator`` and ``vsc`` blocks, disturbance sources, and a linear actuator
between the commanded torque and the plant), the operating point at a frozen time t* is:

* the plant on the desired trajectory: q = qd(t*), q' = qd'(t*), so S = 0 and qbar = 0;
* the estimates frozen at their true values P-hat = (m1, m2) of the plant (the estimator
  is not a state of the linear model);
* the disturbance zero (an exogenous input; it only shifts the operating point);
* the sat term at S = 0, the middle of its linear range: its slope is d0/phi;
* the actuator passing the commanded torque at DC (its output = DC gain x its input).

``plant_side(t, phi)`` is R(s): from the actuator's output (the plant's torque input) back
to the actuator's input (the commanded torque), everything but the actuator linearised
(``cosim.analysis.model.linear_model``, the loop opened at the actuator's output: the
signal models of ``cosim analyze --input/--output/--open-at``).
The loop opened at the actuator input is then v -> A(s) -> R(s), closed by v = R A v
(positive feedback as wired), so the loop gain in the usual negative-feedback convention
is L(s) = -R(s) A(s).
"""
from __future__ import annotations

import dataclasses

import control
import numpy as np

from cosim.analysis.linearize import GroupModel, OperatingPoint
from cosim.analysis.lti import desired_frequencies, linear_system
from cosim.core.block import Block
from cosim.core.diagram import Diagram
from cosim.core.errors import DiagramError, LinearizationError


def rebuilt(block: Block, **values) -> Block:
    """A new block of the same type and name, with some parameters changed."""
    given = {k: v for k, v in block.parameter_values().items() if v is not None}
    return type(block)(block.name, **{**given, **values})


def with_block_params(diagram: Diagram, name: str, **values) -> Diagram:
    """A copy of ``diagram`` with block ``name`` rebuilt with some parameters changed."""
    rebuilt_block = rebuilt(diagram.blocks[name], **values)
    blocks = dict(diagram.blocks)
    blocks[name] = rebuilt_block
    return dataclasses.replace(diagram, blocks=blocks)


def _one_of_type(diagram: Diagram, type_name: str) -> str:
    names = [n for n, b in diagram.blocks.items() if b.type_name == type_name]
    if len(names) != 1:
        raise DiagramError(f"loop analysis needs exactly one '{type_name}' block, found "
                           f"{len(names)}" + (f" ({', '.join(names)})" if names else ""))
    return names[0]


class LoopModel:
    """The loop of a Figure-2-like diagram, opened at the input of ``actuator``."""

    def __init__(self, diagram: Diagram, actuator: str = "actuator"):
        self.diagram = diagram
        wiring = diagram.check()
        self.wiring = wiring
        if actuator not in diagram.blocks:
            raise DiagramError(f"unknown actuator block '{actuator}' "
                               f"(blocks: {', '.join(diagram.blocks)})")
        block = diagram.blocks[actuator]
        if block.linear_model() is None or len(block.input_ports) != 1 \
                or len(block.output_ports) != 1:
            raise DiagramError(f"block '{actuator}' ({block.type_name}) is not a linear block "
                               f"with one input and one output (transfer_function or "
                               f"state_space)")
        self.actuator = actuator
        self.reference = _one_of_type(diagram, "reference")
        index = {n: i for i, n in enumerate(wiring.names)}
        ref = index[self.reference]
        ref_block = diagram.blocks[self.reference]
        source = wiring.sources[ref][ref_block.input_index("q")]
        self.plant = wiring.names[source.block]
        self.desired = [wiring.sources[ref][ref_block.input_index(p)]
                        for p in ("qd", "qd_dot")]
        self.estimators = [n for n, b in diagram.blocks.items() if b.type_name == "estimator"]
        self.sources_held_zero = [n for n, b in diagram.blocks.items()
                                  if b.type_name == "disturbance"]
        self.vsc = [n for n, b in diagram.blocks.items() if b.type_name == "vsc"]
        act = index[actuator]
        feed = wiring.sources[act][0]
        self.command = (feed.block, feed.port, feed.elements)
        self.command_name = (f"{wiring.names[feed.block]}."
                             f"{wiring.blocks[feed.block].output_ports[feed.port].name}")
        self.consumers = [(wiring.names[i], b.input_ports[slot].name)
                          for i, b in enumerate(wiring.blocks)
                          for slot, s in enumerate(wiring.sources[i]) if s.block == act]
        if len(self.consumers) != 1:
            raise DiagramError(f"loop analysis needs the actuator '{actuator}' to feed exactly "
                               f"one input, it feeds {len(self.consumers)}")
        self._true_parameters()

    def _true_parameters(self) -> None:
        plant = self.diagram.blocks[self.plant]
        if not all(hasattr(plant.p, k) for k in ("m1", "m2")):
            raise DiagramError(f"loop analysis: plant '{self.plant}' ({plant.type_name}) has no "
                               f"true masses m1, m2 to freeze the estimates at")
        self.true_parameters = [float(plant.p.m1), float(plant.p.m2)]

    # -- building blocks ----------------------------------------------------------------
    def with_phi(self, phi: float | None) -> Diagram:
        """The diagram with every sat-mode vsc block's boundary layer set to ``phi``."""
        diagram = self.diagram
        if phi is None:
            return diagram
        if not self.vsc:
            raise DiagramError("loop analysis: no 'vsc' block to set phi on")
        for name in self.vsc:
            block = diagram.blocks[name]
            if block.p.mode != "sat":
                raise DiagramError(f"block '{name}': phi only acts in mode sat, not "
                                   f"{block.p.mode}")
            diagram = with_block_params(diagram, name, phi=[float(phi)] * block.p.size)
        return diagram

    def actuator_system(self, cutoff: float | None = None) -> control.StateSpace:
        """The actuator as a python-control system, with its cut-off changed if asked."""
        block: Block = self.diagram.blocks[self.actuator]
        if cutoff is not None:
            if block.param_spec("cutoff") is None or getattr(block.p, "cutoff", None) is None:
                raise DiagramError(f"block '{self.actuator}' has no 'cutoff' to vary (give a "
                                   f"transfer_function with cutoff)")
            block = rebuilt(block, cutoff=float(cutoff))
        return linear_system(block)

    def operating_point(self, t: float, diagram: Diagram | None = None) -> OperatingPoint:
        """The frozen operating point at t* (see the module doc)."""
        diagram = diagram or self.diagram
        probe = GroupModel(diagram, OperatingPoint(t=t), None)
        qd, qd_dot = ([float(v) for v in probe.base_values[s.block][s.port][s.elements]]
                      for s in self.desired)
        plant = diagram.blocks[self.plant]
        if plant.state_size != len(qd) + len(qd_dot):
            raise LinearizationError(f"loop analysis: cannot place plant '{self.plant}' on the "
                                     f"trajectory (state size {plant.state_size})")
        states = {self.plant: qd + qd_dot}
        states.update({name: list(self.true_parameters) for name in self.estimators})
        point = OperatingPoint(t=t, states=states)
        placed = GroupModel(diagram, point, None)
        ref = self.wiring.names.index(self.reference)
        ref_block = diagram.blocks[self.reference]
        for port, wanted in (("q", qd), ("qdot", qd_dot)):
            s = self.wiring.sources[ref][ref_block.input_index(port)]
            if not np.allclose(placed.base_values[s.block][s.port][s.elements], wanted,
                               rtol=0.0, atol=1e-12):
                raise LinearizationError(f"loop analysis: plant '{self.plant}' with state "
                                         f"(qd, qd') does not output q = qd, q' = qd'")
        command = placed.base_values[self.command[0]][self.command[1]][self.command[2]]
        dc = np.atleast_2d(control.dcgain(self.actuator_system()))
        consumer, port = self.consumers[0]
        point.inputs[f"{consumer}.{port}"] = (dc @ np.asarray(command, dtype=float)).tolist()
        for name in self.sources_held_zero:
            for target, slot in self._consumers_of(name):
                port_spec = diagram.blocks[target].input_ports[slot]
                point.inputs[f"{target}.{port_spec.name}"] = [0.0] * port_spec.size
        return point

    def _consumers_of(self, name: str) -> list[tuple[str, int]]:
        i = self.wiring.names.index(name)
        return [(self.wiring.names[j], slot) for j in range(len(self.wiring.blocks))
                for slot, s in enumerate(self.wiring.sources[j]) if s.block == i]

    def plant_side(self, t: float, phi: float | None = None) -> control.StateSpace:
        """R(s) at frozen time t: actuator output -> commanded torque (module doc).

        ``cosim.analysis.model.linear_model`` from the actuator's output, the loop opened
        there, to the commanded torque, the estimators frozen; the actuator's own states
        (driven by the command, read only through the opening) are dropped, which is exact:
        nothing else depends on them."""
        from cosim.analysis.model import linear_model

        diagram = self.with_phi(phi)
        point = self.operating_point(t, diagram)
        opened = f"{self.actuator}.{diagram.blocks[self.actuator].output_ports[0].name}"
        full = linear_model(diagram, [opened], [self.command_name], [opened], point,
                            frozen=self.estimators).system
        labels = list(full.state_labels)
        keep = [k for k, label in enumerate(labels)
                if not label.startswith(f"{self.actuator}/")]
        drop = [k for k in range(len(labels)) if k not in keep]
        A, B, C, D = (np.asarray(M) for M in (full.A, full.B, full.C, full.D))
        if np.any(A[np.ix_(keep, drop)]) or np.any(C[:, drop]):
            raise LinearizationError(f"loop analysis: the actuator's states reach the loop "
                                     f"other than through '{opened}'")
        consumer, port = self.consumers[0]
        return control.ss(A[np.ix_(keep, keep)], B[keep], C[:, keep], D,
                          states=[labels[k] for k in keep], inputs=[f"{consumer}/{port}[{k}]"
                          for k in range(B.shape[1])], outputs=full.output_labels)


def trajectory_times(diagram: Diagram, count: int) -> list[float]:
    """``count`` frozen times spread over one period of the slowest trajectory frequency."""
    frequencies = desired_frequencies(diagram)
    period = 2.0 * np.pi / min(frequencies) if frequencies else 1.0
    return [float(t) for t in np.linspace(0.0, period, count, endpoint=False)]

