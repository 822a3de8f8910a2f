"""cosim run X.ssp on an SSP written by hand (not by our exporter): a referenced .ssv and
an inline parameter set with a prefix, a nested system, a unit conversion and a linear
transformation in one connection; and bad SSPs, each exit 2 with one line naming the .ssp,
the file inside it, the element and its line.

The reference is the same system written as a YAML diagram of native blocks, the
connection's map worked out by hand: N.m -> mN.m multiplies by 1000, then factor 0.5 and
offset 0.25, so u = 500 d + 0.25, a polynomial block [0.25, 500]; the source's amplitude
1.5 (top-level .ssv) and the gain 4 (inline set) instead of the FMUs' 2 and 3. The FMUs
(exported once per module from the native blocks) run the blocks' own equations, so the
runs agree to rounding under either coupling.
"""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.fmi.exporter.package import export_fmu
from cosim.loading.loader import diagram_from_text, load_diagram
from tests.ssp_helpers import (
    CHAIN_YAML,
    SSD_NAMESPACES,
    inline_parameters,
    ssp_schema,
    write_ssp,
)

pytestmark = [pytest.mark.needs_cc, pytest.mark.slow]

HAND_SSD = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {SSD_NAMESPACES} version="1.0" name="hand-written">
  <ssd:System name="top">
    <ssd:ParameterBindings>
      <ssd:ParameterBinding source="params/top.ssv"/>
    </ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="source" source="resources/source.fmu">
        <ssd:Connectors>
          <ssd:Connector name="source.d[0]" kind="output"><ssc:Real unit="N.m"/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:System name="inner">
        <ssd:Connectors>
          <ssd:Connector name="in" kind="input"><ssc:Real unit="mN.m"/></ssd:Connector>
          <ssd:Connector name="out" kind="output"/>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding prefix="scale.">
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="gains">
                <ssv:Parameters>
                  <ssv:Parameter name="scale.k[0]"><ssv:Real value="4.0"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
        <ssd:Elements>
          <ssd:Component name="lag" source="resources/lag.fmu">
            <ssd:Connectors>
              <ssd:Connector name="lag.u[0]" kind="input"/>
              <ssd:Connector name="lag.y[0]" kind="output"/>
            </ssd:Connectors>
          </ssd:Component>
          <ssd:Component name="scale" source="resources/scale.fmu">
            <ssd:Connectors>
              <ssd:Connector name="scale.u[0]" kind="input"/>
              <ssd:Connector name="scale.y[0]" kind="output"/>
            </ssd:Connectors>
          </ssd:Component>
        </ssd:Elements>
        <ssd:Connections>
          <ssd:Connection startConnector="in" endElement="lag" endConnector="lag.u[0]"/>
          <ssd:Connection startElement="lag" startConnector="lag.y[0]" endElement="scale" endConnector="scale.u[0]"/>
          <ssd:Connection startElement="scale" startConnector="scale.y[0]" endConnector="out"/>
        </ssd:Connections>
      </ssd:System>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="source" startConnector="source.d[0]" endElement="inner" endConnector="in">
        <ssc:LinearTransformation factor="0.5" offset="0.25"/>
      </ssd:Connection>
    </ssd:Connections>
  </ssd:System>
  <ssd:Units>
    <ssc:Unit name="N.m"><ssc:BaseUnit kg="1" m="2" s="-2"/></ssc:Unit>
    <ssc:Unit name="mN.m"><ssc:BaseUnit kg="1" m="2" s="-2" factor="0.001"/></ssc:Unit>
  </ssd:Units>
  <ssd:DefaultExperiment startTime="0.0" stopTime="1.0"/>
</ssd:SystemStructureDescription>
"""

TOP_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="top">
  <ssv:Parameters>
    <ssv:Parameter name="source.source.amplitude[0]"><ssv:Real value="1.5"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""

REFERENCE_YAML = """\
simulation: {t_end: 1.0, step: 0.01, error_estimate: none}
blocks:
  source: {type: disturbance, form: sine, amplitude: 1.5, frequency: 3.0, size: 1}
  conversion: {type: polynomial, coefficients: [0.25, 500.0]}
  lag: {type: transfer_function, cutoff: 5.0, size: 1}
  scale: {type: gain, k: 4.0, size: 1}
connections:
  - [source.d, conversion.u]
  - [conversion.y, lag.u]
  - [lag.y, scale.u]
