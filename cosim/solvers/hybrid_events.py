"""What the hybrid master (``cosim.solvers.hybrid``) does at an event: the time events
first, then the crossings (native and model-exchange FMUs' indicators), ``on_event`` and
its ``Reset`` (an FMU's event mode), the outputs again, the event iteration up to
``max_event_iterations``; chattering and Zeno checks; the history blocks' quiet time
events (``_store_history``) and the input-jump watchers' looks (``_watch``). A mixin of
``HybridMaster``: its methods use the master's buffers, blocks and crossings."""
from __future__ import annotations

import math

from cosim.core.block import BEFORE_EVENTS, TIME_EVENT, Reset
from cosim.core.errors import SimulationError
from cosim.core.mathops import FLOAT_MATH
from cosim.solvers.discrete import coincident

#: more events than this within one communication step is chattering
MAX_EVENTS_PER_STEP = 10_000


class EventHandling:
    """The hybrid master's events (module docstring)."""

    def _events(self, t: float, z: list[float], fired: list[int], timed: list[int],
                fmu_events: list[tuple[int, str, str]] = ()) -> None:
        """The events at t: time events first, then crossings; resets, outputs again, and
        the event iteration until no crossing fires (module docstring). ``fmu_events``:
        the model-exchange FMUs' time and step events (block, kind, function)."""
        crossings = self.crossings
        before = crossings.side[:]
        crossings.accept(z)
        pending = [(i, TIME_EVENT, "time", "next_time_event") for i in timed]
        pending += [(i, kind, kind, function) for i, kind, function in fmu_events]
        pending += [(crossings.crossings[j].block, crossings.crossings[j].name,
                     "zero_crossing", crossings.crossings[j].name) for j in fired]
        fmus = self.me.indices if self.has_me else ()
        for _ in range(self.max_iterations):
            self._count(t, pending)
            resets, handled = [], set()
            for i, name, kind, function in pending:
                self.current = i
                self.events.append((t, self.names[i], kind, function))
                if i in fmus:                      # event mode: once per FMU and iteration
                    if i not in handled:
                        self.me.handle(t, i)
                        handled.add(i)
                    continue
                resets.append((i, name, self.blocks[i].call_on_event(
                    FLOAT_MATH, t, self.x[i], self.inputs_of(i), self.d[i], name)))
            changed = {i for i, name, reset in resets if self._apply(t, i, name, reset)}
            changed |= handled
            instants = self.now
            self.now = instants | (changed & self.held)   # a reset held block: evaluated
            self.evaluate_at(t)
            self.now = instants
            again = crossings.settle(before, z, self.crossing_values(t)) if len(crossings) \
                else []
            if not again:
                return
            pending = [(crossings.crossings[j].block, crossings.crossings[j].name,
                        "zero_crossing", crossings.crossings[j].name) for j in again]
        names = sorted({self.names[i] for i, _, _, _ in pending})
        raise SimulationError(f"the event iteration did not settle after "
                              f"max_event_iterations = {self.max_iterations} iterations at one "
                              f"instant (crossings of block(s) {', '.join(names)} keep firing)",
                              block=names[0], time=t)

    def _input_events(self, t: float) -> bool:
        """Model-exchange FMUs whose discrete inputs changed at the point t (just
        evaluated): their input events, the outputs again; whether there was one."""
        changed = self.me.input_events(t)
        for i in changed:
            self.events.append((t, self.names[i], "input", "discrete inputs"))
        if changed:
            self.evaluate_at(t)
        return bool(changed)

    def _count(self, t: float, pending: list) -> None:
        """Chattering and Zeno: a block's crossing events closer than min_event_interval,
        or too many events in one communication step, are a SimulationError."""
        self.events_in_step += len(pending)
        if self.events_in_step > MAX_EVENTS_PER_STEP:
            raise SimulationError(f"more than {MAX_EVENTS_PER_STEP} events within one "
                                  f"communication step (chattering)",
                                  block=self.names[pending[0][0]], time=t)
        window = self.min_interval * max(1.0, abs(t))
        for i, _, kind, function in pending:
            last = self.last_event.get(i)
            if kind == "zero_crossing" and last is not None and 0.0 < t - last <= window:
                raise SimulationError(f"crossing '{function}' fired {t - last:.3g} s after the "
                                      f"block's previous event, closer than min_event_interval "
                                      f"x max(1, |t|) = {window:.3g} s (chattering or Zeno)",
                                      block=self.names[i], time=t)
            if kind == "zero_crossing":
                self.last_event[i] = t

    def _apply(self, t: float, i: int, name: str, reset) -> bool:
        """Apply block i's Reset of its event ``name``; True if it changed x or d."""
        if reset is None:
            return False
        block, where = self.blocks[i], self.names[i]
        if not isinstance(reset, Reset):
            raise SimulationError(f"on_event returned {type(reset).__name__} (expected a Reset "
                                  f"or None)", block=where, time=t)
        if reset.stop and self.stop_reason is None:
            self.stop_reason = reset.reason or (f"block '{where}' asked to stop at its event "
                                                f"'{name}' at t = {t:.12g} s")
        changed = False
        for kind, new, size in (("x", reset.x, block.state_size),
                                ("d", reset.d, block.discrete_size)):
            if new is None:
                continue
            if len(new) != size:
                raise SimulationError(f"Reset({kind}=...) of event '{name}' has {len(new)} "
                                      f"value(s), for a state of {size}", block=where, time=t)
            (self.x if kind == "x" else self.d)[i] = [float(v) for v in new]
            changed = True
        return changed

    def _next_time_event(self, i: int, t: float) -> float | None:
        """Block i's next time event after t, checked to be after t."""
        self.current = i
        value = self.blocks[i].next_time_event(t)
        if value is None:
            return None
        value = float(value)
        if not value > t or coincident(value, t) or not math.isfinite(value):
            raise SimulationError(f"next_time_event({t:.12g}) returned {value!r}, not a time "
                                  f"after t", block=self.names[i], time=t)
        return value

    def _watch(self, t: float, which: str) -> None:
        """The ``watches_input_jumps`` blocks' look at their inputs at the point t, just
        before its events and instants (``BEFORE_EVENTS``, from outputs evaluated at t
        afresh, so that both looks see values computed alike) or just after them
        (``AFTER_EVENTS``): their Resets applied, recorded as no event."""
        if which == BEFORE_EVENTS:
            instants, self.now = self.now, set()
            self.evaluate_at(t)
            self.now = instants
        for i in self.watchers:
            self.current = i
            reset = self.blocks[i].call_on_event(FLOAT_MATH, t, self.x[i], self.inputs_of(i),
                                                 self.d[i], which)
            self._apply(t, i, which, reset)

    def _store_history(self, t: float, blocks: list[int]) -> None:
        """The time events of ``history_events`` blocks at t: their Resets of d applied,
        recorded as no event (Block.history_events); the outputs are evaluated after."""
        for i in blocks:
            self.current = i
            reset = self.blocks[i].call_on_event(FLOAT_MATH, t, self.x[i], self.inputs_of(i),
                                                 self.d[i], TIME_EVENT)
            self._apply(t, i, TIME_EVENT, reset)
