"""The general library's blocks in C: the generated model of one block of each type (and
mode) compiled and called directly, against the Python equations; and a diagram of them
exported as an FMU and run by fmpy, against the master."""
from __future__ import annotations

import ctypes
import subprocess

import numpy as np
import pytest

import blocks
import cosim
from cosim.codegen.c_emitter import model_header, model_source
from cosim.codegen.c_runtime import runtime_sources
from cosim.codegen.group_model import group_model
from cosim.codegen.toolchain import CFLAGS, find_c_compiler
from cosim.core.diagram import Diagram
from cosim.core.errors import ExportError
from cosim.core.mathops import FLOAT_MATH
from tests.unit.codegen.test_c_emitter import HARNESS, _pointer, _random_point

H, SUBSTEPS = 0.01, 2


def under_test() -> list:
    """One block of each new library type (and mode); inputs kept inside every domain by
    the test's choice of points (function blocks of restricted domain get |u| + 0.5)."""
    functions = [blocks.Function(f"f_{name}", function=name, size=2)
                 for name in blocks.functions.FUNCTIONS]
    return functions + [
        blocks.Ramp("ramp", slope=[2.0, -1.0], start_time=0.3),
        blocks.Sine("sine", amplitude=2.0, frequency=3.0, phase=0.1, bias=[1.0, 0.0]),
        blocks.Chirp("chirp", f0=0.5, f1=3.0, t1=2.0),
        blocks.Clock("clock"),
        blocks.Gain("matrix_gain", K=[[1.0, 2.0], [-0.5, 0.25], [3.0, 0.0]]),
        blocks.Product("product", ops="*/*", size=2),
        blocks.MinMax("min_elements", size=3),
        blocks.MinMax("max_inputs", mode="max", inputs=3, size=2),
        blocks.Selector("selector", indices=[2, 0], size=3),
        blocks.Expression("expression", expression="k*u1*sin(u2) - t + u1**2",
                          inputs=["u1", "u2"], parameters={"k": 2.0}, size=2),
        blocks.LookupTable("table_clip", breakpoints=[-1.0, 0.0, 0.5, 2.0],
                           values=[1.0, 0.0, 2.0, -1.0], size=2),
        blocks.LookupTable("table_linear", breakpoints=[-1.0, 0.0, 0.5, 2.0],
                           values=[1.0, 0.0, 2.0, -1.0], extrapolation="linear"),
        blocks.LookupTable2D("table_2d", row_breakpoints=[0.0, 1.0, 3.0],
                             column_breakpoints=[-1.0, 0.0, 2.0],
                             table=[[0.0, 1.0, 2.0], [1.0, 2.0, 4.0], [-2.0, 0.0, 1.0]]),
        blocks.FirstOrder("first_order", k=2.0, tau=0.5, y0=0.3, size=2),
        blocks.SecondOrder("second_order", wn=5.0, zeta=0.2, y0=0.1),
        blocks.Derivative("derivative", tau=0.05),
        blocks.ZeroPoleGain("zpk", zeros=[-1.0], poles=["-2+3j", "-2-3j"], gain=13.0),
        blocks.Pid("pid", kp=2.0, ki=1.5, kd=0.1, n=50.0, x0=0.2),
    ]


DOMAIN = {"f_sqrt", "f_log", "f_log10", "f_asin", "f_acos", "f_reciprocal", "product"}


