"""The transport delay (category continuous): y(t) = u(t - delay), from a stored history.

The history is the block's own discrete state, a shift register of fixed size: d[0] is the
time t_n of the newest sample, d[1] the number c of samples taken (at most N), then for
each element e the samples d[2 + e N + i] = u_e(t_n - i T), i = 0 .. N-1
(N = floor(max_delay / T) + 4, T the ``history_step``). A sample is taken at every
t = k T (a time event of the block, k = 1, 2, ...; ``history_events``: the master stores
it without recording an event), so the history is accepted once per accepted point and
is the same on every engine and in an exported FMU (the FMU's discrete state). It starts
as ``initial``; the first sample is u(t_start) itself (the engines apply the block's
time event at t_start too, before the first row), so node c - 1 is t_start (a multiple
of T) and node c, ``initial``, the input before it.

The output is ``initial`` for s = t - delay before t_start, else the 4-point Lagrange
interpolation (a cubic, error O(T^4)) of the history at s: with p = (t_n - s) / T, in
the interval j = floor(p), the nodes a .. a + 3 with a = j - 1 (clipped to 0 .. N - 4),
so that s lies between the two middle nodes, or a = j - 2 when node j + 2 would lie
before t_start (j + 2 > c - 1) (the kink or jump of u there is not interpolated across).
Since delay >= T, s <= t_n at every time of the
step after t_n: the output never reads the input of the current step, so ``y`` has no
feedthrough from ``u`` (only from the ``delay`` input of a variable delay) and a loop may
close through the block. The interval j is chosen among the few an output can fall in
(two for a fixed delay, floor(max_delay / T) + 1 for a variable one) with m.where, so the
equations trace; on floats the chosen one is computed directly, with the same operations.

Jumps (``watches_input_jumps``): at every point with events or sample instants the master
shows the block its input just before them (``BEFORE_EVENTS``: kept in d as u-) and just
after them (``AFTER_EVENTS``). A difference J = u+ - u- that is not 0 is a jump: it goes
into a free slot of ``max_jumps`` (pending, t_j, J) and into A, the sum of every jump so
far. The history stores the smooth part v = u - A (continuous across the jumps, so the
cubic never interpolates across one); the output is cubic(v)(t - tau) + B, B the sum of
the jumps delivered. The block's zero crossing t - (t_j + tau) of the earliest pending
jump (rising) lands the master on t_j + tau, where ``on_event`` moves every jump due
into B: the output jumps there, with two rows and a line in events.csv as at any event.
Without jumps A = B = 0 and the numbers are the ones before this existed, bit for bit.
A jump more than the slots hold stops the run with a reason naming the block.
"""
from __future__ import annotations

import math

from cosim.core.block import AFTER_EVENTS, BEFORE_EVENTS, TIME_EVENT, Block, Param, Reset
from cosim.core.mathops import FLOAT_MATH

#: two times closer than this times max(1, |t|) are one sample instant (as the master's)
_COINCIDENT = 1e-12
#: |p - (c - 1)| below this (in history steps) is s = t_start itself
_AT_START = 1e-9
#: the time of a free jump slot in the crossing's minimum (later than any run)
_NEVER = 1e300
#: the zero crossing that lands the master on a delayed jump
DELAYED_JUMP = "delayed_jump"


def lagrange4(p, a: int, v: list) -> object:
    """The cubic through (a + i, v[i]), i = 0..3, at position p (floats or traced)."""
    r = p - a
    r1, r2, r3 = r - 1.0, r - 2.0, r - 3.0
    return (-(r1 * r2 * r3) * v[0] / 6.0 + (r * r2 * r3) * v[1] / 2.0
            - (r * r1 * r3) * v[2] / 2.0 + (r * r1 * r2) * v[3] / 6.0)


