"""A diagram-sized C function written as a sequence of bounded-size parts.

GCC's time on one function grows faster than the function (its CSE, dead-store and
register passes are superlinear in the number of statements), so a model of thousands of
blocks written as one function takes minutes to compile. ``chunked_function`` writes the
same statements, in the same order, split into part functions of at most ``CHUNK``
statements each; a value computed in one part and used in a later one is kept in a
scratch array ``s`` (a double stored and read back: the same number). The parent function
calls the parts in order, so it computes exactly what the single function did.

Each part is written between ``PART_BEGIN`` and ``PART_END`` comment lines, so the text
compiles as it is (an FMU's model.c), and ``split_parts`` can move the parts into their
own translation units, compiled in parallel (``cosim.solvers.compiled.build_library``).
"""
from __future__ import annotations

from typing import Sequence

from cosim.codegen.c_expressions import _c_call, _function, c_literal, emit_assignments, group_symbol
from cosim.codegen.symbolic import Expr, nodes_in_order

#: at most this many statements a part function (GCC compiles a part of this size in
#: in about 0.01-0.03 s at -O1 on this machine; docs/performance.md, "compile time linear")
CHUNK = 50
#: comment lines around each part function (``split_parts`` cuts the file at them)
PART_BEGIN = "/* cosim:part-begin */"
PART_END = "/* cosim:part-end */"
#: what every translation unit holding parts includes
PART_PREAMBLE = ('#include <math.h>\n#include <string.h>\n#include "cosim_runtime.h"\n'
                 '#include "model.h"\n')


def chunked_function(name: str, signature: str, arguments: Sequence[str],
                     roots: Sequence[Expr], targets: Sequence[str],
                     chunk: int | None = None) -> str:
    """The C function ``signature`` computing ``roots`` into ``targets``: one function
    when its statements number at most ``chunk`` (by default ``CHUNK``); else parts ``<name>_part<k>`` (external,
    hidden) of at most ``chunk`` statements called in order, their shared values in a
    scratch array on the parent's stack. ``arguments`` are the signature's parameter
    names (passed on to every part); ``signature`` may be static."""
    chunk = CHUNK if chunk is None else chunk
    nodes = nodes_in_order(roots)
    if len(nodes) + len(targets) <= chunk:
        return _function(signature, emit_assignments(roots, targets), *arguments)
    part_of = {node.key: k // chunk for k, node in enumerate(nodes)}
    slot: dict[tuple, int] = {}           # node key -> index in s (used by a later part)
    for node in nodes:
        for a in node.args:
            if a.op not in ("const", "sym") and part_of[a.key] != part_of[node.key] \
                    and a.key not in slot:
                slot[a.key] = len(slot)
    parameters = _parameters(signature)
    n_parts = part_of[nodes[-1].key] + 1 if nodes else 0
    local: dict[tuple, str] = {}

    def ref(e: Expr, part: int) -> str:
        if e.op == "const":
            return c_literal(e.value)
        if e.op == "sym":
            return group_symbol(e.value)
        if part_of[e.key] != part:
            return f"s[{slot[e.key]}]"
        return local[e.key]

    bodies: list[list[str]] = [[] for _ in range(n_parts)]
    for k, node in enumerate(nodes):
        part = part_of[node.key]
        local[node.key] = f"v{k}"
        bodies[part].append(f"    const double v{k} = "
                            f"{_c_call(node.op, [ref(a, part) for a in node.args])};")
        if node.key in slot:
            bodies[part].append(f"    s[{slot[node.key]}] = v{k};")
    tail = []                              # targets of constants and symbols
    for target, root in zip(targets, roots):
        if root.op in ("const", "sym"):
            tail.append(f"    {target} = {ref(root, -1)};")
        else:
            part = part_of[root.key]
            bodies[part].append(f"    {target} = {local[root.key]};")
    bodies += [tail[k:k + chunk] for k in range(0, len(tail), chunk)]  # parts of their own
    n_parts = len(bodies)
    part_signature = f"void {name}_part{{k}}({parameters}, double *restrict s)"
    lines = [f"{part_signature.format(k=k)};" for k in range(n_parts)]
    for k, body in enumerate(bodies):
        lines += [PART_BEGIN,
                  _function(part_signature.format(k=k), body, *arguments, "s").rstrip(),
                  PART_END]
    call = ", ".join(arguments)
    main = [f"    double s[{max(1, len(slot))}];"]
    main += [f"    {name}_part{k}({call}, s);" for k in range(n_parts)]
    lines.append(_function(signature, main, *arguments))
    return "\n".join(lines) + "\n"


def _parameters(signature: str) -> str:
    """The parameter list of a C function signature (between its outer parentheses)."""
    return signature[signature.index("(") + 1:signature.rindex(")")]


def split_parts(text: str, files: int) -> tuple[str, list[str]]:
    """``text`` without its part functions, and those parts in at most ``files``
    translation units (consecutive parts together, each unit with ``PART_PREAMBLE``)."""
    kept, parts, inside, current = [], [], False, []
    for line in text.split("\n"):
        if line == PART_BEGIN:
            inside, current = True, []
        elif line == PART_END:
            inside = False
            parts.append("\n".join(current))
        elif inside:
            current.append(line)
        else:
            kept.append(line)
    if not parts:
        return text, []
    files = max(1, min(files, len(parts)))
    size = -(-len(parts) // files)
    units = [PART_PREAMBLE + "\n" + "\n\n".join(parts[k:k + size]) + "\n"
             for k in range(0, len(parts), size)]
    return "\n".join(kept), units
