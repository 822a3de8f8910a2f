"""The cache's helper libraries (cosim/core/cache.py): built once, loaded only while their
bytes have the hash recorded when they were built."""
from __future__ import annotations

import ctypes
import stat

import pytest

from cosim.core import toolchain
from cosim.core.cache import cache_root, helper_library, trusted

pytestmark = pytest.mark.needs_cc

SOURCE = b"__attribute__((visibility(\"default\"))) int cosim_test_answer(void) { return 42; }\n"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_cache_root_follows_the_environment(cache):
    assert cache_root() == cache


def test_a_helper_library_is_built_once_into_a_private_folder(cache):
    library = helper_library("answer", SOURCE)
    assert ctypes.CDLL(str(library)).cosim_test_answer() == 42
    assert trusted(library)
    assert stat.S_IMODE(library.parent.stat().st_mode) == 0o700
    before = library.stat().st_mtime_ns
    assert helper_library("answer", SOURCE) == library      # the second use: no build
    assert library.stat().st_mtime_ns == before


def test_a_changed_library_is_built_again_not_loaded(cache):
    library = helper_library("answer", SOURCE)
    library.write_bytes(b"planted")                          # not the bytes it recorded
    assert not trusted(library)
    again = helper_library("answer", SOURCE)
    assert again == library and trusted(again)
    assert ctypes.CDLL(str(again)).cosim_test_answer() == 42


def test_another_source_is_another_library(cache):
    other = SOURCE.replace(b"42", b"7")
    assert helper_library("answer", other) != helper_library("answer", SOURCE)


def test_without_a_compiler_the_error_says_so(cache, monkeypatch):
    monkeypatch.setattr(toolchain, "find_c_compiler",
                        lambda: (_ for _ in ()).throw(toolchain.ExportError("no C compiler")))
    with pytest.raises(toolchain.ExportError, match="no C compiler"):
        helper_library("answer", SOURCE + b"\n")