"""


@pytest.fixture(scope="module")
def component_fmus(tmp_path_factory):
    """source.fmu, lag.fmu and scale.fmu (FMI 2, CS + ME), each one block of the chain."""
    folder = tmp_path_factory.mktemp("components")
    diagram = diagram_from_text(CHAIN_YAML)
    return {name: export_fmu(diagram, [name], folder / f"{name}.fmu", "2", "both").path
            for name in ("source", "lag", "scale")}


def hand_ssp(path, fmus, ssd: str = HAND_SSD, ssv: str = TOP_SSV, leave_out=()):
    members = {"SystemStructure.ssd": ssd, "params/top.ssv": ssv}
    members.update({f"resources/{name}.fmu": fmu for name, fmu in fmus.items()})
    for name in leave_out:
        members.pop(name)
    return write_ssp(path, members)


def test_the_hand_written_ssd_is_standard():
    ssp_schema().validate(HAND_SSD)
    ssp_schema("SystemStructureParameterValues.xsd").validate(TOP_SSV)


def test_flattened_with_parameters_and_the_composed_map(tmp_path, component_fmus):
    diagram = load_diagram(hand_ssp(tmp_path / "hand.ssp", component_fmus))
    assert sorted(diagram.blocks) == ["inner_lag", "inner_lag_lag_u_map", "inner_scale",
                                      "source"]
    conversion = diagram.blocks["inner_lag_lag_u_map"]
    assert conversion.type_name == "polynomial"
    assert list(conversion.p.coefficients) == [0.25, 500.0]
    assert diagram.blocks["inner_scale"].p.parameters == {"scale.k[0]": 4.0}
    assert diagram.blocks["source"].p.parameters == {"source.amplitude[0]": 1.5}
    assert diagram.settings.step == 0.01            # the FMUs' default step: none in the SSD
    assert diagram.settings.t_end == 1.0


@pytest.mark.parametrize("coupling, interface", [("jacobi", "cs"), ("continuous", "me")])
def test_runs_as_the_yaml_reference(tmp_path, component_fmus, coupling, interface):
    ssp = hand_ssp(tmp_path / "hand.ssp", component_fmus)
    diagram = load_diagram(ssp, {"simulation.coupling": coupling,
                                 "simulation.error_estimate": "none"})
    assert {b.interface for n, b in diagram.blocks.items() if n != "inner_lag_lag_u_map"} \
        == {interface}
    ours = cosim.run(diagram)
    reference = cosim.run(diagram_from_text(REFERENCE_YAML,
                                            overrides={"simulation.coupling": coupling}))
    assert ours.summary["status"] == "ok"
    scale = np.max(np.abs(reference["scale.y"]))
    assert scale > 100.0
    for theirs, mine in [("scale.y", "inner_scale.scale_y"), ("lag.y", "inner_lag.lag_y"),
                         ("source.d", "source.source_d")]:
        difference = np.max(np.abs(reference[theirs][:, 0] - ours[mine][:, 0]))
        assert difference <= 1e-12 * scale, (theirs, difference)


def line_of(text: str, marker: str) -> int:
    return text[:text.index(marker)].count("\n") + 1


BROKEN = {
    "unknown connector": (
        HAND_SSD.replace('endElement="scale" endConnector="scale.u[0]"',
                         'endElement="scale" endConnector="scale.v[0]"'),
        'endConnector="scale.v[0]"', ["SystemStructure.ssd:", "<Connection startElement=\"lag\" "
                                      "startConnector=\"lag.y[0]\" endElement=\"scale\" "
                                      "endConnector=\"scale.v[0]\">", "no connector 'scale.v[0]'"]),
    "unsupported transformation": (
        HAND_SSD.replace('<ssc:LinearTransformation factor="0.5" offset="0.25"/>',
                         '<ssc:IntegerMappingTransformation><ssc:MapEntry source="1" '
                         'target="2"/></ssc:IntegerMappingTransformation>'),
        '<ssd:Connection startElement="source"',
        ["SystemStructure.ssd:", '<Connection startElement="source"',
         "IntegerMappingTransformation is not supported"]),
    "connector the FMU lacks": (
        HAND_SSD.replace('<ssd:Connector name="lag.y[0]" kind="output"/>',
                         '<ssd:Connector name="lag.y[0]" kind="output"/>'
                         '<ssd:Connector name="lag.z" kind="output"/>'),
        'name="lag.z"', ["SystemStructure.ssd:", '<Connector name="lag.z" kind="output">',
                         "has no variable 'lag.z'"]),
    "connector without a name": (
        HAND_SSD.replace('<ssd:Connector name="lag.y[0]" kind="output"/>',
                         '<ssd:Connector kind="output"/>'),
        '<ssd:Connector kind="output"/>',
        ['<Connector kind="output">: ssd:Connector needs a name attribute']),
    "connector without a kind": (
        HAND_SSD.replace('<ssd:Connector name="lag.y[0]" kind="output"/>',
                         '<ssd:Connector name="lag.y[0]"/>'),
        '<ssd:Connector name="lag.y[0]"/>',
        ['<Connector name="lag.y[0]">: ssd:Connector needs a kind attribute']),
    "connector of no SSP kind": (
        HAND_SSD.replace('<ssd:Connector name="lag.y[0]" kind="output"/>',
                         '<ssd:Connector name="lag.y[0]" kind="outptu"/>'),
        '<ssd:Connector name="lag.y[0]" kind="outptu"/>',
        ["kind 'outptu' is not an SSP 1.0 connector kind"]),
    "connection without a start connector": (
        HAND_SSD.replace('startElement="lag" startConnector="lag.y[0]"', 'startElement="lag"'),
        '<ssd:Connection startElement="lag" endElement',
        ['<Connection startElement="lag" endElement="scale" endConnector="scale.u[0]">: '
         'ssd:Connection needs a startConnector attribute']),
    "connection without an end connector": (
        HAND_SSD.replace('endElement="scale" endConnector="scale.u[0]"', 'endElement="scale"'),
        'endElement="scale"/>',
        ["ssd:Connection needs an endConnector attribute"]),
    "component without a name": (
        HAND_SSD.replace('<ssd:Component name="lag" source=', '<ssd:Component source='),
        '<ssd:Component source="resources/lag.fmu"',
        ['<Component source="resources/lag.fmu">: ssd:Component needs a name attribute']),
    "value bound to an output": (
        HAND_SSD.replace('<ssv:Parameter name="scale.k[0]"><ssv:Real value="4.0"/>',
                         '<ssv:Parameter name="scale.y[0]"><ssv:Real value="4.0"/>'),
        '<ssv:Parameter name="scale.y[0]">',
        ["<Parameter name=\"scale.y[0]\">: component 'scale': variable 'scale.y[0]' (causality "
         "'output', variability 'continuous') cannot be given a start value"]),
    "Boolean bound to a Real": (
        HAND_SSD.replace('<ssv:Parameter name="scale.k[0]"><ssv:Real value="4.0"/>',
                         '<ssv:Parameter name="scale.k[0]"><ssv:Boolean value="true"/>'),
        '<ssv:Parameter name="scale.k[0]">',
        ["<Parameter name=\"scale.k[0]\">: component 'scale': 'scale.k[0]' is of type Real"]),
    "unit without a name": (
        HAND_SSD.replace('<ssc:Unit name="N.m">', '<ssc:Unit>'), "<ssc:Unit>",
        ["<Unit>: ssc:Unit needs a name attribute"]),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_a_bad_ssp_is_exit_2_naming_file_member_element_and_line(tmp_path, cli, component_fmus,
                                                                 case):
    ssd, marker, wanted = BROKEN[case]
    ssp = hand_ssp(tmp_path / "bad.ssp", component_fmus, ssd=ssd)
    code, out, err = cli("run", str(ssp), "--out", str(tmp_path / "run"))
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"cosim: error: {ssp}: "), err
    if marker is not None:
        wanted = wanted + [f"SystemStructure.ssd:{line_of(ssd, marker)}:"]
    for part in wanted:
        assert part in err, (part, err)
    assert not (tmp_path / "run").exists()


def test_parameters_that_match_nothing_are_ignored_with_a_warning(tmp_path, component_fmus,
                                                                 caplog):
    """SSP 1.0: names in a parameter source that match no element or variable are ignored;
    cosim warns, naming the file, line and parameter."""
    ssv = TOP_SSV.replace('<ssv:Parameter name="source.source.amplitude[0]">',
                          '<ssv:Parameter name="nowhere.amplitude[0]"><ssv:Real value="9"/>'
                          '</ssv:Parameter><ssv:Parameter name="source.source.gain">'
                          '<ssv:Real value="9"/></ssv:Parameter>'
                          '<ssv:Parameter name="source.source.amplitude[0]">')
    ssp = hand_ssp(tmp_path / "extra.ssp", component_fmus, ssv=ssv)
    with caplog.at_level("WARNING", logger="cosim.ssp"):
        diagram = load_diagram(ssp)
    assert diagram.blocks["source"].p.parameters == {"source.amplitude[0]": 1.5}
    messages = [r.getMessage() for r in caplog.records if r.name == "cosim.ssp"]
    assert len(messages) == 2, messages
    assert f"{ssp}: params/top.ssv:5: <Parameter name=\"nowhere.amplitude[0]\">: parameter " \
           f"'nowhere.amplitude[0]' names no element of system 'top'" in messages[0]
    assert "params/top.ssv:5: <Parameter name=\"source.gain\">: component 'source': its FMU " \
           "has no variable 'source.gain'; ignored" in messages[1]


def test_missing_ssd_and_missing_fmu(tmp_path, cli, component_fmus):
    ssp = hand_ssp(tmp_path / "no-ssd.ssp", component_fmus, leave_out=["SystemStructure.ssd"])
    code, _, err = cli("run", str(ssp))
    assert code == 2 and err.count("\n") == 1
    assert f"{ssp}: has no SystemStructure.ssd" in err
    ssp = hand_ssp(tmp_path / "no-fmu.ssp", component_fmus, leave_out=["resources/scale.fmu"])
    code, _, err = cli("run", str(ssp))
    assert code == 2 and err.count("\n") == 1
    line = line_of(HAND_SSD, '<ssd:Component name="scale"')
    assert f"{ssp}: SystemStructure.ssd:{line}: <Component name=\"scale\" " \
           f"source=\"resources/scale.fmu\">: the FMU resources/scale.fmu is not in the " \
           f"archive" in err, err


def test_not_a_zip_and_a_system_input_fed_from_nothing(tmp_path, cli, component_fmus):
    text = tmp_path / "text.ssp"
    text.write_text("not a zip")
    code, _, err = cli("run", str(text))
    assert code == 2 and f"{text}: is not an SSP (not a zip archive)" in err
    ssd = HAND_SSD.replace('<ssd:System name="top">',
                           '<ssd:System name="top"><ssd:Connectors><ssd:Connector name="ext" '
                           'kind="input"/></ssd:Connectors>').replace(
        'startElement="source" startConnector="source.d[0]"', 'startConnector="ext"')
    ssp = hand_ssp(tmp_path / "open.ssp", component_fmus, ssd=ssd)
    code, _, err = cli("run", str(ssp))
    assert code == 2 and "input connector 'ext'" in err and "type: ssp" in err, err


# the hand-written system with its input and output at the top level: no source inside
OPEN_SSD = HAND_SSD.replace(
    '<ssd:System name="top">',
    '<ssd:System name="top"><ssd:Connectors><ssd:Connector name="ext" kind="input">'
    '<ssc:Real unit="N.m"/></ssd:Connector><ssd:Connector name="result" kind="output"/>'
    '</ssd:Connectors>').replace(
    'startElement="source" startConnector="source.d[0]"', 'startConnector="ext"').replace(
    '</ssd:Connection>\n    </ssd:Connections>',
    '</ssd:Connection>\n      <ssd:Connection startElement="inner" startConnector="out" '
    'endConnector="result"/>\n    </ssd:Connections>')

SYSTEM_BLOCK_YAML = """\
simulation: {t_end: 1.0, step: 0.01, error_estimate: none, coupling: COUPLING}
blocks:
  source: {type: disturbance, form: sine, amplitude: 1.5, frequency: 3.0, size: 1}
  motor: {type: ssp, path: open.ssp}
  after: {type: gain, k: 2.0, size: 1}
