"""The compiled loop with FMUs in it: the C loop calls the FMUs' own functions.

The native blocks become one group model (``cosim.codegen.group_model``); each FMU's outputs
are the group's external inputs ``u``, its inputs read from the group's outputs ``y``.
The C loop (``loop_source``) makes the continuous master's step: at t_k every FMU's
outputs (fmi2GetReal) into ``u``, the model's outputs and dx/dt, the record; then each
co-simulation FMU steps (its outputs and inputs added to their histories, fmi2SetReal with
the inputs' predicted mean over the step, fmi2DoStep), then RK4 over the continuous state
with ``u`` predicted at every stage's time by the FMU's extrapolation. The extrapolation's
formulas are the Extrapolator's own, traced (``cosim.solvers.generated.EXTRAPOLATION``) and
written as C; so the numbers are the other engines'.

Model-exchange FMUs (FMI 2, or FMI 3 with its Float64 calls) join the continuous system:
their states are stacked after the native ones, and at every stage (``system_evaluate``)
each is put at the stage's time and state (fmi2SetTime, fmi2SetContinuousStates), its
outputs read (fmi2GetReal) into ``u``, the native model evaluated, its inputs set from
``y`` (fmi2SetReal) and its derivatives read (fmi2GetDerivatives). As on the other
engines, the steps are then the event integrator's (``cosim_<method>_grid``,
``cosim.codegen.c_runtime``), with fmi2CompletedIntegratorStep after each for FMUs that
need it; one asking for event mode or to terminate stops the run.

The FMI functions are resolved once by the FMU block (``c_functions``: addresses from its
loaded library, the component, the value references) and handed to the loop as an array
of ``cosim_fmu`` structs. Which FMUs run here: ``compiled_fmu_problem``.
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass

from cosim.codegen.c_emitter import c_expression, c_literal
from cosim.codegen.group_model import GroupModel
from cosim.codegen.symbolic import Symbol
from cosim.core.diagram import Diagram, Wiring
from cosim.solvers.extrapolation import GAUSS
from cosim.solvers.generated import EXTRAPOLATION
from cosim.solvers.plan import block_roles

#: what the C loop reports when an FMI call fails: the function, by its index in
#: ``cosim_fmu`` (the block's ``c_function_names`` gives its name: FMI 2's here)
FUNCTIONS = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep", "fmi2SetTime",
             "fmi2SetContinuousStates", "fmi2GetDerivatives", "fmi2CompletedIntegratorStep")
GET, SET, STEP, SET_TIME, SET_STATES, GET_DERIVATIVES, COMPLETED = range(len(FUNCTIONS))
#: the status the loop reports when completedIntegratorStep asks for event mode (-1) or to
#: terminate (-2)
EVENT_MODE, TERMINATE = -1, -2
#: fmi2Discard: a co-simulation FMU's doStep that ended early (asked to terminate, FMI 2);
#: the loop finishes the step and records its point; Python decides whether that row stays
#: (``FmuBlock.c_discarded_step``)
DISCARD = 2


class CFmu(ctypes.Structure):
    """``cosim_fmu`` of the loop's C source: one FMU's component and functions (the
    model-exchange ones NULL for a co-simulation FMU, doStep NULL for a model-exchange one)."""

    _fields_ = [("component", ctypes.c_void_p), ("get", ctypes.c_void_p),
                ("set", ctypes.c_void_p), ("step", ctypes.c_void_p),
                ("vr_in", ctypes.c_void_p), ("vr_out", ctypes.c_void_p),
                ("set_time", ctypes.c_void_p), ("set_states", ctypes.c_void_p),
                ("get_derivatives", ctypes.c_void_p), ("completed", ctypes.c_void_p)]


@dataclass
class CompiledFmu:
    """Where one FMU's values are in the loop: its outputs (offset in the loop's ``fy``),
    the model outputs ``y`` its inputs read, the ``u`` slots its outputs feed."""

    index: int
    order: int
    n_out: int
    out_offset: int
    input_columns: list[int]
    u_slots: list[tuple[int, int]]          # (u index, element of its flat outputs)
    model_exchange: bool = False            # joins the continuous system
    nx: int = 0                             # model exchange: its states,
    x_offset: int = 0                       # after the native ones (MODEL_NX + x_offset)
    needs_completed: bool = False           # model exchange: completedIntegratorStep
    feeds_through: bool = False             # model exchange: outputs depend on inputs
    version: int = 2                        # FMI 3: model exchange only
    n_vr_in: int = 0                        # value references (FMI 3 arrays: fewer than
    n_vr_out: int = 0                       # the values)


def compiled_fmu_problem(diagram: Diagram, wiring: Wiring, i: int) -> str | None:
    """Why the compiled loop cannot call block i (an FMU block), or None. Checked after
    ``cosim.solvers.plan.called_block_problem`` (``run.choose_engine``), which refuses what
    neither fast loop does (ME FMUs with event indicators or discrete inputs, sampled ME
    FMUs, CS event mode)."""
    block, name = wiring.blocks[i], wiring.names[i]
    where = f"block '{name}'"
    if diagram.settings.coupling != "continuous":
        return f"{where} is an FMU, which the compiled loop calls on the continuous coupling only"
    kind = "model-exchange" if block.joins_continuous_system else "co-simulation"
    if not getattr(block, "c_loop_ready", False):
        versions = "FMI 2 or 3" if block.joins_continuous_system else "FMI 2"
        return f"{where} is not an {versions} {kind} FMU of continuous Float64 ports"
    if block.fed_ports:
        if not block.joins_continuous_system:
            return (f"{where} is a co-simulation FMU that feeds inputs through to outputs, "
                    f"which the compiled loop does not order")
        others = [wiring.names[j] for j, other in enumerate(wiring.blocks) if j != i
                  and other.joins_continuous_system and getattr(other, "fed_ports", None)]
        if others:
            return (f"{where} and {', '.join(repr(n) for n in others)} are model-exchange "
                    f"FMUs that feed inputs through to outputs; the compiled loop orders "
                    f"one such FMU only")
    for source in wiring.sources[i]:
        other = wiring.blocks[source.block]
        if other.self_stepping or other.joins_continuous_system:
            return f"{where} is fed by another FMU, which the compiled loop does not do yet"
    return None


def compiled_fmus(diagram: Diagram, wiring: Wiring, model: GroupModel,
                  called: list[int]) -> list[CompiledFmu]:
    """Each FMU's place in the loop's arrays."""
    roles = block_roles(diagram, wiring)
    column = {slot.name: k for k, slot in enumerate(model.outputs)}
    index = {name: i for i, name in enumerate(wiring.names)}
    result, offset, x_offset = [], 0, 0
    for i in called:
        block = wiring.blocks[i]
        inputs = []
        for source in wiring.sources[i]:
            src = wiring.blocks[source.block]
            port = src.output_ports[source.port]
            inputs += [column[f"{src.name}.{port.name}[{e}]"]
                       for e in range(*source.elements.indices(port.size))]
        joined = bool(block.joins_continuous_system)
        nx = len(block.initial_state) if joined else 0
        result.append(CompiledFmu(i, roles.extrapolation[i] if not joined else 0,
                                  sum(p.size for p in block.output_ports), offset, inputs, [],
                                  joined, nx, x_offset,
                                  joined and bool(block.needs_completed),
                                  joined and bool(block.fed_ports), block.fmu.version,
                                  *block.c_value_reference_counts()))
        offset += result[-1].n_out
        x_offset += nx
    by_block = {f.index: f for f in result}
    for k, slot in enumerate(model.inputs):
        consumer = index[slot.block]
        port_index = wiring.blocks[consumer].input_index(slot.port)
        source = wiring.sources[consumer][port_index]
        fmu = wiring.blocks[source.block]
        element = range(*source.elements.indices(
            fmu.output_ports[source.port].size))[slot.index]
        first = sum(p.size for p in fmu.output_ports[:source.port])
        by_block[source.block].u_slots.append((k, first + element))
    return result


def _formula(name: str, **operands: str) -> str:
    """An extrapolation formula as C over the named operands."""
    names = {Symbol("ex", (k,)): v for k, v in operands.items()}
    return c_expression(EXTRAPOLATION[name], lambda symbol: names[symbol])


def _push(h: str, order: int, n: int, values: str) -> list[str]:
    """C: ``Extrapolator.push(t, values[0..n))`` on the history ``h`` (a cosim_history)."""
    lines = [f"    for (int j = {order}; j > 0; j--) {{ {h}.t[j] = {h}.t[j - 1]; "
             f"for (int e = 0; e < {n}; e++) {h}.v[j][e] = {h}.v[j - 1][e]; }}" if order else "",
             f"    {h}.t[0] = t;",
             f"    for (int e = 0; e < {n}; e++) {h}.v[0][e] = {values}[e];"]
    if order >= 1:
        lines.append(f"    if (ctx->k >= 1) for (int e = 0; e < {n}; e++) {h}.d1[e] = "
                     + _formula("difference", a=f"{h}.v[0][e]", b=f"{h}.v[1][e]",
                                ta=f"{h}.t[0]", tb=f"{h}.t[1]") + ";")
    if order >= 2:
        old = _formula("difference", a=f"{h}.v[1][e]", b=f"{h}.v[2][e]", ta=f"{h}.t[1]",
                       tb=f"{h}.t[2]")
        lines.append(f"    if (ctx->k >= 2) for (int e = 0; e < {n}; e++) {{ double q = {old}; "
                     f"{h}.d2[e] = " + _formula("difference", a=f"{h}.d1[e]", b="q",
                                                ta=f"{h}.t[0]", tb=f"{h}.t[2]") + "; }")
    return [line for line in lines if line]


def _predict_function(name: str, order: int) -> str:
    """C: ``Extrapolator.at(time)`` into ``out`` for a history of ``order``."""
    linear = _formula("linear", y0="h->v[0][e]", d1="h->d1[e]", s0="s0")
    quadratic = _formula("quadratic", y0="h->v[0][e]", d1="h->d1[e]", d2="h->d2[e]",
                         s0="s0", s1="s1")
    lines = [f"static void {name}(const cosim_history *h, long k, int n, double time, "
             f"double *out) {{"]
    if order >= 2:
        lines += ["    if (k >= 2) { const double s0 = time - h->t[0];",
                  "        const double s1 = s0 * (time - h->t[1]);",
                  f"        for (int e = 0; e < n; e++) out[e] = {quadratic}; return; }}"]
    if order >= 1:
        lines += ["    if (k >= 1) { const double s0 = time - h->t[0];",
                  f"        for (int e = 0; e < n; e++) out[e] = {linear}; return; }}"]
    lines += ["    for (int e = 0; e < n; e++) out[e] = h->v[0][e];", "}"]
    return "\n".join(lines)


def _cs_steps(fmus: list[CompiledFmu], width: int) -> list[str]:
    """C: each co-simulation FMU's step from t (histories, inputs' predicted mean, doStep)."""
    midpoint = _formula("midpoint", a="a[e]", b="b[e]")
    steps = []
    for k, f in enumerate(fmus):
        if f.model_exchange:
            continue
        n_in = len(f.input_columns)
        steps += [f"    /* FMU {k}: block {f.index} */",
                  *_push(f"ctx->h{k}", f.order, f.n_out, f"(fy + {f.out_offset})")]
        steps += [f"    {{ double in[{max(n_in, 1)}];"]
        steps += [f"    in[{e}] = y[{c}];" for e, c in enumerate(f.input_columns)]
        steps += _push(f"ctx->g{k}", f.order, n_in, "in")
        steps += [f"    double mean[{max(n_in, 1)}];",
                  f"    if ({f.order} >= 1 && ctx->k >= 1) {{ double a[{width}], b[{width}];",
                  f"        predict{f.order}(&ctx->g{k}, ctx->k, {n_in}, "
                  f"t + {c_literal(GAUSS[0])} * h, a);",
                  f"        predict{f.order}(&ctx->g{k}, ctx->k, {n_in}, "
                  f"t + {c_literal(GAUSS[1])} * h, b);",
                  f"        for (int e = 0; e < {n_in}; e++) mean[e] = {midpoint}; }}",
                  f"    else for (int e = 0; e < {n_in}; e++) mean[e] = ctx->g{k}.v[0][e];",
                  f"    if ({n_in} > 0) FMI_CALL({k}, {SET}, 0, fmus[{k}].set("
                  f"fmus[{k}].component, fmus[{k}].vr_in, {n_in}, mean), k);",
                  # noSetFMUStatePriorToCurrentPoint true: no rollback in this loop; a
                  # discard (a terminate request) ends the run after this step's point
                  f"    {{ int s_ = fmus[{k}].step(fmus[{k}].component, t, h, 1);",
                  f"      if (s_ == {DISCARD} && ctx->discarded < 0) {{ ctx->discarded = {k}; "
                  f"ctx->discarded_at = t; }}",
                  f"      else if (s_ > 1) {{ loop_failed(ctx, {k}, {STEP}, s_, time, 0); "
                  f"return k; }} }} }}"]
    return steps


def _joined_outputs(fmus: list[CompiledFmu], fed: bool) -> list[str]:
    """C in ``system_evaluate``: each model-exchange FMU whose outputs feed through from its
    inputs (``fed``) or not, at (time, its states) (a fed one with its inputs from ``y``
    first), its outputs into ``fy`` and ``u`` (at a stage only if a native block reads
    them)."""
    lines = []
    for k, f in enumerate(fmus):
        if not f.model_exchange or f.feeds_through != fed:
            continue
        c = f"fmus[{k}].component"
        lines.append(f"    FMI_CALL({k}, {SET_TIME}, 1, fmus[{k}].set_time({c}, time), );")
        if f.nx:
            lines.append(f"    FMI_CALL({k}, {SET_STATES}, 1, fmus[{k}].set_states({c}, "
                         f"x + MODEL_NX + {f.x_offset}, {f.nx}), );")
        if fed:
            lines += _set_inputs(k, f, outputs=1)
        read = "1" if f.u_slots else "ctx->at_point"
        lines.append(f"    if ({read}) {{ FMI_CALL({k}, {GET}, 1, "
                     f"{_get_call(k, f, f'fy + {f.out_offset}')}, );")
        lines.append("        " + " ".join(f"u[{slot}] = fy[{f.out_offset + e}];"
                                           for slot, e in f.u_slots) + " }")
    return lines


def _set_inputs(k: int, f: CompiledFmu, outputs: int) -> list[str]:
    """C: a model-exchange FMU's inputs set from the native outputs ``y``."""
    n_in = len(f.input_columns)
    if not n_in:
        return []
    return [f"    {{ double in[{n_in}]; "
            + " ".join(f"in[{e}] = y[{col}];" for e, col in enumerate(f.input_columns))
            + f" FMI_CALL({k}, {SET}, {outputs}, {_set_call(k, f, 'in')}, ); }}"]


