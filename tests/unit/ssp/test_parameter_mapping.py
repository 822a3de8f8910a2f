"""SSP 1.0 parameter mappings (ssd:ParameterMapping; cosim/ssp/mapping.py): an inline
ssm:ParameterMapping and an .ssm member rename the parameter set's names onto the
components' variables; a linear transformation changes the value on the way; Boolean and
Integer mapping tables; names no entry maps keep their own name; a target naming nothing is
exit 2 at its entry. Every SSP is built here with zipfile (tests/ssp_helpers.write_ssp).

The fast tests read the SSD only (a placeholder .fmu member: read_ssd does not open it);
the slow ones run the hand-written SSP of test_reading.py with its exported FMUs.
"""
from __future__ import annotations

import logging

import numpy as np
import pytest

import cosim
from cosim.core.errors import SspError
from cosim.loading.loader import load_diagram
from cosim.ssp.archive import SspArchive
from cosim.ssp.ssd import read_ssd
from tests.ssp_helpers import SSD_NAMESPACES, ssp_schema, write_ssp
from tests.unit.ssp.test_reading import (  # noqa: F401  (component_fmus: a fixture)
    HAND_SSD,
    TOP_SSV,
    component_fmus,
    hand_ssp,
    line_of,
)

SSM_NS = 'xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping"'
SSC_NS = 'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"'
TOP_BINDING = '<ssd:ParameterBinding source="params/top.ssv"/>'


def ssm(entries: str) -> str:
    """An .ssm file of ``entries``."""
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssm:ParameterMapping {SSM_NS} '
            f'{SSC_NS} version="1.0">\n{entries}\n</ssm:ParameterMapping>\n')


def ssv(values: dict[str, tuple[str, str]]) -> str:
    """An .ssv file: ``{"amp": ("Real", "1.5")}``."""
    body = "\n".join(f'    <ssv:Parameter name="{n}"><ssv:{kind} value="{v}"/></ssv:Parameter>'
                     for n, (kind, v) in values.items())
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet '
            'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
            f'version="1.0" name="top">\n  <ssv:Parameters>\n{body}\n  </ssv:Parameters>\n'
            '</ssv:ParameterSet>\n')


def bound_with(mapping: str) -> str:
    """HAND_SSD with the top-level binding of params/top.ssv through ``mapping`` (an
    ssd:ParameterMapping element)."""
    assert TOP_BINDING in HAND_SSD
    ssd = HAND_SSD.replace(TOP_BINDING, f'<ssd:ParameterBinding source="params/top.ssv">'
                                        f'{mapping}</ssd:ParameterBinding>')
    return ssd.replace(SSD_NAMESPACES, f"{SSD_NAMESPACES} {SSM_NS}")


AMP_SSV = ssv({"amp": ("Real", "1.5"), "source.source.frequency": ("Real", "2.0")})
INLINE = ('<ssd:ParameterMapping><ssm:ParameterMapping version="1.0">'
          '<ssm:MappingEntry source="amp" target="source.source.amplitude[0]"/>'
          '</ssm:ParameterMapping></ssd:ParameterMapping>')
FROM_FILE = '<ssd:ParameterMapping source="params/top.ssm"/>'
LINEAR_SSM = ssm('  <ssm:MappingEntry source="amp" target="source.source.amplitude[0]">\n'
                 '    <ssc:LinearTransformation factor="2.0" offset="0.5"/>\n'
                 '  </ssm:MappingEntry>\n'
                 '  <ssm:MappingEntry source="amp" target="inner.scale.scale.k[0]"/>')


