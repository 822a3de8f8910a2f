"""docs/blocks.md runs: its ```python blocks, its math table, its YAML, its example's export.

The ```python blocks are executed in order in one namespace, as a reader would paste them;
their own assertions check the example block ``second_order`` against its analytic solution
(tolerances stated and explained on the page). Then the example block is traced, its
declared feedthrough compared with what its equations read, the page's math table compared
with ``cosim.core.mathops.MATH_FUNCTIONS``, the page's YAML diagram validated and run with
the block registered for the test only, and (with a C compiler) the block exported as FMI 2
and FMI 3 FMUs that fmpy's validator accepts.
"""
from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

import blocks
import cosim
from cosim.cli.main import main
from cosim.codegen.contract import feedthrough_mismatches
from cosim.codegen.symbolic import trace_block
from cosim.core.mathops import MATH_BY_NAME

DOC = Path(__file__).resolve().parents[2] / "docs" / "blocks.md"
HAS_CC = shutil.which("cc") is not None


def fenced(language: str) -> list[str]:
    """The bodies of the ```<language> blocks of the page, in order."""
    return re.findall(rf"^```{language}\n(.*?)^```$", DOC.read_text(encoding="utf-8"),
                      flags=re.MULTILINE | re.DOTALL)


@pytest.fixture(scope="module")
def namespace() -> dict:
    """What the page's Python blocks define, after running all of them (their asserts too)."""
    sources = fenced("python")
    assert len(sources) >= 5, "docs/blocks.md lost its python blocks"
    ns: dict = {"__name__": "docs_blocks"}
    for number, source in enumerate(sources, 1):
        code = compile(source, f"{DOC}:python block {number}", "exec")
        exec(code, ns)
    return ns


def test_the_python_blocks_run(namespace):
    for name in ("SecondOrder", "step_diagram", "analytic_step", "LinearSecondOrder",
                 "DeadZone"):
        assert name in namespace, name


def test_the_example_traces_and_declares_its_feedthrough(namespace):
    block = namespace["SecondOrder"]("plant", wn=5.0, zeta=0.2)
    traced = trace_block(block)
    assert [len(port) for port in traced.outputs] == [1, 1, 1]
    assert len(traced.derivatives) == 2
    assert feedthrough_mismatches(traced) == []
    assert block.feedthrough == {"y": (), "y_dot": (), "y_ddot": ("u",)}
    assert sorted(traced.parameters) == ["k", "wn", "y0", "y_dot0", "zeta"]
    linear = namespace["LinearSecondOrder"]("plant", wn=5.0, zeta=0.2)
    assert feedthrough_mismatches(trace_block(linear)) == []
    assert trace_block(linear).parameters.keys() == {"y0", "y_dot0"}


def test_the_math_table_is_the_math_namespace():
    text = DOC.read_text(encoding="utf-8")
    listed = re.findall(r"^\| `m\.(\w+)\((.*?)\)` \|", text, flags=re.MULTILINE)
    assert [name for name, _ in listed] == list(MATH_BY_NAME)
    for name, arguments in listed:
        assert len(arguments.split(",")) == MATH_BY_NAME[name].arity, name


@pytest.fixture
def registered(namespace, monkeypatch):
    """``second_order`` in the block library, for this test only."""
    monkeypatch.setitem(blocks.LIBRARY, "second_order", namespace["SecondOrder"])
    return namespace


def test_the_yaml_validates_and_runs(registered, tmp_path, capsys):
    (yaml_text,) = fenced("yaml")
    path = tmp_path / "step.yaml"
    path.write_text(yaml_text)
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr().out
    expected = fenced("text")[-1].replace("step.yaml", str(path))
    assert out == expected, out
    results = cosim.run(cosim.load(path))
    y, _ = registered["analytic_step"](results.time, wn=5.0, zeta=0.2)
    assert np.max(np.abs(results["plant.y[0]"] - y)) < 1e-9
    plant = cosim.load(path).blocks["plant"]
    assert [p.unit for p in plant.output_ports] == ["m", "m/s", "m/s2"]


@pytest.mark.skipif(not HAS_CC, reason="no C compiler (cc)")
@pytest.mark.parametrize("fmi_version", ["2", "3"])
def test_the_example_exports_to_a_valid_fmu(namespace, tmp_path, fmi_version):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    from cosim.fmi.exporter.package import export_fmu

    diagram = namespace["step_diagram"](namespace["SecondOrder"]("plant", wn=5.0, zeta=0.2))
    fmu = export_fmu(diagram, ["plant"], tmp_path / f"plant{fmi_version}.fmu",
                     fmi_version=fmi_version, interface="both")
    assert validate_fmu(str(fmu.path)) == []
    variables = {v.name: v for v in read_model_description(fmu.path).modelVariables}
    assert variables["plant.u[0]"].causality == "input"
    assert {variables[n].causality for n in ("plant.y[0]", "plant.y_dot[0]",
                                             "plant.y_ddot[0]")} == {"output"}
    assert variables["plant.wn"].variability == "tunable"
    assert variables["plant.y0"].variability == "fixed"


@pytest.mark.skipif(not HAS_CC, reason="no C compiler (cc)")
def test_the_export_command_of_the_page(registered, tmp_path):
    from fmpy.validation import validate_fmu

    (yaml_text,) = fenced("yaml")
    path = tmp_path / "step.yaml"
    path.write_text(yaml_text)
    out = tmp_path / "plant3.fmu"
    assert main(["export-fmu", str(path), "--block", "plant", "-o", str(out), "--fmi", "3",
                 "--interface", "cs"]) == 0
    assert validate_fmu(str(out)) == []
