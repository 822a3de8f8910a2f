"""SSPs as other tools write them (issue 25): a connection written from its input to its
output, a value bound to a system's input connector, libcosim's step annotation, a URI
scheme cosim does not read, a system without components. The hand-written SSP of
test_reading.py, changed in one place each time.
"""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.loading.loader import diagram_from_text, load_diagram
from tests.ssp_helpers import SSD_NAMESPACES, inline_parameters, ssp_schema, write_ssp
from tests.unit.ssp.test_reading import (  # noqa: F401  (component_fmus: a fixture)
    HAND_SSD,
    OPEN_SSD,
    TOP_SSV,
    component_fmus,
    hand_ssp,
    line_of,
)

pytestmark = [pytest.mark.needs_cc, pytest.mark.slow]

FORWARD = '<ssd:Connection startElement="lag" startConnector="lag.y[0]" endElement="scale" ' \
          'endConnector="scale.u[0]"/>'
BACKWARD = '<ssd:Connection startElement="scale" startConnector="scale.u[0]" ' \
           'endElement="lag" endConnector="lag.y[0]"/>'
#: source.d -> inner.in with in = 0.5 d + 0.25, written from in to d: d = 2 in - 0.5
TOP_FORWARD = '<ssd:Connection startElement="source" startConnector="source.d[0]" ' \
              'endElement="inner" endConnector="in">\n        <ssc:LinearTransformation ' \
              'factor="0.5" offset="0.25"/>'
TOP_BACKWARD = '<ssd:Connection startElement="inner" startConnector="in" ' \
               'endElement="source" endConnector="source.d[0]">\n        ' \
               '<ssc:LinearTransformation factor="2.0" offset="-0.5"/>'


def test_connections_written_end_to_start_run_as_written_start_to_end(tmp_path,
                                                                     component_fmus):
    assert FORWARD in HAND_SSD and TOP_FORWARD in HAND_SSD
    backward = HAND_SSD.replace(FORWARD, BACKWARD).replace(TOP_FORWARD, TOP_BACKWARD)
    ssp_schema().validate(backward)
    settings = {"simulation.coupling": "jacobi"}
    forward_run = cosim.run(load_diagram(hand_ssp(tmp_path / "f.ssp", component_fmus),
                                         settings))
    backward_diagram = load_diagram(hand_ssp(tmp_path / "b.ssp", component_fmus,
                                             ssd=backward), settings)
    maps = [b.p.coefficients for b in backward_diagram.blocks.values()
            if b.type_name == "polynomial"]
    assert len(maps) == 1 and list(maps[0]) == pytest.approx([0.25, 500.0])   # N.m -> mN.m
    # (x1000), then the written map turned around
    backward_run = cosim.run(backward_diagram)
    assert backward_run.summary["status"] == "ok"
    wanted = forward_run["inner_scale.scale_y"]
    assert np.max(np.abs(wanted)) > 1.0
    assert np.max(np.abs(backward_run["inner_scale.scale_y"] - wanted)) <= 1e-12 * np.max(
        np.abs(wanted))


def test_a_value_bound_to_the_systems_input_connector_is_applied(tmp_path, component_fmus):
    """ext (N.m) = 2 bound at the top: lag's input starts at 500 * 2 + 0.25 (the unit
    conversion and transformation on the way), as a constant 1000.25 into lag would."""
    ssv = TOP_SSV.replace('<ssv:Parameters>', '<ssv:Parameters><ssv:Parameter name="ext">'
                          '<ssv:Real value="2.0"/></ssv:Parameter>')
    ssp = hand_ssp(tmp_path / "bound.ssp", component_fmus, ssd=OPEN_SSD, ssv=ssv)
    diagram = load_diagram(ssp, {"simulation.coupling": "jacobi"})
    assert diagram.blocks["inner_lag"].p.parameters == {"lag.u[0]": pytest.approx(1000.25)}
    ours = cosim.run(diagram)
    assert ours.summary["status"] == "ok", ours.summary.get("message")
    reference = cosim.run(diagram_from_text("""\
simulation: {t_end: 1.0, step: 0.01, error_estimate: none, coupling: jacobi}
blocks:
  c: {type: constant, value: [1000.25]}
  lag: {type: transfer_function, cutoff: 5.0, size: 1}
  scale: {type: gain, k: 4.0, size: 1}
connections:
  - [c.y, lag.u]
  - [lag.y, scale.u]
"""))
    wanted = reference["scale.y"][:, 0]
    assert wanted[-1] > 1000.0
    assert np.max(np.abs(ours["inner_scale.scale_y"][:, 0] - wanted)) <= 1e-12 * wanted[-1]


