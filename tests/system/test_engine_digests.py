"""figure2's results.csv, bit for bit, in every engine and coupling.

The held-input couplings (Jacobi, Gauss-Seidel) give the same files as before the engine
was split into layers (digests taken at commit 2506c75, the
last flat layout, on this project's Linux x86-64 machine with the locked dependencies of
that day): the continuous coupling, which became the default afterwards, left them alone.
The continuous coupling's digests were taken when it was introduced (2026-12-16), and
the monolithic solve's when its LSODA went from solve_ivp to odeint (same day).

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

#: sha256 of results.csv of diagrams/figure2.yaml (0..20 s, 1 ms)
DIGESTS = {
    "continuous": "fb9735e5ce07d601f34b85a389261d3e2374d855ce449953a6799c091094904b",
    "continuous, substeps 2": "30b10f219a13db0aa1b1062a447ff134a832caa7fb2e1ec864697a97d36dc227",
    # LSODA through odeint (stepping to the grid in Fortran) since 2026-12-16; before, through
    # solve_ivp: 4c1689cb...ffaf (the two differ by 1.5e-7 at rtol 1e-8)
    "monolithic": "a7eb7b16ea420f4ca5135e9dfc7248f887d0d5682392f9252819930cb5ffb268",
    # unchanged since 2506c75:
    "jacobi": "a0a0b10e1da31590350685cbc046339ac7bf601f73d0b98d8f074d2f7d77d18b",
    "gauss-seidel": "4169b1a1e11dd344e864c6f4c5925a48a83e5dabcf188d563b9ff9bdc78147bb",
    "jacobi, substeps 2": "dd1f6c8f6bce8848a8ede8cc7f689fc7f41112e5f956e4a26bc71615ce4d4480",
}
JACOBI = {"simulation.coupling": "jacobi"}

CASES = [
    ("continuous", {"simulation.engine": "generated"}),
    ("continuous", {"simulation.engine": "interpreted"}),
    pytest.param("continuous", {"simulation.engine": "compiled"}, marks=pytest.mark.needs_cc),
    ("continuous, substeps 2", {"simulation.substeps": 2}),
    ("jacobi", {**JACOBI, "simulation.engine": "generated"}),
    ("jacobi", {**JACOBI, "simulation.engine": "interpreted"}),
    pytest.param("jacobi", {**JACOBI, "simulation.engine": "compiled"},
                 marks=pytest.mark.needs_cc),
    ("gauss-seidel", {"simulation.coupling": "gauss-seidel"}),
    ("monolithic", {"simulation.solver": "monolithic"}),
    ("jacobi, substeps 2", {**JACOBI, "simulation.substeps": 2}),
]


@pytest.mark.slow
@pytest.mark.parametrize("expected, overrides", CASES,
                         ids=["generated", "interpreted", "compiled", "substeps-2",
                              "jacobi-generated", "jacobi-interpreted", "jacobi-compiled",
                              "gauss-seidel", "monolithic", "jacobi-substeps-2"])
def test_results_csv_is_bitwise_what_it_was(figure2_yaml, tmp_path, expected, overrides):
    diagram = cosim.load(figure2_yaml, {**overrides, "simulation.error_estimate": "none"})
    results = cosim.run(diagram)
    assert results.summary["status"] == "ok"
    results.write_csv(tmp_path / "results.csv")
    digest = hashlib.sha256((tmp_path / "results.csv").read_bytes()).hexdigest()
    assert digest == DIGESTS[expected], f"{overrides}: results.csv changed"
