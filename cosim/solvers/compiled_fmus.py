"""The compiled loop with co-simulation FMUs in it: the C loop calls the FMUs' own functions.

The native blocks become one group model (``cosim.codegen.group_model``); each FMU's outputs
are the group's external inputs ``u``, its inputs read from the group's outputs ``y``.
The C loop (``loop_source``) makes the continuous master's step: at t_k every FMU's
outputs (fmi2GetReal) into ``u``, the model's outputs and dx/dt, the record; then each FMU
steps (its outputs and inputs added to their histories, fmi2SetReal with the inputs'
predicted mean over the step, fmi2DoStep), then RK4 over the native state with ``u``
predicted at every stage's time by the FMU's extrapolation. The extrapolation's formulas
are the Extrapolator's own, traced (``cosim.solvers.generated.EXTRAPOLATION``) and
written as C; so the numbers are the other engines'.

The FMI functions are resolved once by the FMU block (``c_functions``: addresses from its
loaded library, the component, the value references) and handed to the loop as an array
of ``cosim_fmu`` structs. Only FMI 2 co-simulation FMUs whose outputs do not depend on
their inputs at the same time, fed by native blocks, run here (``compiled_fmu_problem``).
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

#: what the C loop reports when an FMI call fails: the function, by its index
FUNCTIONS = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep")
DOING = ("reading outputs", "setting inputs", "stepping")


class CFmu(ctypes.Structure):
    """``cosim_fmu`` of the loop's C source: one FMU's component and functions."""

    _fields_ = [("component", ctypes.c_void_p), ("get", ctypes.c_void_p),
                ("set", ctypes.c_void_p), ("step", ctypes.c_void_p),
                ("vr_in", ctypes.c_void_p), ("vr_out", ctypes.c_void_p)]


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


def compiled_fmu_problem(diagram: Diagram, wiring: Wiring, i: int) -> str | None:
    """Why the compiled loop cannot call block i (an FMU block), or None."""
    block, name = wiring.blocks[i], wiring.names[i]
    where = f"block '{name}'"
    if diagram.settings.coupling != "continuous":
        return f"{where} is an FMU, which the compiled loop calls on the continuous coupling only"
    if block.joins_continuous_system:
        return f"{where} is a model-exchange FMU, which the compiled loop does not call yet"
    if not getattr(block, "c_loop_ready", False):
        return f"{where} is not an FMI 2 co-simulation FMU of continuous Float64 ports"
    if block.fed_ports:
        return f"{where} feeds inputs through to outputs, which the compiled loop does not order"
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
    result, offset = [], 0
    for i in called:
        block = wiring.blocks[i]
        inputs = []
        for source in wiring.sources[i]:
            src = wiring.blocks[source.block]
            port = src.output_ports[source.port]
            inputs += [column[f"{src.name}.{port.name}[{e}]"]
                       for e in range(*source.elements.indices(port.size))]
        result.append(CompiledFmu(i, roles.extrapolation[i],
                                  sum(p.size for p in block.output_ports), offset, inputs, []))
        offset += result[-1].n_out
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


def loop_source(model: GroupModel, fmus: list[CompiledFmu], outputs_and_derivatives: str,
                method: str, stages: int) -> str:
    """The C loop around the model with the FMUs called through ``cosim_fmu``."""
    n_fy = max(1, sum(f.n_out for f in fmus))
    width = max([1] + [f.n_out for f in fmus] + [len(f.input_columns) for f in fmus])
    midpoint = _formula("midpoint", a="a[e]", b="b[e]")
    fields = "".join(f"    cosim_history h{k}; cosim_history g{k};\n" for k in range(len(fmus)))
    predicts = "\n".join(_predict_function(f"predict{o}", o) for o in (0, 1, 2))
    fill_u = "\n".join(
        f"    {{ double p[{width}]; predict{f.order}(&ctx->h{k}, ctx->k, {f.n_out}, time, p); "
        + " ".join(f"u[{slot}] = p[{e}];" for slot, e in f.u_slots) + " }"
        for k, f in enumerate(fmus))
    at_point = "\n".join(" ".join(f"u[{slot}] = fy[{f.out_offset + e}];"
                                  for slot, e in f.u_slots) for f in fmus)
    steps = []
    for k, f in enumerate(fmus):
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
                  f"    if ({n_in} > 0) {{ int s = fmus[{k}].set(fmus[{k}].component, "
                  f"fmus[{k}].vr_in, {n_in}, mean);",
                  f"        if (s > 1) {{ failed[0] = {k}; failed[1] = 1; failed[2] = s; "
                  f"return k; }} }}",
                  f"    {{ int s = fmus[{k}].step(fmus[{k}].component, t, h, 1);",
                  f"      if (s > 1) {{ failed[0] = {k}; failed[1] = 2; failed[2] = s; "
                  f"return k; }} }} }}"]
    gets = "\n".join(
        f"        {{ int s = fmus[{k}].get(fmus[{k}].component, fmus[{k}].vr_out, {f.n_out}, "
        f"fy + {f.out_offset}); if (s > 1) {{ failed[0] = {k}; failed[1] = 0; "
        f"failed[2] = s; return k; }} }}" for k, f in enumerate(fmus))
    return f"""/* cosim compiled run with FMUs: the master's loop calling the FMUs' functions. */