connections:
  - [source.d, motor.ext]
  - [motor.result, after.u]
"""


@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_a_whole_ssp_as_one_block_of_a_yaml_diagram(tmp_path, component_fmus, coupling):
    """type: ssp: the system's top-level connectors are the block's ports; its numbers are
    the YAML reference's (the reference's source outside, the gain 2 after it)."""
    ssp_schema().validate(OPEN_SSD)
    hand_ssp(tmp_path / "open.ssp", component_fmus, ssd=OPEN_SSD,
             ssv=TOP_SSV.replace("source.source.amplitude[0]", "inner.scale.scale.k[0]")
             .replace('"1.5"', '"4.0"'))
    path = tmp_path / "with-system.yaml"
    path.write_text(SYSTEM_BLOCK_YAML.replace("COUPLING", coupling))
    diagram = load_diagram(path)
    assert [p.name for p in diagram.blocks["motor"].input_ports] == ["ext", "inside_result"]
    assert [p.name for p in diagram.blocks["motor"].output_ports] == ["inside_ext", "result"]
    assert {"motor__inner_lag", "motor__inner_scale"} <= set(diagram.blocks)
    ours = cosim.run(diagram)
    reference = cosim.run(diagram_from_text(
        REFERENCE_YAML, overrides={"simulation.coupling": coupling}))
    expected = 2.0 * reference["scale.y"][:, 0]
    assert np.max(np.abs(ours["after.y"][:, 0] - expected)) <= 1e-12 * np.max(np.abs(expected))
    assert np.array_equal(ours["motor.result"][:, 0] * 2.0, ours["after.y"][:, 0])


def test_a_bad_ssp_block_names_the_yaml_line_and_the_ssp(tmp_path, cli, component_fmus):
    path = tmp_path / "with-system.yaml"
    path.write_text(SYSTEM_BLOCK_YAML.replace("COUPLING", "jacobi"))
    code, _, err = cli("validate", str(path))
    assert code == 2 and err.count("\n") == 1, err
    assert f"{path}:4: block 'motor': {tmp_path / 'open.ssp'}: no such file" in err, err


def test_a_component_connector_without_a_unit_has_its_fmu_variables(tmp_path, component_fmus):
    """source.d[0] is N.m in the FMU: left off the connector, the conversion to mN.m is
    still made; with suppressUnitConversion it is not."""
    no_unit = HAND_SSD.replace('<ssd:Connector name="source.d[0]" kind="output">'
                               '<ssc:Real unit="N.m"/></ssd:Connector>',
                               '<ssd:Connector name="source.d[0]" kind="output"/>')
    assert no_unit != HAND_SSD
    diagram = load_diagram(hand_ssp(tmp_path / "a.ssp", component_fmus, ssd=no_unit))
    assert list(diagram.blocks["inner_lag_lag_u_map"].p.coefficients) == [0.25, 500.0]
    suppressed = no_unit.replace('endElement="inner" endConnector="in">',
                                 'endElement="inner" endConnector="in" '
                                 'suppressUnitConversion="true">')
    diagram = load_diagram(hand_ssp(tmp_path / "b.ssp", component_fmus, ssd=suppressed))
    assert list(diagram.blocks["inner_lag_lag_u_map"].p.coefficients) == [0.25, 0.5]


def test_an_xml_syntax_error_names_its_line(tmp_path, cli, component_fmus):
    broken = HAND_SSD.replace('<ssd:Connector name="lag.u[0]" kind="input"/>',
                              '<ssd:Connector name="lag.u[0]" kind="input">')
    ssp = hand_ssp(tmp_path / "syntax.ssp", component_fmus, ssd=broken)
    code, _, err = cli("run", str(ssp))
    assert code == 2 and err.count("\n") == 1, err
    assert f"{ssp}: SystemStructure.ssd:" in err and "XML syntax error" in err, err
    assert err.count("line") <= 1 and "(column " in err, err      # not "line 2, line 2"


def test_a_connection_ending_at_an_output_says_an_output(tmp_path, cli, component_fmus):
    ssd = HAND_SSD.replace('endElement="scale" endConnector="scale.u[0]"',
                           'endElement="scale" endConnector="scale.y[0]"')
    code, _, err = cli("run", str(hand_ssp(tmp_path / "out.ssp", component_fmus, ssd=ssd)))
    assert code == 2 and "'scale.y[0]' is an output connector of component 'scale'" in err, err


def test_an_fmu_without_a_binary_for_this_platform_names_its_component(tmp_path, cli,
                                                                        component_fmus):
    import zipfile
    stripped = tmp_path / "scale.fmu"
    with zipfile.ZipFile(component_fmus["scale"]) as source, \
            zipfile.ZipFile(stripped, "w") as target:
        for name in source.namelist():
            if not name.startswith("binaries/"):
                target.writestr(name, source.read(name))
    ssp = hand_ssp(tmp_path / "nobinary.ssp", dict(component_fmus, scale=stripped))
    code, _, err = cli("run", str(ssp))
    assert code == 2 and err.count("\n") == 1, err
    line = line_of(HAND_SSD, '<ssd:Component name="scale"')
    assert f"{ssp}: SystemStructure.ssd:{line}: <Component name=\"scale\"" in err
    assert "has no binary for this platform" in err, err


FOREIGN_SSD = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {SSD_NAMESPACES} version="1.0" name="two filters">
  <ssd:System name="filters">
    <ssd:Elements>
      <ssd:Component name="source" source="resources/source.fmu">
        <ssd:Connectors><ssd:Connector name="source.d[0]" kind="output"/></ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="first" source="resources/filter.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"/><ssd:Connector name="y" kind="output"/>
        </ssd:Connectors>
        {inline_parameters("first", {"k": ("Real", "2.0")})}
      </ssd:Component>
      <ssd:Component name="second" source="resources/filter.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"/><ssd:Connector name="yd" kind="output"/>
        </ssd:Connectors>
        {inline_parameters("second", {"T": ("Real", "0.05"), "d": ("Real", "0.5")})}
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="source" startConnector="source.d[0]" endElement="first" endConnector="u"/>
      <ssd:Connection startElement="first" startConnector="y" endElement="second" endConnector="u">
        <ssc:LinearTransformation factor="-1.5"/>
      </ssd:Connection>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="0.5"/>
</ssd:SystemStructureDescription>
"""