def test_libcosims_step_annotation_is_the_default_step(tmp_path, component_fmus, caplog):
    annotated = HAND_SSD.replace(
        '<ssd:DefaultExperiment startTime="0.0" stopTime="1.0"/>',
        '<ssd:DefaultExperiment startTime="0.0" stopTime="1.0"><ssd:Annotations>'
        '<ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm xmlns:osp='
        '"http://opensimulationplatform.com/SSP/OSPAnnotations"><osp:FixedStepAlgorithm '
        'baseStepSize="0.02"/></osp:Algorithm></ssc:Annotation></ssd:Annotations>'
        '</ssd:DefaultExperiment>')
    assert annotated != HAND_SSD
    ssp = hand_ssp(tmp_path / "osp.ssp", component_fmus, ssd=annotated)
    with caplog.at_level("WARNING", logger="cosim.ssp"):
        diagram = load_diagram(ssp)
    assert diagram.settings.step == 0.02
    assert any("step 0.02 s from libcosim's osp:FixedStepAlgorithm" in r.getMessage()
               for r in caplog.records)
    assert load_diagram(hand_ssp(tmp_path / "plain.ssp", component_fmus)).settings.step != 0.02


@pytest.mark.parametrize("source", ["proxyfmu://localhost?file=resources/lag.fmu",
                                    "https://example.org/lag.fmu"])
def test_a_component_source_with_another_uri_scheme_is_refused(tmp_path, cli, component_fmus,
                                                               source):
    ssd = HAND_SSD.replace('source="resources/lag.fmu"', f'source="{source}"')
    ssp = hand_ssp(tmp_path / "proxy.ssp", component_fmus, ssd=ssd)
    code, _, err = cli("run", str(ssp), "--out", str(tmp_path / "run"))
    assert code == 2 and err.count("\n") == 1, err
    line = line_of(ssd, '<ssd:Component name="lag"')
    scheme = source.split(":")[0]
    assert f"{ssp}: SystemStructure.ssd:{line}: " in err
    assert f"has the URI scheme '{scheme}', which cosim does not read" in err


EMPTY_SSD = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {SSD_NAMESPACES} version="1.0" name="empty">
  <ssd:System name="nothing">
    <ssd:Elements/>
  </ssd:System>
</ssd:SystemStructureDescription>
"""


def test_a_system_without_components_is_one_line_and_import_writes_nothing(tmp_path, cli):
    ssp = write_ssp(tmp_path / "empty.ssp", {"SystemStructure.ssd": EMPTY_SSD})
    code, _, err = cli("run", str(ssp), "--out", str(tmp_path / "run"))
    assert code == 2 and err.count("\n") == 1, err
    assert f"{ssp}: SystemStructure.ssd:3: <System name=\"nothing\">: system 'nothing' holds " \
           f"no component" in err
    out = tmp_path / "imported" / "empty.yaml"
    code, _, err = cli("import-ssp", str(ssp), "-o", str(out))
    assert code == 2 and err.count("\n") == 1 and "holds no component" in err, err
    assert not out.exists()


# -- CS FMUs declaring no output dependencies, in a loop -------------------------------------
LOOP_SSD = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {SSD_NAMESPACES} version="1.0" name="loop">
  <ssd:System name="top">
    <ssd:Elements>
      <ssd:Component name="a" source="resources/undeclared.fmu" implementation="CoSimulation">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"/>
          <ssd:Connector name="y" kind="output"/>
        </ssd:Connectors>
        PARAMETERS
      </ssd:Component>
      <ssd:Component name="b" source="resources/undeclared.fmu" implementation="CoSimulation">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"/>
          <ssd:Connector name="y" kind="output"/>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
      <ssd:Connection startElement="b" startConnector="y" endElement="a" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="0.2"/>
</ssd:SystemStructureDescription>
"""

LOOP_YAML = """\
simulation: {{t_end: 0.2, step: 0.001, coupling: jacobi, error_estimate: none}}
blocks:
  a: {{type: fmu, path: {fmu}, parameters: {{y: 1.0}}{extra}}}
  b: {{type: fmu, path: {fmu}{extra}}}
connections:
  - [a.y, b.u]
  - [b.y, a.u]
"""