#include <string.h>
#include <math.h>
#include <stddef.h>
#include "cosim_runtime.h"
#include "model.h"

typedef int (*fmu_get_fn)(void *, const unsigned int *, size_t, double *);
typedef int (*fmu_set_fn)(void *, const unsigned int *, size_t, const double *);
typedef int (*fmu_step_fn)(void *, double, double, int);
typedef struct {{ void *component; fmu_get_fn get; fmu_set_fn set; fmu_step_fn step;
                 const unsigned int *vr_in; const unsigned int *vr_out; }} cosim_fmu;
typedef struct {{ double t[3]; double v[3][{width}]; double d1[{width}]; double d2[{width}];
                 }} cosim_history;
typedef struct {{
    const double *p;
    long k;
{fields}}} loop_context;

{outputs_and_derivatives}

{predicts}

static void fmu_system_derivatives(void *context, double time, const double *x,
                                   const double *held, double *dx) {{
    loop_context *ctx = (loop_context *)context;
    double u[MODEL_ARRAY(MODEL_NU)];
    memcpy(u, held, sizeof(double) * MODEL_ARRAY(MODEL_NU));
{fill_u}
    model_derivatives(ctx->p, time, x, u, dx);
}}

__attribute__((visibility("default")))
long cosim_run_fmu_loop(double t_start, double h, long n_steps, double bound, double *x,
                        double *x_before, double *records, int *bad_state,
                        const cosim_fmu *fmus, int *failed) {{
    double y[MODEL_ARRAY(MODEL_NY)];
    double u[MODEL_ARRAY(MODEL_NU)] = {{0}};
    double dx[MODEL_ARRAY(MODEL_NX)];
    double fy[{n_fy}];
    double work[{stages + 1} * MODEL_ARRAY(MODEL_NX)];
    loop_context context, *ctx = &context;
    memset(ctx, 0, sizeof context);
    ctx->p = model_parameter_start;
    *bad_state = -1;
    failed[0] = -1;
    for (long k = 0; k <= n_steps; k++) {{
        double t = t_start + (double)k * h;
        ctx->k = k;
{gets}
{at_point}
        model_outputs_and_derivatives(model_parameter_start, t, x, u, y, dx);
        memcpy(records + k * (MODEL_NY + {n_fy}), y, sizeof(double) * MODEL_NY);
        memcpy(records + k * (MODEL_NY + {n_fy}) + MODEL_NY, fy, sizeof(double) * {n_fy});
        if (k == n_steps) return k;
        memcpy(x_before, x, sizeof(double) * MODEL_ARRAY(MODEL_NX));
{chr(10).join(steps)}
        if (MODEL_NX > 0) cosim_{method}(fmu_system_derivatives, (void *)ctx, t, h,
                                        MODEL_SUBSTEPS, MODEL_NX, x, u, work, dx);
        for (int i = 0; i < MODEL_NX; i++) {{
            if (!(x[i] > -bound && x[i] < bound)) {{ *bad_state = i; return k; }}
        }}
    }}
    return n_steps;
}}

__attribute__((visibility("default")))
void cosim_initial_state(double *x) {{ model_initial_state(model_parameter_start, x); }}
"""
