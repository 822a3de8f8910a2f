"""An exported model's directional derivatives in C, from its traced equations.

The unknowns are the model's outputs then its state derivatives, the knowns its states then
its inputs; ``model_jacobian_entries`` are the non-zero entries of d unknowns / d knowns
(``cosim.codegen.derivative.jacobian_entries``, the chain rule over the same expressions the
FMU computes, so the derivatives are exact to rounding). ``jacobian_source`` writes them as

    model_jacobian(p, t, x, u[, d, yh], jac)    the entries at a point, in table order
    model_directional_derivative(...)           FMI's (unknowns, knowns, seed) product

and the tables of each entry's unknown and known. A hybrid model's held outputs and discrete
states are constants between its events (derivative 0). A model with an operation that has no
derivative rule gets a ``model_directional_derivative`` that reports so.
"""
from __future__ import annotations

from cosim.codegen.c_chunks import chunked_function
from cosim.codegen.c_expressions import _function
from cosim.codegen.derivative import jacobian_entries
from cosim.codegen.group_model import GroupModel
from cosim.codegen.symbolic import Expr, Symbol

#: the signature of the product the FMI wrappers call (declared by them): 0 ok, 1 error
DIRECTIONAL_SIGNATURE = (
    "int model_directional_derivative(const double *p, double t, const double *x, "
    "const double *u, const double *d, const double *yh, const unsigned *unknowns, "
    "size_t n_unknowns, const unsigned *knowns, size_t n_knowns, const double *seed, "
    "double *sensitivity, char *msg, size_t size)")


def model_jacobian_entries(model: GroupModel) -> list[tuple[int, int, Expr]] | None:
    """(unknown, known, derivative) of every non-zero entry, unknowns ``y`` then ``dx``,
    knowns ``x`` then ``u``; None if an operation has no derivative rule."""
    rows = list(model.output_exprs) + list(model.derivative_exprs)
    wrt = ([Symbol("x", (k,)) for k in range(len(model.states))]
           + [Symbol("u", (k,)) for k in range(len(model.inputs))])
    try:
        return jacobian_entries(rows, wrt)
    except NotImplementedError:
        return None


def provides_directional_derivatives(model: GroupModel) -> bool:
    """Whether the model's equations differentiate (every operation has a rule)."""
    return model_jacobian_entries(model) is not None


def jacobian_source(model: GroupModel) -> str:
    """The C of the model's directional derivatives (module doc), for model.c."""
    entries = model_jacobian_entries(model)
    arguments = ("p", "t", "x", "u", "d", "yh", "unknowns", "n_unknowns", "knowns",
                 "n_knowns", "seed", "sensitivity", "msg", "size")
    if entries is None:
        return "#include <stdio.h>\n" + _function(DIRECTIONAL_SIGNATURE, [
            '    snprintf(msg, size, "not provided by this FMU: an operation of its '
            'equations has no derivative rule");', "    return 1;"], *arguments)
    n = len(entries)
    rows = ", ".join(str(i) for i, _, _ in entries) or "0"
    columns = ", ".join(str(j) for _, j, _ in entries) or "0"
    jacobian = chunked_function(
        "model_jacobian", "static void model_jacobian(const double *p, double t, "
        "const double *x, const double *u, const double *d, const double *yh, double *jac)",
        ("p", "t", "x", "u", "d", "yh", "jac"), [e for _, _, e in entries],
        [f"jac[{k}]" for k in range(n)])
    body = f"""    enum {{ NJ = {n}, NROW = MODEL_NY + MODEL_NX, NCOL = MODEL_NX + MODEL_NU }};
    static const int row[NJ > 0 ? NJ : 1] = {{{rows}}};
    static const int column[NJ > 0 ? NJ : 1] = {{{columns}}};
    double jac[NJ > 0 ? NJ : 1], weight[NCOL > 0 ? NCOL : 1], sum[NROW > 0 ? NROW : 1];
    for (int k = 0; k < NCOL; k++) weight[k] = 0.0;
    for (int k = 0; k < NROW; k++) sum[k] = 0.0;
    for (size_t j = 0; j < n_knowns; j++) {{
        unsigned vr = knowns[j];
        if (vr >= VR_X && vr < VR_DX) weight[vr - VR_X] += seed[j];
        else if (vr >= VR_U && vr < VR_Y) weight[MODEL_NX + vr - VR_U] += seed[j];
        else {{
            snprintf(msg, size, "known %u is not a state or an input (value reference %u)",
                     (unsigned)j, vr);
            return 1;
        }}
    }}
    for (size_t i = 0; i < n_unknowns; i++) {{
        unsigned vr = unknowns[i];
        if (!((vr >= VR_Y && vr < VR_X) || (vr >= VR_DX && vr < VR_Z))) {{
            snprintf(msg, size, "unknown %u is not an output or a state derivative "
                     "(value reference %u)", (unsigned)i, vr);
            return 1;
        }}
    }}
    model_jacobian(p, t, x, u, d, yh, jac);
    for (int k = 0; k < NJ; k++) sum[row[k]] += jac[k] * weight[column[k]];
    for (size_t i = 0; i < n_unknowns; i++) {{
        unsigned vr = unknowns[i];
        sensitivity[i] = vr < VR_X ? sum[vr - VR_Y] : sum[MODEL_NY + vr - VR_DX];
    }}
    return 0;"""
    return ("#include <stdio.h>\n" + jacobian + "\n"
            + _function(DIRECTIONAL_SIGNATURE, [body], *arguments))
