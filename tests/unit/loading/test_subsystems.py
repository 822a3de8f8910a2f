"""Subsystems: a diagram in a file or inline, flattened before any engine sees it; results
named by the inner ports, the subsystem's ports as aliases, dotted parameter overrides,
nesting, and errors naming the path, file and line."""
from __future__ import annotations

import re
import textwrap

import control
import numpy as np
import pytest

import cosim

CONTROLLER = """
blocks:
  e: {type: sum, signs: "+-", size: 1}
  pi: {type: pid, kp: 1.0, ki: 2.0}
connections:
  - [e.y, pi.u]
"""

LOOP = """
simulation: {t_end: 3.0, step: 0.001}
blocks:
  r: {type: constant, value: [1.0]}
  ctrl1:
    type: subsystem
    diagram: controller.yaml
    inputs: {r: e.u1, y: e.u2}
    outputs: {u: pi.y}
    parameters: {pi.kp: 3.0}
  plant: {type: first_order, tau: 0.5}
connections:
  - [r.y, ctrl1.r]
  - [plant.y, ctrl1.y]
  - [ctrl1.u, plant.u]
record: [plant.y, ctrl1.u]
"""


def write(folder, name: str, text: str):
    path = folder / name
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return path


def closed_loop_reference(t, kp, ki):
    """python-control: the PI loop on 1/(0.5 s + 1), unit step."""
    s = control.TransferFunction.s
    loop = control.feedback((kp + ki / s) / (0.5 * s + 1), 1)
    return control.step_response(loop, T=t)[1]


def test_a_subsystem_from_a_file_runs_as_its_flat_diagram(tmp_path):
    write(tmp_path, "controller.yaml", CONTROLLER)
    diagram = cosim.load(write(tmp_path, "loop.yaml", LOOP))
    assert sorted(diagram.blocks) == ["ctrl1.e", "ctrl1.pi", "plant", "r"]
    assert diagram.blocks["ctrl1.pi"].p.kp == 3.0          # the override
    results = cosim.run(diagram)
    assert set(results.signals) == {"plant.y", "ctrl1.pi.y"}         # inner names
    reference = closed_loop_reference(results.time, 3.0, 2.0)
    assert np.max(np.abs(results["plant.y[0]"] - reference)) < 1e-8


def test_inline_nested_and_reused_subsystems(tmp_path):
    write(tmp_path, "controller.yaml", CONTROLLER)
    text = """
    simulation: {t_end: 2.0, step: 0.001}
    blocks:
      r: {type: constant, value: [1.0]}
      outer:
        type: subsystem
        blocks:
          inner: {type: subsystem, diagram: controller.yaml, inputs: {r: e.u1, y: e.u2},
                  outputs: {u: pi.y}}
          g: {type: gain, k: 1.0}
        connections: [[inner.u, g.u]]
        inputs: {r: inner.r, y: inner.y}
        outputs: {u: g.y}
        parameters: {inner.pi.ki: 4.0}
      again: {type: subsystem, diagram: controller.yaml, inputs: {r: e.u1, y: e.u2},
              outputs: {u: pi.y}, parameters: {pi.kp: 2.0}}
      p1: {type: first_order, tau: 0.5}
      p2: {type: first_order, tau: 0.5}
    connections:
      - [r.y, outer.r]
      - [p1.y, outer.y]
      - [outer.u, p1.u]
      - [r.y, again.r]
      - [p2.y, again.y]
      - [again.u, p2.u]
    plots: {both: {signals: [outer.u, again.u]}}
    """
    diagram = cosim.load(write(tmp_path, "nested.yaml", text), {"again.pi.ki": 1.0})
    assert diagram.blocks["outer.inner.pi"].p.ki == 4.0
    assert diagram.blocks["again.pi"].p.ki == 1.0               # --set into a subsystem
    assert diagram.plots["both"]["signals"] == ["outer.g.y", "again.pi.y"]
    results = cosim.run(diagram)
    assert np.max(np.abs(results["p1.y[0]"] - closed_loop_reference(results.time, 1.0, 4.0))) \
        < 1e-8
    assert np.max(np.abs(results["p2.y[0]"] - closed_loop_reference(results.time, 2.0, 1.0))) \
        < 1e-8


