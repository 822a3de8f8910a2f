"""The batch loop's vector math (``cosim.solvers.batch_lanes``): each lane function gives,
lane by lane, the bits of the scalar C function a single run calls, special values
(NaN, infinities, signed zeros, the clip edges and their neighbours) included; on 2 lanes
(SSE2) and, where the CPU has AVX2, on 4."""
from __future__ import annotations

import ctypes
import itertools
import math

import numpy as np
import pytest

from cosim.core.mathops import MATH_BY_NAME
from cosim.core.toolchain import compile_shared_library
from cosim.solvers import batch_lanes
from cosim.solvers.batch_lanes import LANE_FUNCTIONS, lane_header

pytestmark = pytest.mark.needs_cc

#: the operands every function is tried on (every combination for two or three operands)
SPECIAL = [math.nan, -math.nan, -math.inf, -3.0, -1.0 - 2**-52, -1.0, -1.0 + 2**-53, -0.5,
           -5e-324, -0.0, 0.0, 5e-324, 0.5, 1.0 - 2**-53, 1.0, 1.0 + 2**-52, 2.0, math.inf]


def _source(lanes: int) -> str:
    """C with, per lane function, ``vector_<op>`` (the lane function) over arrays n (a multiple of lanes) and
    ``scalar_<op>``: the scalar C function on each element."""
    scalar = "\n".join(f.c_definition for f in MATH_BY_NAME.values() if f.c_definition)
    parts = ["#include <math.h>\n#include <stdint.h>", scalar, lane_header(lanes)]
    for op, vector in LANE_FUNCTIONS.items():
        arity = MATH_BY_NAME[op].arity
        names = ["a", "b", "c"][:arity]
        c_name = MATH_BY_NAME[op].c_name
        parts.append(
            f"__attribute__((visibility(\"default\"))) void vector_{op}(const double *a, "
            "const double *b, const double *c, long n, double *out) {\n"
            "    (void)b; (void)c;\n"
            "    for (long i = 0; i < n; i += LANES) {\n"
            + "".join(f"        vd v{k}; for (int l = 0; l < LANES; l++) v{k}[l] = "
                      f"{k}[i + l];\n" for k in names)
            + f"        vd r = {vector}({', '.join('v' + k for k in names)});\n"
            "        for (int l = 0; l < LANES; l++) out[i + l] = r[l];\n    }\n}\n"
            f"__attribute__((visibility(\"default\"))) void scalar_{op}(const double *a, "
            "const double *b, const double *c, long n, double *out) {\n"
            "    (void)b; (void)c;\n"
            f"    for (long i = 0; i < n; i++) out[i] = {c_name}("
            + ", ".join(f"{k}[i]" for k in names) + ");\n}\n")
    return "\n".join(parts)


@pytest.fixture(scope="module", params=[2, 4])
def library(request, tmp_path_factory):
    if request.param == 4 and not batch_lanes.cpu_has_avx2():
        pytest.skip("no AVX2 on this CPU")
    folder = tmp_path_factory.mktemp(f"lanes{request.param}")
    (folder / "lanes.c").write_text(_source(request.param))
    compile_shared_library([folder / "lanes.c"], folder / "lanes.so", [folder],
                           counted=False)
    return ctypes.CDLL(str(folder / "lanes.so")), request.param


@pytest.mark.parametrize("op", sorted(LANE_FUNCTIONS))
def test_lane_function_gives_the_scalar_bits(library, op):
    lib, lanes = library
    arity = MATH_BY_NAME[op].arity
    rows = list(itertools.product(SPECIAL, repeat=arity))
    rows += rows[:(-len(rows)) % lanes]                  # a whole number of vectors
    operands = [np.ascontiguousarray([r[k] for r in rows]) for k in range(arity)]
    operands += [np.zeros(len(rows))] * (3 - arity)
    pointer = ctypes.POINTER(ctypes.c_double)
    got, want = np.empty(len(rows)), np.empty(len(rows))
    for name, out in ((f"vector_{op}", got), (f"scalar_{op}", want)):
        getattr(lib, name)(*[a.ctypes.data_as(pointer) for a in operands],
                           ctypes.c_long(len(rows)), out.ctypes.data_as(pointer))
    assert np.array_equal(got.view(np.uint64), want.view(np.uint64)), \
        [(row, g, w) for row, g, w in zip(rows, got, want)
         if np.float64(g).view(np.uint64) != np.float64(w).view(np.uint64)][:5]


def test_the_lanes_follow_the_cpu():
    assert batch_lanes.LANES == (4 if batch_lanes.cpu_has_avx2() else 2)
