"""Hostile SSP and FMU archives through the command line: a member that would be written
outside its folder, a link member, a zip bomb; each a one-line error, exit 2, no traceback,
nothing written outside the target, nothing left in the cache."""
from __future__ import annotations

import zipfile

import pytest

from tests.hostile import refused, tree, zip_members
from tests.ssp_helpers import SSD_NAMESPACES

SSD = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {SSD_NAMESPACES} version="1.0" name="x">
  <ssd:System name="top"><ssd:Elements>
    <ssd:Component name="c" source="{{source}}"/>
  </ssd:Elements></ssd:System>
</ssd:SystemStructureDescription>
"""


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("COSIM_CACHE", str(folder))
    return folder


@pytest.mark.parametrize("member", ["//{victim}", "/{victim}", "../../victim", "C:/victim",
                                    "resources/../../victim"])
@pytest.mark.parametrize("command", ["validate", "run", "draw", "import-ssp"])
def test_an_ssp_member_outside_the_folder_is_refused(tmp_path, cli, cache, member, command,
                                                     monkeypatch):
    victim = tmp_path / "home" / ".bashrc"
    name = member.format(victim=str(victim).lstrip("/"))
    ssp = zip_members(tmp_path / "x.ssp", {"SystemStructure.ssd": SSD.format(source=name),
                                           name: b"echo owned\n"})
    monkeypatch.chdir(tmp_path)
    before = tree(tmp_path)
    extra = {"import-ssp": ["-o", tmp_path / "x.yaml"], "draw": ["-o", tmp_path / "x.svg"],
             "run": ["--out", tmp_path / "run"]}.get(command, [])
    refused(cli(command, ssp, *extra), r"x\.ssp: member .*(absolute|'\.\.'|drive letter)")
    assert not victim.exists()
    assert tree(tmp_path) == before                  # no output, no cache entry


def test_an_ssp_link_member_is_refused(tmp_path, cli, cache):
    ssp = zip_members(tmp_path / "x.ssp", {"SystemStructure.ssd": SSD.format(source="r/m.fmu")},
                      symlinks={"r/m.fmu": "/etc/passwd"})
    refused(cli("validate", ssp), r"member 'r/m\.fmu': a symbolic link")
    assert tree(cache) == set()


def test_an_ssp_zip_bomb_is_refused_and_the_limit_can_be_raised(tmp_path, cli, cache,
                                                                monkeypatch):
    ssp = zip_members(tmp_path / "x.ssp", {"SystemStructure.ssd": SSD.format(source="r/m.fmu"),
                                           "r/m.fmu": bytes(16 << 20)},
                      compression=zipfile.ZIP_DEFLATED)
    refused(cli("validate", ssp), r"member 'r/m\.fmu': compressed \d+ to 1 .*"
                                  r"COSIM_MAX_COMPRESSION_RATIO")
    monkeypatch.setenv("COSIM_MAX_COMPRESSION_RATIO", "1000000")
    monkeypatch.setenv("COSIM_MAX_MEMBER_BYTES", "1000")
    refused(cli("validate", ssp), r"16777216 bytes uncompressed \(limit 1000; set "
                                  r"COSIM_MAX_MEMBER_BYTES")
    assert tree(cache) == set()


def test_a_refused_ssp_leaves_nothing_in_the_cache(tmp_path, cli, cache):
    ssp = zip_members(tmp_path / "x.ssp", {"SystemStructure.ssd": SSD.format(source="r/m.fmu"),
                                           "r/m.fmu": b"not a zip"})
    refused(cli("validate", ssp), r"x\.ssp: .*m\.fmu")
    assert [p for p in tree(cache) if p.count("/") > 1] == []   # no extracted folder kept


def test_an_ssp_reference_outside_the_archive_is_refused(tmp_path, cli, cache):
    for source in ("/etc/passwd", "../../x.fmu"):
        ssp = zip_members(tmp_path / "x.ssp", {"SystemStructure.ssd": SSD.format(source=source)})
        refused(cli("validate", ssp), r"the reference .* (not a relative path|leaves the archive)")


@pytest.mark.parametrize("member", ["../evil.so", "/tmp/evil.so", "binaries\\evil.so"])
def test_an_fmu_member_outside_the_folder_is_refused(tmp_path, cli, write_yaml, member):
    fmu = zip_members(tmp_path / "m.fmu", {"modelDescription.xml": "<fmiModelDescription "
                                           "fmiVersion='2.0'/>", member: b"code"})
    diagram = write_yaml("""
        simulation: {t_end: 0.1, step: 0.01}
        blocks:
          m: {type: fmu, path: m.fmu}
        connections: []
        """)
    refused(cli("validate", diagram), r"FMU .*m\.fmu: member .*(absolute|'\.\.'|backslash)")


def test_an_fmu_declaring_too_many_variables_is_refused_before_fmpy_reads_it(
        tmp_path, cli, write_yaml, monkeypatch):
    variables = "".join(f'<ScalarVariable name="v{i}" valueReference="{i}"><Real/>'
                        f'</ScalarVariable>' for i in range(50))
    xml = (f'<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">'
           f'<ModelVariables>{variables}</ModelVariables></fmiModelDescription>')
    zip_members(tmp_path / "m.fmu", {"modelDescription.xml": xml})
    diagram = write_yaml("""
        simulation: {t_end: 0.1, step: 0.01}
        blocks:
          m: {type: fmu, path: m.fmu}
        connections: []
        """)
    monkeypatch.setenv("COSIM_MAX_FMU_VARIABLES", "10")
    refused(cli("validate", diagram), r"declares more than 10 variables \(limit 10; set "
                                      r"COSIM_MAX_FMU_VARIABLES")
    monkeypatch.setenv("COSIM_MAX_XML_BYTES", "100")
    refused(cli("validate", diagram), r"'modelDescription\.xml': \d+ bytes \(limit 100")


def test_a_quarter_million_variables_are_refused_at_the_default_limit_in_seconds(
        tmp_path, cli, write_yaml):
    import time

    variables = "".join(f'<ScalarVariable name="v{i}" valueReference="{i}"><Real/>'
                        f'</ScalarVariable>' for i in range(250_000))
    xml = (f'<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">'
           f'<ModelVariables>{variables}</ModelVariables></fmiModelDescription>')
    zip_members(tmp_path / "m.fmu", {"modelDescription.xml": xml},
                compression=zipfile.ZIP_DEFLATED)
    diagram = write_yaml("""
        simulation: {t_end: 0.1, step: 0.01}
        blocks:
          m: {type: fmu, path: m.fmu}
        connections: []
        """)
    started = time.perf_counter()
    refused(cli("validate", diagram), r"declares more than 200000 variables \(limit 200000")
    assert time.perf_counter() - started < 20   # issue 27: fmpy read a million in 40-75 s