class TransportDelay(Block):
    """y(t) = u(t - delay), initial before the input's history reaches back that far."""

    type_name = "transport_delay"
    doc = ("Transport delay: y(t) = u(t - delay), a cubic (4-point Lagrange) interpolation "
           "of the input stored every `history_step`; no feedthrough from `u` (delay >= "
           "history_step), so a loop may close through it. With `max_delay` the delay is "
           "an input `delay` (s). Input `u`, output `y`.")
    equations = ("y(t) = initial for t - tau < t_start; else, with p = (t_n - (t - tau)) / T "
                 "(t_n the newest sample, samples u_i = u(t_n - i T)), j = floor(p), "
                 "a = j - 1 (j - 2 if node j + 2 is before t_start; a in [0, N - 4]) and "
                 "r = p - a: y = -(r-1)(r-2)(r-3)/6 u_a + r(r-2)(r-3)/2 u_a+1 - "
                 "r(r-1)(r-3)/2 u_a+2 + r(r-1)(r-2)/6 u_a+3 (4-point Lagrange, error "
                 "O(T^4) for a smooth u); tau = delay, or clip(input delay, T, max_delay); "
                 "the first sample is u(t_start) itself. A jump J of u at an event (u "
                 "just after the point's events minus just before) is kept apart: the "
                 "history stores v = u - A (A the sum of the jumps so far), y = cubic(v) + "
                 "B (B the sum of the jumps delivered), each jump delivered into B at "
                 "t_j + tau. Linear model (cosim analyze): "
                 "e^(-tau s), exact in Bode and margins, a Pade approximant of order "
                 "`pade_order` as a state-space model")
    events = ("A sample of u is stored at t_start and at every t = k history_step (a time "
              "event the master lands on, recorded as no event). The master shows the "
              "block its input just before and just after the events and sample "
              "instants of every point (recorded as no event): a jump there (a step, a "
              "relay switching, a hold's new value) is stored with both sides and never "
              "interpolated across, and delivered sharp at t + delay by the zero crossing "
              "`delayed_jump` (t - (t_j + delay), rising): an event there, two rows, a "
              "line in events.csv (a unit step at 0.2503 s, T = 10 ms: the integral of "
              "the output exact, against 4.7e-3 off before). At most `max_jumps` jumps "
              "wait at once; one more stops the run (status stopped, the reason naming "
              "the block). A jump of u at t_start is `initial` to u(t_start), sharp too. "
              "A kink of u is interpolated across (second order there). In an exported "
              "FMU the jumps of signals inside it are kept; a change of the FMU's own "
              "inputs (set by the importer) counts as a jump only at one of its event "
              "points or sample instants, elsewhere it is sampled as a continuous "
              "signal.")
    example = {"delay": 0.5, "history_step": 0.01, "initial": 0.0}
    #: parameters a YAML entry leaves out that take the diagram's step (cosim.loading)
    step_defaults = ("history_step",)
    params = (Param("delay", "float", default=1.0, minimum=0.0, exclusive_minimum=True,
                    unit="s", structural=True,
                    doc="the delay tau (>= history_step); unused with max_delay"),
              Param("initial", "vector", default=[0.0],
                    doc="the input before t_start (the output until t_start + delay)"),
              Param("history_step", "float", minimum=0.0, exclusive_minimum=True, unit="s",
                    structural=True,
                    doc="the period T the input is stored at (in YAML, default: the "
                        "diagram's step)"),
              Param("max_delay", "float", default=None, minimum=0.0, exclusive_minimum=True,
                    unit="s", structural=True,
                    doc="if given: a variable delay read from the input `delay`, limited "
                        "to [history_step, max_delay]"),
              Param("pade_order", "int", default=3, minimum=1, maximum=10,
                    doc="order of the Pade approximant of e^(-tau s) in the linear model "
                        "(cosim analyze: poles, zeros, step; Bode and margins are exact)"),
              Param("max_jumps", "int", default=16, minimum=1, maximum=1000, structural=True,
                    doc="the most jumps of the input the block holds at once (those not "
                        "yet delivered at t + delay); one more stops the run, saying so"),
              Param("size", "int", default=None, minimum=1, structural=True,
                    doc="number of elements (default: the length of initial)"))

    def configure(self) -> None:
        p = self.p
        n = p.size or len(p.initial)
        step = p.history_step
        variable = p.max_delay is not None
        longest = p.max_delay if variable else p.delay
        name = "max_delay" if variable else "delay"
        if longest < step:
            raise self.fail(name, f"must be >= history_step = {step:g} s (the output reads "
                                  f"only stored samples: no feedthrough), got {longest:g}")
        if longest / step > 100_000:
            raise self.fail(name, f"needs {longest / step:.0f} stored samples per element "
                                  f"(at most 100000: a longer history_step)")
        self.n, self.variable = n, variable
        self.slots = int(math.floor(longest / step * (1.0 + 1e-12))) + 4
        self.add_input("u", n)
        if variable:
            self.add_input("delay", 1, unit="s")
        self.add_output("y", n, depends_on=["delay"] if variable else [])
        if variable:
            self.intervals = (0, self.slots - 4)
        else:
            top = int(math.floor(p.delay / step * (1.0 + 1e-12)))
            self.intervals = (max(top - 1, 0), min(top, self.slots - 4))
        initial = self.vector("initial", n)
        self.initial_values = [float(v) for v in initial]
        self.jumps = p.max_jumps
        self.add_zero_crossing(DELAYED_JUMP, "rising")
        # d: [t_n, c, samples], then (module docstring "Jumps") B, A, u before (n each) and
        # max_jumps slots [pending, t_j, J (n)]
        self.base = 2 + n * self.slots
        self.initial_discrete_state = ([0.0, 0.0] + [float(v) for v in initial
                                                     for _ in range(self.slots)]
                                       + [0.0] * (3 * n + self.jumps * (2 + n)))

    # -- for linear analysis (cosim.analysis.delays) ----------------------------------------
    @property
    def map_held_discrete(self) -> range:
        """The discrete-state entries of the jump bookkeeping (B, A, u before the events,
        the slots): the stability predictor's map holds them at their values (a small change
        of the state is no jump; cosim.analysis.hybrid_map)."""
        return range(self.base, len(self.initial_discrete_state))

    def transport_delay(self, u) -> float:
        """The delay tau (s) with the inputs ``u`` (an operating point's): ``delay``, or the
        input ``delay`` limited to [history_step, max_delay]. The linear model is
        e^(-tau s) per element (at a steady state y does not move with tau)."""
        return float(self._tau(FLOAT_MATH, u))

    # -- the equations ---------------------------------------------------------------------
    def _tau(self, m, u):
        p = self.p
        if not self.variable:
            return p.delay
        return m.clip(u[1][0], p.history_step, p.max_delay)

    def outputs(self, m, t, x, u, d):
        step, slots = self.p.history_step, self.slots
        position = (d[0] - t + self._tau(m, u)) / step
        low, high = self.intervals
        late = t - d[0]          # > 0: a stage of the segment after the newest sample
        delivered = self.base    # B: the jumps delivered so far, added to the smooth part
        return [[self._interpolate(m, position, d[1], d[2 + e * slots: 2 + (e + 1) * slots],
                                   low, high, self.initial_values[e], late) + d[delivered + e]
                 for e in range(self.n)]]

    def _interpolate(self, m, p, count, values: list, low: int, high: int, initial, late):
        """The history at position p (module docstring): ``initial`` before t_start (p >
        count - 1; at s = t_start itself too when ``late`` > 0, so that the last stage of
        the segment that ends at t_start + tau reads the left limit, not u(t_start)), else
        the cubic of interval clip(floor(p), low, high), its nodes not
        reaching before t_start where the history allows it."""
        def cubic(j: int, a: int):
            a = min(max(a, 0), self.slots - 4)
            return lagrange4(p, a, values[a:a + 4])

        def interval(j: int):
            # nodes j-1 .. j+2, or j-2 .. j+1 when node j+2 would be before t_start
            return m.where(count - (j + 2.5), cubic(j, j - 1), cubic(j, j - 2))
        start = p - (count - 1.0)                   # > 0: s before t_start
        if isinstance(p, float):
            if start - _AT_START > 0.0 or (start + _AT_START > 0.0 and late > 0.0):
                return initial
            j = min(max(math.floor(p), low), high)
            return cubic(j, j - 1) if count - (j + 2.5) > 0.0 else cubic(j, j - 2)
        y = interval(high)
        for j in range(high - 1, low - 1, -1):       # p < j + 1: interval j (or lower)
            y = m.where((j + 1) - p, interval(j), y)
        return m.where(start - _AT_START, initial,
                       m.where(start + _AT_START, m.where(late, initial, y), y))

    def next_time_event(self, t):
        step = self.p.history_step
        k = math.floor(t / step) + 1
        while k * step - t <= _COINCIDENT * max(1.0, abs(t)):
            k += 1
        return k * step

    history_events = True
    watches_input_jumps = True

    # -- jumps (module docstring "Jumps") --------------------------------------------------
    def _slot(self, k: int) -> int:
        """The index in d of jump slot k: [pending, t_j, J (n)]."""
        return self.base + 3 * self.n + k * (2 + self.n)

    def zero_crossings(self, m, t, x, u, d):
        """t - (t_j + tau) of the earliest jump not yet delivered (rising: the master lands
        on t_j + tau, which is 0 at that sum's float); -1e300 while none waits."""
        earliest = _NEVER
        for k in range(self.jumps):
            at = self._slot(k)
            earliest = m.min(earliest, m.where(d[at], d[at + 1], _NEVER))
        return [t - (earliest + self._tau(m, u))]

    @property
    def event_period(self) -> float:
        """The period (s) of its time events, the samples of the history (for the
        stability predictor's hyperperiod, ``cosim.analysis.map_period``)."""
        return self.p.history_step

    def on_event(self, m, t, x, u, d, event):
        if event == TIME_EVENT:
            return self._sample(m, t, u, d)
        if event == BEFORE_EVENTS:
            new = list(d)
            new[self.base + 2 * self.n:self.base + 3 * self.n] = list(u[0])
            return Reset(d=new)
        if event == AFTER_EVENTS:
            return self._note_jump(m, t, u, d)
        return self._deliver(m, t, u, d)

    def _sample(self, m, t, u, d):
        """The history shifted, the newest sample the smooth part u - A at t."""
        slots, seen = self.slots, self.base + self.n
        new = [t, m.min(d[1] + 1.0, float(slots))]
        for e in range(self.n):
            start = 2 + e * slots
            new += [u[0][e] - d[seen + e]] + list(d[start:start + slots - 1])
        return Reset(d=new + list(d[self.base:]))

    def _note_jump(self, m, t, u, d):
        """J = u (after the point's events) - u (before): if it is not 0, into the first
        free slot (pending, t_j = t) and A += J; a jump with every slot taken stops."""
        n, base = self.n, self.base
        jump = [u[0][e] - d[base + 2 * n + e] for e in range(n)]
        size = 0.0
        for v in jump:
            size = size + m.abs(v)
        jumped = m.where(size, 1.0, 0.0)
        new = list(d)
        taken = 0.0
        for k in range(self.jumps):
            at = self._slot(k)
            write = jumped * (1.0 - d[at]) * (1.0 - taken)
            taken = taken + write
            new[at] = d[at] + write
            new[at + 1] = m.where(write, t, d[at + 1])
            for e in range(n):
                new[at + 2 + e] = m.where(write, jump[e], d[at + 2 + e])
        for e in range(n):
            new[base + n + e] = d[base + n + e] + jump[e]
            new[base + 2 * n + e] = u[0][e]
        return Reset(d=new, stop=jumped * (1.0 - taken),
                     reason=f"block '{self.name}': more than max_jumps = {self.jumps} jumps "
                            f"of its input wait to be delivered at t + delay (raise "
                            f"max_jumps)")

    def _deliver(self, m, t, u, d):
        """At the crossing: every waiting jump with t_j <= t - tau added to B, its slot
        freed."""
        n, base, tau = self.n, self.base, self._tau(m, u)
        new = list(d)
        delivered = [d[base + e] for e in range(n)]
        for k in range(self.jumps):
            at = self._slot(k)
            due = d[at] * m.where((d[at + 1] + tau) - t, 0.0, 1.0)
            new[at] = d[at] - due
            for e in range(n):
                delivered[e] = delivered[e] + due * d[at + 2 + e]
        new[base:base + n] = delivered
        return Reset(d=new)