FOREIGN_REFERENCE = """\
simulation: {t_end: 0.5, step: 0.001, error_estimate: none}
blocks:
  source: {type: disturbance, form: sine, amplitude: 2.0, frequency: 3.0, size: 1}
  first: {type: fmu, path: filter.fmu, parameters: {k: 2.0}}
  minus: {type: gain, k: -1.5, size: 1}
  second: {type: fmu, path: filter.fmu, parameters: {T: 0.05, d: 0.5}}
connections:
  - [source.d, first.u]
  - [first.y, minus.u]
  - [minus.y, second.u]
"""


def test_fmus_of_another_tool_with_plain_variable_names(tmp_path, component_fmus):
    """Two CS-only FMUs written in C for the tests (tests/fmus/filter_cs), connectors named
    u, y, yd: ports of size 1 named after them, co-simulation under the default continuous
    coupling (there is no ME), the same numbers as the YAML diagram of the same FMUs."""
    from tests.fmu_helpers import build_fmu
    ssp_schema().validate(FOREIGN_SSD)
    fmu = build_fmu("filter_cs", tmp_path / "fmus", name="filter")
    ssp = write_ssp(tmp_path / "filters.ssp", {"SystemStructure.ssd": FOREIGN_SSD,
                                                "resources/source.fmu": component_fmus["source"],
                                                "resources/filter.fmu": fmu})
    diagram = load_diagram(ssp)
    assert diagram.blocks["second"].interface == "cs"
    assert [p.name for p in diagram.blocks["second"].input_ports] == ["u"]
    assert [p.name for p in diagram.blocks["second"].output_ports] == ["yd"]
    assert list(diagram.blocks["second_u_map"].p.coefficients) == [0.0, -1.5]
    assert diagram.settings.step == 0.001   # the FMUs' smaller stepSize: filter 1 ms, source 10 ms
    ours = cosim.run(diagram)
    (tmp_path / "fmus" / "reference.yaml").write_text(FOREIGN_REFERENCE)
    reference = cosim.run(load_diagram(tmp_path / "fmus" / "reference.yaml"))
    assert ours.summary["status"] == reference.summary["status"] == "ok"
    np.testing.assert_array_equal(ours["second.yd"], reference["second.yd"])
    assert np.max(np.abs(reference["second.yd"])) > 0.1


