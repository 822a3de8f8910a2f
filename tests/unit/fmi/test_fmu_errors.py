"""Bad FMUs and bad FMU blocks: `cosim run` exits 2 with one line naming the file, the
YAML line and what is wrong; `cosim inspect` likewise (tests/unit/cli/test_cli_inspect.py)."""
from __future__ import annotations

import re
import zipfile
from pathlib import Path

import pytest

from cosim.cli.main import main
from tests.fmu_helpers import build_fmu, compiler, model_xml, zip_fmu

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]

DIAGRAM = """\
simulation: {{t_end: 0.01, step: 0.001}}
blocks:
  src: {{type: constant, value: {value}}}
  f:
    type: fmu
    path: {path}
{extra}
connections:
  - [src.y, f.u]
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("bad")
    build_fmu("filter_cs", folder)
    return folder


def run_error(folder: Path, path: str, extra: str = "", value: str = "[1.0]",
              capsys=None, located: bool = True) -> str:
    """Run a diagram with one FMU block; return the one error line (exit status 2)."""
    diagram = folder / "d.yaml"
    diagram.write_text(DIAGRAM.format(path=path, extra=extra, value=value))
    capsys.readouterr()
    assert main(["run", str(diagram), "--out", str(folder / "out")]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    if located:                 # found while loading: the YAML file and line come first
        assert lines[0].startswith(f"cosim: error: {diagram}:")
    return lines[0]


def yaml_line(message: str) -> int:
    return int(re.match(r"cosim: error: [^:]+:(\d+):", message).group(1))


def test_missing_file(folder, capsys):
    message = run_error(folder, "nowhere/missing.fmu", capsys=capsys)
    assert "missing.fmu: file not found" in message and yaml_line(message) == 4


def test_not_a_zip(folder, capsys):
    (folder / "text.fmu").write_text("this is not an FMU\n")
    assert "text.fmu: is not an FMU (not a zip archive)" in run_error(folder, "text.fmu",
                                                                     capsys=capsys)


def test_zip_without_model_description(folder, capsys):
    with zipfile.ZipFile(folder / "empty.fmu", "w") as archive:
        archive.writestr("binaries/linux64/x.so", b"")
    assert "empty.fmu: has no modelDescription.xml" in run_error(folder, "empty.fmu",
                                                                capsys=capsys)


def test_malformed_model_description(folder, capsys):
    zip_fmu(folder / "broken.fmu", "<fmiModelDescription fmiVersion='2.0'", {})
    message = run_error(folder, "broken.fmu", capsys=capsys)
    assert "broken.fmu: invalid modelDescription.xml" in message


def test_model_description_against_the_schema(folder, capsys):
    xml = model_xml("filter_cs").replace('causality="input"', 'causality="sideways"')
    zip_fmu(folder / "schema.fmu", xml, {})
    message = run_error(folder, "schema.fmu", capsys=capsys)
    assert "schema.fmu: invalid modelDescription.xml" in message and "sideways" in message


def test_fmi_1(folder, capsys):
    xml = '<?xml version="1.0"?><fmiModelDescription fmiVersion="1.0" modelName="old" ' \
          'modelIdentifier="old" guid="{1}" numberOfContinuousStates="0" ' \
          'numberOfEventIndicators="0"/>'
    zip_fmu(folder / "old.fmu", xml, {})
    message = run_error(folder, "old.fmu", capsys=capsys)
    assert "old.fmu: is an FMI 1.0 FMU; only FMI 2.0 and 3.0 are supported" in message


def test_no_interface_of_the_kind_asked(folder, capsys):
    message = run_error(folder, "filter_cs.fmu", "    interface: me", capsys=capsys)
    assert "filter_cs.fmu: has no Model Exchange interface (it offers Co-Simulation)" in message


def test_no_binary_for_this_platform(folder, capsys):
    build_fmu("filter_cs", folder, platform="win64", name="windows_only")
    message = run_error(folder, "windows_only.fmu", capsys=capsys)
    assert "windows_only.fmu: has no binary for this platform" in message
    assert "binaries for: win64" in message


def test_mapped_variable_does_not_exist(folder, capsys):
    message = run_error(folder, "filter_cs.fmu", "    inputs: {u: [w]}", capsys=capsys)
    assert "filter_cs.fmu: port 'u': no variable 'w' (its inputs: u)" in message


def test_mapped_variable_of_the_wrong_causality(folder, capsys):
    message = run_error(folder, "filter_cs.fmu", "    inputs: {u: [y]}", capsys=capsys)
    assert "port 'u': variable 'y' has causality 'output', expected 'input'" in message


def test_size_mismatch_with_the_port_it_feeds(folder, capsys):
    message = run_error(folder, "filter_cs.fmu", "    inputs: {u: [u]}", value="[1.0, 2.0]",
                        capsys=capsys)
    assert "size mismatch: src.y has 2 element(s), f.u expects 1" in message
    assert yaml_line(message) == 9                       # the connection's line


def test_parameter_that_cannot_be_set(folder, capsys):
    message = run_error(folder, "filter_cs.fmu", "    parameters: {yd: 1.0}", capsys=capsys)
    assert "parameters: variable 'yd' (causality 'output'" in message
    assert "cannot be given a start value" in message


def test_unknown_parameter_and_wrong_type(folder, capsys):
    assert "parameters: no variable 'kk' (its parameters: u, y, k, T, d" in run_error(
        folder, "filter_cs.fmu", "    parameters: {kk: 1.0}", capsys=capsys)
    assert "parameters: 'k' is of type Real, got 'big'" in run_error(
        folder, "filter_cs.fmu", "    parameters: {k: big}", capsys=capsys)


def test_block_options(folder, capsys):
    assert "parameter 'interface' must be cs or me, got 'fmi'" in run_error(
        folder, "filter_cs.fmu", "    interface: fmi", capsys=capsys)
    assert "parameter 'colour' is unknown" in run_error(
        folder, "filter_cs.fmu", "    colour: red", capsys=capsys)


def test_fmu_that_refuses_to_instantiate(folder, capsys):
    xml = model_xml("filter_cs").replace("f001}", "ffff}")       # a GUID its binary rejects
    build_fmu("filter_cs", folder, xml=xml, name="wrong_guid")
    message = run_error(folder, "wrong_guid.fmu", capsys=capsys)
    # found when the run starts: the line of the block's entry all the same
    assert message.startswith(f"cosim: error: {folder / 'd.yaml'}:4: block 'f': FMU ")
    assert "wrong_guid.fmu: instantiation failed" in message


def test_a_broken_shared_library_is_found_when_loading_with_its_path_in_the_fmu(folder,
                                                                               capsys):
    broken = folder / "broken_binary.fmu"
    with zipfile.ZipFile(folder / "filter_cs.fmu") as good, \
            zipfile.ZipFile(broken, "w") as bad:
        for item in good.infolist():
            data = good.read(item)
            bad.writestr(item, b"not a shared library" if item.filename.endswith(".so")
                         else data)
    working_folder = Path.cwd()
    message = run_error(folder, "broken_binary.fmu", capsys=capsys)
    assert Path.cwd() == working_folder     # fmpy changes into the binary's folder to load
    assert yaml_line(message) == 4 and "cannot load its binary" in message
    assert "broken_binary.fmu:binaries/" in message and "cosim-fmu-" not in message
    assert not (folder / "out").exists()         # found before the run, nothing written