@pytest.fixture(scope="module")
def undeclared_fmus(tmp_path_factory):
    """filter_cs (y: no feedthrough) and a copy whose y lists no dependencies attribute
    (FMI 2.0: then it depends on every input)."""
    from tests.fmu_helpers import build_fmu, model_xml
    folder = tmp_path_factory.mktemp("undeclared")
    xml = model_xml("filter_cs")
    assert '<Unknown index="2" dependencies=""/>' in xml
    build_fmu("filter_cs", folder)
    build_fmu("filter_cs", folder, name="undeclared",
              xml=xml.replace('<Unknown index="2" dependencies=""/>', '<Unknown index="2"/>'))
    return folder


def loop_yaml(folder, fmu: str, extra: str = ""):
    return LOOP_YAML.format(fmu=folder / f"{fmu}.fmu", extra=f", {extra}" if extra else "")


def test_cs_fmus_without_declared_dependencies_in_a_jacobi_loop_run(tmp_path, undeclared_fmus,
                                                                    caplog):
    """libcosim runs this loop; cosim did not (y counted as fed through from u). Coupled at
    communication points they are read with the inputs of the step before: the numbers of
    the same FMUs declaring no feedthrough."""
    ssd = LOOP_SSD.replace("PARAMETERS", inline_parameters("start", {"y": ("Real", "1.0")}))
    ssp_schema().validate(ssd)
    ssp = write_ssp(tmp_path / "loop.ssp", {"SystemStructure.ssd": ssd,
                                           "resources/undeclared.fmu":
                                               undeclared_fmus / "undeclared.fmu"})
    with caplog.at_level("WARNING", logger="cosim.ssp"):
        diagram = load_diagram(ssp, {"simulation.coupling": "jacobi", "simulation.step": 0.001,
                                     "simulation.error_estimate": "none"})
    assert diagram.blocks["a"].p.output_dependencies == "declared_only"
    assert any("declare no dependencies" in r.getMessage() and "coupling jacobi" in
               r.getMessage() for r in caplog.records)
    ours = cosim.run(diagram)
    assert ours.summary["status"] == "ok", ours.summary.get("message")
    reference = cosim.run(diagram_from_text(loop_yaml(undeclared_fmus, "filter_cs")))
    assert np.max(np.abs(reference["a.y"])) > 0.5
    for block in ("a", "b"):
        assert np.array_equal(ours[f"{block}.y"], reference[f"{block}.y"]), block


def test_the_yaml_loop_needs_output_dependencies_declared_only(tmp_path, undeclared_fmus):
    from cosim.core.errors import AlgebraicLoopError
    with pytest.raises(AlgebraicLoopError):
        diagram_from_text(loop_yaml(undeclared_fmus, "undeclared")).check()
    run = cosim.run(diagram_from_text(loop_yaml(undeclared_fmus, "undeclared",
                                                "output_dependencies: declared_only")))
    reference = cosim.run(diagram_from_text(loop_yaml(undeclared_fmus, "filter_cs")))
    assert np.array_equal(run["a.y"], reference["a.y"])


