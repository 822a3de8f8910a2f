"""A large C function written in parts of bounded size (cosim.codegen.c_chunks): the parts
hold at most CHUNK statements, split_parts moves them into their own translation units,
and a compiled run in parts gives the numbers of the same run as one function, bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.codegen import c_chunks
from cosim.codegen.c_chunks import PART_BEGIN, chunked_function, split_parts
from cosim.codegen.symbolic import constant, symbol
from cosim.loading.loader import diagram_from_text

SIGNATURE = "void f(const double *p, double t, const double *x, const double *u, double *y)"
ARGUMENTS = ("p", "t", "x", "u", "y")


def _chain(n: int) -> tuple[list, list[str]]:
    """y[k] = (x0 * 2 + 1) * 2 + 1 ... k times: each value feeds the next."""
    roots, value = [], symbol("x", 0)
    for _ in range(n):
        value = value * constant(2.0) + constant(1.0)
        roots.append(value)
    return roots, [f"y[{k}]" for k in range(n)]


def test_a_small_function_is_one_function():
    roots, targets = _chain(5)
    text = chunked_function("f", SIGNATURE, ARGUMENTS, roots, targets, chunk=50)
    assert PART_BEGIN not in text and text.startswith(SIGNATURE)


def test_a_large_function_is_written_in_parts_of_at_most_chunk_statements():
    roots, targets = _chain(40)             # 80 nodes
    text = chunked_function("f", SIGNATURE, ARGUMENTS, roots, targets, chunk=10)
    rest, units = split_parts(text, 3)
    assert len(units) == 3 and PART_BEGIN not in rest
    parts = [p for unit in units for p in unit.split("\n\n")[1:] if p.startswith("void f_part")]
    assert len(parts) == 8
    for part in parts:
        assert sum(line.startswith("    const double v") for line in part.splitlines()) <= 10
    # the parent calls each part in order, its values passing through s
    assert [line.strip() for line in rest.splitlines() if "f_part" in line and "(p," in line] \
        == [f"f_part{k}(p, t, x, u, y, s);" for k in range(8)]
    assert "s[" in units[0]


def test_constant_targets_get_parts_too():
    roots = [constant(float(k)) for k in range(25)]
    text = chunked_function("f", SIGNATURE, ARGUMENTS, roots,
                            [f"y[{k}]" for k in range(25)], chunk=10)
    assert text.count(PART_BEGIN) == 3


def _chain_yaml(n: int) -> str:
    lines = ["simulation: {t_end: 0.05, step: 0.001, engine: compiled, error_estimate: none}",
             "blocks:", "  source: {type: constant, value: [1.0]}"]
    connections, previous = [], "source.y"
    for i in range(n):
        kind = "{type: gain, k: [1.5]}" if i % 2 == 0 else \
            "{type: transfer_function, cutoff: 10.0, gain: 1.0, size: 1}"
        lines.append(f"  b{i}: {kind}")
        connections.append(f"  - [{previous}, b{i}.u]")
        previous = f"b{i}.y"
    return "\n".join(lines + ["connections:"] + connections
                     + ["record: [" + ", ".join(f"b{i}.y" for i in range(n)) + "]", ""])


@pytest.mark.needs_cc
@pytest.mark.slow
def test_a_compiled_run_in_parts_gives_the_numbers_of_one_function(tmp_path, monkeypatch):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    text = _chain_yaml(40)
    monkeypatch.setattr(c_chunks, "CHUNK", 10_000)
    whole = cosim.run(diagram_from_text(text))
    monkeypatch.setattr(c_chunks, "CHUNK", 7)
    parts = cosim.run(diagram_from_text(text))
    assert len(list((tmp_path / "cache").glob("*/part_*.c"))) >= 2
    assert list((tmp_path / "cache").glob("*/diagram.so"))
    for i in range(40):
        assert np.array_equal(whole[f"b{i}.y"], parts[f"b{i}.y"]), f"b{i}"
    assert float(np.max(np.abs(parts["b39.y"]))) > 0.0