def _get_call(k: int, f: CompiledFmu, values: str) -> str:
    """C: FMU k's outputs into ``values`` (fmi2GetReal, or fmi3GetFloat64 with its count)."""
    if f.version == 3:
        return (f"((fmu3_get_fn)fmus[{k}].get)(fmus[{k}].component, fmus[{k}].vr_out, "
                f"{f.n_vr_out}, {values}, {f.n_out})")
    return f"fmus[{k}].get(fmus[{k}].component, fmus[{k}].vr_out, {f.n_out}, {values})"


def _set_call(k: int, f: CompiledFmu, values: str) -> str:
    """C: FMU k's inputs from ``values`` (fmi2SetReal, or fmi3SetFloat64 with its count)."""
    n_in = len(f.input_columns)
    if f.version == 3:
        return (f"((fmu3_set_fn)fmus[{k}].set)(fmus[{k}].component, fmus[{k}].vr_in, "
                f"{f.n_vr_in}, {values}, {n_in})")
    return f"fmus[{k}].set(fmus[{k}].component, fmus[{k}].vr_in, {n_in}, {values})"


def _joined_derivatives(fmus: list[CompiledFmu]) -> list[str]:
    """C in ``system_evaluate``: each model-exchange FMU's inputs from ``y``, its
    derivatives into ``dx``."""
    lines = []
    for k, f in enumerate(fmus):
        if not f.model_exchange:
            continue
        c = f"fmus[{k}].component"
        if not f.feeds_through:                 # a fed one's are set already
            lines += _set_inputs(k, f, outputs=0)
        if f.nx:
            lines.append(f"    FMI_CALL({k}, {GET_DERIVATIVES}, 0, fmus[{k}].get_derivatives("
                         f"{c}, dx + MODEL_NX + {f.x_offset}, {f.nx}), );")
    return lines


