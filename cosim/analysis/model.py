"""``linear_model``: the linear model of a diagram from named input signals to named output
signals, loops opened at named signals (see ``cosim.analysis.interconnect``).

    model = linear_model(diagram, inputs=["controller.y"], outputs=["plant.y"],
                         open_at=["controller.y"])
    model.system          # control.StateSpace (discrete, dt = T, if blocks are sampled)

Python-control names cannot hold dots: the system's labels are ``block/port[i]``.
"""
from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator, Sequence

import control
import numpy as np

from cosim.analysis.interconnect import (LinearModel, Signals, block_models, connect,
                                         reading_matrix, selection)
from cosim.analysis.jacobians import BlockJacobian
from cosim.analysis.linearize import OperatingPoint
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import DiagramError, LinearizationError, UsageError


def _label(name: str) -> str:
    return name.replace(".", "/", 1)


def _indices(signals: Signals, diagram: Diagram, wiring: Wiring, texts: Sequence[str],
             what: str) -> list[int]:
    found: list[int] = []
    for text in texts:
        found += signals.resolve(diagram, wiring, text, what)
    return found


def sample_time_of(diagram: Diagram) -> float | None:
    """The one sample time of the diagram's sampled blocks (s), None if none is sampled;
    a LinearizationError for several rates."""
    times = sorted({o.sample_time for o in diagram.options.values() if o.sampled})
    if len(times) > 1:
        raise LinearizationError(f"blocks are sampled at several rates ({', '.join(f'{t:g}' for t in times)} s): "
                                 f"a multirate sampled-data model is not built; give them one "
                                 f"sample time")
    return times[0] if times else None


@contextmanager
def started(diagram: Diagram) -> Iterator[None]:
    """Model-exchange FMU blocks instantiated, initialised and joined to the continuous
    system (their states known, their equations callable) for the duration; stopped after."""
    fmus = [b for b in diagram.blocks.values() if b.self_stepping]
    try:
        for block in fmus:
            if not block.joins_continuous_system:
                raise LinearizationError(f"block '{block.name}' ({block.type_name}) steps "
                                         f"itself (a co-simulation FMU): it has no equations "
                                         f"to linearise; use its model-exchange version")
            block.start(diagram.settings.t_start, diagram.settings.step)
            block.join_continuous_system()
        yield
    finally:
        for block in fmus:
            block.stop()


def linear_model(diagram: Diagram, inputs: Sequence[str] = (), outputs: Sequence[str] = (),
                 open_at: Sequence[str] = (), point: OperatingPoint | None = None,
                 frozen: Sequence[str] = ()) -> LinearModel:
    """The linear model from ``inputs`` to ``outputs`` (signal names), opened at ``open_at``,
    about ``point`` (default: t_start and the initial states; ``point.inputs`` set block
    inputs there). ``frozen`` blocks keep their state at the point (it is not a state of the
    model). Model-exchange FMUs are started for it (``started``)."""
    if not outputs:
        raise UsageError("name at least one output signal (--output block.port)")
    with started(diagram):
        return _linear_model(diagram, inputs, outputs, open_at, point, frozen)


def _frozen(model: BlockJacobian) -> BlockJacobian:
    """A block's model without its states (they stay at the operating point)."""
    return BlockJacobian(np.zeros((0, 0)), np.zeros((0, model.B.shape[1])),
                         np.zeros((model.C.shape[0], 0)), model.D, model.how)


def _linear_model(diagram: Diagram, inputs: Sequence[str], outputs: Sequence[str],
                  open_at: Sequence[str], point: OperatingPoint | None,
                  frozen: Sequence[str] = ()) -> LinearModel:
    wiring = diagram.check()
    for name in frozen:
        if name not in diagram.blocks:
            raise DiagramError(f"unknown frozen block '{name}' (blocks: "
                               f"{', '.join(diagram.blocks)})")
    point = point or OperatingPoint(t=diagram.settings.t_start)
    signals = Signals.of(wiring)
    w_at = _indices(signals, diagram, wiring, inputs, "input")
    y_at = _indices(signals, diagram, wiring, outputs, "output")
    opened = _indices(signals, diagram, wiring, open_at, "opening")
    n = len(signals.names)
    E = selection(w_at, n).T
    P = np.eye(n)
    P[opened, opened] = 0.0
    models = [_frozen(m) if name in frozen else m
              for name, m in zip(wiring.names, block_models(wiring, point))]
    how = {name: m.how for name, m in zip(wiring.names, models)}
    T = sample_time_of(diagram)
    sampled = [i for i, name in enumerate(wiring.names)
               if diagram.options_of(name).sampled]
    notes: list[str] = [f"block '{name}': the FMU's Jacobians by finite differences (it "
                         f"does not provide directional derivatives)"
                         for name, block, m in zip(wiring.names, wiring.blocks, models)
                         if block.self_stepping and m.how == "finite differences"]
    if T is None:
        A, B, C, D = connect(models, reading_matrix(wiring, signals), P, E)
        states = _state_labels(wiring, [i for i, name in enumerate(wiring.names)
                                        if name not in frozen], models)
        dt = 0
    else:
        A, B, C, D, states = _sampled_data(wiring, signals, models, sampled, P, E, T, frozen)
        dt = T
        notes.append(f"sampled-data model at T = {T:g} s: the continuous part discretised "
                     f"by its zero-order hold (control.c2d, zoh) from the held outputs of "
                     f"the sampled blocks ({', '.join(wiring.names[i] for i in sampled)}) "
                     f"and the inputs, held over T; outputs at the sample instants")
    S = selection(y_at, n)
    labels = [_label(signals.names[k]) + ":in" for k in w_at]
    if not w_at:          # python-control cannot hold a (1, 0) D: one input that is zero
        B, D, labels = np.zeros((A.shape[0], 1)), np.zeros((n, 1)), ["none"]
    system = control.ss(A, B, S @ C, S @ D, dt, states=states, inputs=labels,
                        outputs=[_label(signals.names[k]) for k in y_at])
    return LinearModel(system, [signals.names[k] for k in w_at],
                       [signals.names[k] for k in y_at],
                       [signals.names[k] for k in opened], how, T, notes)


