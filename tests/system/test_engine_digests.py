"""figure2's results.csv, bit for bit, in every engine: the same as before the engine was
split into layers (digests taken at commit 2506c75, the last flat layout, on this project's
Linux x86-64 machine with the locked dependencies of that day).

The generated, interpreted and compiled engines perform the same floating-point operations
in the same order, so their files are identical to each other; the monolithic LSODA solve
and Gauss-Seidel coupling are different computations with digests of their own. A digest
that changes means a number changed: if that is intended (a new method, say), say so in
the commit and take the new digest; a change of scipy or libm can also move the last bits
of the monolithic and transcendental results.
"""
from __future__ import annotations

import hashlib

import pytest

import cosim

#: sha256 of results.csv of diagrams/figure2.yaml (0..20 s, 1 ms) before the layering
BEFORE = {
    "jacobi": "a0a0b10e1da31590350685cbc046339ac7bf601f73d0b98d8f074d2f7d77d18b",
    "gauss-seidel": "4169b1a1e11dd344e864c6f4c5925a48a83e5dabcf188d563b9ff9bdc78147bb",
    "monolithic": "4c1689cb107f983794ded5c2519cca20d81b98eba330892f8f0ad0bae682ffaf",
    "substeps 2": "dd1f6c8f6bce8848a8ede8cc7f689fc7f41112e5f956e4a26bc71615ce4d4480",
}

CASES = [
    ("jacobi", {"simulation.engine": "generated"}),
    ("jacobi", {"simulation.engine": "interpreted"}),
    pytest.param("jacobi", {"simulation.engine": "compiled"}, marks=pytest.mark.needs_cc),
    ("gauss-seidel", {"simulation.coupling": "gauss-seidel"}),
    ("monolithic", {"simulation.solver": "monolithic"}),
    ("substeps 2", {"simulation.substeps": 2}),
]


@pytest.mark.slow
@pytest.mark.parametrize("expected, overrides", CASES,
                         ids=["generated", "interpreted", "compiled", "gauss-seidel",
                              "monolithic", "substeps-2"])
def test_results_csv_is_bitwise_what_it_was(figure2_yaml, tmp_path, expected, overrides):
    diagram = cosim.load(figure2_yaml, overrides)
    results = cosim.run(diagram)
    assert results.summary["status"] == "ok"
    results.write_csv(tmp_path / "results.csv")
    digest = hashlib.sha256((tmp_path / "results.csv").read_bytes()).hexdigest()
    assert digest == BEFORE[expected], f"{overrides}: results.csv changed"