def _completions(fmus: list[CompiledFmu]) -> list[str]:
    """C in ``system_completed``: completedIntegratorStep of each model-exchange FMU that
    needs it, at (time, its states), as the event integrator makes it."""
    lines = []
    for k, f in enumerate(fmus):
        if not f.needs_completed:
            continue
        c = f"fmus[{k}].component"
        lines += [f"    {{ int enter = 0, terminate = 0;",
                  f"      FMI_CALL({k}, {SET_TIME}, 0, fmus[{k}].set_time({c}, time), );"]
        if f.nx:
            lines.append(f"      FMI_CALL({k}, {SET_STATES}, 0, fmus[{k}].set_states({c}, "
                         f"x + MODEL_NX + {f.x_offset}, {f.nx}), );")
        if f.version == 3:               # fmi3Boolean out-flags
            call = (f"{{ bool e3 = false, t3 = false; FMI_CALL({k}, {COMPLETED}, 0, "
                    f"((fmu3_completed_fn)fmus[{k}].completed)({c}, true, &e3, &t3), ); "
                    f"enter = e3; terminate = t3; }}")
        else:
            call = (f"FMI_CALL({k}, {COMPLETED}, 0, fmus[{k}].completed({c}, 1, &enter, "
                    f"&terminate), );")
        lines += [f"      {call}",
                  f"      if (terminate) {{ loop_failed(ctx, {k}, {COMPLETED}, {TERMINATE}, "
                  f"time, 0); return; }}",
                  f"      if (enter) {{ loop_failed(ctx, {k}, {COMPLETED}, {EVENT_MODE}, "
                  f"time, 0); return; }} }}"]
    return lines


