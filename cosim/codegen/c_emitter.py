"""C code from expression graphs, and the C model of a group of blocks.

``emit_assignments`` turns expressions into C statements (one ``const double`` per distinct
node, so common sub-expressions are computed once) assigning them to C lvalues.
``model_header`` / ``model_source`` write the C model of a ``GroupModel``
(``cosim.codegen.group_model``) against the small runtime (``cosim.codegen.c_runtime``):

    model_initial_state(p, x)              initial state from the parameters
    model_outputs(p, t, x, u, y)           every output at time t (evaluation order implied)
    model_derivatives(p, t, x, u, dx)      dx/dt of the group state (Model Exchange)
    model_zoh(h, zoh)                      ZOH matrices of the linear blocks for step h
    model_step(p, t, h, x, u, zoh)         advance x from t to t + h as the master does

``p`` parameters, ``x`` the group state, ``u`` the external inputs, ``y`` outputs (all
double arrays, in the order of the GroupModel's slots). The operations mirror
``cosim.core.mathops`` and ``cosim.core.methods`` exactly (same association order, same RK4
formula), so the compiled model agrees with the Python blocks to the last bit.
"""
from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from cosim.codegen.group_model import GroupModel, Stepper
from cosim.codegen.symbolic import Expr, Symbol, nodes_in_order
from cosim.core.mathops import MATH_FUNCTIONS
from cosim.core.methods import METHODS, zero_order_hold

_INFIX = {"add": "+", "sub": "-", "mul": "*", "div": "/"}
#: the C function each operation calls: the math table's, and pow for ``**``
_CALLS = {function.name: function.c_name for function in MATH_FUNCTIONS} | {"pow": "pow"}

SymbolNamer = Callable[[Symbol], str]


def c_literal(value: float) -> str:
    """A C double literal that reads back as exactly ``value``."""
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "(-INFINITY)"
    text = repr(float(value))
    return f"({text})" if text.startswith("-") else text


def group_symbol(symbol: Symbol) -> str:
    """C names of the group-level symbols: ``t``, ``p[k]``, ``x[k]``, ``u[k]``, ..."""
    if symbol.kind == "time":
        return "t"
    if len(symbol.index) == 1 and isinstance(symbol.index[0], int):
        return f"{symbol.kind}[{symbol.index[0]}]"
    raise ValueError(f"no C name for symbol {symbol}")


def emit_assignments(roots: Sequence[Expr], targets: Sequence[str],
                     name_of: SymbolNamer = group_symbol, indent: str = "    ") -> list[str]:
    """C statements computing ``roots`` into the lvalues ``targets``."""
    names: dict[tuple, str] = {}

    def ref(e: Expr) -> str:
        if e.op == "const":
            return c_literal(e.value)
        if e.op == "sym":
            return name_of(e.value)
        return names[e.key]

    lines = []
    for node in nodes_in_order(roots):
        code = _c_call(node.op, [ref(a) for a in node.args])
        names[node.key] = f"v{len(names)}"
        lines.append(f"{indent}const double {names[node.key]} = {code};")
    lines += [f"{indent}{target} = {ref(root)};" for target, root in zip(targets, roots)]
    return lines


def _c_call(op: str, args: list[str]) -> str:
    if op in _INFIX:
        return f"{args[0]} {_INFIX[op]} {args[1]}"
    if op == "neg":
        return f"-{args[0]}"
    if op in _CALLS:
        return f"{_CALLS[op]}({', '.join(args)})"
    raise ValueError(f"no C code for operation '{op}'")


def c_expression(expr: Expr, name_of: SymbolNamer) -> str:
    """``expr`` as one parenthesised C expression (for element-wise method formulas)."""
    if expr.op == "const":
        return c_literal(expr.value)
    if expr.op == "sym":
        return name_of(expr.value)
    text = _c_call(expr.op, [c_expression(a, name_of) for a in expr.args])
    return f"({text})" if expr.op in _INFIX or expr.op == "neg" else text


def _array(name: str, values: Sequence[float], kind: str = "static const double") -> str:
    body = ", ".join(c_literal(v) for v in values) or "0.0"
    return f"{kind} {name}[{max(1, len(values))}] = {{{body}}};"


