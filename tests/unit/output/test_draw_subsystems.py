"""cosim draw of a diagram with subsystems: each one box with its own ports and the wires
across its edge on them (none inside it), --expand PATH opens one (its inner subsystems
boxes again), --expand alone every one, an unknown PATH a one-line error."""
from __future__ import annotations

import pytest

import cosim
from cosim.output.collapse import collapsed
from tests.unit.loading.test_subsystem_aliases import NESTED
from tests.unit.output.test_drawing import svg_texts

SHARED = """
simulation: {t_end: 1.0, step: 0.01}
blocks:
  r: {type: constant, value: [1.0]}
  c:
    type: subsystem
    blocks:
      e: {type: sum, signs: "+-", size: 1}
      k: {type: gain, k: 2.0}
      also: {type: gain, k: 1.0}
    connections: [[e.y, k.u]]
    inputs: {r: [e.u1, also.u], y: e.u2}
    outputs: {u: k.y}
  p: {type: first_order, tau: 0.5}
connections: [[r.y, c.r], [p.y, c.y], [c.u, p.u]]
"""


def edges(diagram) -> set[str]:
    return {str(c) for c in diagram.connections}


def test_a_subsystem_is_one_box_with_its_ports():
    view = collapsed(cosim.diagram_from_text(SHARED))
    assert sorted(view.blocks) == ["c", "p", "r"]
    box = view.blocks["c"]
    assert [p.name for p in box.input_ports] == ["r", "y"]
    assert [p.name for p in box.output_ports] == ["u"]
    assert box.state_size == 0
    # r.y feeds two inner inputs through port r: one wire; e.y -> k.u is inside: none
    assert edges(view) == {"r.y -> c.r", "p.y -> c.y", "c.u -> p.u"}


def test_nested_subsystems_open_one_level_at_a_time():
    diagram = cosim.diagram_from_text(NESTED)
    assert list(diagram.subsystems) == ["outer", "outer.inner"]
    assert sorted(collapsed(diagram).blocks) == ["outer", "r"]
    one = collapsed(diagram, {"outer"})
    assert sorted(one.blocks) == ["outer.h", "outer.inner", "r"]
    assert edges(one) == {"r.y -> outer.inner.u", "outer.inner.y -> outer.h.u"}
    assert collapsed(diagram, True) is diagram
    assert sorted(collapsed(diagram, {"outer", "outer.inner"}).blocks) == sorted(diagram.blocks)


def test_cosim_draw_boxes_and_expands(cli, tmp_path):
    path = tmp_path / "shared.yaml"
    path.write_text(SHARED)
    svg = tmp_path / "a.svg"
    code, out, err = cli("draw", path, "-o", svg)
    assert code == 0, err
    assert "1 subsystem(s) drawn as one box" in out
    texts, ids = svg_texts(svg)
    assert "block-c" in ids and "block-c.e" not in ids and "subsystem" in texts
    code, out, err = cli("draw", path, "-o", svg, "--force", "--expand")
    assert code == 0, err
    texts, ids = svg_texts(svg)
    assert {"block-c.e", "block-c.k", "block-c.also"} <= ids and "block-c" not in ids
    code, out, err = cli("draw", path, "-o", svg, "--force", "--expand", "nope")
    assert code == 2 and "--expand nope: not a subsystem" in err
    assert len(err.strip().splitlines()) == 1
