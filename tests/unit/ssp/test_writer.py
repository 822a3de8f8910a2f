"""cosim export-ssp: the SSD and .ssv files against the SSP 1.0 schema, the default
components, the connections, units and experiment written, errors before any compiling,
and fmpy's own SSP reader and simulator on what we write.

One export of the small chain diagram per module (`chain_ssp`, compiling two FMUs).
"""
from __future__ import annotations

import zipfile

import numpy as np
import pytest
from lxml import etree

import cosim
from cosim.core.errors import ExportError
from cosim.loading.loader import diagram_from_text, load_diagram
from cosim.ssp.archive import NS
from cosim.ssp.writer import default_components, parse_groups
from tests.ssp_helpers import CHAIN_YAML, ssp_member, ssp_schema

pytestmark = pytest.mark.needs_cc


@pytest.fixture(scope="module")
def chain_yaml(tmp_path_factory):
    path = tmp_path_factory.mktemp("chain") / "chain.yaml"
    path.write_text(CHAIN_YAML)
    return path


@pytest.fixture(scope="module")
def chain_ssp(chain_yaml):
    from cosim.cli.main import main
    out = chain_yaml.with_suffix(".ssp")
    assert main(["export-ssp", str(chain_yaml), "-o", str(out), "-q"]) == 0
    return out


def ssd_root(path):
    return etree.fromstring(ssp_member(path, "SystemStructure.ssd"))


def test_every_member_is_valid_against_the_ssp_schema(chain_ssp):
    with zipfile.ZipFile(chain_ssp) as archive:
        names = archive.namelist()
    assert names[0] == "SystemStructure.ssd"
    assert set(names) == {"SystemStructure.ssd", "resources/source.fmu", "resources/source.ssv",
                          "resources/lag.fmu", "resources/lag.ssv"}
    ssp_schema().validate(ssp_member(chain_ssp, "SystemStructure.ssd").decode())
    values = ssp_schema("SystemStructureParameterValues.xsd")
    for name in ("resources/source.ssv", "resources/lag.ssv"):
        values.validate(ssp_member(chain_ssp, name).decode())


def test_a_broken_ssd_is_rejected_by_the_schema(chain_ssp):
    """The validation can fail: a connector without its required kind, and elements out of
    the schema's order, are both errors."""
    import xmlschema
    schema = ssp_schema()
    root = ssd_root(chain_ssp)
    connector = root.find(f".//{{{NS['ssd']}}}Connector")
    del connector.attrib["kind"]
    with pytest.raises(xmlschema.XMLSchemaValidationError, match="kind"):
        schema.validate(etree.tostring(root).decode())
    root = ssd_root(chain_ssp)
    experiment = root.find(f"{{{NS['ssd']}}}DefaultExperiment")
    root.remove(experiment)
    root.insert(0, experiment)              # before ssd:System
    with pytest.raises(xmlschema.XMLSchemaValidationError):
        schema.validate(etree.tostring(root).decode())


def test_components_connections_parameters_units_and_experiment(chain_ssp):
    root = ssd_root(chain_ssp)
    ssd, ssc = NS["ssd"], NS["ssc"]
    components = {c.get("name"): c for c in root.iter(f"{{{ssd}}}Component")}
    assert list(components) == ["source", "lag"]
    connectors = {c: [(k.get("name"), k.get("kind")) for k in
                      components[c].iter(f"{{{ssd}}}Connector")] for c in components}
    assert connectors == {"source": [("source.d[0]", "output")],
                          "lag": [("lag.u[0]", "input"), ("lag.y[0]", "output"),
                                  ("scale.y[0]", "output")]}
    [connection] = root.iter(f"{{{ssd}}}Connection")
    assert dict(connection.attrib) == {"startElement": "source", "startConnector": "source.d[0]",
                                       "endElement": "lag", "endConnector": "lag.u[0]"}
    source_connector = components["source"].find(f".//{{{ssd}}}Connector")
    assert source_connector.find(f"{{{ssc}}}Real").get("unit") == "N.m"
    [unit] = root.iter(f"{{{ssc}}}Unit")
    assert unit.get("name") == "N.m"
    assert dict(unit.find(f"{{{ssc}}}BaseUnit").attrib) == {"kg": "1", "m": "2", "s": "-2"}
    experiment = root.find(f"{{{ssd}}}DefaultExperiment")
    assert (experiment.get("startTime"), experiment.get("stopTime")) == ("0.0", "1.0")
    settings = experiment.find(".//{urn:cosim:ssp:simulation}Simulation")
    assert settings.get("step") == "0.01" and settings.get("coupling") == "jacobi"
    values = etree.fromstring(ssp_member(chain_ssp, "resources/lag.ssv"))
    assert [(p.get("name"), p[0].get("value")) for p in values.iter(f"{{{NS['ssv']}}}Parameter")] \
        == [("scale.k[0]", "3.0")]


def test_default_components_of_figure2(figure2_yaml):
    """Stateful blocks one each, sources their own, stateless blocks with the stateful
    block they feed (the nearest downstream), compiled nothing."""
    diagram = load_diagram(figure2_yaml)
    assert default_components(diagram, diagram.check()) == {
        "trajectory": ["trajectory"], "disturbance": ["disturbance"],
        "estimator": ["reference", "adaptive_law", "estimator"],
        "actuator": ["damping", "vsc", "torque", "actuator"], "plant": ["plant"]}


def test_a_stateless_sink_joins_the_block_feeding_it_and_named_groups_are_kept():
    diagram = diagram_from_text(CHAIN_YAML)
    wiring = diagram.check()
    assert default_components(diagram, wiring) == {"source": ["source"],
                                                   "lag": ["lag", "scale"]}
    assert default_components(diagram, wiring, {"front": ["source", "lag"]}) == {
        "front": ["source", "lag"], "scale": ["scale"]}