def _c_string(text: str) -> str:
    """``text`` as a C string literal that is safe whatever it holds: its UTF-8 bytes,
    each one outside printable ASCII (a newline, an ESC, a NUL, a non-ASCII byte) as a
    three-digit octal escape (which, unlike ``\\x``, never swallows the next character),
    ``\\``, ``"`` escaped, and ``?`` as ``\\?`` so no trigraph (``??/``) can form."""
    parts = []
    for byte in text.encode("utf-8"):
        character = chr(byte)
        if character in '\\"?':
            parts.append("\\" + character)
        elif 0x20 <= byte < 0x7f:
            parts.append(character)
        else:
            parts.append(f"\\{byte:03o}")
    return '"' + "".join(parts) + '"'


def zoh_size(model: GroupModel) -> int:
    """Number of doubles holding the ZOH matrices (Ad then Bd per linear block)."""
    return sum(s.size * (s.size + s.B.shape[1]) for s in model.steppers if s.method == "zoh")


def model_header(model: GroupModel, identifier: str, guid: str, hybrid: str = "") -> str:
    """``model.h``: sizes, value-reference layout, and the model functions; a hybrid
    model's declarations ``hybrid`` (from ``cosim.codegen.hybrid_emitter``) appended."""
    n_ub = sum(len(s.input_exprs) for s in model.steppers)
    n_z = len(model.hybrid.crossings) if model.hybrid is not None else 0
    return f"""/* Generated by cosim from blocks {', '.join(model.names)}. Do not edit. */
#ifndef COSIM_MODEL_H
#define COSIM_MODEL_H

#define MODEL_IDENTIFIER {_c_string(identifier)}
#define MODEL_GUID {_c_string(guid)}
#define MODEL_NP {len(model.params)}
#define MODEL_NX {len(model.states)}
#define MODEL_NU {len(model.inputs)}
#define MODEL_NY {len(model.outputs)}
#define MODEL_NUB {n_ub}
#define MODEL_NZOH {zoh_size(model)}
#define MODEL_SUBSTEPS {model.substeps}
#define MODEL_STEP {c_literal(model.step)}
#define MODEL_NZ {n_z}

/* value references: time, parameters, inputs, outputs, states, derivatives, and the event
 * indicators of a hybrid model */
#define VR_TIME 0u
#define VR_P 1u
#define VR_U (VR_P + MODEL_NP)
#define VR_Y (VR_U + MODEL_NU)
#define VR_X (VR_Y + MODEL_NY)
#define VR_DX (VR_X + MODEL_NX)
#define VR_Z (VR_DX + MODEL_NX)
#define VR_END (VR_Z + MODEL_NZ)
#define MODEL_ARRAY(n) ((n) > 0 ? (n) : 1)
{hybrid}
extern const double model_parameter_start[MODEL_ARRAY(MODEL_NP)];
extern const int model_parameter_fixed[MODEL_ARRAY(MODEL_NP)];
extern const char *const model_variable_names[VR_END];

void model_initial_state(const double *p, double *x);
void model_outputs(const double *p, double t, const double *x, const double *u, double *y);
void model_derivatives(const double *p, double t, const double *x, const double *u, double *dx);
void model_zoh_default(double *zoh);
void model_zoh(double h, double *zoh);
void model_step(const double *p, double t, double h, double *x, const double *u,
                const double *zoh);

#endif
"""


#: the functions of model.c besides the arrays and ``model_initial_state``
MODEL_FUNCTIONS = ("outputs", "derivatives", "step", "zoh")


