"""C code generation: literals, common sub-expressions, and the generated model of every
library block compiled and called directly, against the Python equations and the master's
own steppers (RK4 with substeps, exact ZOH)."""
from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest

import blocks as library
from cosim.codegen.c_emitter import c_literal, emit_assignments, model_header, model_source
from cosim.codegen.c_runtime import runtime_sources
from cosim.codegen.group_model import group_model
from cosim.codegen.symbolic import SYMBOLIC_MATH, symbol
from cosim.codegen.toolchain import CFLAGS, find_c_compiler
from cosim.core.diagram import Diagram
from cosim.core.errors import ExportError
from cosim.core.mathops import FLOAT_MATH
from cosim.solvers.steppers import make_stepper

H, SUBSTEPS = 0.01, 3

HARNESS = r"""
#include "model.h"
#define API __attribute__((visibility("default")))
API void h_outputs(const double *p, double t, const double *x, const double *u, double *y) {
    model_outputs(p, t, x, u, y); }
API void h_derivatives(const double *p, double t, const double *x, const double *u,
                       double *dx) { model_derivatives(p, t, x, u, dx); }
API void h_step(const double *p, double t, double h, double *x, const double *u) {
    double zoh[MODEL_ARRAY(MODEL_NZOH)];
    model_zoh(h, zoh);
    model_step(p, t, h, x, u, zoh); }
API void h_step_default(const double *p, double t, double *x, const double *u) {
    double zoh[MODEL_ARRAY(MODEL_NZOH)];
    model_zoh_default(zoh);
    model_step(p, t, MODEL_STEP, x, u, zoh); }
API void h_initial_state(const double *p, double *x) { model_initial_state(p, x); }
"""


def test_c_literals_read_back_exactly():
    for value in (0.0, 1.0, -2.5, 1e-300, 2.0 / 3.0, -1e22, 123456789.123456789):
        text = c_literal(value)
        assert float(text.strip("()")) == value
        assert text.startswith("(") == (value < 0)
    assert c_literal(math.inf) == "INFINITY" and c_literal(math.nan) == "NAN"


def test_common_sub_expressions_are_computed_once():
    x = symbol("x", 0)
    s = SYMBOLIC_MATH.sin(x)
    lines = emit_assignments([s * 2.0 + SYMBOLIC_MATH.sin(x), s], ["y[0]", "y[1]"])
    assert sum("sin(" in line for line in lines) == 1
    assert lines[-1].strip().startswith("y[1] = v")