TYPED_SSD = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {SSD_NAMESPACES} version="1.0" name="typed">
  <ssd:System name="typed">
    <ssd:Elements>
      <ssd:Component name="a" source="resources/types2.fmu">
        <ssd:Connectors>
          <ssd:Connector name="label_length" kind="output"><ssc:Integer/></ssd:Connector>
          <ssd:Connector name="b_out" kind="output"><ssc:Boolean/></ssd:Connector>
        </ssd:Connectors>
        {inline_parameters("a", {"label": ("String", "abcde")})}
      </ssd:Component>
      <ssd:Component name="b" source="resources/types2.fmu">
        <ssd:Connectors>
          <ssd:Connector name="n_in" kind="input"><ssc:Integer/></ssd:Connector>
          <ssd:Connector name="b_in" kind="input"><ssc:Boolean/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        {inline_parameters("b", {"k": ("Real", "2.0")})}
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="label_length" endElement="b" endConnector="n_in"/>
      <ssd:Connection startElement="a" startConnector="b_out" endElement="b" endConnector="b_in"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="1.0"/>
</ssd:SystemStructureDescription>
"""

TYPED_REFERENCE = """\
simulation: {t_end: 1.0, step: STEP, error_estimate: none, coupling: jacobi}
blocks:
  a: {type: fmu, path: types2.fmu, interface: cs, inputs: {},
      outputs: {label_length: [label_length], b_out: [b_out]}, parameters: {label: abcde}}
  b: {type: fmu, path: types2.fmu, interface: cs, inputs: {n_in: [n_in], b_in: [b_in]},
      outputs: {y: [y]}, parameters: {k: 2.0}}