def test_an_ssv_binding_survives_an_fmu_that_resets_in_setup_experiment(tmp_path):
    """quirks_cs applies its default k = 1 in fmi2SetupExperiment: the bound k = 3 is set
    after it (as libcosim and fmpy set it; before, the run gave y = 1 + t); the unconnected
    input u has the bound start value 1: y = k u + x = 3 + t."""
    from tests.fmu_helpers import build_fmu
    fmu = build_fmu("quirks_cs", tmp_path / "fmu")
    ssd = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {SSD_NAMESPACES} version="1.0" name="reset">
  <ssd:System name="top">
    <ssd:Elements>
      <ssd:Component name="q" source="resources/quirks_cs.fmu">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"/>
        </ssd:Connectors>
        {inline_parameters("values", {"k": ("Real", "3.0"), "u": ("Real", "1.0")})}
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="0.5"/>
</ssd:SystemStructureDescription>
"""
    ssp_schema().validate(ssd)
    ssp = write_ssp(tmp_path / "reset.ssp", {"SystemStructure.ssd": ssd,
                                            "resources/quirks_cs.fmu": fmu})
    run = cosim.run(load_diagram(ssp, {"simulation.step": 0.1,
                                       "simulation.error_estimate": "none"}))
    assert run.summary["status"] == "ok", run.summary.get("message")
    # u = 1 (its start value from the .ssv), k = 3: y = 3 + x, x = t
    assert np.allclose(run["q.y"][:, 0], 3.0 + run.time, atol=1e-12)


def test_libcosims_fixed_step_algorithm_couples_at_communication_points(tmp_path,
                                                                          undeclared_fmus,
                                                                          caplog):
    """libcosim's demo SSP has this shape (two 20-sim FMUs in a loop of outputs declaring no
    dependencies, an osp:FixedStepAlgorithm annotation): cosim refused it as an algebraic
    loop on its default continuous coupling. The annotation means libcosim's fixed-step
    algorithm, so the default coupling is jacobi (with a warning), and the loop runs with
    the numbers of the same FMUs declaring no feedthrough; simulation.coupling overrides."""
    from cosim.core.errors import AlgebraicLoopError
    ssd = LOOP_SSD.replace("PARAMETERS", inline_parameters("start", {"y": ("Real", "1.0")}))
    ssd = ssd.replace(
        '<ssd:DefaultExperiment startTime="0.0" stopTime="0.2"/>',
        '<ssd:DefaultExperiment startTime="0.0" stopTime="0.2"><ssd:Annotations>'
        '<ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm xmlns:osp='
        '"http://opensimulationplatform.com/SSP/OSPAnnotations"><osp:FixedStepAlgorithm '
        'baseStepSize="0.001"/></osp:Algorithm></ssc:Annotation></ssd:Annotations>'
        '</ssd:DefaultExperiment>')
    assert "osp:FixedStepAlgorithm" in ssd
    ssp_schema().validate(ssd)
    ssp = write_ssp(tmp_path / "osp_loop.ssp", {"SystemStructure.ssd": ssd,
                                               "resources/undeclared.fmu":
                                                   undeclared_fmus / "undeclared.fmu"})
    with caplog.at_level("WARNING", logger="cosim.ssp"):
        diagram = load_diagram(ssp, {"simulation.error_estimate": "none"})
    assert diagram.settings.coupling == "jacobi" and diagram.settings.step == 0.001
    assert any("coupling jacobi, as libcosim's osp:FixedStepAlgorithm" in r.getMessage()
               for r in caplog.records)
    ours = cosim.run(diagram)
    assert ours.summary["status"] == "ok", ours.summary.get("message")
    reference = cosim.run(diagram_from_text(loop_yaml(undeclared_fmus, "filter_cs")))
    assert np.max(np.abs(reference["a.y"])) > 0.5
    for block in ("a", "b"):
        assert np.array_equal(ours[f"{block}.y"], reference[f"{block}.y"]), block
    with pytest.raises(AlgebraicLoopError):
        load_diagram(ssp, {"simulation.coupling": "continuous"}).check()


def test_an_ssd_version_2_in_ssp1_namespaces_is_read_as_ssp1(tmp_path, component_fmus,
                                                             caplog, cli):
    """OMSimulator 3's test suite writes version="2.0" with SSP 1.0's namespaces and
    elements: read as 1.0 with a warning, the numbers of the version 1.0 file; another
    version is refused, naming it."""
    plain = cosim.run(load_diagram(hand_ssp(tmp_path / "v1.ssp", component_fmus)))
    two = HAND_SSD.replace('version="1.0" name="hand-written"',
                           'version="2.0" name="hand-written"')
    assert two != HAND_SSD
    with caplog.at_level("WARNING", logger="cosim.ssp"):
        diagram = load_diagram(hand_ssp(tmp_path / "v2.ssp", component_fmus, ssd=two))
    assert any("SSD version '2.0' in SSP 1.0's namespaces" in r.getMessage()
               for r in caplog.records)
    run = cosim.run(diagram)
    assert run.summary["status"] == "ok"
    for name in plain.columns()[0][1:]:
        assert np.array_equal(run[name], plain[name]), name
    three = HAND_SSD.replace('version="1.0" name="hand-written"',
                             'version="3.0" name="hand-written"')
    status, _, err = cli("validate", hand_ssp(tmp_path / "v3.ssp", component_fmus, ssd=three))
    assert status == 2 and "SSD version '3.0'" in err and "Traceback" not in err, err
