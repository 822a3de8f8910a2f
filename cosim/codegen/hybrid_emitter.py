"""The C of a hybrid model (``GroupModel.hybrid``, ``cosim.codegen.hybrid_group``, with its
``cosim.codegen.hybrid_schedule``): the functions and tables ``runtime/cosim_hybrid.c``
(the hybrid master in C) calls.

    model_h_outputs(p, t, x, u, d, yh, y)       every output (discrete blocks' held ones)
    model_h_derivatives(p, t, x, u, d, yh, dx)  dx/dt, the outputs inside the group
                                                 evaluated again (continuous coupling)
    model_h_crossings(p, t, x, u, d, yh, z)     the zero-crossing functions
    model_h_held(now, p, t, x, u, d, yh)        the held outputs of the discrete blocks
                                                 whose clock is in ``now``, in order
    model_h_update(c, p, t, x, u, d, yh, dn)    clock c's block's update, into dn
    model_h_event(e, p, t, x, u, d, yh, xn, dn, set)  event e's Reset into xn, dn;
                                                 returns whether it stops the run
    model_h_watch(phase, p, t, x, u, d, yh, dn, reason)  the input-jump watchers' Resets
                                                 before (phase 0) or after (1) a point's
                                                 events into dn (runtime/cosim_jumps.c);
                                                 the index of one asking to stop, or -1

``d`` the discrete states, ``yh`` the held outputs; events: the crossings in order, then
one time event per block with ``next_time_event``.
"""
from __future__ import annotations

from dataclasses import dataclass

from cosim.codegen.c_emitter import (
    _array,
    _c_string,
    _function,
    c_literal,
    emit_assignments,
)
from cosim.codegen.hybrid_group import GroupReset, HeldOutputs
from cosim.codegen.hybrid_schedule import HybridSchedule
from cosim.codegen.symbolic import Expr, symbol
from cosim.core.hybrid import AFTER_EVENTS, BEFORE_EVENTS, TIME_EVENT

ARGS = "const double *p, double t, const double *x, const double *u, const double *d, " \
       "const double *yh"
ARG_NAMES = ("p", "t", "x", "u", "d", "yh")
DIRECTION_CODES = {"rising": 1, "falling": -1, "either": 0}


@dataclass
class _Clock:
    """A discrete block's instants, update and held outputs, for the C tables."""

    block: int
    name: str
    period: float
    offset: float
    d_offset: int
    update: list[Expr]
    held: HeldOutputs | None


def _events(model) -> list[tuple[int, str, GroupReset]]:
    """(block index, event name, Reset) of every event: the crossings in order, then one
    time event per block with next_time_event."""
    hybrid = model.hybrid
    resets = {(r.block, r.event): r for r in hybrid.events}
    events = [(model.names.index(c.block), c.name, resets[(c.block, c.name)])
              for c in hybrid.crossings]
    events += [(model.names.index(b), TIME_EVENT, resets[(b, TIME_EVENT)])
               for b in hybrid.time_event_blocks]
    return events


def _clocks(model, schedule: HybridSchedule) -> list[_Clock]:
    held = {h.block: h for h in model.hybrid.held}
    return [_Clock(model.names.index(u.block), u.block, *schedule.periods[u.block], u.offset,
                   u.exprs, held.get(u.block)) for u in model.hybrid.updates]


