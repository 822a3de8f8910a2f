"""Linear models of a diagram between named signals, with loops opened at any signal.

The signals are the diagram's output elements, ``block.port[i]`` (``block.port`` for all of
a port's elements). Each block is linearised on its own at the operating point
(``cosim.analysis.jacobians``: exact, traced, directional derivatives or finite
differences), then the blocks are connected as the diagram wires them, as Simulink Control
Design's block-by-block linearisation does:

    y = C x + D u,   u = R s,   s = P y + E w,   dx = A x + B u

``y`` every signal, ``s`` the signals as their readers see them, ``w`` the model's inputs:
an *input* at a signal adds w to it downstream of the point where it is measured (an
"input perturbation"); an *opening* at a signal (``P`` zero there) cuts it from its
readers, who see only what is injected there. An *output* measures a signal before any
injection or opening. Algebraic loops are linear here: ``(I - D R P) y = ...`` is solved
(an error if it is singular); the operating point's signals on a loop are solved first, as
the master solves them.

A diagram with sampled blocks (``sample_time``, one rate) is a sampled-data model: the
continuous part, from the held outputs of the sampled blocks (and the inputs, held too) to
every continuous signal, is discretised by its zero-order hold at the sample time
(``control.c2d``), the sampled blocks by theirs, and the two are connected as a
discrete-time model at the sample time.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import control
import numpy as np
from scipy.linalg import block_diag

from cosim.analysis.evaluation import Evaluator
from cosim.analysis.jacobians import BlockJacobian, block_jacobian
from cosim.analysis.linearize import OperatingPoint
from cosim.core.diagram import Diagram, Wiring, resolve_output
from cosim.core.errors import DiagramError, LinearizationError
from cosim.core.mathops import FLOAT_MATH
from cosim.core.signals import parse_signal


@dataclass
class Signals:
    """The diagram's output elements, numbered: signal k is ``names[k]``."""

    names: list[str]
    start: dict[tuple[int, int], int]        # (block index, port index) -> first signal

    @classmethod
    def of(cls, wiring: Wiring) -> "Signals":
        names, start = [], {}
        for i, (name, block) in enumerate(zip(wiring.names, wiring.blocks)):
            for p, port in enumerate(block.output_ports):
                start[(i, p)] = len(names)
                names += [f"{name}.{port.name}[{k}]" for k in range(port.size)]
        return cls(names, start)

    def resolve(self, diagram: Diagram, wiring: Wiring, text: str, what: str) -> list[int]:
        """The signal numbers ``text`` names; a DiagramError naming ``what`` if it is not
        an output of the diagram."""
        try:
            ref = parse_signal(text)
        except DiagramError as error:
            raise DiagramError(f"{what} '{text}': {error.message}") from None
        if ref.block in diagram.blocks:
            block = diagram.blocks[ref.block]
            if block.output_index(ref.port) is None and block.input_index(ref.port) is not None:
                outputs = ", ".join(p.name for p in block.output_ports) or "none"
                raise DiagramError(f"{what} '{text}': {ref.block}.{ref.port} is an input; "
                                   f"name the output that feeds it (outputs of '{ref.block}': "
                                   f"{outputs})")
        try:
            name, port, elements = resolve_output(diagram, text)
        except DiagramError as error:
            raise DiagramError(f"{what}: {error.message}") from None
        i = wiring.names.index(name)
        p = wiring.blocks[i].output_index(port)
        first = self.start[(i, p)]
        return [first + k for k in range(wiring.blocks[i].output_ports[p].size)[elements]]


@dataclass
class LinearModel:
    """A linear model of a diagram and what it is: ``system`` (python-control, continuous
    or discrete with ``dt``), how each block was linearised, where it was opened."""

    system: control.StateSpace
    inputs: list[str]
    outputs: list[str]
    open_at: list[str]
    how: dict[str, str]
    sample_time: float | None = None
    notes: list[str] = field(default_factory=list)


