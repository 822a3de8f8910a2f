"""The continuous coupling's batch loop over lanes of cases (``cosim.solvers.compiled_batch``).

The cases of a batch are advanced ``LANES`` at a time, structure of arrays: each parameter,
state, output and derivative of a lane group is one GCC vector (``vd``) holding that value
of its ``LANES`` cases, so one vector operation does the same addition, multiplication or
division for every case of the group. The operations are the single run's, in its order,
on the same IEEE doubles (element-wise, no contraction: the library has the single run's
flags, ``-ffp-contract=off`` and no ``-ffast-math``), so each lane's numbers are that
case's single run's bit for bit. ``abs``, ``sat``, ``clip``, ``min``, ``max``, ``where``
and ``sgn`` are done on whole vectors by comparison and selection (``LANE_FUNCTIONS``: the
scalar ``?:``'s values lane by lane); the other math functions (``cos``, ``sin``, ...)
are called lane by lane on the scalar C function the single run calls. Four lanes (AVX2,
no FMA) where the CPU has AVX2, else two (SSE2). The values of time alone
(``w``) are computed once per time for all lanes (the memo of ``batch_loop_source``).

A group with fewer cases than ``LANES`` repeats its last case in the spare lanes (their
numbers are not kept). A case that diverges stops alone: its state and the state before
its last step are copied out of the lanes when it stops; its lane goes on computing,
unread.
"""
from __future__ import annotations

import re
from typing import Mapping, Sequence

from cosim.codegen.c_expressions import INFIX, c_call, c_literal
from cosim.codegen.c_runtime import stepper_source
from cosim.codegen.group_model import GroupModel
from cosim.codegen.method_tracing import trace_method
from cosim.codegen.symbolic import Expr, nodes_in_order
from cosim.core.methods import METHODS



def cpu_has_avx2() -> bool:
    """Whether this machine's CPU has AVX2 (Linux's /proc/cpuinfo flags; False elsewhere)."""
    try:
        with open("/proc/cpuinfo") as info:
            return any(line.startswith("flags") and " avx2" in line for line in info)
    except OSError:
        return False


#: cases per vector: 4 doubles (one AVX2 register, the lane code compiled for AVX2 by a
#: ``#pragma GCC target``, without FMA) where the CPU has AVX2, else 2 (one SSE2 register)
LANES = 4 if cpu_has_avx2() else 2

#: the math functions done on whole vectors, exactly as their scalar C (comparisons and
#: selections, a sign bit cleared): the others are called lane by lane
LANE_FUNCTIONS = {"abs": "lane_fabs", "sat": "lane_sat", "clip": "lane_clip",
                  "min": "lane_min", "max": "lane_max", "where": "lane_where",
                  "sgn": "lane_sgn"}

#: the symbol kinds that differ between cases (a vector each); the others (time, the
#: external inputs, the time-only values) are one scalar for every lane
_PER_CASE = {"p", "x"}


def lane_assignments(roots: Sequence[Expr], targets: Sequence[str]) -> list[str]:
    """C statements computing ``roots`` into the ``vd`` lvalues ``targets``: arithmetic
    on vectors (a scalar operand is broadcast by GCC), math functions lane by lane.

    The lane-by-lane calls come first (``_calls_first``): each round of calls whose
    arguments are ready is one lane loop, after only what those arguments need, so
    few vectors are live across the calls (x86-64 saves no vector register over a
    call: each live one is spilled and reloaded around every call). Every node is still
    the same operation on the same operands, so the numbers are unchanged."""
    names: dict[tuple, tuple[str, bool]] = {}

    def ref(e: Expr) -> tuple[str, bool]:
        if e.op == "const":
            return f"((double){c_literal(e.value)})", False
        if e.op == "sym":
            s = e.value
            if s.kind == "time":
                return "t", False
            if len(s.index) != 1 or not isinstance(s.index[0], int):
                raise ValueError(f"no C name for symbol {s}")
            return f"{s.kind}[{s.index[0]}]", s.kind in _PER_CASE
        return names[e.key]

    nodes = nodes_in_order(roots)
    vector = _vector_nodes(nodes)
    partner = _sin_cos_pairs(nodes)
    lines = []
    for item in _calls_first(nodes, vector):
        if isinstance(item, list):                       # one lane loop of calls
            lines += _call_loop(item, partner, names, ref)
            continue
        node = item
        args = [ref(a) for a in node.args]
        name = f"v{len(names)}"
        names[node.key] = (name, vector[node.key])
        if not vector[node.key]:
            lines.append(f"    const double {name} = {c_call(node.op, [a for a, _ in args])};")
        elif node.op in INFIX or node.op == "neg":
            lines.append(f"    const vd {name} = {c_call(node.op, [a for a, _ in args])};")
        else:                                            # LANE_FUNCTIONS
            vectors = ", ".join(a if v else f"lane_all({a})" for a, v in args)
            lines.append(f"    const vd {name} = {LANE_FUNCTIONS[node.op]}({vectors});")
    for target, root in zip(targets, roots):
        value, is_vector = ref(root)
        lines.append(f"    {target} = {value if is_vector else f'lane_all({value})'};")
    return lines