def hybrid_header(model, schedule: HybridSchedule) -> str:
    """The defines and declarations model.h adds for a hybrid model."""
    hybrid = model.hybrid
    return f"""
/* hybrid: discrete states, held outputs, crossings, clocks, time events (cosim_hybrid.c) */
#define MODEL_HYBRID 1
#define MODEL_ND {len(hybrid.discrete_start)}
#define MODEL_NH {hybrid.held_size}
#define MODEL_NCLOCK {len(hybrid.updates)}
#define MODEL_NTIMED {len(hybrid.time_event_blocks)}
#define MODEL_NEVENTS {len(hybrid.crossings) + len(hybrid.time_event_blocks)}
#define MODEL_NBLOCKS {len(model.names)}
#define MODEL_NWATCH {len(_watchers(model))}
#define MODEL_EVENT_TOLERANCE {c_literal(schedule.event_tolerance)}
#define MODEL_MAX_EVENT_ITERATIONS {int(schedule.max_event_iterations)}
#define MODEL_MIN_EVENT_INTERVAL {c_literal(schedule.min_event_interval)}

extern const double model_discrete_start[MODEL_ARRAY(MODEL_ND)];
extern const int model_crossing_direction[MODEL_ARRAY(MODEL_NZ)];
extern const int model_event_block[MODEL_ARRAY(MODEL_NEVENTS)];
extern const char *const model_event_names[MODEL_ARRAY(MODEL_NEVENTS)];
extern const char *const model_block_names[MODEL_ARRAY(MODEL_NBLOCKS)];
extern const double model_clock_period[MODEL_ARRAY(MODEL_NCLOCK)];
extern const double model_clock_offset[MODEL_ARRAY(MODEL_NCLOCK)];
extern const int model_clock_block[MODEL_ARRAY(MODEL_NCLOCK)];
extern const int model_timed_first[MODEL_ARRAY(MODEL_NTIMED)];
extern const int model_timed_count[MODEL_ARRAY(MODEL_NTIMED)];
extern const int model_timed_quiet[MODEL_ARRAY(MODEL_NTIMED)];
extern const double model_timed_times[];

void model_h_outputs({ARGS}, double *y);
void model_h_derivatives({ARGS}, double *dx);
void model_h_crossings({ARGS}, double *z);
void model_h_held(const int *now, const double *p, double t, const double *x, const double *u,
                  const double *d, double *yh);
void model_h_update(int c, {ARGS}, double *dn);
int model_h_event(int e, {ARGS}, double *xn, double *dn, int *set);
int model_h_watch(int phase, {ARGS}, double *dn, const char **reason);
"""


def hybrid_source(model, schedule: HybridSchedule) -> list[str]:
    """The tables and functions of model.c for a hybrid GroupModel."""
    hybrid = model.hybrid
    events, clocks = _events(model), _clocks(model, schedule)
    times, first, counts = [], [], []
    for name in hybrid.time_event_blocks:
        first.append(len(times))
        counts.append(len(schedule.time_events[name]))
        times += schedule.time_events[name]
    return [
        _array("model_discrete_start", hybrid.discrete_start, "const double"),
        _int_array("model_crossing_direction",
                   [DIRECTION_CODES[c.direction] for c in hybrid.crossings]),
        _int_array("model_event_block", [b for b, _, _ in events]),
        "const char *const model_event_names[MODEL_ARRAY(MODEL_NEVENTS)] = {"
        + (", ".join(_c_string(n) for _, n, _ in events) or "0") + "};",
        "const char *const model_block_names[MODEL_ARRAY(MODEL_NBLOCKS)] = {"
        + ", ".join(_c_string(n) for n in model.names) + "};",
        _array("model_clock_period", [c.period for c in clocks], "const double"),
        _array("model_clock_offset", [c.offset for c in clocks], "const double"),
        _int_array("model_clock_block", [c.block for c in clocks]),
        _int_array("model_timed_first", first),
        _int_array("model_timed_count", counts),
        _int_array("model_timed_quiet", [int(name in hybrid.history_blocks)
                                         for name in hybrid.time_event_blocks]),
        _array("model_timed_times", times, "const double"), "",
        _function(f"void model_h_outputs({ARGS}, double *y)",
                  emit_assignments(model.output_exprs,
                                   [f"y[{k}]" for k in range(len(model.outputs))]),
                  *ARG_NAMES, "y"),
        _function(f"void model_h_derivatives({ARGS}, double *dx)",
                  emit_assignments(model.derivative_exprs,
                                   [f"dx[{k}]" for k in range(len(model.states))]),
                  *ARG_NAMES, "dx"),
        _function(f"void model_h_crossings({ARGS}, double *z)",
                  emit_assignments([c.expr for c in hybrid.crossings],
                                   [f"z[{k}]" for k in range(len(hybrid.crossings))]),
                  *ARG_NAMES, "z"),
        _held_function(clocks),
        _update_function(clocks),
        _event_function(events),
        _watch_function(model),
    ]


