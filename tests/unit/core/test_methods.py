"""Integration methods are defined once (cosim.core.methods): the float step, the generated
Python loop and the C stepper are made from one definition and agree to the last bit."""
from __future__ import annotations

import ctypes
import math
import subprocess

import numpy as np
import pytest

from cosim.codegen.c_runtime import generated_header
from cosim.codegen.toolchain import CFLAGS, find_c_compiler
from cosim.core.errors import ExportError
from cosim.core.methods import METHODS, RK4, zero_order_hold


def oscillator(t: float, x: list) -> list:
    """A forced, damped oscillator: x'' + 0.4 x' + 4 x = sin(3 t)."""
    return [x[1], math.sin(3.0 * t) - 0.4 * x[1] - 4.0 * x[0]]


def integrate(dt: float, t_end: float = 2.0) -> list:
    x, t = [1.0, 0.0], 0.0
    for k in range(int(round(t_end / dt))):
        x = RK4.step(oscillator, k * dt, x, dt)
    return x


def test_rk4_is_fourth_order_on_a_linear_system_with_an_exact_solution():
    """x' = -x from 1 over 1 s: the error ratio of halved steps is 2^4 = 16 (within 10 %)."""
    errors = []
    for dt in (0.1, 0.05, 0.025):
        x = [1.0]
        for _ in range(int(round(1.0 / dt))):
            x = RK4.step(lambda t, s: [-s[0]], 0.0, x, dt)
        errors.append(abs(x[0] - math.exp(-1.0)))
    for coarse, fine in zip(errors, errors[1:]):
        assert coarse / fine == pytest.approx(16.0, rel=0.1)


def test_rk4_step_is_the_textbook_formula():
    """The definition, spelled out by hand for one step, gives the same bits."""
    t, x, dt = 0.3, [0.2, -0.1], 0.01
    half, sixth = 0.5 * dt, dt / 6.0
    k1 = oscillator(t, x)
    k2 = oscillator(t + half, [a + half * b for a, b in zip(x, k1)])
    k3 = oscillator(t + half, [a + half * b for a, b in zip(x, k2)])
    k4 = oscillator(t + dt, [a + dt * b for a, b in zip(x, k3)])
    by_hand = [a + sixth * (b + 2.0 * (c + d) + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)]
    assert RK4.step(oscillator, t, x, dt) == by_hand


def test_zero_order_hold_is_exact_for_a_first_order_lag():
    Ad, Bd = zero_order_hold([[-100.0]], [[100.0]], 1e-3)
    assert Ad[0, 0] == pytest.approx(math.exp(-0.1), rel=1e-15)
    assert Bd[0, 0] == pytest.approx(1.0 - math.exp(-0.1), rel=1e-14)


@pytest.mark.needs_cc
@pytest.mark.parametrize("name", sorted(METHODS))
def test_the_generated_c_stepper_gives_the_float_steps_bits(tmp_path, name):
    """cosim_<method> of cosim_generated.h against ExplicitMethod.step, 3 substeps x 50."""
    try:
        compiler = find_c_compiler()
    except ExportError:
        pytest.skip("no C compiler")
    (tmp_path / "cosim_generated.h").write_text(generated_header())
    (tmp_path / "harness.c").write_text(f"""
#include <math.h>
#include "cosim_generated.h"
static void f(void *context, double t, const double *x, const double *u, double *dx) {{
    (void)context; (void)u;
    dx[0] = x[1];
    dx[1] = sin(3.0 * t) - 0.4 * x[1] - 4.0 * x[0];
}}
__attribute__((visibility("default"))) void run(double *x, double h, int substeps, int n) {{
    double work[{(len(METHODS[name].stages) + 1) * 2}];
    for (int k = 0; k < n; k++) cosim_{name}(f, 0, k * h, h, substeps, 2, x, 0, work, 0);
}}
""")
    result = subprocess.run(compiler + list(CFLAGS) + ["-Wall", "-Werror", f"-I{tmp_path}",
                                                        str(tmp_path / "harness.c"), "-o",
                                                        str(tmp_path / "h.so"), "-lm"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    library = ctypes.CDLL(str(tmp_path / "h.so"))
    x = np.array([1.0, 0.0])
    library.run(x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), ctypes.c_double(0.03),
                ctypes.c_int(3), ctypes.c_int(50))
    expected, dt = [1.0, 0.0], 0.03 / 3
    for k in range(50):
        for j in range(3):
            expected = METHODS[name].step(oscillator, k * 0.03 + j * dt, expected, dt)
    assert x.tolist() == expected
