"""The math table is the one declaration of each function: the float namespace, the tracer
and both emitters read it, and the C helpers compute what the float implementations do."""
from __future__ import annotations

import ctypes
import math
import subprocess

import pytest

from cosim.codegen.c_runtime import generated_header
from cosim.codegen.python_emitter import RUNTIME
from cosim.codegen.symbolic import SYMBOLIC_MATH, Expr, constant, symbol
from cosim.codegen.toolchain import CFLAGS, find_c_compiler
from cosim.core.errors import ExportError
from cosim.core.mathops import FLOAT_MATH, MATH_FUNCTIONS

SAMPLES = [-2.5, -1.0, -0.5, -0.3, 0.0, 0.5, 0.7, 1.0, 3.25]


def arguments(arity: int) -> list[tuple[float, ...]]:
    """A few argument tuples, inside every function's domain, including its kinks."""
    if arity == 1:
        return [(v,) for v in SAMPLES]
    if arity == 2:
        return [(a, b) for a in SAMPLES[::2] for b in SAMPLES[1::2]]
    return [(v, -1.0, 1.0) for v in SAMPLES] + [(v, 2.0, -2.0) for v in SAMPLES[:3]]


def in_domain(name: str, args: tuple) -> bool:
    return not ((name in ("log", "log10") and args[0] <= 0) or (name == "sqrt" and args[0] < 0)
                or (name in ("asin", "acos") and abs(args[0]) > 1))


def test_every_user_reads_the_same_rows():
    names = {f.name for f in MATH_FUNCTIONS}
    assert {n for n in vars(FLOAT_MATH) if n != "pi"} == names
    assert {n for n in vars(SYMBOLIC_MATH) if n != "pi"} == names
    assert set(RUNTIME) == {f"_{n}" for n in names}
    assert FLOAT_MATH.pi == SYMBOLIC_MATH.pi == math.pi


@pytest.mark.parametrize("function", MATH_FUNCTIONS, ids=lambda f: f.name)
def test_tracing_builds_a_node_and_folds_constants_with_the_float_implementation(function):
    traced = getattr(SYMBOLIC_MATH, function.name)
    node = traced(*[symbol("input", 0, i) for i in range(function.arity)])
    assert isinstance(node, Expr) and node.op == function.name
    for args in arguments(function.arity):
        if in_domain(function.name, args):
            folded = traced(*[constant(a) for a in args])
            assert folded.op == "const" and folded.value == function.evaluate(*args)


@pytest.fixture(scope="module")
def c_math(tmp_path_factory):
    """Each C helper of cosim_generated.h, compiled into a library of thin wrappers."""
    try:
        compiler = find_c_compiler()
    except ExportError:
        pytest.skip("no C compiler")
    folder = tmp_path_factory.mktemp("math")
    (folder / "cosim_generated.h").write_text(generated_header())
    wrappers = ['#include <math.h>', '#include "cosim_generated.h"']
    for f in MATH_FUNCTIONS:
        params = ", ".join(f"double a{i}" for i in range(f.arity))
        call = ", ".join(f"a{i}" for i in range(f.arity))
        wrappers.append(f'__attribute__((visibility("default"))) double call_{f.name}({params}) '
                        f'{{ return {f.c_name}({call}); }}')
    (folder / "math.c").write_text("\n".join(wrappers) + "\n")
    result = subprocess.run(compiler + list(CFLAGS) + ["-Wall", "-Werror", f"-I{folder}",
                                                        str(folder / "math.c"), "-o",
                                                        str(folder / "math.so"), "-lm"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return ctypes.CDLL(str(folder / "math.so"))


@pytest.mark.needs_cc
@pytest.mark.parametrize("function", MATH_FUNCTIONS, ids=lambda f: f.name)
def test_c_computes_what_the_float_implementation_does(c_math, function):
    """Bitwise: the C helper (or libm function) is the float implementation in C."""
    call = getattr(c_math, f"call_{function.name}")
    call.restype = ctypes.c_double
    call.argtypes = [ctypes.c_double] * function.arity
    for args in arguments(function.arity):
        if in_domain(function.name, args):
            assert call(*args) == function.evaluate(*args), (function.name, args)