def _vector_nodes(nodes: Sequence[Expr]) -> dict[tuple, bool]:
    """Each node's key: whether its value differs between cases (reads a parameter or a
    state, directly or through its arguments)."""
    vector: dict[tuple, bool] = {}

    def of(e: Expr) -> bool:
        if e.op == "sym":
            return e.value.kind in _PER_CASE
        return e.op != "const" and vector[e.key]

    for node in nodes:
        vector[node.key] = any(of(a) for a in node.args)
    return vector


def _is_lane_call(node: Expr, vector: Mapping[tuple, bool]) -> bool:
    return (vector[node.key] and node.op not in INFIX and node.op != "neg"
            and node.op not in LANE_FUNCTIONS)


def _calls_first(nodes: Sequence[Expr], vector: Mapping[tuple, bool]) -> list:
    """``nodes`` (each after its arguments) reordered: for each round r of lane-by-lane
    calls (r: how many calls deep a node is), the nodes that the calls of round r need,
    then those calls as one list (one lane loop); then every other node, in its order."""
    depth: dict[tuple, int] = {}
    for node in nodes:
        below = max((depth[a.key] for a in node.args if a.key in depth), default=0)
        depth[node.key] = below + _is_lane_call(node, vector)
    needed: set = set()                  # the nodes some call's arguments are built from
    for node in reversed(nodes):
        if _is_lane_call(node, vector) or node.key in needed:
            needed.update(a.key for a in node.args if a.key in depth)
    order: list = []
    done: set = set()
    for level in range(1, max(depth.values(), default=0) + 1):
        for node in nodes:
            if node.key in needed and not _is_lane_call(node, vector) \
                    and depth[node.key] == level - 1:
                order.append(node)
                done.add(node.key)
        calls = [n for n in nodes if _is_lane_call(n, vector) and depth[n.key] == level]
        order.append(calls)
        done.update(n.key for n in calls)
    return order + [n for n in nodes if n.key not in done]


def _call_loop(calls: Sequence[Expr], partner: Mapping[tuple, Expr],
               names: dict[tuple, tuple[str, bool]], ref) -> list[str]:
    """One lane loop calling ``calls``' scalar C functions lane by lane; a ``sin`` and
    a ``cos`` of the same argument read it once, side by side (GCC calls ``sincos``)."""
    declared, body, placed = [], [], set()
    for node in calls:
        if node.key in placed:
            continue
        group = [node] + ([partner[node.key]] if node.key in partner
                          and partner[node.key].key not in placed else [])
        args = [ref(a) for a in node.args]
        if len(group) == 2:
            body.append(f"const double a{len(names)} = {args[0][0]}[l];")
            lane_args = [f"a{len(names)}"]
        else:
            lane_args = [f"{a}[l]" if v else a for a, v in args]
        for member in group:
            name = f"v{len(names)}"
            names[member.key] = (name, True)
            placed.add(member.key)
            declared.append(name)
            body.append(f"{name}[l] = {c_call(member.op, lane_args)};")
    return [f"    vd {', '.join(declared)};",
            "    for (int l = 0; l < LANES; l++) {", *[f"        {b}" for b in body], "    }"]


def _sin_cos_pairs(nodes: Sequence[Expr]) -> dict[tuple, Expr]:
    """``sin(a)`` and ``cos(a)`` of the same ``a``, each the other's partner: computed in
    one lane loop, so the compiler calls ``sincos`` once per lane as it does in the single
    run's scalar code (the same values as ``sin`` and ``cos``)."""
    by_argument: dict[tuple, dict[str, Expr]] = {}
    for node in nodes:
        if node.op in ("sin", "cos"):
            by_argument.setdefault(node.args[0].key, {})[node.op] = node
    pairs: dict[tuple, Expr] = {}
    for found in by_argument.values():
        if len(found) == 2:
            pairs[found["sin"].key], pairs[found["cos"].key] = found["cos"], found["sin"]
    return pairs


def lane_stepper(method: str) -> str:
    """The method's stepper (``cosim.codegen.c_runtime``'s, the same formulas) on lanes:
    ``lane_<method>`` over ``vd`` states."""
    text = stepper_source(trace_method(METHODS[method]), grid=False)
    text = text.replace(f"cosim_{method}(cosim_derivatives_fn",
                        f"lane_{method}(lane_derivatives_fn")
    text = text.replace("double *x, const double *u, double *work,",
                        "vd *x, const double *u, vd *work,")
    text = text.replace("const double *first)", "const vd *first)")
    return re.sub(r"^    double \*", "    vd *", text, flags=re.M)


