"""The C of a hybrid model (``GroupModel.hybrid``, ``cosim.codegen.hybrid_model``): the
functions and tables ``runtime/cosim_hybrid.c`` (the hybrid master in C) calls.

    model_h_outputs(p, t, x, u, d, yh, y)       every output (discrete blocks' held ones)
    model_h_derivatives(p, t, x, u, d, yh, dx)  dx/dt, the outputs inside the group
                                                 evaluated again (continuous coupling)
    model_h_crossings(p, t, x, u, d, yh, z)     the zero-crossing functions
    model_h_held(now, p, t, x, u, d, yh)        the held outputs of the discrete blocks
                                                 whose clock is in ``now``, in order
    model_h_update(c, p, t, x, u, d, yh, dn)    clock c's block's update, into dn
    model_h_event(e, p, t, x, u, d, yh, xn, dn, set)  event e's Reset into xn, dn;
                                                 returns whether it stops the run

``d`` the discrete states, ``yh`` the held outputs; events: the crossings in order, then
one time event per block with ``next_time_event``.
"""
from __future__ import annotations

from cosim.codegen.c_emitter import _array, _c_string, _function, c_literal, emit_assignments
from cosim.codegen.hybrid_model import DIRECTION_CODES, HybridParts

ARGS = "const double *p, double t, const double *x, const double *u, const double *d, " \
       "const double *yh"
ARG_NAMES = ("p", "t", "x", "u", "d", "yh")


def hybrid_header(hybrid: HybridParts, n_states: int) -> str:
    """The defines and declarations model.h adds for a hybrid model."""
    n_events = len(hybrid.events)
    return f"""
/* hybrid: discrete states, held outputs, crossings, clocks, time events (cosim_hybrid.c) */
#define MODEL_HYBRID 1
#define MODEL_ND {len(hybrid.discrete_start)}
#define MODEL_NH {hybrid.held_size}
#define MODEL_NCLOCK {len(hybrid.clocks)}
#define MODEL_NTIMED {len(hybrid.timed)}
#define MODEL_NEVENTS {n_events}
#define MODEL_NBLOCKS {len(hybrid.block_names)}
#define MODEL_EVENT_TOLERANCE {c_literal(hybrid.event_tolerance)}
#define MODEL_MAX_EVENT_ITERATIONS {int(hybrid.max_event_iterations)}
#define MODEL_MIN_EVENT_INTERVAL {c_literal(hybrid.min_event_interval)}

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
extern const double model_timed_times[];

void model_h_outputs({ARGS}, double *y);
void model_h_derivatives({ARGS}, double *dx);
void model_h_crossings({ARGS}, double *z);
void model_h_held(const int *now, const double *p, double t, const double *x, const double *u,
                  const double *d, double *yh);
void model_h_update(int c, {ARGS}, double *dn);
int model_h_event(int e, {ARGS}, double *xn, double *dn, int *set);
"""


def hybrid_source(model) -> list[str]:
    """The tables and functions of model.c for a hybrid GroupModel."""
    hybrid: HybridParts = model.hybrid
    events = hybrid.events
    times, first = [], []
    for event in hybrid.timed:
        first.append(len(times))
        times += event.times
    parts = [
        _array("model_discrete_start", hybrid.discrete_start, "const double"),
        _int_array("model_crossing_direction",
                   [DIRECTION_CODES[c.direction] for c in hybrid.crossings]),
        _int_array("model_event_block", [e.block for e in events]),
        "const char *const model_event_names[MODEL_ARRAY(MODEL_NEVENTS)] = {"
        + (", ".join(_c_string(e.name) for e in events) or "0") + "};",
        "const char *const model_block_names[MODEL_ARRAY(MODEL_NBLOCKS)] = {"
        + ", ".join(_c_string(n) for n in hybrid.block_names) + "};",
        _array("model_clock_period", [c.period for c in hybrid.clocks], "const double"),
        _array("model_clock_offset", [c.offset for c in hybrid.clocks], "const double"),
        _int_array("model_clock_block", [c.block for c in hybrid.clocks]),
        _int_array("model_timed_first", first),
        _int_array("model_timed_count", [len(e.times) for e in hybrid.timed]),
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
                  emit_assignments([c.crossing for c in hybrid.crossings],
                                   [f"z[{k}]" for k in range(len(hybrid.crossings))]),
                  *ARG_NAMES, "z"),
        _held_function(hybrid),
        _update_function(hybrid),
        _event_function(hybrid),
    ]
    return parts


def _int_array(name: str, values: list[int]) -> str:
    return f"const int {name}[{max(1, len(values))}] = {{{', '.join(map(str, values)) or '0'}}};"


def _held_function(hybrid: HybridParts) -> str:
    body = []
    for c, clock in enumerate(hybrid.clocks):
        body.append(f"    if (now[{c}]) {{ /* {clock.block_name} */")
        body += emit_assignments(clock.held, [f"yh[{clock.held_offset + k}]"
                                              for k in range(len(clock.held))], indent="        ")
        body.append("    }")
    return _function("void model_h_held(const int *now, const double *p, double t, "
                     "const double *x, const double *u, const double *d, double *yh)",
                     body, "now", "p", "t", "x", "u", "d", "yh")


def _update_function(hybrid: HybridParts) -> str:
    body = ["    switch (c) {"]
    for c, clock in enumerate(hybrid.clocks):
        body.append(f"    case {c}: {{ /* {clock.block_name} */")
        body += emit_assignments(clock.update, [f"dn[{clock.d_offset + k}]"
                                                for k in range(len(clock.update))],
                                 indent="        ")
        body.append("        break; }")
    body.append("    default: break;\n    }")
    return _function(f"void model_h_update(int c, {ARGS}, double *dn)", body,
                     "c", *ARG_NAMES, "dn")


def _event_function(hybrid: HybridParts) -> str:
    body = ["    *set = 0;", "    switch (e) {"]
    for e, event in enumerate(hybrid.events):
        body.append(f"    case {e}: {{ /* {event.block_name}: {event.name} */")
        roots, targets = [], []
        if event.x is not None:
            roots += event.x
            targets += [f"xn[{event.x_offset + k}]" for k in range(len(event.x))]
        if event.d is not None:
            roots += event.d
            targets += [f"dn[{event.d_offset + k}]" for k in range(len(event.d))]
        body += emit_assignments(roots, targets, indent="        ")
        if targets:
            body.append("        *set = 1;")
        body.append(f"        return {1 if event.stop else 0}; }}")
    body.append("    default: return 0;\n    }")
    return _function(f"int model_h_event(int e, {ARGS}, double *xn, double *dn, int *set)",
                     body, "e", *ARG_NAMES, "xn", "dn", "set")