@pytest.mark.parametrize("groups, message", [
    (["front=source,nothing"], "unknown block 'nothing'"),
    (["a=source,lag", "b=lag"], "block 'lag' is in two components"),
    (["bad name=lag"], "expected NAME=BLOCK"),
    (["a=lag", "a=scale"], "given twice"),
])
def test_bad_groups_are_refused_before_compiling(tmp_path, cli, groups, message):
    yaml = tmp_path / "chain.yaml"
    yaml.write_text(CHAIN_YAML)
    args = ["export-ssp", str(yaml), "-o", str(tmp_path / "x.ssp")]
    for group in groups:
        args += ["--group", group]
    code, out, err = cli(*args)
    assert code == 2 and message in err and err.count("\n") == 1, err
    assert not (tmp_path / "x.ssp").exists()


def test_parse_groups():
    assert parse_groups(["ctrl=reference, vsc", "arm=plant"]) == {
        "ctrl": ["reference", "vsc"], "arm": ["plant"]}
    with pytest.raises(ExportError):
        parse_groups(["ctrl="])


def test_fmpy_reads_our_ssp(chain_ssp):
    from fmpy.ssp.ssd import read_ssd
    ssd = read_ssd(str(chain_ssp))          # fmpy validates against its own copy of the XSD
    assert [c.name for c in ssd.system.elements] == ["source", "lag"]
    [connection] = ssd.system.connections
    assert (connection.startElement, connection.endConnector) == ("source", "lag.u[0]")
    binding = ssd.system.elements[1].parameterBindings[0]
    assert [(p.name, float(p.value)) for p in binding.parameterValues[0].parameters] == [
        ("scale.k[0]", 3.0)]


# fmpy.ssp.simulation.simulate_ssp drives the FMI 2 CS FMUs with inputs held over each
# step (Jacobi), as cosim's coupling: jacobi does; it records, at row k (time t_k), the
# connectors' values after the step to t_k+1, and it starts every input at 0 (the sine
# source is 0 at t = 0, so the first step agrees). The same C code computes both runs, so
# only rounding may differ: 1e-12 on signals of size ~3 (measured 6.2e-15).
FMPY_TOLERANCE = 1e-12


def test_fmpy_simulates_our_ssp_as_cosim_does_under_jacobi(chain_ssp, chain_yaml):
    from fmpy.ssp.simulation import simulate_ssp
    theirs = simulate_ssp(str(chain_ssp), stop_time=1.0, step_size=0.01)
    ours = cosim.run(load_diagram(chain_ssp))
    native = cosim.run(load_diagram(chain_yaml))
    assert len(theirs) == 100 and np.allclose(theirs["time"], native.time[:-1])
    for fmpy_name, port, native_name in [("lag.scale.y[0]", "lag.scale_y", "scale.y"),
                                         ("lag.lag.y[0]", "lag.lag_y", "lag.y")]:
        assert np.max(np.abs(theirs[fmpy_name] - ours[port][1:, 0])) < FMPY_TOLERANCE
        assert np.max(np.abs(theirs[fmpy_name] - native[native_name][1:, 0])) < FMPY_TOLERANCE
    assert np.max(np.abs(native["scale.y"])) > 0.5        # not a trivially zero signal


def test_one_named_group_for_everything(tmp_path, cli, chain_yaml):
    """--group all=...: one component, so no connection; valid, and the same numbers."""
    out = tmp_path / "one.ssp"
    code, stdout, err = cli("export-ssp", str(chain_yaml), "-o", str(out),
                            "--group", "all=source,lag,scale")
    assert code == 0, err
    assert "1 FMUs" in stdout and "0 connections" in stdout
    ssp_schema().validate(ssp_member(out, "SystemStructure.ssd").decode())
    assert ssd_root(out).find(f".//{{{NS['ssd']}}}Connections") is None
    ours = cosim.run(load_diagram(out))
    native = cosim.run(load_diagram(chain_yaml))
    assert np.max(np.abs(ours["all.scale_y"] - native["scale.y"])) < 1e-12


def test_a_sampled_block_is_refused_before_compiling(tmp_path, cli):
    yaml = tmp_path / "sampled.yaml"
    yaml.write_text(CHAIN_YAML.replace("scale: {type: gain, k: 3.0, size: 1}",
                                       "scale: {type: gain, k: 3.0, size: 1, sample_time: 0.02}")
                    .replace("coupling: jacobi", "coupling: continuous"))
    code, _, err = cli("export-ssp", str(yaml), "-o", str(tmp_path / "x.ssp"))
    assert code == 2, err
    # one line naming the file, the block's line, the block and why; no Python repr
    assert err.strip().count("\n") == 0 and "BlockOptions" not in err, err
    assert f"{yaml}:6: block 'scale' (gain): its sample_time option (0.02 s) cannot be " \
           f"exported" in err, err
    assert not (tmp_path / "x.ssp").exists()


@pytest.mark.slow
def test_a_title_with_control_characters_from_python_still_writes_a_well_formed_ssd(tmp_path):
    """The loader refuses such a title in a file; a diagram built in Python may hold one,
    and the SSD (XML 1.0) cannot: the characters become U+FFFD instead of a traceback."""
    from cosim.ssp.writer import export_ssp
    diagram = diagram_from_text(CHAIN_YAML)
    diagram.title = "chain \x1b[31m red\x07"
    out = tmp_path / "chain.ssp"
    export_ssp(diagram, out, groups={"all": ["source", "lag", "scale"]})
    root = ssd_root(out)                                   # parses: well-formed
    assert root.get("name") == "chain \ufffd[31m red\ufffd"
