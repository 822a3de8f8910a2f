"""The JSON schema of the diagram format: a valid draft 2020-12 schema, generated from the
block library and the settings (a new block type or setting is in it at once), every YAML
of diagrams/ valid against it, mutated ones rejected; and ``cosim validate``'s first pass
against it, one line naming the file, the line, the block and what was expected."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import jsonschema
import pytest

from cosim.core.block import Block, Param
from cosim.loading import library, schema
from cosim.loading.conformance import schema_errors
from cosim.loading.schema import diagram_schema
from cosim.loading.yamlsource import load_yaml

ROOT = Path(__file__).resolve().parents[3]
DIAGRAMS = sorted((ROOT / "diagrams").rglob("*.yaml"))


def test_cosim_schema_prints_a_valid_draft_2020_12_schema(cli, tmp_path):
    code, out, err = cli("schema")
    assert code == 0, err
    printed = json.loads(out)
    jsonschema.Draft202012Validator.check_schema(printed)
    assert printed == json.loads(json.dumps(diagram_schema()))
    assert cli("schema", "-o", tmp_path / "s.json")[0] == 0
    assert json.loads((tmp_path / "s.json").read_text()) == printed
    code, _, err = cli("schema", "-o", tmp_path / "no" / "s.json")
    assert code == 2 and "no folder" in err and len(err.strip().splitlines()) == 1


def test_block_parameters_carry_kind_unit_default_range_and_doc():
    defs = diagram_schema()["$defs"]
    m1 = defs["two_link_arm"]["properties"]["m1"]
    assert m1["type"] == "number" and m1["exclusiveMinimum"] == 0.0
    assert m1["default"] == 1.0 and m1["x-unit"] == "kg" and "unit: kg" in m1["description"]
    mode = defs["vsc"]["properties"]["mode"]
    assert mode["enum"] == ["none", "sgn", "sat"] and mode["default"] == "sat"
    assert defs["fmu"]["required"] == ["type", "path"]
    assert set(defs) - {"block"} == set(library.library_classes()) | {"fmu", "ssp", "subsystem"}
    options = defs["gain"]["properties"]
    assert options["sample_time"]["type"] == "number" and "sampled" in \
        options["sample_time"]["description"]
    assert options["extrapolation"]["enum"] == [0, 1, 2]


@pytest.mark.parametrize("path", DIAGRAMS, ids=lambda p: p.stem)
def test_every_diagram_is_valid(path):
    data, _ = load_yaml(path)
    assert [e.message for e in schema_errors(data)] == []


def figure2_data(figure2_yaml):
    data, _ = load_yaml(figure2_yaml)
    return data


@pytest.mark.parametrize("mutate", [
    lambda d: d["blocks"]["plant"].update(type="two_link_ram"),
    lambda d: d["blocks"]["plant"].update(m1=-1.0),
    lambda d: d["blocks"]["plant"].update(m1="heavy"),
    lambda d: d["blocks"]["vsc"].update(phi=[0.1, 0.0]),
    lambda d: d["blocks"]["vsc"].update(mode="smooth"),
    lambda d: d["blocks"]["vsc"].update(phy=[0.1, 0.1]),
    lambda d: d["blocks"]["actuator"].pop("cutoff") and d["blocks"]["actuator"].pop("gain")
    and d["blocks"]["trajectory"].pop("amplitudes"),
    lambda d: d["simulation"].update(stp=0.001),
    lambda d: d["simulation"].update(solver="euler"),
    lambda d: d["simulation"].update(substeps=1.5),
    lambda d: d.update(conections=[]),
    lambda d: d["metrics"]["rms_error"].update(op="median"),
    lambda d: d["plots"]["tracking"].update(colour="red"),
    lambda d: d["connections"].append(["a.y"]),
], ids=["type", "range", "kind", "vector-element", "choice", "unknown-parameter",
        "missing-parameter", "unknown-setting", "setting-choice", "setting-kind",
        "section", "metric-op", "plot-key", "connection"])
def test_mutated_figure2_is_rejected(figure2_yaml, mutate):
    data = figure2_data(figure2_yaml)
    mutate(data)
    assert schema_errors(data)


@pytest.mark.parametrize("old, new, fragment", [
    ("type: two_link_arm", "type: two_link_ram", "block 'plant': unknown block type "
                                                 "'two_link_ram' (known: adaptive_law"),
    ("m1: 1.0", "m1: heavy", "block 'plant': parameter 'm1' must be a number > 0, "
                             "got 'heavy'"),
    ("mode: sat", "mode: smooth", "block 'vsc': parameter 'mode' must be one of "
                                  "none, sgn, sat, got 'smooth'"),
    ("substeps: 1 ", "substeps: 1.5 ", "simulation: 'substeps' must be a whole number, got 1.5"),
    ("solver: cosim ", "solver: euler ", "simulation: 'solver' must be one of cosim, monolithic, got 'euler'"),
    ("op: rms}", "op: median}", "metrics: 'rms_error': op must be one of max_abs, rms"),
    ("    gain: 1.0\n", "    gain: 1.0\n    extrapolation: 3\n",
     "block 'actuator': 'extrapolation' must be one of 0, 1, 2 (the polynomial order), got 3"),
])
def test_validate_reports_the_schemas_error_on_one_line(cli, figure2_yaml, write_yaml,
                                                        old, new, fragment):
    text = figure2_yaml.read_text()
    assert old in text
    path = write_yaml(text.replace(old, new))
    last = new.strip().splitlines()[-1].strip()
    line = next(i for i, t in enumerate(path.read_text().splitlines(), 1) if last in t)
    code, out, err = cli("validate", path)
    assert code == 2 and out == ""
    assert err.strip().splitlines() == [err.strip()]
    assert f"{path}:{line}: {fragment}" in err, err


class Valve(Block):
    """A block type the library does not have (to show the schema follows the library)."""

    type_name = "valve_test"
    doc = "a test valve"
    params = (Param("opening", "float", default=0.5, minimum=0.0, maximum=1.0, unit="1"),)

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=["u"])

    def outputs(self, m, t, x, u):
        return [u[0] * self.p.opening]


@dataclass
class MoreSettings(schema.SimulationSettings):
    """The settings with one field more, as a future version may have."""

    sample_time: float = 0.0     # s, 0: continuous


def test_the_schema_follows_the_library_and_the_settings(monkeypatch):
    classes = dict(library.library_classes(), valve_test=Valve)
    monkeypatch.setattr(library, "library_classes", lambda: classes)
    monkeypatch.setattr(schema, "SimulationSettings", MoreSettings)
    generated = diagram_schema()
    opening = generated["$defs"]["valve_test"]["properties"]["opening"]
    assert (opening["minimum"], opening["maximum"]) == (0.0, 1.0)
    setting = generated["properties"]["simulation"]["properties"]["sample_time"]
    assert setting == {"type": "number", "default": 0.0, "description": "s, 0: continuous"}
    data = {"simulation": {"sample_time": 0.01},
            "blocks": {"v": {"type": "valve_test", "opening": 1.5}}}
    assert [list(e.absolute_path) for e in schema_errors(data, generated)] == [
        ["blocks", "v", "opening"]]


def test_a_setting_typed_by_a_dataclass_is_a_mapping_of_its_fields():
    control = diagram_schema()["properties"]["simulation"]["properties"]["step_control"]
    mapping, none = control["anyOf"]
    assert none == {"type": "null"} and mapping["required"] == ["tolerance"]
    assert set(mapping["properties"]) == {"tolerance", "min_step", "max_step"}
    data = {"simulation": {"step_control": {"tolerance": 1e-6, "tol": 1}},
            "blocks": {"c": {"type": "constant", "value": [1.0]}}}
    assert schema_errors(data)
    data["simulation"]["step_control"] = {"tolerance": 1e-6, "max_step": 1e-3}
    assert not schema_errors(data)