connections: [[a.label_length, b.n_in], [a.b_out, b.b_in]]
"""


def test_integer_and_boolean_connectors_and_a_string_parameter(tmp_path):
    """Typed FMU variables (tests/fmus/types2: n_out/label_length Integer, b_out Boolean)
    flow through SSP connections as through YAML ones; a String parameter value is set."""
    from tests.fmu_helpers import build_fmu
    ssp_schema().validate(TYPED_SSD)
    fmu = build_fmu("types2", tmp_path / "fmus")
    ssp = write_ssp(tmp_path / "typed.ssp", {"SystemStructure.ssd": TYPED_SSD,
                                              "resources/types2.fmu": fmu})
    diagram = load_diagram(ssp, {"simulation.coupling": "jacobi"})
    assert diagram.blocks["a"].p.parameters == {"label": "abcde"}
    ours = cosim.run(diagram)
    (tmp_path / "fmus" / "reference.yaml").write_text(
        TYPED_REFERENCE.replace("STEP", repr(diagram.settings.step)))
    reference = cosim.run(load_diagram(tmp_path / "fmus" / "reference.yaml"))
    assert ours.summary["status"] == reference.summary["status"] == "ok"
    assert np.all(ours["a.label_length"] == 5.0) and np.all(ours["a.b_out"] == 1.0)
    np.testing.assert_array_equal(ours["b.y"], reference["b.y"])
    assert 4.0 < ours["b.y"][-1, 0] < 5.0           # x' = 2 (0 + 5 - x): toward 5


def test_a_nested_system_input_connected_to_nothing_leaves_its_inputs_at_their_start(
        tmp_path, component_fmus):
    """Legal SSP: inner's input connector fed by nothing; lag's input keeps its start value
    (0), as an unconnected component input does, so lag and scale stay at 0."""
    connection = HAND_SSD[HAND_SSD.index('<ssd:Connection startElement="source"'):]
    connection = connection[:connection.index("</ssd:Connection>") + len("</ssd:Connection>")]
    ssd = HAND_SSD.replace(f"<ssd:Connections>\n      {connection}\n    </ssd:Connections>", "")
    assert ssd != HAND_SSD
    ssp_schema().validate(ssd)
    diagram = load_diagram(hand_ssp(tmp_path / "open-inner.ssp", component_fmus, ssd=ssd))
    assert sorted(diagram.blocks) == ["inner_lag", "inner_scale", "source"]
    result = cosim.run(diagram)
    assert result.summary["status"] == "ok"
    assert np.max(np.abs(result["source.source_d"])) > 1.0
    assert np.max(np.abs(result["inner_scale.scale_y"])) == 0.0


def test_import_ssp_of_a_bad_ssp_writes_nothing(tmp_path, cli, component_fmus):
    """The SSP is checked whole before the FMUs are copied out: no <stem>_fmus left."""
    ssd = BROKEN["unknown connector"][0]
    ssp = hand_ssp(tmp_path / "bad.ssp", component_fmus, ssd=ssd)
    out = tmp_path / "imported" / "bad.yaml"
    code, _, err = cli("import-ssp", str(ssp), "-o", str(out))
    assert code == 2 and err.count("\n") == 1 and "no connector 'scale.v[0]'" in err, err
    assert not out.exists() and not (tmp_path / "imported" / "bad_fmus").exists()


def test_import_ssp_with_a_file_where_the_fmu_folder_goes(tmp_path, cli, component_fmus):
    ssp = hand_ssp(tmp_path / "hand.ssp", component_fmus)
    (tmp_path / "hand_fmus").write_text("in the way")
    out = tmp_path / "hand.yaml"
    code, _, err = cli("import-ssp", str(ssp), "-o", str(out))
    assert code == 2 and err.count("\n") == 1, err
    assert f"the FMU folder {tmp_path / 'hand_fmus'}: exists and is not a folder" in err, err
    assert not out.exists()


@pytest.mark.parametrize("command", ["validate", "import-ssp"])
def test_a_connector_without_a_name_is_one_line_from_validate_and_import(tmp_path, cli,
                                                                         component_fmus, command):
    ssd = BROKEN["connector without a name"][0]
    ssp = hand_ssp(tmp_path / "bad.ssp", component_fmus, ssd=ssd)
    extra = ["-o", str(tmp_path / "bad.yaml")] if command == "import-ssp" else []
    code, _, err = cli(command, str(ssp), *extra)
    line = line_of(ssd, '<ssd:Connector kind="output"/>')
    assert code == 2 and err.count("\n") == 1, err
    assert f"{ssp}: SystemStructure.ssd:{line}: <Connector kind=\"output\">: ssd:Connector " \
           f"needs a name attribute" in err, err


# inner gets a parameter connector K connected to scale's parameter connector scale.k[0];
# the top-level .ssv binds inner.K = 6, over inner's own binding of scale.k[0] = 4
PARAMETER_CONNECTOR_SSD = HAND_SSD.replace(
    '<ssd:Connector name="out" kind="output"/>',
    '<ssd:Connector name="out" kind="output"/><ssd:Connector name="K" kind="parameter"/>'
).replace(
    '<ssd:Connector name="scale.y[0]" kind="output"/>',
    '<ssd:Connector name="scale.y[0]" kind="output"/>'
    '<ssd:Connector name="scale.k[0]" kind="parameter"/>'
).replace(
    '<ssd:Connection startConnector="in" endElement="lag" endConnector="lag.u[0]"/>',
    '<ssd:Connection startConnector="in" endElement="lag" endConnector="lag.u[0]"/>\n'
    '          <ssd:Connection startConnector="K" endElement="scale" endConnector="scale.k[0]"/>')
K_SSV = TOP_SSV.replace(
    "</ssv:Parameters>",
    '<ssv:Parameter name="inner.K"><ssv:Real value="6.0"/></ssv:Parameter></ssv:Parameters>')


def test_a_system_parameter_connector_gives_its_bound_value_to_the_component(tmp_path,
                                                                              component_fmus):
    ssp_schema().validate(PARAMETER_CONNECTOR_SSD)
    ssp = hand_ssp(tmp_path / "k.ssp", component_fmus, ssd=PARAMETER_CONNECTOR_SSD, ssv=K_SSV)
    diagram = load_diagram(ssp, {"simulation.coupling": "jacobi"})
    assert diagram.blocks["inner_scale"].p.parameters == {"scale.k[0]": 6.0}
    ours = cosim.run(diagram)
    reference = cosim.run(diagram_from_text(REFERENCE_YAML.replace("k: 4.0", "k: 6.0"),
                                            overrides={"simulation.coupling": "jacobi"}))
    scale = np.max(np.abs(reference["scale.y"]))
    assert np.max(np.abs(reference["scale.y"][:, 0] - ours["inner_scale.scale_y"][:, 0])) \
        <= 1e-12 * scale


@pytest.mark.parametrize("start, wanted", [
    ('startElement="lag" startConnector="lag.y[0]"',
     "parameter connector 'scale.k[0]' of component 'scale' can only be connected from a "
     "system's parameter connector"),
    ('startConnector="in"', "not from 'in' (input)")])
def test_a_component_parameter_connector_fed_by_a_signal_is_refused(tmp_path, cli,
                                                                    component_fmus, start,
                                                                    wanted):
    ssd = PARAMETER_CONNECTOR_SSD.replace(
        '<ssd:Connection startConnector="K" endElement="scale" endConnector="scale.k[0]"/>',
        f'<ssd:Connection {start} endElement="scale" endConnector="scale.k[0]"/>')
    code, _, err = cli("run", str(hand_ssp(tmp_path / "s.ssp", component_fmus, ssd=ssd)))
    assert code == 2 and err.count("\n") == 1 and wanted in err, err


def test_a_system_parameter_connector_feeding_an_input_is_refused(tmp_path, cli,
                                                                  component_fmus):
    ssd = PARAMETER_CONNECTOR_SSD.replace(
        '<ssd:Connection startConnector="in" endElement="lag" endConnector="lag.u[0]"/>',
        '<ssd:Connection startConnector="K" endElement="lag" endConnector="lag.u[0]"/>')
    code, _, err = cli("run", str(hand_ssp(tmp_path / "s.ssp", component_fmus, ssd=ssd,
                                           ssv=K_SSV)))
    assert code == 2 and err.count("\n") == 1, err
    assert "system parameter connector 'K' feeds an input" in err, err


def test_an_offset_unit_conversion_degc_to_kelvin(tmp_path, component_fmus):
    """source.d in degC into inner.in in K: K = degC + 273.15, then the connection's
    factor 0.5 and offset 0.25: u = 0.5 d + (0.5 * 273.15 + 0.25)."""
    ssd = HAND_SSD.replace('<ssc:Real unit="N.m"/>', '<ssc:Real unit="degC"/>').replace(
        '<ssc:Real unit="mN.m"/>', '<ssc:Real unit="K"/>').replace(
        '<ssc:Unit name="N.m"><ssc:BaseUnit kg="1" m="2" s="-2"/></ssc:Unit>',
        '<ssc:Unit name="degC"><ssc:BaseUnit K="1" offset="273.15"/></ssc:Unit>').replace(
        '<ssc:Unit name="mN.m"><ssc:BaseUnit kg="1" m="2" s="-2" factor="0.001"/></ssc:Unit>',
        '<ssc:Unit name="K"><ssc:BaseUnit K="1"/></ssc:Unit>')
    assert ssd.count("degC") == 2 and ssd.count('"K"') == 2
    ssp_schema().validate(ssd)
    diagram = load_diagram(hand_ssp(tmp_path / "kelvin.ssp", component_fmus, ssd=ssd),
                           {"simulation.coupling": "jacobi"})
    offset = 0.5 * 273.15 + 0.25
    assert list(diagram.blocks["inner_lag_lag_u_map"].p.coefficients) == [offset, 0.5]
    ours = cosim.run(diagram)
    reference = cosim.run(diagram_from_text(
        REFERENCE_YAML.replace("[0.25, 500.0]", f"[{offset!r}, 0.5]"),
        overrides={"simulation.coupling": "jacobi"}))
    scale = np.max(np.abs(reference["scale.y"]))
    assert scale > 100.0
    assert np.max(np.abs(reference["scale.y"][:, 0] - ours["inner_scale.scale_y"][:, 0])) \
        <= 1e-12 * scale


def two_bindings(first: dict, second: dict) -> str:
    """One ssd:ParameterBindings with two inline bindings, ``first`` then ``second``."""
    a, b = inline_parameters("first", first), inline_parameters("second", second)
    inner = b[len("<ssd:ParameterBindings>"):-len("</ssd:ParameterBindings>")]
    return a.replace("</ssd:ParameterBindings>", inner + "</ssd:ParameterBindings>")


PRECEDENCE_SSD = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {SSD_NAMESPACES} version="1.0" name="precedence">
  <ssd:System name="top">
    {inline_parameters("top", {"inner.scale.scale.k[0]": ("Real", "4.0")})}
    <ssd:Elements>
      <ssd:Component name="source" source="resources/source.fmu">
        <ssd:Connectors><ssd:Connector name="source.d[0]" kind="output"/></ssd:Connectors>
        {two_bindings({"source.amplitude[0]": ("Real", "5.0")},
                      {"source.amplitude[0]": ("Real", "6.0")})}
      </ssd:Component>
      <ssd:System name="inner">
        <ssd:Connectors><ssd:Connector name="in" kind="input"/></ssd:Connectors>
        {inline_parameters("inner", {"scale.scale.k[0]": ("Real", "3.0")})}
        <ssd:Elements>
          <ssd:Component name="scale" source="resources/scale.fmu">
            <ssd:Connectors>
              <ssd:Connector name="scale.u[0]" kind="input"/>
              <ssd:Connector name="scale.y[0]" kind="output"/>
            </ssd:Connectors>
            {inline_parameters("own", {"scale.k[0]": ("Real", "2.0")})}
          </ssd:Component>
        </ssd:Elements>
        <ssd:Connections>
          <ssd:Connection startConnector="in" endElement="scale" endConnector="scale.u[0]"/>
        </ssd:Connections>
      </ssd:System>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="source" startConnector="source.d[0]" endElement="inner" endConnector="in"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="0.1"/>
</ssd:SystemStructureDescription>
"""


