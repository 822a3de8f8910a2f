"""Hostile YAML: each refused before anything is built, in one line, exit 2, no traceback
(cosim.loading.yamlsource's screen, cosim.core.limits)."""
from __future__ import annotations

import subprocess
import sys
import time

import pytest

from tests.hostile import refused

HEADER = "simulation: {t_end: 0.1, step: 0.01}\n"


def laughs(levels: int = 9) -> str:
    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for level in range(1, levels):
        name, previous = chr(ord("a") + level), chr(ord("a") + level - 1)
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{previous}"] * 9) + "]")
    return "\n".join(lines) + "\n"


HOSTILE = {
    "billion laughs": (laughs(), r":\d+: the document's aliases expand to more than 1000000 "
                                 r"values \(limit 1000000; set COSIM_MAX_YAML_VALUES"),
    "recursive alias": (HEADER + "blocks: &a [*a]\n", r":2: the alias \*a refers to a value "
                                                      r"that contains it"),
    "deep nesting": (HEADER + "blocks: " + "[" * 20000 + "]" * 20000 + "\n",
                     r":2: lists and mappings nested more than 100 deep"),
    "5000-digit integer": (HEADER + "blocks: {g: {type: gain, k: " + "9" * 5000 + "}}\n",
                           r":2: a number of 5000 characters \(limit 100"),
    "list key": (HEADER + "? [a, b]\n: 1\n", r":2: a key must be a plain value .* not a list"),
    "map key": (HEADER + "? {a: 1}\n: 1\n", r":2: a key must be a plain value .* not a "
                                            r"mapping"),
    "python tag": ("title: !!python/name:os.system x\n", r":1: the tag '!!python/name:os\."
                                                         r"system' is not allowed"),
    "python object": ("title: !!python/object/apply:os.system [echo]\n",
                      r":1: the tag '!!python/object/apply:os\.system' is not allowed"),
    "local tag": ("title: !shell x\n", r":1: the tag '!shell' is not allowed"),
    "huge size": (HEADER + "blocks:\n  g: {type: gain, k: 2.0, size: 1000000000}\n"
                           "  c: {type: constant, value: [1.0]}\nconnections: [[c.y, g.u]]\n",
                  r":3: block 'g': parameter 'size' is 1000000000: more elements than a port "
                  r"may have \(limit 1000000; set COSIM_MAX_PORT_SIZE"),
}


@pytest.mark.parametrize("case", HOSTILE)
@pytest.mark.parametrize("command", ["validate", "run"])
def test_hostile_yaml_is_one_line_exit_2(tmp_path, cli, case, command):
    text, pattern = HOSTILE[case]
    diagram = tmp_path / "hostile.yaml"
    diagram.write_text(text)
    started = time.perf_counter()
    refused(cli(command, diagram, *(["--out", tmp_path / "run"] if command == "run" else [])),
            r"hostile\.yaml" + pattern)
    assert time.perf_counter() - started < 5.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hostile.yaml"]


def test_a_document_over_the_size_limit_is_refused_before_reading(tmp_path, cli, monkeypatch):
    diagram = tmp_path / "big.yaml"
    diagram.write_text(HEADER + "# " + "x" * 5000 + "\n")
    monkeypatch.setenv("COSIM_MAX_YAML_BYTES", "1000")
    refused(cli("validate", diagram), r"big\.yaml: the file has \d+ bytes \(limit 1000; set "
                                      r"COSIM_MAX_YAML_BYTES")


def test_limits_are_raised_by_their_environment_variable(tmp_path, cli, monkeypatch):
    diagram = tmp_path / "deep.yaml"
    diagram.write_text(HEADER + "title: " + "[" * 150 + "]" * 150 + "\n")
    refused(cli("validate", diagram), "nested more than 100 deep")
    monkeypatch.setenv("COSIM_MAX_YAML_DEPTH", "200")
    code, out, err = cli("validate", diagram)
    assert "nested" not in err and "Traceback" not in err


def test_billion_laughs_in_a_process_ends_at_once(tmp_path):
    diagram = tmp_path / "laughs.yaml"
    diagram.write_text(laughs())
    started = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "cosim", "validate", diagram],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert time.perf_counter() - started < 30