def model_source(model: GroupModel, functions: tuple[str, ...] = MODEL_FUNCTIONS,
                 hybrid: Sequence[str] | None = None) -> str:
    """``model.c``: the group's equations and its one-step advance, in C. ``functions``
    says which of ``MODEL_FUNCTIONS`` to write (an FMU needs all; a compiled run's loop
    has its own step, so writing only what it calls halves what the compiler reads);
    without ``zoh`` the ZOH functions are stubs (no matrix exponential computed). For a
    hybrid model its functions for the hybrid master in C instead (``hybrid``, from
    ``cosim.codegen.hybrid_emitter``, which calls this). A diagram-sized function is
    written in parts of bounded size (``cosim.codegen.c_chunks``)."""
    from cosim.codegen.c_chunks import chunked_function   # it builds on this module
    names = (["time"] + [p.name for p in model.params] + [s.name for s in model.inputs]
             + [s.name for s in model.outputs] + [s.name for s in model.states]
             + [f"der({s.name})" for s in model.states]
             + ([f"{c.block}.{c.name}" for c in model.hybrid.crossings]
                if model.hybrid is not None else []))
    parts = [
        f"/* Generated by cosim from blocks {', '.join(model.names)}. Do not edit. */",
        '#include <math.h>', '#include "cosim_runtime.h"', '#include "model.h"', "",
        _array("model_parameter_start", [p.value for p in model.params], "const double"),
        f"const int model_parameter_fixed[MODEL_ARRAY(MODEL_NP)] = "
        f"{{{', '.join('1' if p.fixed else '0' for p in model.params) or '0'}}};",
        "const char *const model_variable_names[VR_END] = {\n    "
        + ",\n    ".join(_c_string(n) for n in names) + "\n};", "",
        chunked_function("model_initial_state",
                         "void model_initial_state(const double *p, double *x)", ("p", "x"),
                         model.state_start, [f"x[{k}]" for k in range(len(model.states))]),
    ]
    if model.hybrid is not None:         # the hybrid master in C calls its own functions
        if hybrid is None:
            raise ValueError("a hybrid model's C is written by cosim.codegen.hybrid_emitter")
        parts += list(hybrid) + _zoh_functions(model)
        return "\n".join(parts) + "\n"
    if "outputs" in functions:
        parts.append(chunked_function("model_outputs", _SIGNATURES["outputs"],
                                      ("p", "t", "x", "u", "y"), model.output_exprs,
                                      [f"y[{k}]" for k in range(len(model.outputs))]))
    if "derivatives" in functions or "step" in functions:
        parts.append(chunked_function("model_derivatives", _SIGNATURES["derivatives"],
                                      ("p", "t", "x", "u", "dx"), model.derivative_exprs,
                                      [f"dx[{k}]" for k in range(len(model.states))]))
    if "step" in functions:
        parts += [block_derivatives_function(k, s) for k, s in enumerate(model.steppers)
                  if s.method in METHODS]
    parts += _zoh_functions(model) if "zoh" in functions else _zoh_stubs()
    if "step" in functions:
        parts.append(_step_function(model))
    parts += _unused_stubs(functions)
    return "\n".join(parts) + "\n"


#: the signatures the runtime's model instance links against (cosim_runtime.c)
_SIGNATURES = {
    "outputs": "void model_outputs(const double *p, double t, const double *x, "
               "const double *u, double *y)",
    "derivatives": "void model_derivatives(const double *p, double t, const double *x, "
                   "const double *u, double *dx)",
    "step": "void model_step(const double *p, double t, double h, double *x, "
            "const double *u, const double *zoh)",
}


def _unused_stubs(functions: tuple[str, ...]) -> list[str]:
    """For a model.c written for a compiled run's own loop: the functions it leaves out,
    which the runtime's FMU instance (linked, never used there) refers to, abort if
    called."""
    missing = [name for name in _SIGNATURES if name not in functions
               and not (name == "derivatives" and "step" in functions)]
    if not missing:
        return []
    return ["void abort(void);"] + [_SIGNATURES[name] + " {\n    abort();\n}\n"
                                    for name in missing]


def _zoh_stubs() -> list[str]:
    """``model_zoh_default`` and ``model_zoh`` doing nothing: for a loop that uses no ZOH
    matrices (the continuous coupling)."""
    return [_function("void model_zoh_default(double *zoh)", [], "zoh"),
            _function("void model_zoh(double h, double *zoh)", [], "h", "zoh")]


def _function(signature: str, body: list[str], *arguments: str) -> str:
    unused = [f"    (void){a};" for a in arguments]
    return signature + " {\n" + "\n".join(unused + body) + "\n}\n"