def _function(signature: str, body: list[str], *arguments: str) -> str:
    return "\n".join([signature + " {", *[f"    (void){a};" for a in arguments], *body, "}"])


#: the lane code (the end of loop.c) compiled for AVX2, not FMA: -ffp-contract=off stays,
#: so each + - * / is one IEEE operation of the single run (GCC; other compilers ignore it
#: and build the vectors from SSE2 registers, the same numbers)
AVX2 = '#pragma GCC target("avx2")\n'

LANE_TYPES = r"""
typedef void (*lane_derivatives_fn)(void *context, double t, const vd *x, const double *u,
                                    vd *dx);
static inline vd lane_all(double s) {
    vd v;
    for (int l = 0; l < LANES; l++) v[l] = s;
    return v;
}
/* the scalar functions of cosim.core.mathops on whole vectors, the same values lane by
   lane: a comparison gives each lane's mask (all ones or zero), lane_pick takes a where
   the mask is set, else b (the scalar ?:); fabs clears the sign bit, as fabs does */
typedef long long vm __attribute__((vector_size(LANES * sizeof(double)),
                                    aligned(sizeof(double))));
static inline vd lane_pick(vm m, vd a, vd b) { return (vd)(((vm)a & m) | ((vm)b & ~m)); }
static inline vd lane_fabs(vd x) { return (vd)((vm)x & ~(vm)lane_all(-0.0)); }
static inline vd lane_sat(vd x) {
    return lane_pick((vm)(x < lane_all(-1.0)), lane_all(-1.0),
                     lane_pick((vm)(x > lane_all(1.0)), lane_all(1.0), x));
}
static inline vd lane_clip(vd x, vd lo, vd hi) {
    return lane_pick((vm)(x < lo), lo, lane_pick((vm)(x > hi), hi, x));
}
static inline vd lane_min(vd a, vd b) { return lane_pick((vm)(b < a), b, a); }
static inline vd lane_max(vd a, vd b) { return lane_pick((vm)(b > a), b, a); }
static inline vd lane_where(vd c, vd a, vd b) {
    return lane_pick((vm)(c > lane_all(0.0)), a, b);
}
static inline vd lane_sgn(vd x) {
    return lane_pick((vm)(x > lane_all(0.0)), lane_all(1.0),
                     lane_pick((vm)(x < lane_all(0.0)), lane_all(-1.0), x * 0.0));
}
"""

