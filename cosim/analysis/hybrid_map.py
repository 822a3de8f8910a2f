"""The hybrid master's step as a function of the map's state, for the stability predictor
(``cosim.analysis.stability``) on diagrams with hybrid blocks (discrete states, sample
instants, zero crossings, time events: ``cosim.solvers.hybrid``).

The master the run uses (``HybridMaster`` on the continuous coupling,
``JacobiHybridMaster``, ``GaussSeidelHybridMaster``) is run from t_start to the operating
point's grid point k0 (its own trajectory: every clock, time event and crossing side as
the run has them there) and saved. The map's state after the point k0 has been processed
(events, outputs, updates) is

* every block's continuous state x;
* every block's discrete state d (unit delays, sampled controllers' states, a transport
  delay's history and its bookkeeping, modes, sources' levels);
* the held outputs of the blocks evaluated only at their instants (discrete blocks,
  sampled continuous blocks): what the coming segments read of them until their next
  instant. Over a hyperperiod from an instant of every block they are recomputed before
  they are read (columns of zeros); with sample offsets they are the state.

``HybridStepMap.advance`` restores the saved master, writes a state vector into it, lets
the blocks evaluated at every point evaluate their outputs at k0 again (the exchange at
the point, from the perturbed state), runs the master's own ``advance`` over ``n``
communication steps and reads the vector back. Events in between are the master's (a
crossing that fires under a perturbation is located as in a run); the nominal map's
events are kept (``events``): a zero crossing or a mode switching inside the map's span
means the linearisation is not that of one mode.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from cosim.core.diagram import Diagram

#: attributes of the hybrid master that change as it runs (data only), saved and restored
_RUNNING = ("k", "t", "z", "upcoming", "epoch", "next_time", "last_event", "events_in_step",
            "stop_reason", "now", "time", "current", "probing", "steps_taken",
            "held_values", "held_inputs", "swept")
#: the buffers other objects hold references to: restored in place
_BUFFERS = ("x", "d", "values", "inputs")


def master_class(coupling: str):
    """The hybrid master class the interpreted engine runs a hybrid diagram on."""
    from cosim.solvers.hybrid import HybridMaster

    if coupling == "jacobi":
        from cosim.solvers.hybrid_jacobi import JacobiHybridMaster
        return JacobiHybridMaster
    if coupling == "gauss-seidel":
        from cosim.solvers.hybrid_gauss_seidel import GaussSeidelHybridMaster
        return GaussSeidelHybridMaster
    return HybridMaster


@dataclasses.dataclass(frozen=True)
class Entry:
    """One element of the map's state: kind (x, d or held), block name, element."""

    kind: str
    block: str
    element: int

    def label(self) -> str:
        """``pid.x[0]``, ``sensor.d[3]``, ``ctrl.y[0] (held)``."""
        if self.kind == "held":
            return f"{self.block}.held[{self.element}]"
        return f"{self.block}.{self.kind}[{self.element}]"


class HybridStepMap:
    """The hybrid master's ``n`` communication steps from grid point ``k0`` (after it is
    processed) as a function of the map's state vector (module docstring). ``states``
    (by block name) replace the initial continuous states when k0 is 0; at a later point
    the master's own run to it gives x and d (the operating point of a run, ``--at``);
    ``start``: the saved state of another map at k0 (of the same diagram), taken instead
    of running there (the exact reference map starts where the master's run is)."""

    def __init__(self, diagram: Diagram, k0: int, n: int,
                 states: dict[str, list[float]] | None = None, master=None,
                 start: dict | None = None):
        settings = diagram.settings
        settings = dataclasses.replace(settings, t_end=settings.t_start
                                       + (k0 + n + 1) * settings.step,
                                       error_estimate="none")
        diagram = dataclasses.replace(diagram, settings=settings)
        self.wiring = wiring = diagram.check()
        self.k0, self.n = k0, n
        cls = master or master_class(settings.coupling)
        self.master = m = cls(diagram, wiring)
        m.stiffness_due = None                 # no stiffness warning from the probes
        m.bound = float("inf")                 # divergence is the map's to judge
        names, blocks = wiring.names, wiring.blocks
        if states and k0 == 0:
            for i, name in enumerate(names):
                if name in states:
                    m.x[i] = [float(v) for v in states[name]]
        m.begin(_no_record)
        if start is not None:                  # another map's master at k0: its state
            self.saved = start
            self._restore()
        while m.k < k0:
            m.advance(_no_record)
        self.t0 = settings.t_start + k0 * settings.step
        self.held = sorted(m.held)
        self.entries = ([Entry("x", names[i], j) for i, b in enumerate(blocks)
                         for j in range(len(m.x[i]))]
                        + [Entry("d", names[i], j) for i, b in enumerate(blocks)
                           for j in range(len(m.d[i]))]
                        + [Entry("held", names[i], j) for i in self.held
                           for j in range(sum(len(p) for p in m.values[i]))])
        #: the discrete entries a block keeps for events only (``map_held_discrete``: a
        #: transport delay's jump bookkeeping), held at their values by ``hybrid_phi``
        self.bookkeeping = {(names[i], j) for i, b in enumerate(blocks)
                            for j in getattr(b, "map_held_discrete", ())}
        self.saved = self._save()
        self.events: list = []

    # -- saving and restoring the master ---------------------------------------------
    def _save(self) -> dict:
        m = self.master
        saved = {name: _copy(getattr(m, name)) for name in _RUNNING + _BUFFERS
                 if hasattr(m, name)}
        saved["clocks"] = [c.j for c in m.clocks]
        saved["crossings"] = _copy((m.crossings.side, m.crossings.zero,
                                            m.crossings.at_zero))
        saved["events"] = len(m.events)
        return saved

    def _restore(self) -> None:
        m, saved = self.master, self.saved
        for name in _BUFFERS:
            getattr(m, name)[:] = _copy(saved[name])
        for name in _RUNNING:
            if name in saved:
                setattr(m, name, _copy(saved[name]))
        for clock, j in zip(m.clocks, saved["clocks"]):
            clock.j = j
        m.crossings.side, m.crossings.zero, m.crossings.at_zero = _copy(
            saved["crossings"])
        del m.events[saved["events"]:]
        m.system.t_now = None

    def _exchange(self) -> None:
        """The outputs at k0 of the blocks evaluated at every point, from the state the
        buffers hold (held blocks keep theirs), and the crossings' values there."""
        m = self.master
        m.now = set()
        m.evaluate_at(m.t)
        m.system.t_now = None
        if len(m.crossings):
            m.z = m.crossing_values(m.t)
        if hasattr(m, "held_values"):
            m.hold_inputs()

    # -- the state vector ------------------------------------------------------------
    def vector(self) -> np.ndarray:
        """The master's state (x, d, held outputs) as the map's vector."""
        m = self.master
        parts = [v for x in m.x for v in x] + [v for d in m.d for v in d]
        for i in self.held:
            parts += [e for port in m.values[i] for e in port]
        return np.array(parts, dtype=float)

    def _write(self, z: np.ndarray) -> None:
        m, start = self.master, 0
        for i, x in enumerate(m.x):
            m.x[i] = z[start:start + len(x)].tolist()
            start += len(x)
        for i, d in enumerate(m.d):
            m.d[i] = z[start:start + len(d)].tolist()
            start += len(d)
        for i in self.held:
            ports = []
            for port in m.values[i]:
                ports.append(z[start:start + len(port)].tolist())
                start += len(port)
            m.values[i] = ports

    def initial(self) -> np.ndarray:
        """The state at the operating point (after k0 is processed)."""
        self._restore()
        return self.vector()

    def advance(self, z: np.ndarray) -> np.ndarray:
        """The state after ``n`` communication steps of the master from ``z`` at k0."""
        self._restore()
        self._write(z)
        self._exchange()
        m = self.master
        while m.k < self.k0 + self.n and m.stop_reason is None:
            m.advance(_no_record)
        self.events = m.events[self.saved["events"]:]
        return self.vector()


