"""YAML with the line of every value."""
from __future__ import annotations

import pytest

from cosim.core.errors import DiagramError
from cosim.loading.yamlsource import parse_yaml


def test_lines_of_values_and_keys():
    data, lines = parse_yaml("a:\n  b: 1\n  c: [1, 2]\nx:\n  - y: 2\n", "f.yaml")
    assert data == {"a": {"b": 1, "c": [1, 2]}, "x": [{"y": 2}]}
    assert lines.line("a", "c", 1) == 3
    assert lines.line("x", 0, "y") == 5
    assert lines.key_line("a", "b") == 2
    assert lines.line("a", "missing") == lines.line("a")


def test_duplicate_keys_are_an_error():
    with pytest.raises(DiagramError, match="duplicate key 'b'") as error:
        parse_yaml("a:\n  b: 1\n  b: 2\n", "f.yaml")
    assert error.value.line == 3


def test_syntax_error_has_a_line():
    with pytest.raises(DiagramError, match="YAML syntax error") as error:
        parse_yaml("a: 1\nb: [1, 2\nc: 3\n", "f.yaml")
    assert error.value.line is not None and error.value.file == "f.yaml"