def operating_values(wiring: Wiring, point: OperatingPoint) -> tuple[list, list]:
    """(states, outputs) of every block at the operating point, outputs as the wiring
    delivers them at (t, states), algebraic loops solved (``cosim.analysis.evaluation``)."""
    if wiring.loops and point.inputs:
        raise LinearizationError(
            f"the diagram has the algebraic {wiring.loops[0].description}: an operating "
            f"point with given inputs ({', '.join(point.inputs)}) is not supported with a "
            f"loop (give the states only: the loop is then solved there)")
    for name in point.states:
        if name not in wiring.names:
            raise DiagramError(f"operating point: unknown block '{name}'")
    states = []
    for name, block in zip(wiring.names, wiring.blocks):
        x = point.states.get(name, block.initial_state)
        if len(x) != block.state_size:
            raise LinearizationError(f"operating point: block '{name}' has "
                                     f"{block.state_size} state(s), got {len(x)}")
        states.append([float(v) for v in x])
    if wiring.loops:                      # solved as the master solves them
        return states, Evaluator(wiring).evaluate(point.t, states)[0]
    values = [[[0.0] * p.size for p in b.output_ports] for b in wiring.blocks]
    for i in wiring.schedule:
        u = block_inputs(wiring, point, values, i)
        block = wiring.blocks[i]           # a discrete state at its start (a delay's history)
        values[i] = [list(map(float, v)) for v in
                     block.call_outputs(FLOAT_MATH, point.t, states[i], u,
                                        block.initial_discrete_state)]
    return states, values


def block_inputs(wiring: Wiring, point: OperatingPoint, values: list, i: int) -> list:
    """Block i's inputs at the operating point: as wired, or as ``point.inputs`` sets them
    (``block.port``: values)."""
    name, block = wiring.names[i], wiring.blocks[i]
    u = []
    for slot, s in enumerate(wiring.sources[i]):
        given = point.inputs.get(f"{name}.{block.input_ports[slot].name}")
        u.append([float(v) for v in given] if given is not None
                 else values[s.block][s.port][s.elements])
    return u


def block_models(wiring: Wiring, point: OperatingPoint) -> list[BlockJacobian]:
    """Every block's Jacobians at the operating point."""
    for key in point.inputs:
        block, _, port = key.partition(".")
        if block not in wiring.names or \
                wiring.blocks[wiring.names.index(block)].input_index(port) is None:
            raise DiagramError(f"operating point: '{key}' is not an input port of the diagram")
    states, values = operating_values(wiring, point)
    models = []
    for i, block in enumerate(wiring.blocks):
        u = block_inputs(wiring, point, values, i)
        models.append(block_jacobian(block, point.t, states[i], u))
    return models


def reading_matrix(wiring: Wiring, signals: Signals) -> np.ndarray:
    """R: every block's inputs (stacked in block order) from the signals."""
    rows = []
    for i, block in enumerate(wiring.blocks):
        for slot, port in enumerate(block.input_ports):
            s = wiring.sources[i][slot]
            size = wiring.blocks[s.block].output_ports[s.port].size
            first = signals.start[(s.block, s.port)]
            rows += [first + k for k in range(size)[s.elements]]
    R = np.zeros((len(rows), len(signals.names)))
    R[np.arange(len(rows)), rows] = 1.0
    return R


def connect(models: Sequence[BlockJacobian], R: np.ndarray, P: np.ndarray, E: np.ndarray,
            Q: np.ndarray | None = None
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) from the inputs w to every signal y of blocks connected by
    u = R (P y + E w) + Q w; the blocks' signals are stacked in block order."""
    A = block_diag(*[m.A for m in models])
    B = block_diag(*[m.B for m in models])
    C = block_diag(*[m.C for m in models])
    D = block_diag(*[m.D for m in models])
    n_y = C.shape[0]
    W = R @ E if Q is None else R @ E + Q          # u = R P y + W w
    loop = np.eye(n_y) - D @ R @ P
    try:
        K = np.linalg.solve(loop, np.hstack([C, D @ W]))
    except np.linalg.LinAlgError:
        raise LinearizationError("the linearised algebraic loop is singular at the operating "
                                 "point (I - D R is not invertible): the loop has no unique "
                                 "solution there") from None
    Cy, Dy = K[:, :C.shape[1]], K[:, C.shape[1]:]
    A_closed = A + B @ R @ P @ Cy
    B_closed = B @ (R @ P @ Dy + W)
    return A_closed, B_closed, Cy, Dy


def selection(indices: Sequence[int], size: int) -> np.ndarray:
    """Rows of the identity picking ``indices`` out of ``size``."""
    S = np.zeros((len(indices), size))
    S[np.arange(len(indices)), list(indices)] = 1.0
    return S