def _library_diagram() -> tuple[Diagram, list[str]]:
    """One block of each library kind (and mode), every input fed by a constant."""
    under_test = [
        library.Gain("gain", k=[2.0, -3.0]),
        library.Sum("sum", signs="+-", size=2),
        library.Mux("mux", sizes=[1, 2]),
        library.Demux("demux", sizes=[2, 1]),
        library.TransferFunction("tf", numerator=[1.0, 3.0], denominator=[1.0, 2.0, 5.0],
                                 size=2),
        library.TransferFunction("lowpass", cutoff=100.0, size=2),
        library.StateSpace("ss", A=[[0.0, 1.0], [-4.0, -0.4]], B=[[0.0], [1.0]],
                           C=[[1.0, 0.0]], D=[[0.5]], x0=[0.1, -0.2]),
        library.TwoLinkArm("arm", m1=1.3, q0=[0.2, -0.1], qdot0=[0.5, 0.0]),
        library.ReferenceGenerator("reference"),
        library.AdaptiveLaw("law", length=1.2),
        library.SwitchingTerm("vsc_sat", mode="sat"),
        library.SwitchingTerm("vsc_sgn", mode="sgn"),
        library.SwitchingTerm("vsc_none", mode="none"),
        library.GradientEstimator("est_switching", sigma="switching"),
        library.GradientEstimator("est_off", sigma="off"),
        library.GradientEstimator("est_fixed", sigma="fixed"),
        library.SinusoidTrajectory("trajectory", amplitudes=[[1.0, 0.1], [0.1, 0.1]],
                                   frequencies=[[1.0, 3.0], [2.0, 4.0]], phases=[[0.1, 0.0],
                                                                                  [0.0, 0.3]]),
        library.Disturbance("decaying", form="decaying"),
        library.Disturbance("sine", form="sine", frequency=2.0),
        library.Disturbance("step", form="step", start=0.5),
        library.Constant("constant", value=[1.5, -0.5]),
    ]
    diagram = Diagram().add(*under_test)
    for block in under_test:
        for port in block.input_ports:
            feed = library.Constant(f"feed_{block.name}_{port.name}", value=[0.0] * port.size)
            diagram.add(feed).connect(f"{feed.name}.y", f"{block.name}.{port.name}")
    return diagram, [b.name for b in under_test]


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """The group of all blocks under test, compiled with a harness that exports it."""
    try:
        find_c_compiler()
    except ExportError:
        pytest.skip("no C compiler")
    diagram, names = _library_diagram()
    wiring = diagram.check()
    model = group_model(wiring, [wiring.names.index(n) for n in names], H, SUBSTEPS)
    folder = tmp_path_factory.mktemp("codegen")
    (folder / "model.h").write_text(model_header(model, "test", "{test}"))
    (folder / "model.c").write_text(model_source(model))
    (folder / "harness.c").write_text(HARNESS)
    for name, text in runtime_sources().items():
        (folder / name).write_text(text)
    import subprocess
    result = subprocess.run(find_c_compiler() + list(CFLAGS) + [
        "-Wall", "-Werror", f"-I{folder}", str(folder / "model.c"),
        str(folder / "cosim_runtime.c"), str(folder / "harness.c"), "-o",
        str(folder / "model.so"), "-lm"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return diagram, wiring, model, ctypes.CDLL(str(folder / "model.so"))


def _pointer(a: np.ndarray):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def _random_point(model, wiring, rng):
    """Random inputs and states, and each block's view of them (x, u per port)."""
    u = rng.normal(size=max(1, len(model.inputs)))
    x = rng.uniform(-1.5, 1.5, size=max(1, len(model.states)))
    views = {}
    for name in model.names:
        block = wiring.blocks[wiring.names.index(name)]
        xb = [x[k] for k, s in enumerate(model.states) if s.block == name]
        ub = [[u[k] for k, s in enumerate(model.inputs) if s.block == name and s.port == port.name]
              for port in block.input_ports]
        views[name] = (block, xb, ub)
    return u, x, views


@pytest.mark.needs_cc
def test_outputs_and_derivatives_equal_the_python_equations(compiled):
    diagram, wiring, model, lib = compiled
    rng = np.random.default_rng(7)
    p = np.array([s.value for s in model.params] or [0.0])
    for t in (0.0, 0.37, 2.5):
        u, x, views = _random_point(model, wiring, rng)
        y = np.zeros(len(model.outputs))
        dx = np.zeros(max(1, len(model.states)))
        lib.h_outputs(_pointer(p), ctypes.c_double(t), _pointer(x), _pointer(u), _pointer(y))
        lib.h_derivatives(_pointer(p), ctypes.c_double(t), _pointer(x), _pointer(u),
                          _pointer(dx))
        expected_y = []
        for name in model.names:
            block, xb, ub = views[name]
            expected_y += [v for port in block.outputs(FLOAT_MATH, t, xb, ub) for v in port]
        expected_dx = [v for name in model.names
                       for v in views[name][0].derivatives(FLOAT_MATH, t, views[name][1],
                                                           views[name][2])]
        np.testing.assert_allclose(y, expected_y, rtol=1e-15, atol=1e-15)
        np.testing.assert_allclose(dx[:len(model.states)], expected_dx, rtol=1e-15, atol=1e-15)


@pytest.mark.needs_cc
def test_one_step_equals_the_masters_steppers(compiled):
    diagram, wiring, model, lib = compiled
    rng = np.random.default_rng(11)
    p = np.array([s.value for s in model.params] or [0.0])
    u, x, views = _random_point(model, wiring, rng)
    expected = []
    for name in model.names:
        block, xb, ub = views[name]
        if block.state_size:
            expected += make_stepper(block, H, SUBSTEPS)(0.2, xb, ub)
    for function, args in ((lib.h_step_default, ()), (lib.h_step, (ctypes.c_double(H),))):
        x_next = x.copy()
        if args:
            lib.h_step(_pointer(p), ctypes.c_double(0.2), *args, _pointer(x_next), _pointer(u))
        else:
            lib.h_step_default(_pointer(p), ctypes.c_double(0.2), _pointer(x_next), _pointer(u))
        # default: the master's own ZOH matrices; recomputed: the C matrix exponential
        np.testing.assert_allclose(x_next[:len(model.states)], expected,
                                   rtol=1e-15 if not args else 1e-13, atol=1e-15)


@pytest.mark.needs_cc
def test_parameters_are_live_and_initial_states_come_from_them(compiled):
    diagram, wiring, model, lib = compiled
    names = [s.name for s in model.params]
    p = np.array([s.value for s in model.params])
    assert "gain.k[1]" in names and "arm.q0[0]" in names and "ss.x0[1]" in names
    p[names.index("gain.k[1]")] = 10.0
    p[names.index("arm.q0[0]")] = 0.75
    u, x, _ = _random_point(model, wiring, np.random.default_rng(3))
    y = np.zeros(len(model.outputs))
    lib.h_outputs(_pointer(p), ctypes.c_double(0.0), _pointer(x), _pointer(u), _pointer(y))
    column = [s.name for s in model.outputs].index("gain.y[1]")
    source = [s.name for s in model.inputs].index("gain.u[1]")
    assert y[column] == 10.0 * u[source]
    x0 = np.zeros(len(model.states))
    lib.h_initial_state(_pointer(p), _pointer(x0))
    states = [s.name for s in model.states]
    assert x0[states.index("arm.state[0]")] == 0.75
    assert x0[states.index("ss.state[1]")] == -0.2
    assert x0[states.index("est_off.state[1]")] == 1.2


@pytest.mark.needs_cc
def test_structural_parameters_are_not_exposed(compiled):
    _, _, model, _ = compiled
    names = {s.name for s in model.params}
    assert not any(n.startswith(("tf.", "lowpass.", "vsc_sat.mode", "mux.")) for n in names)
    assert "vsc_sat.phi[0]" in names and "vsc_none.d0[0]" not in names   # unused by mode none