def loop_source(model: GroupModel, fmus: list[CompiledFmu], outputs_and_derivatives: str,
                method: str, stages: int) -> str:
    """The C loop around the model with the FMUs called through ``cosim_fmu``."""
    joined = any(f.model_exchange for f in fmus)
    completing = any(f.needs_completed for f in fmus)
    n_fy = max(1, sum(f.n_out for f in fmus))
    n_joined_x = sum(f.nx for f in fmus)
    width = max([1] + [f.n_out for f in fmus] + [len(f.input_columns) for f in fmus])
    fields = "".join(f"    cosim_history h{k}; cosim_history g{k};\n"
                     for k, f in enumerate(fmus) if not f.model_exchange)
    predicts = "\n".join(_predict_function(f"predict{o}", o) for o in (0, 1, 2))
    fill_u = "\n".join(
        f"    {{ double p[{width}]; predict{f.order}(&ctx->h{k}, ctx->k, {f.n_out}, time, p); "
        + " ".join(f"u[{slot}] = p[{e}];" for slot, e in f.u_slots) + " }"
        for k, f in enumerate(fmus) if not f.model_exchange)
    at_point = "\n".join(" ".join(f"u[{slot}] = fy[{f.out_offset + e}];"
                                  for slot, e in f.u_slots)
                         for f in fmus if not f.model_exchange)
    gets = "\n".join(
        f"        FMI_CALL({k}, {GET}, 1, fmus[{k}].get(fmus[{k}].component, "
        f"fmus[{k}].vr_out, {f.n_out}, fy + {f.out_offset}), k);"
        for k, f in enumerate(fmus) if not f.model_exchange)
    if joined:
        stage = ("    double y[MODEL_ARRAY(MODEL_NY)], fy[" + str(n_fy) + "];\n"
                 "    system_evaluate(ctx, time, x, u, y, fy, dx, 1);")
        point = "        system_evaluate(ctx, t, x, u, y, fy, dx, k < n_steps);"
        step = (f"cosim_{method}_grid(fmu_system_derivatives, (void *)ctx, t, h, "
                f"MODEL_SUBSTEPS, LOOP_NX, x, u, work, dx, "
                f"{'system_completed' if completing else 'NULL'})")
    else:
        stage = "    model_derivatives(ctx->p, time, x, u, dx);"
        point = "        model_outputs_and_derivatives(ctx->p, t, x, u, y, dx);"
        step = (f"cosim_{method}(fmu_system_derivatives, (void *)ctx, t, h, MODEL_SUBSTEPS, "
                f"LOOP_NX, x, u, work, dx)")
    fed = _joined_outputs(fmus, fed=True)
    # the fed FMU's inputs: native outputs that do not depend on its outputs (one such FMU,
    # no algebraic loop), so a first evaluation of the native model gives them
    fed_first = "\n".join(["    model_outputs_and_derivatives(ctx->p, time, x, u, y, dx);",
                           *fed]) if fed else ""
    evaluate = f"""
/* every block at (time, x): the joined FMUs' outputs into fy and u (one that feeds
   through after its inputs, from a first native evaluation), the native outputs y and
   dx/dt, then (with_derivatives) the joined FMUs' inputs and derivatives */
static void system_evaluate(loop_context *ctx, double time, const double *x, double *u,
                            double *y, double *fy, double *dx, int with_derivatives) {{
    const cosim_fmu *fmus = ctx->fmus;
    if (ctx->failed[0] >= 0) {{ for (int i = 0; i < LOOP_NX; i++) dx[i] = 0.0; return; }}
{chr(10).join(_joined_outputs(fmus, fed=False))}
{fed_first}
    model_outputs_and_derivatives(ctx->p, time, x, u, y, dx);
    if (!with_derivatives) return;
{chr(10).join(_joined_derivatives(fmus))}
}}
""" if joined else ""
    completed = f"""
static void fmu_system_derivatives(void *context, double time, const double *x,
                                   const double *held, double *dx);

/* the end of a step without events, as the event integrator makes it: every block at
   (time, x), then completedIntegratorStep of the FMUs that need it */
static void system_completed(void *context, double time, const double *x) {{
    loop_context *ctx = (loop_context *)context;
    const cosim_fmu *fmus = ctx->fmus;
    double dx[MODEL_ARRAY(LOOP_NX)];
    fmu_system_derivatives(context, time, x, ctx->held, dx);
    if (ctx->failed[0] >= 0) return;
{chr(10).join(_completions(fmus))}
}}
""" if completing else ""
    return f"""/* cosim compiled run with FMUs: the master's loop calling the FMUs' functions. */
#include <string.h>
#include <math.h>
#include <stddef.h>
#include <stdbool.h>
#include "cosim_runtime.h"
#include "model.h"

#define LOOP_NX (MODEL_NX + {n_joined_x})
typedef int (*fmu_get_fn)(void *, const unsigned int *, size_t, double *);
typedef int (*fmu_set_fn)(void *, const unsigned int *, size_t, const double *);
typedef int (*fmu_step_fn)(void *, double, double, int);
typedef int (*fmu_time_fn)(void *, double);
typedef int (*fmu_states_fn)(void *, const double *, size_t);
typedef int (*fmu_derivatives_fn)(void *, double *, size_t);
typedef int (*fmu_completed_fn)(void *, int, int *, int *);
typedef int (*fmu3_get_fn)(void *, const unsigned int *, size_t, double *, size_t);
typedef int (*fmu3_set_fn)(void *, const unsigned int *, size_t, const double *, size_t);
typedef int (*fmu3_completed_fn)(void *, bool, bool *, bool *);
typedef struct {{ void *component; fmu_get_fn get; fmu_set_fn set; fmu_step_fn step;
                 const unsigned int *vr_in; const unsigned int *vr_out;
                 fmu_time_fn set_time; fmu_states_fn set_states;
                 fmu_derivatives_fn get_derivatives; fmu_completed_fn completed; }} cosim_fmu;
typedef struct {{ double t[3]; double v[3][{width}]; double d1[{width}]; double d2[{width}];
                 }} cosim_history;
typedef struct {{
    const double *p;
    long k;
    const cosim_fmu *fmus;
    int *failed;                 /* fmu, function, status, at a point before its row */
    double *failed_time;
    int at_point;                /* evaluating the communication point (not a stage) */
    const double *held;          /* u at the point, for the completion's evaluation */
    int discarded;               /* the CS FMU whose doStep returned discard, or -1 */
    double discarded_at;         /* the start of that step, s */
{fields}}} loop_context;

/* a failed FMI call: what Python needs to report it (cosim.solvers.compiled_fmus) */
static void loop_failed(loop_context *ctx, int fmu, int function, int status, double time,
                        int outputs) {{
    ctx->failed[0] = fmu; ctx->failed[1] = function; ctx->failed[2] = status;
    ctx->failed[3] = ctx->at_point && outputs; *ctx->failed_time = time;
}}
#define FMI_CALL(fmu, function, outputs, call, returned) do {{ int s_ = (call); \\
    if (s_ > 1) {{ loop_failed(ctx, fmu, function, s_, time, outputs); return returned; }} \\
    }} while (0)

{outputs_and_derivatives}

{predicts}
{evaluate}
static void fmu_system_derivatives(void *context, double time, const double *x,
                                   const double *held, double *dx) {{
    loop_context *ctx = (loop_context *)context;
    double u[MODEL_ARRAY(MODEL_NU)];
    memcpy(u, held, sizeof(double) * MODEL_ARRAY(MODEL_NU));
{fill_u}
{stage}
}}
{completed}
__attribute__((visibility("default")))
long cosim_run_fmu_loop(const double *p, double t_start, double h, long n_steps,
                        double bound, double *x, double *x_before, double *records,
                        int *bad_state, const cosim_fmu *fmus, int *failed,
                        double *failed_time) {{
    double y[MODEL_ARRAY(MODEL_NY)];
    double u[MODEL_ARRAY(MODEL_NU)] = {{0}};
    double dx[MODEL_ARRAY(LOOP_NX)];
    double fy[{n_fy}] = {{0}};
    double work[{stages + 1} * MODEL_ARRAY(LOOP_NX)];
    loop_context context, *ctx = &context;
    memset(ctx, 0, sizeof context);
    ctx->p = p;
    ctx->fmus = fmus;
    ctx->failed = failed;
    ctx->failed_time = failed_time;
    ctx->held = u;
    ctx->discarded = -1;
    *bad_state = -1;
    failed[0] = -1;
    for (long k = 0; k <= n_steps; k++) {{
        const double t = t_start + (double)k * h, time = t;
        ctx->k = k;
        ctx->at_point = 1;
{gets}
{at_point}
{point}
        memcpy(records + k * (MODEL_NY + {n_fy}), y, sizeof(double) * MODEL_NY);
        memcpy(records + k * (MODEL_NY + {n_fy}) + MODEL_NY, fy, sizeof(double) * {n_fy});
        if (failed[0] < 0 && ctx->discarded >= 0) {{        /* the step's point recorded */
            loop_failed(ctx, ctx->discarded, {STEP}, {DISCARD}, ctx->discarded_at, 0);
            return k;
        }}
        if (failed[0] >= 0 || k == n_steps) return k;
        ctx->at_point = 0;
        memcpy(x_before, x, sizeof(double) * MODEL_ARRAY(LOOP_NX));
{chr(10).join(_cs_steps(fmus, width))}
        if (LOOP_NX > 0) {step};
        if (failed[0] >= 0) return k;
        for (int i = 0; i < LOOP_NX; i++) {{
            if (!(x[i] > -bound && x[i] < bound)) {{ *bad_state = i; return k; }}
        }}
    }}
    return n_steps;
}}

__attribute__((visibility("default")))
void cosim_initial_state(const double *p, double *x) {{ model_initial_state(p, x); }}
"""