@pytest.mark.needs_cc
@pytest.mark.slow
def test_every_engine_and_export_see_the_flat_diagram(tmp_path):
    import fmpy
    write(tmp_path, "controller.yaml", CONTROLLER)
    path = write(tmp_path, "loop.yaml", LOOP.replace("step: 0.001}",
                                                     "step: 0.001, coupling: jacobi}"))
    runs = {e: cosim.run(cosim.load(path, {"simulation.engine": e}))
            for e in ("interpreted", "generated", "compiled")}
    for run in runs.values():
        assert np.max(np.abs(run["plant.y[0]"] - runs["interpreted"]["plant.y[0]"])) < 1e-13
    diagram = cosim.load(path)
    fmu = cosim.export_fmu(diagram, list(diagram.blocks), tmp_path / "loop.fmu",
                           fmi_version="2", interface="cs")
    c = fmpy.simulate_fmu(fmu.path, stop_time=3.0, output_interval=1e-3)
    assert np.max(np.abs(c["plant.y[0]"] - runs["interpreted"]["plant.y[0]"])) < 1e-11
    assert "ctrl1.pi.y[0]" in c.dtype.names


BAD = [
    ("parameters: {pi.kp: 3.0}", "parameters: {pi.kp: abc}",
     r"loop.yaml:9: block 'ctrl1.pi': parameter 'kp' must be a number, got 'abc'"),
    ("parameters: {pi.kp: 3.0}", "parameters: {px.kp: 3.0}",
     r"loop.yaml:9: subsystem 'ctrl1': parameters: 'px.kp': no block 'px' inside"),
    ("parameters: {pi.kp: 3.0}", "parameters: {kp: 3.0}",
     r"loop.yaml:9: subsystem 'ctrl1': parameters: 'kp' must be <block>.<parameter>"),
    ("outputs: {u: pi.y}", "outputs: {u: nope.y}",
     r"loop.yaml:8: subsystem 'ctrl1': outputs: u: 'nope.y' names no block inside"),
    ("  - [r.y, ctrl1.r]\n", "",
     r"loop.yaml:7: input ctrl1.r of subsystem 'ctrl1' is not connected"),
    ("diagram: controller.yaml", "diagram: missing.yaml",
     r"loop.yaml:6: subsystem 'ctrl1': diagram 'missing.yaml': .*no such file"),
    ("diagram: controller.yaml", "diagram: controller.yaml\n    blocks: {}",
     r"subsystem 'ctrl1': needs 'diagram' \(a YAML file\) or inline 'blocks'"),
    ("outputs: {u: pi.y}", "outputs: {u: pi.y}\n    colour: red",
     r"loop.yaml:9: .*'ctrl1'.*'colour'"),
]


@pytest.mark.parametrize("old, new, message", BAD)
def test_errors_name_the_path_the_file_and_the_line(tmp_path, cli, old, new, message):
    write(tmp_path, "controller.yaml", CONTROLLER)
    path = write(tmp_path, "loop.yaml", LOOP.replace(old, new))
    for command in ("validate", "run"):
        code, _, err = cli(command, path)
        assert code == 2 and len(err.strip().splitlines()) == 1, err
        assert re.search(message, err), err


@pytest.mark.parametrize("old, new, message", [
    ("  pi: {type: pid, kp: 1.0, ki: 2.0}", "  pi: {type: pid, kp: 1.0, ki: 2.0, kq: 1}",
     r"controller.yaml:3: block 'ctrl1.pi': parameter 'kq' is unknown"),
    ("  - [e.y, pi.u]", "  - [e.y, pi.v]",
     r"controller.yaml:5: connection ctrl1.e.y -> ctrl1.pi.v: block 'ctrl1.pi' has no "
     r"input 'v'"),
    ("  pi: {type: pid, kp: 1.0, ki: 2.0}", "  pi: {type: pidd}",
     r"controller.yaml:3: block 'ctrl1.pi': unknown block type 'pidd'"),
    ("  - [e.y, pi.u]", "  - [e.y, pi.u]\n  - [e.y, pi.u]",
     r"controller.yaml:6: input ctrl1.pi.u is connected twice"),
])
def test_errors_inside_the_inner_file_name_that_file(tmp_path, cli, old, new, message):
    write(tmp_path, "controller.yaml", CONTROLLER.replace(old, new))
    path = write(tmp_path, "loop.yaml", LOOP)
    code, _, err = cli("run", path)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert re.search(message, err), err


def test_a_file_that_includes_itself_is_an_error(tmp_path, cli):
    path = write(tmp_path, "self.yaml", "blocks:\n  s: {type: subsystem, diagram: self.yaml}\n")
    code, _, err = cli("validate", path)
    assert code == 2 and "self.yaml:2: subsystem 's': 'self.yaml' includes itself" in err
