"""cosim draw: every diagram of diagrams/ drawn as SVG (parsed: every block named, every
box an element) and PNG (the size the layout asks for), the layout's promises (no box
over another, left to right along the flow, feedback found), block styles by kind."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib.image
import pytest

import cosim
from cosim.output.drawing import STYLES, block_kind
from cosim.output.layout import feedback_connections, layout
from tests.system.test_fmu_swap_in import ensure_fmu

ROOT = Path(__file__).resolve().parents[3]
NATIVE = sorted(p for p in (ROOT / "diagrams").rglob("*.yaml") if "fmu" not in p.name)
SWAPPED = sorted((ROOT / "diagrams").glob("figure2-fmu-*.yaml"))


def svg_texts(path: Path) -> tuple[set[str], set[str]]:
    """The text strings and the element ids of an SVG file."""
    tree = ET.parse(path)
    texts = {"".join(e.itertext()).strip() for e in tree.iter() if e.tag.endswith("text")}
    ids = {e.get("id") for e in tree.iter() if e.get("id")}
    return texts, ids


def check_drawing(cli, diagram_path: Path, folder: Path) -> None:
    """Draw as SVG and PNG through the command; check both."""
    diagram = cosim.load(diagram_path)
    svg, png = folder / f"{diagram_path.stem}.svg", folder / f"{diagram_path.stem}.png"
    code, out, err = cli("draw", diagram_path, "-o", svg)
    assert code == 0, err
    assert f"{len(diagram.blocks)} blocks" in out
    texts, ids = svg_texts(svg)
    for name, block in diagram.blocks.items():
        assert name in texts, f"{name} not in the SVG of {diagram_path.name}"
        assert f"block-{name}" in ids
        for port in block.input_ports + block.output_ports:
            assert port.name in texts
    assert cli("draw", diagram_path, "-o", png)[0] == 0
    height, width, _ = matplotlib.image.imread(png).shape
    plan = layout(diagram)
    right = max(b.x + b.width for b in plan.boxes.values())
    assert width >= 150 * right, (width, right)      # 150 dpi, at least the boxes' extent
    assert 0.15 < height / width < 1.2


@pytest.mark.slow
@pytest.mark.parametrize("path", NATIVE, ids=lambda p: p.stem)
def test_every_native_diagram_draws(cli, path, tmp_path):
    check_drawing(cli, path, tmp_path)


@pytest.mark.slow
@pytest.mark.needs_cc
@pytest.mark.parametrize("path", SWAPPED, ids=lambda p: p.stem)
def test_every_fmu_swap_in_diagram_draws(cli, path, tmp_path, fmus_dir):
    group = path.stem.removeprefix("figure2-fmu-").replace("plant", "arm")
    ensure_fmu(fmus_dir, group)
    check_drawing(cli, path, tmp_path)
    diagram = cosim.load(path)
    kinds = {block_kind(b) for b in diagram.blocks.values()}
    assert "fmu" in kinds


def test_figure2_draws_as_svg_with_its_title(cli, figure2_yaml, tmp_path):
    check_drawing(cli, figure2_yaml, tmp_path)
    texts, _ = svg_texts(tmp_path / "figure2.svg")
    assert cosim.load(figure2_yaml).title in texts
    assert {"plant.q", "plant.qdot", "estimator.p_hat"} <= texts     # feedback lanes named


def test_figure2_layout_flows_left_to_right_with_feedback_back(figure2_yaml):
    diagram = cosim.load(figure2_yaml)
    back = feedback_connections(diagram)
    names = {str(diagram.connections[i]) for i in back}
    assert names == {"plant.q -> reference.q", "plant.qdot -> reference.qdot",
                     "plant.q -> adaptive_law.q", "plant.qdot -> adaptive_law.qdot",
                     "estimator.p_hat -> adaptive_law.p_hat"}
    plan = layout(diagram)
    for i, c in enumerate(diagram.connections):
        source, target = plan.boxes[c.source.block], plan.boxes[c.target.block]
        assert (source.layer < target.layer) == (i not in back), str(c)
    assert plan.boxes["disturbance"].layer == plan.boxes["plant"].layer - 1   # beside it
    boxes = list(plan.boxes.values())
    for a in boxes:
        for b in boxes:
            if a is not b:
                apart = (a.x + a.width <= b.x or b.x + b.width <= a.x or
                         a.y + a.height <= b.y or b.y + b.height <= a.y)
                assert apart, f"{a.name} overlaps {b.name}"


SAMPLED = """
simulation: {t_end: 0.1, step: 0.01}
blocks:
  setpoint: {type: constant, value: [1.0]}
  controller: {type: gain, k: [2.0], sample_time: 0.02}
  lag: {type: transfer_function, cutoff: 10.0}
connections:
  - [setpoint.y, controller.u]
  - [controller.y, lag.u]
"""


def test_block_style_is_picked_by_its_properties(figure2_yaml, write_yaml, tmp_path, cli):
    diagram = cosim.load(figure2_yaml)
    kinds = {name: block_kind(b) for name, b in diagram.blocks.items()}
    assert kinds["plant"] == kinds["estimator"] == "stateful"
    assert kinds["trajectory"] == "source" and kinds["torque"] == "fed-through"
    sampled = cosim.load(write_yaml(SAMPLED))
    assert block_kind(sampled.blocks["controller"], sampled.options_of("controller")) \
        == "sampled"
    assert cli("draw", sampled.file, "-o", tmp_path / "sampled.svg")[0] == 0
    texts, _ = svg_texts(tmp_path / "sampled.svg")
    assert "gain, Ts = 0.02 s" in texts and STYLES["sampled"].legend in texts
    assert len({STYLES[k].face for k in STYLES}) == len(STYLES)      # each kind its colour


def test_a_diagram_shows_itself_in_a_notebook(figure2_yaml):
    html = cosim.load(figure2_yaml)._repr_html_()
    assert html.startswith("<svg") and "block-plant" in html
    ET.fromstring(html)
    assert cosim.Diagram()._repr_html_() is None          # built in code: no drawer
    assert repr(cosim.load(figure2_yaml)) == (
        f"<Diagram 'Figure 2: combination law, phi = 0.1, with actuator' from {figure2_yaml}: "
        f"10 blocks, 20 connections>")


@pytest.mark.parametrize("output, problem", [("figure2.gif", "suffix"),
                                             ("nowhere/figure2.svg", "no folder")])
def test_a_bad_output_is_one_line_exit_2(cli, figure2_yaml, tmp_path, output, problem):
    code, _, err = cli("draw", figure2_yaml, "-o", tmp_path / output)
    assert code == 2 and problem in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / output).exists()


def test_the_readmes_drawing_names_every_block_of_figure2(repo_root, figure2_yaml):
    texts, ids = svg_texts(repo_root / "docs" / "figure2.svg")
    for name in cosim.load(figure2_yaml).blocks:
        assert name in texts and f"block-{name}" in ids
    assert "![figure2.yaml drawn by cosim draw](docs/figure2.svg)" in \
        (repo_root / "README.md").read_text()
