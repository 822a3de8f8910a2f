"""Archive members from someone else: names confined to the extraction folder, links
refused, sizes bounded (cosim.core.archives, cosim.core.limits)."""
from __future__ import annotations

import os
import zipfile

import pytest

from cosim.core.archives import check_members, extract_members, private_folder
from cosim.core.errors import CosimError, UsageError
from cosim.core.limits import limit
from tests.hostile import tree, zip_members


def fail(problem: str) -> CosimError:
    return CosimError(problem)


ESCAPING = {
    "absolute": ("/etc/evil", "an absolute name"),
    "double slash": ("//abs/path", "an absolute name"),
    "drive letter": ("C:/Windows/evil.dll", "a drive letter"),
    "dot dot": ("../evil", r"a '\.\.'"),
    "dot dot inside": ("resources/../../evil", r"a '\.\.'"),
    "backslash": ("resources\\..\\..\\evil", "a backslash"),
}


@pytest.mark.parametrize("form", ESCAPING)
def test_a_member_name_that_leaves_the_folder_is_refused_before_anything_is_written(
        tmp_path, form):
    name, problem = ESCAPING[form]
    archive = zip_members(tmp_path / "a.zip", {"ok.txt": "fine", name: "evil"})
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(CosimError, match=problem):
        extract_members(archive, out, fail)
    assert tree(out) == set()                       # not even the good member
    assert not (tmp_path / "evil").exists()


def test_a_symbolic_link_member_is_refused(tmp_path):
    archive = zip_members(tmp_path / "a.zip", {"x": "1"}, symlinks={"link": "/etc/passwd"})
    with pytest.raises(CosimError, match="'link': a symbolic link"):
        extract_members(archive, tmp_path, fail)
    assert not (tmp_path / "link").exists()


def test_good_members_are_extracted_and_folders_made(tmp_path):
    archive = zip_members(tmp_path / "a.zip", {"binaries/linux64/m.so": b"\x7fELF",
                                               "modelDescription.xml": "<x/>"})
    (tmp_path / "out").mkdir()
    extract_members(archive, tmp_path / "out", fail)
    assert (tmp_path / "out/binaries/linux64/m.so").read_bytes() == b"\x7fELF"


def test_extraction_never_writes_through_a_planted_link(tmp_path):
    victim = tmp_path / "victim"
    victim.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "binaries").symlink_to(victim)
    archive = zip_members(tmp_path / "a.zip", {"binaries/m.so": b"code"})
    with pytest.raises(OSError):
        extract_members(archive, out, fail)
    assert tree(victim) == set()


def test_member_and_total_sizes_have_limits_that_an_environment_variable_raises(
        tmp_path, monkeypatch):
    archive = zip_members(tmp_path / "a.zip", {"a": b"x" * 3000, "b": b"y" * 3000})
    monkeypatch.setenv("COSIM_MAX_MEMBER_BYTES", "2000")
    with zipfile.ZipFile(archive) as opened:
        with pytest.raises(CosimError, match=r"'a': 3000 bytes uncompressed \(limit 2000; "
                                             r"set COSIM_MAX_MEMBER_BYTES to raise it\)"):
            check_members(opened, fail)
        monkeypatch.setenv("COSIM_MAX_MEMBER_BYTES", "4000")
        monkeypatch.setenv("COSIM_MAX_ARCHIVE_BYTES", "5000")
        with pytest.raises(CosimError, match="expand to more than 5000 bytes"):
            check_members(opened, fail)
        monkeypatch.setenv("COSIM_MAX_ARCHIVE_BYTES", "6000")
        assert len(check_members(opened, fail)) == 2


def test_a_zip_bomb_is_refused_by_its_compression_ratio(tmp_path, monkeypatch):
    archive = zip_members(tmp_path / "bomb.zip", {"zeros": bytes(8 << 20)},
                          compression=zipfile.ZIP_DEFLATED)
    with zipfile.ZipFile(archive) as opened:
        with pytest.raises(CosimError, match="compressed [0-9]+ to 1"):
            check_members(opened, fail)
        monkeypatch.setenv("COSIM_MAX_COMPRESSION_RATIO", "100000")
        check_members(opened, fail)


def test_a_limit_that_is_not_a_number_is_a_usage_error(monkeypatch):
    monkeypatch.setenv("COSIM_MAX_PORT_SIZE", "lots")
    with pytest.raises(UsageError, match="COSIM_MAX_PORT_SIZE='lots': expected a whole"):
        limit("port_size")


def test_a_private_folder_is_0700(tmp_path):
    folder = tmp_path / "cache"
    folder.mkdir(mode=0o755)
    os.chmod(folder, 0o755)
    private_folder(folder)
    assert folder.stat().st_mode & 0o777 == 0o700