def block_derivatives_function(k: int, stepper: Stepper) -> str:
    """The derivatives of one block in its own state ``xb`` and held inputs ``ub``."""
    body = emit_assignments(stepper.derivatives, [f"dx[{i}]" for i in range(stepper.size)])
    return _function(f"/* {stepper.block} */\nstatic void block_{k}_derivatives(void *context, "
                     f"double t, const double *xb, const double *ub, double *dx)",
                     ["    const double *p = (const double *)context;"] + body,
                     "context", "t", "xb", "ub", "dx")


def _zoh_functions(model: GroupModel) -> list[str]:
    """Default ZOH matrices (for the export step, by the master's own function) and the
    runtime recomputation for another step."""
    defaults, recompute, offset = [], [], 0
    for k, s in enumerate(model.steppers):
        if s.method != "zoh":
            continue
        n, m = s.B.shape
        Ad, Bd = zero_order_hold(s.A, s.B, model.step)
        defaults += list(np.asarray(Ad).ravel()) + list(np.asarray(Bd).ravel())
        recompute.append(f"    {{ /* {s.block} */\n"
                         f"        {_array('A', s.A.ravel())}\n"
                         f"        {_array('B', s.B.ravel())}\n"
                         f"        cosim_zoh({n}, {m}, A, B, h, zoh + {offset}, "
                         f"zoh + {offset + n * n});\n    }}")
        offset += n * (n + m)
    return [
        _array("zoh_default", defaults),
        _function("void model_zoh_default(double *zoh)",
                  ["    for (int i = 0; i < MODEL_NZOH; i++) zoh[i] = zoh_default[i];"], "zoh"),
        _function("void model_zoh(double h, double *zoh)", recompute, "h", "zoh"),
    ]


def _step_function(model: GroupModel) -> str:
    """Inputs of every stateful block at t (Jacobi), then each block's own RK4 or ZOH; or,
    coupling continuous, the method over the group's whole state."""
    if model.coupling == "continuous":
        return _continuous_step(model, "void model_step(const double *p, double t, double h, "
                                       "double *x, const double *u, const double *zoh)",
                                ("p", "t", "h", "x", "u", "zoh"))
    held = [e for s in model.steppers for e in s.input_exprs]
    body = ["    double ub[MODEL_ARRAY(MODEL_NUB)];"]
    body += emit_assignments(held, [f"ub[{k}]" for k in range(len(held))])
    return _function("void model_step(const double *p, double t, double h, double *x, "
                     "const double *u, const double *zoh)", body + _advance_lines(model),
                     "p", "t", "h", "x", "u", "zoh")


def step_from_outputs_function(model: GroupModel) -> str:
    """``model_step_from_outputs``: as ``model_step``, but a held input that is one of the
    model's outputs is read from ``y`` (the outputs just computed at t) instead of being
    computed again: the same values, for a whole-diagram loop that has ``y`` at hand."""
    if model.coupling == "continuous":
        return _continuous_step(model, "void model_step_from_outputs(const double *p, double t, "
                                       "double h, double *x, const double *u, const double *y, "
                                       "const double *zoh)",
                                ("p", "t", "h", "x", "u", "y", "zoh"))
    column = {e.key: j for j, e in enumerate(model.output_exprs)}
    held = [e for s in model.steppers for e in s.input_exprs]
    body = ["    double ub[MODEL_ARRAY(MODEL_NUB)];"]
    rest = []
    for k, expr in enumerate(held):
        if expr.key in column:
            body.append(f"    ub[{k}] = y[{column[expr.key]}];")
        else:
            rest.append((k, expr))
    body += emit_assignments([e for _, e in rest], [f"ub[{k}]" for k, _ in rest])
    return _function("void model_step_from_outputs(const double *p, double t, double h, "
                     "double *x, const double *u, const double *y, const double *zoh)",
                     body + _advance_lines(model), "p", "t", "h", "x", "u", "y", "zoh")


