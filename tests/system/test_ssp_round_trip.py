"""Round trips through SSP: ``cosim export-ssp`` then ``cosim run X.ssp`` gives the YAML
run's numbers, under ``coupling: jacobi`` (co-simulation FMUs, inputs held over the step,
as the native blocks under jacobi) and the default continuous coupling (the components'
model-exchange interface, which joins the continuous system as the native blocks do);
``cosim import-ssp`` of our own export gives back an equivalent diagram that runs to the
same numbers. The small chain, and figure2 over 2 s.

The FMUs compute the blocks' own equations in C in the master's order of operations, so
only rounding differs: 1e-12 relative to each signal's largest value (measured: chain
4.4e-16 jacobi, 2.7e-15 continuous absolute).
"""
from __future__ import annotations

import numpy as np
import pytest
import yaml

import cosim
from cosim.loading.loader import load_diagram
from cosim.ssp.writer import default_components
from tests.ssp_helpers import CHAIN_YAML

pytestmark = [pytest.mark.needs_cc, pytest.mark.slow]
RELATIVE_TOLERANCE = 1e-12
QUICK = {"simulation.error_estimate": "none"}


def exported(cli, yaml_path, *extra):
    out = yaml_path.with_suffix(".ssp")
    code, _, err = cli("export-ssp", str(yaml_path), "-o", str(out), "-q", *extra)
    assert code == 0, err
    return out


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    from cosim.cli.main import main
    folder = tmp_path_factory.mktemp("chain")
    path = folder / "chain.yaml"
    path.write_text(CHAIN_YAML)
    assert main(["export-ssp", str(path), "-o", str(folder / "chain.ssp"), "-q"]) == 0
    return path, folder / "chain.ssp"


@pytest.fixture(scope="module")
def figure2(figure2_yaml, tmp_path_factory):
    from cosim.cli.main import main
    out = tmp_path_factory.mktemp("figure2") / "figure2.ssp"
    assert main(["export-ssp", str(figure2_yaml), "-o", str(out), "-q",
                 "--set", "simulation.t_end=2.0"]) == 0
    return out


def assert_same_numbers(native, diagram, through_ssp, components):
    """Every output element of the native run against its connector in the SSP run."""
    group_of = {b: g for g, blocks in components.items() for b in blocks}
    worst = 0.0
    for name, block in diagram.blocks.items():
        for port in block.output_ports:
            for i in range(port.size):
                mine = native[f"{name}.{port.name}"][:, i]
                theirs = through_ssp[f"{group_of[name]}.{name}_{port.name}"][:, i]
                scale = max(np.max(np.abs(mine)), 1e-300)
                difference = float(np.max(np.abs(mine - theirs)))
                worst = max(worst, difference / scale)
                assert difference <= RELATIVE_TOLERANCE * scale, (name, port.name, i, difference)
    return worst


@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_chain_round_trip(chain, coupling):
    yaml_path, ssp = chain
    values = dict(QUICK, **{"simulation.coupling": coupling})
    diagram = load_diagram(yaml_path, values)
    native = cosim.run(diagram)
    through_ssp = cosim.run(load_diagram(ssp, values))
    assert through_ssp.summary["status"] == "ok"
    assert np.array_equal(native.time, through_ssp.time)
    components = default_components(diagram, diagram.check())
    print(coupling, assert_same_numbers(native, diagram, through_ssp, components))


@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_figure2_round_trip(figure2, figure2_yaml, coupling):
    values = dict(QUICK, **{"simulation.coupling": coupling, "simulation.t_end": 2.0})
    diagram = load_diagram(figure2_yaml, values)
    diagram.record = None
    native = cosim.run(diagram)
    through_ssp = cosim.run(load_diagram(figure2, values))
    assert through_ssp.summary["status"] == "ok"
    components = default_components(diagram, diagram.check())
    assert len(components) == 5
    print(coupling, assert_same_numbers(native, diagram, through_ssp, components))