def _state_labels(wiring: Wiring, members, models=None) -> list[str]:
    """Block i's states i/x[k]; a model's own where it has more (a delay's Pade states)."""
    return [f"{wiring.names[i]}/x[{k}]" for i in members
            for k in range(wiring.blocks[i].state_size if models is None
                           else models[i].A.shape[0])]


def _discretised(model: BlockJacobian, T: float) -> BlockJacobian:
    if not model.A.size:
        return model
    d = control.c2d(control.ss(model.A, model.B, model.C, model.D), T, method="zoh")
    return BlockJacobian(*(np.asarray(M, dtype=float) for M in (d.A, d.B, d.C, d.D)),
                         how=model.how)


def _sampled_data(wiring: Wiring, signals: Signals, models: list[BlockJacobian],
                  sampled: list[int], P: np.ndarray, E: np.ndarray, T: float,
                  frozen: Sequence[str] = ()):
    """(A, B, C, D, state labels) of the discrete-time model at T (see module doc of
    ``cosim.analysis.interconnect``), C and D to every signal in the global order."""
    n, n_w = len(signals.names), E.shape[1]
    is_sampled = np.zeros(n, dtype=bool)
    for i in sampled:
        for p, port in enumerate(wiring.blocks[i].output_ports):
            first = signals.start[(i, p)]
            is_sampled[first:first + port.size] = True
    held = np.nonzero(is_sampled)[0]
    cont = np.nonzero(~is_sampled)[0]
    # pass 1: the continuous part, the sampled blocks' (seen) outputs as inputs v
    silent = [BlockJacobian(np.zeros((0, 0)), np.zeros((0, m.B.shape[1])),
                            np.zeros((m.C.shape[0], 0)), np.zeros_like(m.D), m.how)
              if i in sampled else m for i, m in enumerate(models)]
    E_v = selection(held, n).T
    E_1 = np.hstack([E_v, E * (~is_sampled)[:, None]])
    R = reading_matrix(wiring, signals)
    A1, B1, C1, D1 = connect(silent, R, P, E_1)
    continuous_part = control.ss(A1, B1, C1[cont], D1[cont])
    d = control.c2d(continuous_part, T, method="zoh") if A1.size else continuous_part
    part = BlockJacobian(*(np.atleast_2d(np.asarray(M, dtype=float)).reshape(s) for M, s in
                           zip((d.A, d.B, d.C, d.D),
                               (A1.shape, B1.shape, (len(cont), A1.shape[0]),
                                (len(cont), B1.shape[1])))), how="continuous part")
    # pass 2: signals reordered (continuous ones, then the sampled blocks' in block order)
    order = np.concatenate([cont, held]).astype(int)
    permute = selection(order, n)                   # new = permute @ old
    units = [part] + [_discretised(models[i], T) for i in sampled]
    R_s = reading_matrix(wiring, signals)
    rows_of = _input_rows(wiring)
    # the continuous part reads v (the seen sampled signals), then w itself (injections at
    # continuous signals, already in pass 1); the sampled blocks read the signals
    R_2 = np.vstack([selection(held, n), np.zeros((n_w, n))]
                    + [R_s[rows_of[i]] for i in sampled]) @ permute.T
    Q_2 = np.zeros((R_2.shape[0], n_w))
    Q_2[len(held):len(held) + n_w, :] = np.eye(n_w)
    P_2 = permute @ P @ permute.T
    A, B, C, D = connect(units, R_2, P_2, permute @ E, Q_2)
    kept = [i for i in range(len(models)) if wiring.names[i] not in frozen]
    states = _state_labels(wiring, [i for i in kept if i not in sampled], models)
    states += _state_labels(wiring, [i for i in sampled if i in kept], models)
    return A, B, permute.T @ C, permute.T @ D, states


def _input_rows(wiring: Wiring) -> dict[int, list[int]]:
    """The rows of the reading matrix that are block i's inputs."""
    rows, start = {}, 0
    for i, block in enumerate(wiring.blocks):
        size = sum(p.size for p in block.input_ports)
        rows[i] = list(range(start, start + size))
        start += size
    return rows