LANE_LOOP = r"""
LANE_FUNCTIONS
typedef struct { const vd *p; memo_t *memo; } lane_context_t;
static void lane_system_derivatives(void *context, double t, const vd *x, const double *u,
                                    vd *dx) {
    const lane_context_t *c = (const lane_context_t *)context;
    lane_derivatives(c->p, t, x, u, dx, memo_at(c->memo, t));
}

/* a case leaves its lane: its state and the state before its last step */
static void lane_copy_out(const vd *x, const vd *x_before, int l, long n_x, double *X,
                          double *X_before) {
    for (long i = 0; i < n_x; i++) { X[i] = x[i][l]; X_before[i] = x_before[i][l]; }
}

__attribute__((visibility("default")))
long cosim_run_batch(const double *restrict P, long n_p, long n_cases, double t_start,
                     double h, long n_steps, double bound, double *X, double *X_before,
                     const batch_out_t *out, int *bad_state, long *last) {
    enum { NX = MODEL_ARRAY(MODEL_NX), NY = MODEL_ARRAY(MODEL_NY) };
    const double u[MODEL_ARRAY(MODEL_NU)] = {0};
    const long n_groups = (n_cases + LANES - 1) / LANES;
    vd *PL = malloc(sizeof(vd) * (size_t)(n_groups * (n_p > 0 ? n_p : 1)));
    vd *XL = malloc(sizeof(vd) * (size_t)(n_groups * NX));
    if (!PL || !XL) { free(PL); free(XL); return -1; }
    for (long g = 0; g < n_groups; g++) {
        for (int l = 0; l < LANES; l++) {
            long c = g * LANES + l < n_cases ? g * LANES + l : n_cases - 1;
            for (long k = 0; k < n_p; k++) PL[g * n_p + k][l] = P[c * n_p + k];
            for (long i = 0; i < NX; i++) XL[g * NX + i][l] = X[c * NX + i];
        }
    }
    vd y[NY], dx[NX], x_before[NX], work[WORK * NX];
    long running = n_cases;
    memo_t memo;                /* one per call: threads may share the library */
    memo_reset(&memo);
    for (long c = 0; c < n_cases; c++) { bad_state[c] = -1; last[c] = -1; }
    for (long k = 0; k <= n_steps && running > 0; k++) {
        double t = t_start + (double)k * h;
        for (long g = 0; g < n_groups; g++) {
            const long c0 = g * LANES;
            const int lanes = n_cases - c0 < LANES ? (int)(n_cases - c0) : LANES;
            int active = 0;
            for (int l = 0; l < lanes; l++) active += last[c0 + l] < 0;
            if (!active) continue;
            const vd *p = PL + g * n_p;
            vd *x = XL + g * NX;
            lane_context_t context = {p, &memo};
            lane_outputs_and_derivatives(p, t, x, u, y, dx, memo_at(&memo, t));
            for (int l = 0; l < lanes; l++) {
                if (last[c0 + l] < 0) batch_record(out, c0 + l, k, (const double *)y + l,
                                                   LANES);
            }
            if (k == n_steps) {
                for (int l = 0; l < lanes; l++) {
                    if (last[c0 + l] >= 0) continue;
                    last[c0 + l] = k; running--;
                    lane_copy_out(x, x, l, MODEL_NX, X + (c0 + l) * NX,
                                  X_before + (c0 + l) * NX);
                }
                continue;
            }
            memcpy(x_before, x, sizeof(vd) * NX);
            if (MODEL_NX > 0) LANE_METHOD(lane_system_derivatives, (void *)&context, t, h,
                                          MODEL_SUBSTEPS, MODEL_NX, x, u, work, dx);
            /* every lane's state inside the bound (a NaN is not): nothing to check lane
               by lane (the same comparisons, on whole vectors) */
            vm inside = (vm)lane_all(-1.0) == (vm)lane_all(-1.0);
            for (int i = 0; i < MODEL_NX; i++)
                inside &= (vm)(x[i] > lane_all(-bound)) & (vm)(x[i] < lane_all(bound));
            int all_inside = 1;
            for (int l = 0; l < LANES; l++) all_inside &= inside[l] != 0;
            if (all_inside) continue;
            for (int l = 0; l < lanes; l++) {
                if (last[c0 + l] >= 0) continue;
                for (int i = 0; i < MODEL_NX; i++) {
                    if (!(x[i][l] > -bound && x[i][l] < bound)) {
                        bad_state[c0 + l] = i; last[c0 + l] = k; running--;
                        lane_copy_out(x, x_before, l, MODEL_NX, X + (c0 + l) * NX,
                                      X_before + (c0 + l) * NX);
                        break;
                    }
                }
            }
        }
    }
    free(PL);
    free(XL);
    return n_cases - running;
}
"""


def lane_header(lanes: int) -> str:
    """The lanes' C preamble: ``LANES``, the vector type ``vd`` (for 4 lanes the code after
    it compiled for AVX2, ``AVX2``), then ``LANE_TYPES`` (``lane_all``, the vector math
    functions)."""
    return ("#include <stdlib.h>\n"
            + (AVX2 if lanes == 4 else "")
            + f"#define LANES {lanes}\n"
            "/* LANES doubles; aligned as a double (malloc'd and stack arrays need no more) */\n"
            "typedef double vd __attribute__((vector_size(LANES * sizeof(double)), "
            "aligned(sizeof(double))));\n" + LANE_TYPES)


def lane_loop_source(model: GroupModel, outputs: Sequence[Expr],
                     derivatives: Sequence[Expr], memo: str) -> str:
    """The lane loop's C (``LANE_LOOP``) of a continuous-coupling model whose outputs and
    derivatives read the time-only values ``w`` (computed by ``memo``'s functions)."""
    n_y, n_x = len(model.outputs), len(model.states)
    both = _function("static void lane_outputs_and_derivatives(const vd *p, double t, "
                     "const vd *x, const double *u, vd *y, vd *dx, const double *w)",
                     lane_assignments(list(outputs) + list(derivatives),
                                      [f"y[{k}]" for k in range(n_y)]
                                      + [f"dx[{k}]" for k in range(n_x)]),
                     "p", "t", "x", "u", "y", "dx", "w")
    rates = _function("static void lane_derivatives(const vd *p, double t, const vd *x, "
                      "const double *u, vd *dx, const double *w)",
                      lane_assignments(derivatives, [f"dx[{k}]" for k in range(n_x)]),
                      "p", "t", "x", "u", "dx", "w")
    work = len(METHODS[model.method].stages) + 1
    header = lane_header(LANES)
    loop = LANE_LOOP.replace("LANE_FUNCTIONS", "\n".join([both, rates])) \
        .replace("LANE_METHOD", f"lane_{model.method}").replace("WORK", str(work))
    return "\n".join([header, memo, lane_stepper(model.method), loop])
