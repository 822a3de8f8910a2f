"""Escapes and control characters from a file: shown as escapes in messages, refused in a
title (an export writes XML), escaped by the C emitter and the XML writer by themselves."""
from __future__ import annotations

import shutil
import subprocess

import pytest
from lxml import etree

from cosim.codegen.c_emitter import _c_string
from cosim.fmi.exporter.model_description import _attrs
from tests.hostile import refused

ESC = "\x1b"


def test_an_escape_sequence_in_a_message_is_shown_escaped(tmp_path, cli):
    diagram = tmp_path / "esc.yaml"
    diagram.write_text('simulation: {t_end: 0.1, step: 0.01}\nblocks:\n'
                       '  a: {type: "\\e[2J\\e[31mgain\\u202e"}\nconnections: []\n')
    line = refused(cli("validate", diagram))
    assert ESC not in line and "\u202e" not in line
    assert r"\x1b[2J\x1b[31mgain\u202e" in line


@pytest.mark.parametrize("command", [["export-fmu", "--block", "g", "-o", "x.fmu"],
                                     ["export-ssp", "-o", "x.ssp"], ["validate"]])
def test_a_control_character_in_the_title_is_refused_before_any_export(tmp_path, cli,
                                                                       monkeypatch, command):
    diagram = tmp_path / "t.yaml"
    diagram.write_text('title: "Figure \\e]0;pwned\\a 2"\nsimulation: {t_end: 0.1, step: 0.01}\n'
                       'blocks:\n  c: {type: constant, value: [1.0]}\n  g: {type: gain, k: 2.0}\n'
                       'connections: [[c.y, g.u]]\n')
    monkeypatch.chdir(tmp_path)
    name, rest = command[0], command[1:]
    refused(cli(name, diagram, *rest), r"t\.yaml:1: title: holds the control character "
                                       r"'\\x1b' at position 7; a title is plain text")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.yaml"]


def test_xml_attributes_are_well_formed_whatever_they_hold():
    attributes = _attrs(description="x" + ESC + '&<"' + chr(0) + "y")
    element = etree.fromstring("<a" + attributes + "/>")
    assert element.get("description") == "x\ufffd&<\"\ufffdy"


C_CASES = ["plain", 'quote " backslash \\', "new\nline\r\t", "??= ??/ ??' trigraphs",
           "nul \x00 and esc \x1b", "é µ → 日本", "\\x41 then 1", "trailing ?"]


@pytest.mark.parametrize("text", C_CASES)
def test_c_strings_hold_only_printable_ascii(text):
    literal = _c_string(text)
    assert literal.startswith('"') and literal.endswith('"')
    assert all(0x20 <= ord(c) < 0x7f for c in literal)
    assert "??" not in literal and "\n" not in literal


@pytest.mark.needs_cc
def test_c_strings_compile_to_the_same_bytes(tmp_path):
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler")
    body = "".join(f"fwrite({_c_string(t)}, 1, sizeof({_c_string(t)}) - 1, stdout); "
                   f"putchar(0x1e);\n" for t in C_CASES)
    source = tmp_path / "s.c"
    source.write_text(f"#include <stdio.h>\nint main(void) {{\n{body}return 0;\n}}\n")
    subprocess.run([compiler, "-std=c99", "-trigraphs", "-Wall", "-Werror", "-o",
                    tmp_path / "s", source], check=True)
    out = subprocess.run([tmp_path / "s"], capture_output=True, check=True).stdout
    assert out.split(b"\x1e")[:-1] == [t.encode("utf-8") for t in C_CASES]