def test_import_ssp_of_our_export_is_an_equivalent_diagram(chain, tmp_path, cli):
    yaml_path, ssp = chain
    out = tmp_path / "imported" / "chain.yaml"
    out.parent.mkdir()
    code, _, err = cli("import-ssp", str(ssp), "-o", str(out))
    assert code == 0, err
    data = yaml.safe_load(out.read_text())
    assert (out.parent / "chain_fmus" / "resources" / "lag.fmu").is_file()
    code, _, err = cli("validate", str(out))           # the JSON schema, then the wiring
    assert code == 0, err
    assert data["blocks"]["lag"] == {
        "type": "fmu", "path": "chain_fmus/resources/lag.fmu", "interface": "cs",
        "inputs": {"lag_u": ["lag.u[0]"]},
        "outputs": {"lag_y": ["lag.y[0]"], "scale_y": ["scale.y[0]"]},
        "parameters": {"scale.k[0]": 3.0}}
    assert data["blocks"]["source"]["parameters"] == {"source.amplitude[0]": 2.0,
                                                      "source.frequency": 3.0}
    assert data["connections"] == [["source.source_d", "lag.lag_u"]]
    assert data["simulation"] == {"step": 0.01, "substeps": 1, "coupling": "jacobi",
                                  "error_estimate": "none", "algebraic_loops": "refuse",
                                  "t_start": 0.0, "t_end": 1.0}
    imported = cosim.run(load_diagram(out))
    direct = cosim.run(load_diagram(ssp))
    for signal in ("lag.scale_y", "lag.lag_y", "source.source_d"):
        assert np.array_equal(imported[signal], direct[signal])
    native = cosim.run(load_diagram(yaml_path))
    assert np.max(np.abs(imported["lag.scale_y"][:, 0] - native["scale.y"][:, 0])) < 1e-12


def test_fmi3_co_simulation_export_round_trip(chain, tmp_path, cli):
    """--fmi 3 --interface cs: FMI 3 FMUs in the SSP; under jacobi the same numbers."""
    yaml_path, _ = chain
    out = tmp_path / "chain3.ssp"
    code, _, err = cli("export-ssp", str(yaml_path), "-o", str(out), "--fmi", "3",
                       "--interface", "cs", "-q")
    assert code == 0, err
    diagram = load_diagram(out)
    assert {b.fmu.version for b in diagram.blocks.values()} == {3}
    assert {b.interface for b in diagram.blocks.values()} == {"cs"}
    native_diagram = load_diagram(yaml_path)
    worst = assert_same_numbers(cosim.run(native_diagram), native_diagram, cosim.run(diagram),
                                {"source": ["source"], "lag": ["lag", "scale"]})
    assert worst <= RELATIVE_TOLERANCE


def test_import_ssp_of_figure2_has_figure2s_connections_across_components(figure2, figure2_yaml,
                                                                           tmp_path, cli):
    """Every connection of figure2 between two components, and no other, comes back, with
    the components' vector ports; the parameters are figure2's values."""
    out = tmp_path / "figure2.yaml"
    code, _, err = cli("import-ssp", str(figure2), "-o", str(out), "-q")
    assert code == 0, err
    data = yaml.safe_load(out.read_text())
    native = load_diagram(figure2_yaml)
    group_of = {b: g for g, blocks in default_components(native, native.check()).items()
                for b in blocks}
    expected = []
    for c in native.connections:
        if group_of[c.source.block] != group_of[c.target.block]:
            source = f"{group_of[c.source.block]}.{c.source.block}_{c.source.port}"
            expected.append([source, f"{group_of[c.target.block]}.{c.target.block}_"
                                      f"{c.target.port}"])
    assert sorted(data["connections"]) == sorted(expected) and len(expected) == 12
    plant = data["blocks"]["plant"]["parameters"]
    assert plant["plant.m1"] == native.blocks["plant"].p.m1
    assert plant["plant.q0[1]"] == native.blocks["plant"].p.q0[1]


def test_an_edited_ssv_value_changes_the_run_as_the_yaml_change_would(chain, tmp_path):
    """The exported .ssv values equal the FMUs' built-in start values, so the round trips
    alone cannot tell whether bindings are applied: here lag.ssv's scale.k[0] is edited
    in the archive (3 -> 5) and the run must be the YAML diagram's with k: 5."""
    import zipfile

    yaml_path, ssp = chain
    edited = tmp_path / "edited.ssp"
    with zipfile.ZipFile(ssp) as source, zipfile.ZipFile(edited, "w") as target:
        for info in source.infolist():
            data = source.read(info)
            if info.filename == "resources/lag.ssv":
                assert b'<ssv:Real value="3.0"/>' in data
                data = data.replace(b'<ssv:Real value="3.0"/>', b'<ssv:Real value="5.0"/>')
            target.writestr(info, data)
    through_ssp = cosim.run(load_diagram(edited))
    native = cosim.run(load_diagram(yaml_path, {"scale.k": 5.0}))
    unedited = cosim.run(load_diagram(ssp))
    scale = np.max(np.abs(native["scale.y"]))
    assert np.max(np.abs(through_ssp["lag.scale_y"][:, 0] - native["scale.y"][:, 0])) \
        <= RELATIVE_TOLERANCE * scale
    assert np.allclose(through_ssp["lag.scale_y"], unedited["lag.scale_y"] * 5.0 / 3.0,
                       rtol=1e-12, atol=1e-15)
