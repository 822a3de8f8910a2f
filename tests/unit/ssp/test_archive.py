"""The .ssp archive: members resolved, extracted once into the cache, errors named."""
from __future__ import annotations

import pytest

from cosim.core.errors import SspError
from cosim.ssp.archive import SspArchive
from tests.ssp_helpers import write_ssp


@pytest.fixture
def archive(tmp_path, monkeypatch):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    return SspArchive(write_ssp(tmp_path / "a.ssp", {"SystemStructure.ssd": "<x/>",
                                                    "resources/m.fmu": b"fmu bytes"}))


def test_extracted_once_and_made_whole_again(archive):
    folder = archive.extracted(["resources/m.fmu"])
    assert (folder / "resources/m.fmu").read_bytes() == b"fmu bytes"
    assert folder.parent.name == "ssp"
    assert archive.extracted(["resources/m.fmu"]) == folder
    (folder / "resources/m.fmu").unlink()                 # a damaged copy is replaced
    assert archive.extracted(["resources/m.fmu"]) == folder
    assert (folder / "resources/m.fmu").read_bytes() == b"fmu bytes"
    assert [p.name for p in folder.parent.iterdir()] == [folder.name]   # no temporary left


def test_a_truncated_copy_in_the_cache_is_replaced(archive):
    folder = archive.extracted(["resources/m.fmu"])
    (folder / "resources/m.fmu").write_bytes(b"fmu")          # cut short (a crash, a full disk)
    assert archive.extracted(["resources/m.fmu"]) == folder
    assert (folder / "resources/m.fmu").read_bytes() == b"fmu bytes"


def test_an_xml_syntax_error_names_line_and_column_once(tmp_path):
    bad = SspArchive(write_ssp(tmp_path / "b.ssp", {"p.ssv": "<a>\n<oops>"}))
    with pytest.raises(SspError) as raised:
        bad.read_xml("p.ssv")
    message = str(raised.value)
    assert "p.ssv:2: XML syntax error: " in message, message
    assert message.endswith("(column 7)") and ", line" not in message, message


def test_uris_resolve_relative_to_the_member(archive):
    assert archive.resolve("SystemStructure.ssd", "resources/m.fmu") == "resources/m.fmu"
    assert archive.resolve("sub/x.ssd", "../resources/./m.fmu") == "resources/m.fmu"
    assert archive.resolve("SystemStructure.ssd", "file:resources/m.fmu") == "resources/m.fmu"


def test_a_missing_member_is_named(archive):
    with pytest.raises(SspError, match=r"a\.ssp: has no params\.ssv"):
        archive.read_xml("params.ssv")