def _continuous_step(model: GroupModel, signature: str, arguments: tuple[str, ...]) -> str:
    """A step of the continuous coupling: the method (``cosim_<name>`` from c_runtime) over
    the whole state, its right-hand side ``model_derivatives`` (every output inside the
    group evaluated again at each stage), the external inputs ``u`` held."""
    name = model.method
    work = (len(METHODS[name].stages) + 1)
    rhs = (f"static void system_derivatives(void *context, double t, const double *x, "
           f"const double *u, double *dx) {{\n"
           f"    model_derivatives((const double *)context, t, x, u, dx);\n}}\n")
    body = [f"    double work[{work} * MODEL_ARRAY(MODEL_NX)];",
            f"    if (MODEL_NX > 0) cosim_{name}(system_derivatives, (void *)p, t, h, "
            f"MODEL_SUBSTEPS, MODEL_NX, x, u, work, NULL);"]
    return rhs + "\n" + _function(signature, body, *arguments)


def outputs_and_derivatives_function(model: GroupModel) -> str:
    """``model_outputs_and_derivatives``: the outputs and dx/dt at (t, x) in one pass (their
    common sub-expressions once), and ``model_step_from_first``: the continuous step taking
    that dx/dt as its first stage. For a whole-diagram loop that records the outputs at
    each communication point: the same numbers as model_outputs then model_step, one
    evaluation fewer per step."""
    both = model_outputs_and_derivatives_function(model)
    name = model.method
    work = len(METHODS[name].stages) + 1
    step = _function("static void model_step_from_first(const double *p, double t, double h, "
                     "double *x, const double *u, const double *dx)",
                     [f"    double work[{work} * MODEL_ARRAY(MODEL_NX)];",
                      f"    if (MODEL_NX > 0) cosim_{name}(loop_system_derivatives, (void *)p, "
                      f"t, h, MODEL_SUBSTEPS, MODEL_NX, x, u, work, dx);"],
                     "p", "t", "h", "x", "u", "dx")
    rhs = ("static void loop_system_derivatives(void *context, double t, const double *x, "
           "const double *u, double *dx) {\n"
           "    model_derivatives((const double *)context, t, x, u, dx);\n}\n")
    return "\n".join([both, rhs, step])


def model_outputs_and_derivatives_function(model: GroupModel) -> str:
    """``model_outputs_and_derivatives`` alone (static): the outputs and dx/dt at (t, x),
    in parts of bounded size for a large model (``cosim.codegen.c_chunks``)."""
    from cosim.codegen.c_chunks import chunked_function   # it builds on this module
    exprs = list(model.output_exprs) + list(model.derivative_exprs)
    targets = ([f"y[{k}]" for k in range(len(model.outputs))]
               + [f"dx[{k}]" for k in range(len(model.states))])
    return chunked_function("model_outputs_and_derivatives",
                            "static void model_outputs_and_derivatives(const double *p, "
                            "double t, const double *x, const double *u, double *y, "
                            "double *dx)", ("p", "t", "x", "u", "y", "dx"), exprs, targets)


def _advance_lines(model: GroupModel) -> list[str]:
    """Each stateful block's method (RK4) or exact zero-order hold over one step, inputs ``ub``;
    a method's C stepper ``cosim_<name>`` is generated from its definition (``c_runtime``)."""
    body = []
    u_offset, zoh_offset = 0, 0
    for k, s in enumerate(model.steppers):
        n, nu = s.size, len(s.input_exprs)
        if s.method in METHODS:
            work = (len(METHODS[s.method].stages) + 1) * n
            body.append(f"    {{ /* {s.block}: {s.method} */ double work[{work}];\n"
                        f"      cosim_{s.method}(block_{k}_derivatives, (void *)p, t, h, "
                        f"MODEL_SUBSTEPS, {n}, x + {s.offset}, ub + {u_offset}, work, "
                        f"NULL); }}")
        else:
            m = s.B.shape[1]
            body.append(f"    /* {s.block}: exact zero-order hold */\n"
                        f"    cosim_zoh_step({n}, {m}, zoh + {zoh_offset}, zoh + "
                        f"{zoh_offset + n * n}, x + {s.offset}, ub + {u_offset});")
            zoh_offset += n * (n + m)
        u_offset += nu
    return body
