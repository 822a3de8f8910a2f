"""Units of ports and connections (cosim.core.units, with pint), in code and in YAML."""
from __future__ import annotations

import pytest

import cosim
from blocks import Constant, Gain
from cosim.cli.main import main
from cosim.core.diagram import Diagram
from cosim.core.units import UnitError, check_connection, conversion, set_units


@pytest.mark.parametrize("source, target, factor", [
    ("mm", "m", 0.001), ("N.m", "J", 1.0), ("rad/s", "1/s", 1.0), ("m/s2", "m/s**2", 1.0),
    ("kg.m2", "kg*m**2", 1.0), ("rad", "m", None), ("", "rad/s", None), ("deg", "rad", None),
])
def test_conversion_factors(source, target, factor):
    found = conversion(source, target)
    assert found == (None if factor is None else pytest.approx(factor, rel=1e-12))


def test_incompatible_units_and_offsets_are_errors():
    with pytest.raises(UnitError, match=r"incompatible units: m \(\[length\]\) into rad/s"):
        check_connection("m", "rad/s", "connection a.y -> b.u")
    with pytest.raises(UnitError, match="needs a conversion by 0.001: give the connection "
                                        "'scale: 0.001'"):
        check_connection("mm", "m", "connection a.y -> b.u")
    with pytest.raises(UnitError, match="differ by an offset"):
        conversion("degC", "K")
    check_connection("N.m", "J", "same dimension and scale")        # no error


def two_blocks(source_unit: str, target_unit: str) -> Diagram:
    diagram = Diagram()
    diagram.add(Constant("src", value=[1.0]), Gain("sink", k=[1.0]))
    set_units(diagram.blocks["src"], {"y": source_unit})
    set_units(diagram.blocks["sink"], {"u": target_unit})
    return diagram.connect("src.y", "sink.u")


def test_diagram_check_refuses_incompatible_units_and_accepts_unknown_ones():
    with pytest.raises(UnitError, match="connection src.y -> sink.u: incompatible units"):
        two_blocks("m", "rad/s").check()
    two_blocks("m", "").check()
    two_blocks("", "rad/s").check()
    two_blocks("rad", "m").check()                 # dimensionless connects to anything


def test_set_units_refuses_unknown_ports_and_units_and_a_declared_unit():
    block = Gain("g", k=[1.0])
    with pytest.raises(UnitError, match="no port 'z' \\(its ports: u, y\\)"):
        set_units(block, {"z": "m"})
    set_units(block, {"y": "m"})
    with pytest.raises(UnitError, match="port 'y' is in m .*cannot be given s"):
        set_units(block, {"y": "s"})


SCALED = """
simulation: {t_end: 0.1, step: 0.01}
blocks:
  src: {type: constant, value: [2.0], units: {y: mm}}
  sink: {type: gain, k: [1.0], units: {u: m}}
connections:
  - {from: src.y, to: sink.u, scale: 0.001}
"""


def test_a_scaled_connection_converts_through_a_gain(tmp_path):
    path = tmp_path / "scaled.yaml"
    path.write_text(SCALED)
    diagram = cosim.load(str(path))
    gain = diagram.blocks["sink_u_scale"]
    assert gain.p.k == [0.001]
    assert [p.unit for p in gain.input_ports + gain.output_ports] == ["mm", "m"]
    results = cosim.run(diagram)
    assert results["sink.y"][-1][0] == pytest.approx(0.002, rel=1e-12)
    assert results.unit("src.y") == "mm" and results.unit("sink_u_scale.y") == "m"


@pytest.mark.parametrize("change, line, message", [
    ((", scale: 0.001", ""), 7, "mm into m needs a conversion by 0.001"),
    (("scale: 0.001", "scale: 1000"), 7, "scale 1000 does not convert mm into m"),
    (("y: mm", "y: rad/s"), 7, "incompatible units: rad/s (1 / [time]) into m ([length])"),
    (("y: mm", "y: mmm"), 7, "unit 'mmm' is not a unit pint knows"),
    (("units: {u: m}", "units: [m]"), 5, "units: expected a mapping of port names"),
    (("scale: 0.001", "scale: fast"), 7, "scale must be a number"),
])
@pytest.mark.parametrize("command", ["validate", "run"])
def test_unit_mistakes_are_one_line_errors_with_the_line(tmp_path, capsys, change, line,
                                                          message, command):
    path = tmp_path / "bad.yaml"
    path.write_text(SCALED.replace(*change))
    argv = [command, str(path)] + (["--out", str(tmp_path / "run")] if command == "run" else [])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"bad.yaml:{line}: " in err
    # validate checks the file against the schema first, which finds a value of a wrong type
    schema_found = command == "validate" and ("[m]" in path.read_text()
                                              or "fast" in path.read_text())
    assert (("units" in err or "scale" in err) if schema_found else message in err), err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_figure2_torque_is_in_newton_metres():
    diagram = cosim.load("diagrams/figure2.yaml")
    assert diagram.blocks["torque"].output_ports[0].unit == "N.m"


