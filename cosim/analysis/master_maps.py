"""The master's step as a function of the map's state vector, for the stability predictor
(``cosim.analysis.stability``): ``MapLayout`` cuts the vector into the blocks' states (and
the identified FMUs' realisations and extrapolation histories); ``continuous_map`` and
``held_map`` run the master (continuous coupling; Jacobi or Gauss-Seidel) over ``n``
communication steps from step ``k0`` and give the vector back.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim.core.block import Block
from cosim.core.diagram import Diagram
from cosim.core.mathops import FLOAT_MATH


def _stack(states: list[list[float]]) -> np.ndarray:
    return np.array([v for x in states for v in x], dtype=float)


def _unstack(z: np.ndarray, template: list[list[float]]) -> list[list[float]]:
    out, start = [], 0
    for x in template:
        out.append([float(v) for v in z[start:start + len(x)]])
        start += len(x)
    return out


@dataclass
class MapLayout:
    """How the map's state vector is cut: the native states (one list per block), then per
    identified FMU its realisation's state z, then (continuous coupling) its extrapolation
    history: ``order`` past output points, then ``order`` past input points, newest first."""

    template: list[list[float]]
    #: (index, block, order): each block a ``cs_fmu_map.SteppedSurrogate`` (not imported:
    #: cs_fmu_map runs the master through this module)
    surrogates: list[tuple[int, Block, int]]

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


def continuous_map(diagram: Diagram, wiring, k0: int, n: int, layout: MapLayout):
    """The continuous master's ``n`` steps from step ``k0``: vector -> vector."""
    from cosim.solvers.continuous import ContinuousMaster

    h, t_start = diagram.settings.step, diagram.settings.t_start

    def advance(z: np.ndarray) -> np.ndarray:
        master = ContinuousMaster(diagram, wiring)
        master.stiffness_due = None                # no stiffness warning from the probes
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


def held_map(diagram: Diagram, wiring, k0: int, n: int, layout: MapLayout):
    """The held-input master's (Jacobi, Gauss-Seidel) ``n`` steps from ``k0``."""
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
