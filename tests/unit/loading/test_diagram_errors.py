"""Bad diagrams give a one-line error naming the file, the line and the offending name,
exit status 2, and no traceback (through the command line, as a user sees them)."""
from __future__ import annotations

import pytest

# A small valid diagram: a lag driven by a constant. Line numbers matter below.
VALID = """\
simulation:
  t_end: 0.1
  step: 0.01
blocks:
  source:
    type: constant
    value: [1.0]
  lag:
    type: transfer_function
    cutoff: 10.0
connections:
  - [source.y, lag.u]
"""


def variant(old: str, new: str) -> str:
    assert old in VALID
    return VALID.replace(old, new)


def check_error(cli, path, line, *fragments):
    code, out, err = cli("validate", path)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    message = lines[0]
    location = f"{path}:{line}:" if line else f"{path}"
    assert location in message, message
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_valid_diagram_passes(cli, write_yaml):
    code, out, err = cli("validate", write_yaml(VALID))
    assert code == 0 and "ok" in out and err == ""


def test_yaml_syntax_error(cli, write_yaml):
    path = write_yaml(variant("value: [1.0]", "value: [1.0"))
    check_error(cli, path, None, "YAML syntax error")


def test_unknown_block_type(cli, write_yaml):
    path = write_yaml(variant("type: constant", "type: konstant"))
    check_error(cli, path, 6, "unknown block type 'konstant'", "source")


def test_unknown_parameter(cli, write_yaml):
    path = write_yaml(variant("cutoff: 10.0", "cutoff: 10.0\n    cutof: 3"))
    check_error(cli, path, 11, "block 'lag'", "parameter 'cutof' is unknown")


def test_missing_parameter(cli, write_yaml):
    path = write_yaml(variant("    value: [1.0]\n", ""))
    check_error(cli, path, 5, "block 'source'", "parameter 'value' is missing")


def test_parameter_of_wrong_type(cli, write_yaml):
    path = write_yaml(variant("cutoff: 10.0", "cutoff: fast"))
    check_error(cli, path, 10, "parameter 'cutoff' must be a number", "'fast'")


@pytest.mark.parametrize("setting, value, fragment", [
    ("step", "-0.01", "'step' must be > 0"),
    ("t_end", "-1", "'t_end' must be greater than t_start"),
])
def test_setting_out_of_range(cli, write_yaml, setting, value, fragment):
    path = write_yaml(VALID.replace(f"  {setting}: " + ("0.01" if setting == "step" else "0.1"),
                                    f"  {setting}: {value}"))
    check_error(cli, path, 3 if setting == "step" else 2, fragment)


def test_unknown_setting(cli, write_yaml):
    path = write_yaml(variant("  step: 0.01", "  step: 0.01\n  stepp: 1"))
    check_error(cli, path, 4, "'stepp' is unknown")


def test_negative_mass(figure2_yaml, cli, write_yaml):
    path = write_yaml(figure2_yaml.read_text().replace("m1: 1.0", "m1: -1.0"))
    check_error(cli, path, line_of(path, "m1: -1.0"), "block 'plant'",
                "parameter 'm1' must be > 0, got -1")


def test_phi_not_positive(figure2_yaml, cli, write_yaml):
    path = write_yaml(figure2_yaml.read_text().replace("phi: [0.1, 0.1]", "phi: [0.1, 0.0]"))
    check_error(cli, path, line_of(path, "phi: [0.1, 0.0]"), "block 'vsc'",
                "parameter 'phi' must be > 0, got 0")


def test_unknown_port(cli, write_yaml):
    path = write_yaml(variant("[source.y, lag.u]", "[source.out, lag.u]"))
    check_error(cli, path, 12, "block 'source'", "no output port 'out'", "its outputs: y")


def test_unknown_block_in_connection(cli, write_yaml):
    path = write_yaml(variant("[source.y, lag.u]", "[sorce.y, lag.u]"))
    check_error(cli, path, 12, "unknown block 'sorce'")


def test_size_mismatch(cli, write_yaml):
    # a size written in the entry is kept (without it, the lag would take the width of
    # the signal: cosim.loading.sizes, tests/unit/loading/test_size_inference.py)
    path = write_yaml(variant("value: [1.0]", "value: [1.0, 2.0]").replace(
        "    cutoff: 10.0\n", "    cutoff: 10.0\n    size: 1\n"))
    check_error(cli, path, 13, "size mismatch", "source.y has 2", "lag.u expects 1")


def test_input_not_connected(cli, write_yaml):
    path = write_yaml(variant("  - [source.y, lag.u]\n", ""))
    check_error(cli, path, None, "input lag.u is not connected")


def test_input_connected_twice(cli, write_yaml):
    path = write_yaml(VALID + "  - [source.y, lag.u]\n")
    check_error(cli, path, 13, "input lag.u is connected twice")


def test_connection_into_an_output(cli, write_yaml):
    path = write_yaml(variant("[source.y, lag.u]", "[source.y, lag.y]"))
    check_error(cli, path, 12, "no input (it is an output) port 'y'")


def test_algebraic_loop_names_blocks_and_ports(cli, write_yaml):
    path = write_yaml("""
        blocks:
          a: {type: gain, k: [2.0]}
          b: {type: gain, k: [0.5]}
        connections:
          - [a.y, b.u]
          - [b.y, a.u]
        """)
    message = check_error(cli, path, None, "algebraic loop through blocks a, b")
    assert "a.y -> b.u" in message and "b.y -> a.u" in message


def test_unknown_section(cli, write_yaml):
    path = write_yaml(VALID + "conections: []\n")
    check_error(cli, path, 13, "unknown section 'conections'")


def test_missing_file(cli, tmp_path):
    code, _, err = cli("validate", tmp_path / "nope.yaml")
    assert code == 2 and "no such file" in err and len(err.strip().splitlines()) == 1


def test_bad_set_override(cli, write_yaml):
    path = write_yaml(VALID)
    code, _, err = cli("validate", path, "--set", "nosuch.k=1")
    assert code == 2 and "no block 'nosuch'" in err
    code, _, err = cli("validate", path, "--set", "lag.cutoff=-5")
    assert code == 2 and "parameter 'cutoff' must be > 0" in err


def test_bad_metric_signal(cli, write_yaml):
    path = write_yaml(VALID + "metrics:\n  m: {signal: lag.z, op: rms}\n")
    check_error(cli, path, 14, "metrics: 'm'", "no output port 'z'")


def test_usage_error_is_one_line(cli):
    code, _, err = cli("run")
    assert code == 2 and len(err.strip().splitlines()) == 1


def line_of(path, text: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)