def _copy(value):
    """A copy of nested lists, tuples, dicts and sets of numbers (deepcopy's result, fast:
    the map restores the master once per evaluation)."""
    kind = type(value)
    if kind is list:
        if value and type(value[0]) is float:
            return value[:]
        return [_copy(v) for v in value]
    if kind is tuple:
        return tuple(_copy(v) for v in value)
    if kind is dict:
        return {k: _copy(v) for k, v in value.items()}
    if kind is set:
        return set(value)
    return value


def _no_record(t: float, values: list, grid: bool) -> None:
    """The master's record callback: the map keeps no rows."""


#: a discrete-state entry whose row of the map is e_j to this is held (module docstring)
HELD_TOLERANCE = 1e-9


@dataclasses.dataclass
class HybridPhi:
    """The hybrid master's map about the operating point: ``phi`` over the ``kept``
    entries; ``held``: the discrete-state entries the map leaves as they are whatever the
    state (modes, sources' levels, counters), with their values, held at the point."""

    phi: np.ndarray
    kept: list[Entry]
    held: list[tuple[Entry, float]]
    events: list                   # the nominal map's events (time, block, kind, name)
    modes: list[str]               # each switching block's mode at the point
    start: dict                    # the master's saved state at the point
    distance: float                # the smallest |crossing value| there


def hybrid_phi(diagram: Diagram, k0: int, n: int, states: dict | None,
               jacobian, start: dict | None = None) -> HybridPhi:
    """Phi of the hybrid master over ``n`` steps from grid point ``k0`` (``jacobian``:
    the central differences of ``cosim.analysis.linearize``; ``start``: as for
    ``HybridStepMap``). A discrete-state entry whose
    row is e_j (it keeps its value whatever the state: a mode, a source's level, a
    counter) is held at its value: its eigenvalue 1 is not a motion of the map. So are the
    entries a block keeps for its events only (``map_held_discrete``: a transport delay's
    jumps, their flags and times): a small change of the state is no jump, and central
    differences of a flag are meaningless."""
    from cosim.analysis.operating_modes import operating_modes

    stepper = HybridStepMap(diagram, k0, n, states, start=start)
    z0 = stepper.initial()
    stepper.advance(z0)                     # the point as the map starts from it
    stepper._restore()
    stepper._write(z0)
    stepper._exchange()
    modes, distance = operating_modes(stepper.master)
    stepper.advance(z0)
    events = list(stepper.events)
    phi = jacobian(stepper.advance, z0)
    identity = np.eye(len(z0))
    held_rows = [j for j, entry in enumerate(stepper.entries) if entry.kind == "d"
                 and ((entry.block, entry.element) in stepper.bookkeeping
                      or np.max(np.abs(phi[j] - identity[j])) <= HELD_TOLERANCE)]
    kept = [j for j in range(len(z0)) if j not in set(held_rows)]
    return HybridPhi(phi[np.ix_(kept, kept)], [stepper.entries[j] for j in kept],
                     [(stepper.entries[j], float(z0[j])) for j in held_rows], events,
                     modes, stepper.saved, distance)