def test_conflicting_bindings_higher_up_and_later_win(tmp_path, component_fmus):
    """scale.k[0]: 2 on the component, 3 on inner, 4 on top -> 4 (higher overrides lower);
    source.amplitude[0]: 5 then 6 in two bindings of one element -> 6 (later wins)."""
    ssp_schema().validate(PRECEDENCE_SSD)
    ssp = write_ssp(tmp_path / "precedence.ssp", {
        "SystemStructure.ssd": PRECEDENCE_SSD,
        "resources/source.fmu": component_fmus["source"],
        "resources/scale.fmu": component_fmus["scale"]})
    diagram = load_diagram(ssp, {"simulation.coupling": "jacobi"})
    assert diagram.blocks["inner_scale"].p.parameters == {"scale.k[0]": 4.0}
    assert diagram.blocks["source"].p.parameters == {"source.amplitude[0]": 6.0}
    result = cosim.run(diagram)
    assert np.allclose(result["inner_scale.scale_y"], 4.0 * result["source.source_d"],
                       rtol=1e-14, atol=0.0)
    assert abs(result["source.source_d"][-1, 0] - 6.0 * np.sin(3.0 * 0.1)) < 1e-12  # at t_end


def test_a_broken_fmu_is_named_as_the_archive_member_not_its_cache_copy(tmp_path, cli,
                                                                        component_fmus,
                                                                        monkeypatch):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    ssp = hand_ssp(tmp_path / "garbage.ssp", {**component_fmus, "source": b"garbage"})
    code, _, err = cli("run", str(ssp))
    assert code == 2 and err.count("\n") == 1, err
    assert "<Component name=\"source\" source=\"resources/source.fmu\">: FMU " \
           "resources/source.fmu: is not an FMU" in err, err
    assert str(tmp_path / "cache") not in err, err