def library_diagram() -> tuple[Diagram, list[str]]:
    tested = under_test()
    diagram = Diagram().add(*tested)
    for block in tested:
        for port in block.input_ports:
            feed = blocks.Constant(f"feed_{block.name}_{port.name}", value=[0.0] * port.size)
            diagram.add(feed).connect(f"{feed.name}.y", f"{block.name}.{port.name}")
    return diagram, [b.name for b in tested]


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    try:
        find_c_compiler()
    except ExportError:
        pytest.skip("no C compiler")
    diagram, names = library_diagram()
    wiring = diagram.check()
    model = group_model(wiring, [wiring.names.index(n) for n in names], H, SUBSTEPS)
    folder = tmp_path_factory.mktemp("library_c")
    (folder / "model.h").write_text(model_header(model, "test", "{test}"))
    (folder / "model.c").write_text(model_source(model))
    (folder / "harness.c").write_text(HARNESS)
    for name, text in runtime_sources().items():
        (folder / name).write_text(text)
    result = subprocess.run(find_c_compiler() + list(CFLAGS) + [
        "-Wall", "-Werror", f"-I{folder}", str(folder / "model.c"),
        str(folder / "cosim_runtime.c"), str(folder / "harness.c"), "-o",
        str(folder / "model.so"), "-lm"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return wiring, model, ctypes.CDLL(str(folder / "model.so"))


def _in_domain(u, model):
    """Inputs of the blocks with a restricted domain moved into it: |u| + 0.5, and for
    asin/acos the fraction |u| / (|u| + 1)."""
    u = u.copy()
    for k, slot in enumerate(model.inputs):
        if slot.block in DOMAIN:
            u[k] = abs(u[k]) + 0.5
        if slot.block in ("f_asin", "f_acos"):
            u[k] = abs(u[k]) / (abs(u[k]) + 1.0)
    return u


@pytest.mark.needs_cc
def test_outputs_and_derivatives_equal_the_python_equations(compiled):
    wiring, model, lib = compiled
    rng = np.random.default_rng(5)
    p = np.array([s.value for s in model.params] or [0.0])
    for t in (0.0, 0.37, 2.5):
        u, x, views = _random_point(model, wiring, rng)
        u = _in_domain(u, model)
        for name in model.names:                      # the views again, from the new u
            block = views[name][0]
            views[name] = (block, views[name][1], [
                [u[k] for k, s in enumerate(model.inputs) if s.block == name
                 and s.port == port.name] for port in block.input_ports])
        y = np.zeros(len(model.outputs))
        dx = np.zeros(max(1, len(model.states)))
        lib.h_outputs(_pointer(p), ctypes.c_double(t), _pointer(x), _pointer(u), _pointer(y))
        lib.h_derivatives(_pointer(p), ctypes.c_double(t), _pointer(x), _pointer(u),
                          _pointer(dx))
        expected_y = [v for name in model.names
                      for port in views[name][0].outputs(FLOAT_MATH, t, views[name][1],
                                                         views[name][2]) for v in port]
        expected_dx = [v for name in model.names
                       for v in views[name][0].derivatives(FLOAT_MATH, t, views[name][1],
                                                           views[name][2])]
        np.testing.assert_allclose(y, expected_y, rtol=1e-15, atol=1e-15)
        np.testing.assert_allclose(dx[:len(model.states)], expected_dx, rtol=1e-15,
                                   atol=1e-15)


LOOP = """
simulation: {t_end: 2.0, step: 0.001}
blocks:
  chirp: {type: chirp, f0: 0.2, f1: 2.0, t1: 2.0}
  clock: {type: clock}
  sine: {type: sine, amplitude: 0.5, frequency: 3.0}
  e: {type: expression, expression: "u1 - 0.5*u2 + tanh(u2)", inputs: [u1, u2]}
  pid: {type: pid, kp: 2.0, ki: 1.0, kd: 0.05, n: 50.0}
  table: {type: lookup_table, breakpoints: [-1.0, 0.0, 1.0], values: [-2.0, 0.0, 1.0]}
  lag: {type: first_order, k: 1.0, tau: 0.05}
  plant: {type: zero_pole_gain, poles: ["-1+4j", "-1-4j"], gain: 17.0}
  d: {type: derivative, tau: 0.05}
  p: {type: product, ops: "**"}
  f: {type: function, function: cos}
  mm: {type: min_max, mode: max, inputs: 2}
connections:
  - [chirp.y, e.u1]
  - [plant.y, e.u2]
  - [e.y, pid.u]
  - [pid.y, table.u]
  - [table.y, lag.u]
  - [lag.y, plant.u]
  - [plant.y, d.u]
  - [clock.y, f.u]
  - [f.y, p.u1]
  - [sine.y, p.u2]
  - [p.y, mm.u1]
  - [d.y, mm.u2]
"""


@pytest.mark.needs_cc
@pytest.mark.slow
def test_the_engines_agree_on_a_loop_of_library_blocks():
    runs = {engine: cosim.run(cosim.diagram_from_text(
        LOOP, overrides={"simulation.engine": engine}))
        for engine in ("interpreted", "generated", "compiled")}
    assert {r.summary["engine"] for r in runs.values()} == {"interpreted", "generated",
                                                            "compiled"}
    for name in ("plant.y[0]", "pid.y[0]", "mm.y[0]", "e.y[0]"):
        reference = runs["interpreted"][name]
        assert np.max(np.abs(reference)) > 0.01, name
        for engine in ("generated", "compiled"):
            assert np.max(np.abs(runs[engine][name] - reference)) < 1e-12, (engine, name)


@pytest.mark.needs_cc
@pytest.mark.slow
def test_an_exported_fmu_of_library_blocks_gives_the_masters_numbers(tmp_path):
    import fmpy
    # an exported group is Jacobi-coupled inside (docs/fmu-export.md): the master likewise
    diagram = cosim.diagram_from_text("""
simulation: {t_end: 2.0, step: 0.001, coupling: jacobi}
blocks:
  chirp: {type: chirp, f0: 0.2, f1: 2.0, t1: 2.0}
  ramp: {type: ramp, slope: 1.0, start_time: 0.5}
  e: {type: expression, expression: "u1 - 0.5*u2 + tanh(u2)", inputs: [u1, u2]}
  pid: {type: pid, kp: 2.0, ki: 1.0, kd: 0.05, n: 50.0}
  plant: {type: second_order, wn: 4.0, zeta: 0.3}
  table: {type: lookup_table, breakpoints: [-1.0, 0.0, 1.0], values: [-2.0, 0.0, 1.0]}
  K: {type: gain, K: [[1.0], [-1.0]]}
connections:
  - [chirp.y, e.u1]
  - [plant.y, e.u2]
  - [e.y, pid.u]
  - [pid.y, table.u]
  - [table.y, plant.u]
  - [ramp.y, K.u]
""")
    master = cosim.run(diagram)
    fmu = cosim.export_fmu(diagram, list(diagram.blocks), tmp_path / "library.fmu",
                           fmi_version="2", interface="cs")
    c = fmpy.simulate_fmu(fmu.path, stop_time=2.0, output_interval=1e-3,
                          fmi_type="CoSimulation")
    for name in ("plant.y[0]", "pid.y[0]", "table.y[0]", "K.y[1]", "e.y[0]"):
        assert np.max(np.abs(c[name] - master[name])) < 1e-11, name
