"""Co-simulation FMUs (blocks that step themselves) inside a hybrid diagram.

A co-simulation FMU is a communication-step block: the hybrid master
(``cosim.solvers.hybrid``) steps it over each of its segments, from the point it starts at
to the next point known in advance (the communication grid point, a sample instant or a
time event: ``min(grid, upcoming)``), so a discrete controller's new output reaches the
FMU at the controller's instant, not at the next grid point. Its inputs over a segment
are those of the continuous master: the mean of their extrapolation, the held ones
(piecewise-constant sources: discrete blocks, modes, ``cosim.solvers.held_sources``)
their value at the segment's start. Within the segment the other blocks see the FMU's
outputs extrapolated from its past points (as at the continuous master's stages); at the
segment's end its own. On ``coupling: jacobi`` (``cosim.solvers.hybrid_jacobi``) every
input is held at its value at the segment's start, and the other blocks read the FMU's
outputs of the segment's start (held) until its end.

A zero crossing located inside the segment (at t_e before its end) ends it there: if every
FMU can save its state (``canGetAndSetFMUstate``), each is rolled back to the segment's
start and stepped again to t_e, so it sees the event at its time; otherwise the FMUs stay
ahead, at the segment's end, the points before it evaluated with their extrapolated
outputs, and they see the event's consequences from their next step (docs/master.md).

Points closer than ``MIN_SPACING`` x step to the last one replace it in the extrapolation
history (a point 1e-12 s after an event would otherwise turn rounding into slopes).
"""
from __future__ import annotations

from cosim.solvers.discrete import coincident
from cosim.solvers.extrapolation import Extrapolator

#: a point closer than this fraction of the communication step to the last one replaces it
MIN_SPACING = 1e-2


def _push(history: Extrapolator, t: float, values: list[float], spacing: float) -> None:
    """Add the point (t, values), or replace the newest one if it is closer than
    ``spacing`` (s)."""
    if history.times and t - history.times[0] < spacing:
        history.times[0], history.values[0] = t, values
        history.restore(history.times, history.values)
    else:
        history.push(t, values)


class SteppedFmus:
    """The hybrid master's co-simulation FMUs (``_SteppedBlock``s of the continuous
    master): their step over a segment and their rollback to a located event."""

    def __init__(self, stepped: list, wiring, h: float, t_start: float):
        self.stepped = stepped
        self.indices = {b.index for b in stepped}
        self.spacing = MIN_SPACING * h
        self.until = t_start                     # the time the FMUs have reached (s)
        self.can_roll_back = bool(stepped) and all(
            getattr(wiring.blocks[b.index], "can_save_state", lambda: False)()
            for b in stepped)
        if self.can_roll_back:
            for b in stepped:
                wiring.blocks[b.index].allow_rollback()
        self._saved: list | None = None
        self._start = t_start

    def __bool__(self) -> bool:
        return bool(self.stepped)

    def arrived(self, t: float) -> bool:
        """Whether the FMUs are at t (their own outputs are the ones at t)."""
        return coincident(t, self.until)

    def step(self, master, t: float, target: float) -> None:
        """Every FMU's step from t (the point just evaluated) to target (s)."""
        values = master.values
        self._saved = None
        if self.can_roll_back:
            self._saved = [(b.block.save_state(), list(b.outputs.times), list(b.outputs.values),
                            list(b.inputs.times), list(b.inputs.values)) for b in self.stepped]
        self._start = t
        self._points = [([e for port in values[b.index] for e in port],
                         [e for s, p, elements in b.sources for e in values[s][p][elements]])
                        for b in self.stepped]
        self._take(master, t, target)

    def _take(self, master, t: float, target: float) -> None:
        """Every FMU's step from t to target with the inputs of ``self._points``: their
        extrapolation's mean, or, on the held-input (Jacobi) master, their values at t."""
        for b, (outputs, now) in zip(self.stepped, self._points):
            master.current = b.index
            _push(b.outputs, t, outputs, self.spacing)
            _push(b.inputs, t, now, self.spacing)
            if master.holds_inputs:
                inputs = list(now)
            else:
                inputs = list(b.inputs.mean(t, target - t))
                for k in b.held:
                    inputs[k] = now[k]
            b.block.advance(t, target - t, _ports(inputs, b.input_sizes))
        self.until = target

    def roll_back(self, master, t_event: float) -> bool:
        """The FMUs back at the segment's start and stepped to t_event (s) instead; False
        (nothing done) if they cannot save their state."""
        if self._saved is None:
            return False
        for b, (state, out_t, out_v, in_t, in_v) in zip(self.stepped, self._saved):
            master.current = b.index
            b.block.restore_state(state)
            b.block.discard_state(state)
            b.outputs.restore(out_t, out_v)
            b.inputs.restore(in_t, in_v)
        self._saved = None
        self._take(master, self._start, t_event)
        return True

    def discard(self) -> None:
        """Free the states saved for a rollback that was not needed."""
        if self._saved is not None:
            for b, entry in zip(self.stepped, self._saved):
                b.block.discard_state(entry[0])
        self._saved = None


def _ports(flat: list[float], sizes: list[int]) -> list[list[float]]:
    """A flat list cut into one list per port."""
    result, start = [], 0
    for size in sizes:
        result.append(flat[start:start + size])
        start += size
    return result