def test_validate_reads_every_unit_even_one_no_connection_compares(tmp_path, capsys):
    path = tmp_path / "typo.yaml"
    path.write_text(SCALED.replace("units: {u: m}", "units: {y: mmm}").replace(
        ", scale: 0.001", ""))
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 0   # mm into ""
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "typo.yaml:5: block 'sink': port 'y': unit 'mmm' is not a unit pint knows" in err


def test_loading_figure2_does_not_import_pint():
    import os
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parents[3]
    code = ("import sys, cosim; cosim.load('diagrams/figure2.yaml'); "
            "print('pint' in sys.modules)")
    env = dict(os.environ, PYTHONPATH=str(root))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=root, env=env).stdout
    assert out.strip() == "False"


def test_connect_with_scale_in_python_is_the_yamls_scaled_connection(tmp_path):
    path = tmp_path / "scaled.yaml"
    path.write_text(SCALED)
    from_yaml = cosim.load(str(path))
    diagram = Diagram()
    diagram.add(Constant("src", value=[2.0]), Gain("sink", k=[1.0]))
    set_units(diagram.blocks["src"], {"y": "mm"})
    set_units(diagram.blocks["sink"], {"u": "m"})
    diagram.connect("src.y", "sink.u", scale=0.001)
    diagram.settings.t_end, diagram.settings.step = 0.1, 0.01
    gain = diagram.blocks["sink_u_scale"]
    assert type(gain) is type(from_yaml.blocks["sink_u_scale"]) and gain.p.k == [0.001]
    assert [p.unit for p in gain.input_ports + gain.output_ports] == ["mm", "m"]
    assert [str(c) for c in diagram.connections] == [str(c) for c in from_yaml.connections]
    results = cosim.run(diagram)
    assert results["sink.y"][-1][0] == pytest.approx(0.002, rel=1e-12)


@pytest.mark.parametrize("scale, message", [
    (1000.0, "connection src.y -> sink.u: scale 1000 does not convert mm into m"),
    ("fast", "connection src.y -> sink.u: scale must be a number, got 'fast'"),
    (True, "scale must be a number, got True")])
def test_connect_with_a_wrong_scale_in_python_is_refused(scale, message):
    diagram = Diagram()
    diagram.add(Constant("src", value=[2.0]), Gain("sink", k=[1.0]))
    set_units(diagram.blocks["src"], {"y": "mm"})
    set_units(diagram.blocks["sink"], {"u": "m"})
    with pytest.raises(cosim.DiagramError, match=message):
        diagram.connect("src.y", "sink.u", scale=scale)
    assert list(diagram.blocks) == ["src", "sink"] and not diagram.connections


def test_connect_with_scale_into_an_unknown_port_is_refused():
    diagram = Diagram()
    diagram.add(Constant("src", value=[2.0]), Gain("sink", k=[1.0]))
    with pytest.raises(cosim.DiagramError, match="block 'sink' has no input port 'v'"):
        diagram.connect("src.y", "sink.v", scale=2.0)


def test_half_a_pint_cache_file_falls_back_to_pints_own_definitions(tmp_path, monkeypatch):
    """A process reading pint's cache while another writes it (two test workers, a
    sweep's) sees a truncated pickle: the registry is read without the cache."""
    from cosim.core import units
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path))
    units._registry.cache_clear()
    units._registry()                           # writes the cache
    pickles = list((tmp_path / "pint").rglob("*.pickle"))
    assert pickles
    for path in pickles:
        path.write_bytes(path.read_bytes()[:len(path.read_bytes()) // 2])
    units._registry.cache_clear()
    units.quantity.cache_clear()
    try:
        assert units._registry().Quantity(1.0, "mm").to("m").magnitude == pytest.approx(1e-3)
    finally:
        units._registry.cache_clear()
        units.quantity.cache_clear()