# -- reading only (fast) --------------------------------------------------------------------
ONE_COMPONENT = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {SSD_NAMESPACES} {SSM_NS} version="1.0" name="one">
  <ssd:System name="top">
    <ssd:Elements>
      <ssd:Component name="c" source="resources/c.fmu">
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="params/c.ssv" prefix="p.">
            <ssd:ParameterMapping source="params/c.ssm"/>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"""
TYPED_SSV = ssv({"n": ("Integer", "2"), "flag": ("Boolean", "true"), "x": ("Real", "3.0"),
                 "kept": ("Real", "7.0")})
TABLES_SSM = ssm(
    '  <ssm:MappingEntry source="n" target="mode">\n'
    '    <ssc:IntegerMappingTransformation><ssc:MapEntry source="1" target="10"/>'
    '<ssc:MapEntry source="2" target="20"/></ssc:IntegerMappingTransformation>\n'
    '  </ssm:MappingEntry>\n'
    '  <ssm:MappingEntry source="flag" target="off">\n'
    '    <ssc:BooleanMappingTransformation><ssc:MapEntry source="true" target="false"/>'
    '<ssc:MapEntry source="false" target="true"/></ssc:BooleanMappingTransformation>\n'
    '  </ssm:MappingEntry>\n'
    '  <ssm:MappingEntry source="x" target="y" suppressUnitConversion="true">\n'
    '    <ssc:LinearTransformation factor="-1" offset="1"/>\n'
    '  </ssm:MappingEntry>\n'
    '  <ssm:MappingEntry source="" target="template.only"/>')


def component_values(tmp_path, mapping: str, values: str = TYPED_SSV) -> dict:
    ssp = write_ssp(tmp_path / "one.ssp", {"SystemStructure.ssd": ONE_COMPONENT,
                                           "params/c.ssv": values, "params/c.ssm": mapping,
                                           "resources/c.fmu": b"not read here"})
    component = read_ssd(SspArchive(ssp)).system.elements["c"]
    return {v.name: v.value for v in component.parameters}


def test_the_mappings_here_are_standard():
    for text in (LINEAR_SSM, TABLES_SSM):
        ssp_schema("SystemStructureParameterMapping.xsd").validate(text)
    ssp_schema().validate(bound_with(INLINE))
    ssp_schema().validate(bound_with(FROM_FILE))
    ssp_schema().validate(ONE_COMPONENT)


def test_tables_a_linear_map_and_unmapped_names_keep_their_own(tmp_path, caplog):
    with caplog.at_level(logging.WARNING, logger="cosim.ssp"):
        values = component_values(tmp_path, TABLES_SSM)
    # mapped targets are the component's own names: no prefix; the unmapped 'kept' gets it
    assert values == {"mode": 20, "off": False, "y": -2.0, "p.kept": 7.0}
    assert isinstance(values["mode"], int) and values["off"] is False
    assert any("1 mapping entries with an empty source map nothing" in r.getMessage()
               for r in caplog.records)


@pytest.mark.parametrize("entry, problem", [
    ('<ssm:MappingEntry source="n" target="m"><ssc:IntegerMappingTransformation>'
     '<ssc:MapEntry source="1" target="10"/></ssc:IntegerMappingTransformation>'
     '</ssm:MappingEntry>', "has no ssc:MapEntry for the value 2"),
    ('<ssm:MappingEntry source="flag" target="m"><ssc:LinearTransformation factor="2"/>'
     '</ssm:MappingEntry>', "applies to Real and Integer values, not True"),
    ('<ssm:MappingEntry source="x" target="m"><ssc:EnumerationMappingTransformation>'
     '<ssc:MapEntry source="a" target="b"/></ssc:EnumerationMappingTransformation>'
     '</ssm:MappingEntry>', "EnumerationMappingTransformation is not supported"),
    ('<ssm:MappingEntry source="x" target=""/>', "has an empty target"),
])
def test_a_transformation_that_cannot_apply_names_its_entry(tmp_path, entry, problem):
    with pytest.raises(SspError) as caught:
        component_values(tmp_path, ssm(entry))
    message = str(caught.value)
    assert problem in message and "params/c.ssm:3:" in message, message
    assert "<MappingEntry source=" in message, message


def test_a_mapping_file_that_is_not_an_ssm_names_it(tmp_path):
    with pytest.raises(SspError, match=r"params/c.ssm:2: .*must be ssm:ParameterMapping"):
        component_values(tmp_path, TYPED_SSV)


# -- the hand-written SSP, run (slow) -------------------------------------------------------
@pytest.mark.needs_cc
@pytest.mark.slow
@pytest.mark.parametrize("mapping, members", [
    (INLINE, {}), (FROM_FILE, {"params/top.ssm": ssm(
        '<ssm:MappingEntry source="amp" target="source.source.amplitude[0]"/>')})])
def test_an_inline_and_a_file_mapping_rename_onto_the_fmus_variables(
        tmp_path, component_fmus, mapping, members):
    ssp = hand_ssp(tmp_path / "mapped.ssp", component_fmus, ssd=bound_with(mapping),
                   ssv=AMP_SSV)
    if members:
        write_ssp(ssp, {**members, **read_members(ssp)})
    diagram = load_diagram(ssp)
    # 'amp' mapped; the unmapped frequency keeps its own name (as without a mapping)
    assert diagram.blocks["source"].p.parameters == {"source.amplitude[0]": 1.5,
                                                     "source.frequency": 2.0}


@pytest.mark.needs_cc
@pytest.mark.slow
def test_a_linear_transformation_is_applied_and_one_source_feeds_two_targets(
        tmp_path, component_fmus):
    ssp = hand_ssp(tmp_path / "linear.ssp", component_fmus, ssd=bound_with(FROM_FILE),
                   ssv=AMP_SSV)
    write_ssp(ssp, {**read_members(ssp), "params/top.ssm": LINEAR_SSM})
    diagram = load_diagram(ssp, {"simulation.coupling": "jacobi"})
    assert diagram.blocks["source"].p.parameters["source.amplitude[0]"] == 3.5  # 2 x 1.5 + .5
    assert diagram.blocks["inner_scale"].p.parameters == {"scale.k[0]": 1.5}
    mapped = cosim.run(diagram)
    # the same values written straight into the parameter set, no mapping
    plain = ssv({"source.source.amplitude[0]": ("Real", "3.5"),
                 "source.source.frequency": ("Real", "2.0"),
                 "inner.scale.scale.k[0]": ("Real", "1.5")})
    direct = cosim.run(load_diagram(hand_ssp(tmp_path / "plain.ssp", component_fmus,
                                             ssv=plain), {"simulation.coupling": "jacobi"}))
    assert mapped.summary["status"] == direct.summary["status"] == "ok"
    wanted = direct["inner_scale.scale_y"]
    assert np.max(np.abs(wanted)) > 1.0
    np.testing.assert_array_equal(mapped["inner_scale.scale_y"], wanted)
    np.testing.assert_array_equal(mapped["source.source_d"], direct["source.source_d"])


@pytest.mark.needs_cc
@pytest.mark.slow
@pytest.mark.parametrize("target, problem", [
    ("source.source.nothing", "component 'source': its FMU has no variable 'source.nothing'"),
    ("nowhere.x", "parameter 'nowhere.x' names no element of system 'top'"),
])
def test_a_mapping_onto_an_unknown_parameter_is_exit_2_at_its_entry(
        tmp_path, cli, component_fmus, target, problem):
    text = ssm(f'<ssm:MappingEntry source="amp" target="{target}"/>')
    ssp = hand_ssp(tmp_path / "unknown.ssp", component_fmus, ssd=bound_with(FROM_FILE),
                   ssv=AMP_SSV)
    write_ssp(ssp, {**read_members(ssp), "params/top.ssm": text})
    code, out, err = cli("run", str(ssp), "--out", str(tmp_path / "run"))
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"cosim: error: {ssp}: params/top.ssm:3: <MappingEntry source=\"amp\" "
                          f"target=\"{target}\">: mapping target: "), err
    assert problem in err, err
    assert not (tmp_path / "run").exists()


def read_members(ssp) -> dict[str, bytes]:
    import zipfile
    with zipfile.ZipFile(ssp) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


@pytest.mark.parametrize("mapping, problem", [
    ('<ssd:ParameterMapping source="params/c.ssm"><ssm:ParameterMapping version="1.0"/>'
     '</ssd:ParameterMapping>', "either inline or a source, not both"),
    ('<ssd:ParameterMapping source="params/none.ssm"/>', "params/none.ssm is not in the "
     "archive"),
    ('<ssd:ParameterMapping source="http://x/c.ssm"/>', "URI scheme 'http'"),
    ('<ssd:ParameterMapping type="text/csv" source="params/c.ssm"/>',
     "parameter mapping type 'text/csv'"),
    ('<ssd:ParameterMapping/>', "needs a source (an .ssm file) or an inline"),
])
def test_a_bad_parameter_mapping_element_is_named_in_the_ssd(tmp_path, mapping, problem):
    ssd = ONE_COMPONENT.replace('<ssd:ParameterMapping source="params/c.ssm"/>', mapping)
    ssp = write_ssp(tmp_path / "bad.ssp", {"SystemStructure.ssd": ssd,
                                           "params/c.ssv": TYPED_SSV,
                                           "params/c.ssm": TABLES_SSM,
                                           "resources/c.fmu": b"not read here"})
    with pytest.raises(SspError) as caught:
        read_ssd(SspArchive(ssp))
    message = str(caught.value)
    assert problem in message and f"SystemStructure.ssd:{line_of(ssd, mapping)}:" in message, \
        message