def _int_array(name: str, values: list[int]) -> str:
    return f"const int {name}[{max(1, len(values))}] = {{{', '.join(map(str, values)) or '0'}}};"


def _held_function(clocks: list[_Clock]) -> str:
    body = []
    for c, clock in enumerate(clocks):
        if clock.held is None:
            continue
        body.append(f"    if (now[{c}]) {{ /* {clock.name} */")
        body += emit_assignments(clock.held.exprs, [f"yh[{clock.held.offset + k}]"
                                                    for k in range(len(clock.held.exprs))],
                                 indent="        ")
        body.append("    }")
    return _function("void model_h_held(const int *now, const double *p, double t, "
                     "const double *x, const double *u, const double *d, double *yh)",
                     body, "now", "p", "t", "x", "u", "d", "yh")


def _update_function(clocks: list[_Clock]) -> str:
    body = ["    switch (c) {"]
    for c, clock in enumerate(clocks):
        body.append(f"    case {c}: {{ /* {clock.name} */")
        body += emit_assignments(clock.update, [f"dn[{clock.d_offset + k}]"
                                                for k in range(len(clock.update))],
                                 indent="        ")
        body.append("        break; }")
    body.append("    default: break;\n    }")
    return _function(f"void model_h_update(int c, {ARGS}, double *dn)", body,
                     "c", *ARG_NAMES, "dn")


def _event_function(events: list[tuple[int, str, GroupReset]]) -> str:
    body = ["    *set = 0;", "    switch (e) {"]
    for e, (_, name, reset) in enumerate(events):
        body.append(f"    case {e}: {{ /* {reset.block}: {name} */")
        roots, targets = [reset.stop], ["const double stop"]
        if reset.x is not None:
            roots += reset.x
            targets += [f"xn[{reset.x_offset + k}]" for k in range(len(reset.x))]
        if reset.d is not None:
            roots += reset.d
            targets += [f"dn[{reset.d_offset + k}]" for k in range(len(reset.d))]
        body += emit_assignments(roots, targets, indent="        ")
        if len(targets) > 1:
            body.append("        *set = 1;")
        body.append("        return stop != 0.0; }")
    body.append("    default: return 0;\n    }")
    return _function(f"int model_h_event(int e, {ARGS}, double *xn, double *dn, int *set)",
                     body, "e", *ARG_NAMES, "xn", "dn", "set")


def _watchers(model) -> list[str]:
    """The blocks that watch their inputs' jumps (they have a Reset for AFTER_EVENTS)."""
    return list(dict.fromkeys(r.block for r in model.hybrid.events
                              if r.event == AFTER_EVENTS))


def _watch_function(model) -> str:
    """``model_h_watch``: each watcher's Reset of BEFORE_EVENTS (phase 0) or AFTER_EVENTS
    (phase 1) into dn, the elements it leaves as they are not written."""
    resets = {(r.block, r.event): r for r in model.hybrid.events}
    body = ["    int found = -1;"]
    for phase, event in enumerate((BEFORE_EVENTS, AFTER_EVENTS)):
        body.append(f"    if (phase == {phase}) {{")
        for name in _watchers(model):
            reset = resets.get((name, event))
            if reset is None or reset.d is None:
                continue
            roots, targets = [reset.stop], ["const double stop"]
            for k, expr in enumerate(reset.d):
                if expr.key != symbol("d", reset.d_offset + k).key:
                    roots.append(expr)
                    targets.append(f"dn[{reset.d_offset + k}]")
            body.append(f"        {{ /* {name}: {event} */")
            body += emit_assignments(roots, targets, indent="            ")
            body.append(f"            if (stop != 0.0 && found < 0) {{ found = "
                        f"{model.names.index(name)}; *reason = {_c_string(reset.reason)}; }}")
            body.append("        }")
        body.append("    }")
    body.append("    return found;")
    return _function(f"int model_h_watch(int phase, {ARGS}, double *dn, const char **reason)",
                     body, "phase", *ARG_NAMES, "dn", "reason")
