"""figure2's results.csv in every engine and coupling: bit for bit where our own code fixes
every operation, within a stated tolerance of a stored reference where a BLAS kernel
chosen by the CPU takes part.

- The continuous coupling (RK4 over the stacked state, the default) calls no BLAS: its
  files are compared bit for bit with digests taken when it was introduced (2026-12-16)
  (a change of libm can still move the last bits of transcendental results).
- The generated, interpreted and compiled engines perform the same floating-point
  operations in the same order, so their files are identical to each other, on any
  machine: compared bit for bit, engine against engine, in the same process.
- The held-input couplings (Jacobi, Gauss-Seidel) advance the linear actuator by its exact
  zero-order hold, whose matrices scipy's expm computes through BLAS; the monolithic solve
  runs LSODA, whose linear algebra is BLAS/LAPACK's. OpenBLAS picks its kernels by the CPU
  (AVX2, AVX-512, ...), so their last bits are the machine's, not ours: each is compared
  with a stored reference (tests/system/data/, every 100th row of the file taken on this
  project's machine, an AMD EPYC with OpenBLAS 0.3.31) within a tolerance relative to each
  column's largest value.

The tolerances, measured on that machine between its own kernel and OpenBLAS's Prescott
kernel (OPENBLAS_CORETYPE=Prescott, OPENBLAS_NUM_THREADS=1): the held-input couplings
differ by 5.9e-12 of a column's largest value (the CSV's 12 digits), the monolithic solve
by 1.4e-6 (LSODA at rtol 1e-8 takes other steps when a residual's last bit differs). The
tolerances, 1e-9 and 1e-5, sit well above those and well below what a real change moves:
Jacobi against Gauss-Seidel differ by 0.19, the continuous coupling against the
monolithic solve by 3.4e-4. ``test_the_suite_passes_with_another_blas_kernel`` runs this
file again under that other kernel and one BLAS thread.

A digest or reference that changes means a number changed: if that is intended (a new
method, say), say so in the commit and take the new one (``python -m
tests.system.test_engine_digests --write-references``).
"""
from __future__ import annotations

import hashlib
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cosim

DATA = Path(__file__).parent / "data"
#: every THIN-th row of results.csv is kept in a reference
THIN = 100

#: sha256 of results.csv of diagrams/figure2.yaml (0..20 s, 1 ms): no BLAS takes part
DIGESTS = {
    "continuous": "fb9735e5ce07d601f34b85a389261d3e2374d855ce449953a6799c091094904b",
    "continuous, substeps 2": "30b10f219a13db0aa1b1062a447ff134a832caa7fb2e1ec864697a97d36dc227",
}
JACOBI = {"simulation.coupling": "jacobi"}

#: the BLAS-dependent runs: (reference name, overrides, tolerance of a column's largest value)
REFERENCED = {
    "jacobi": (JACOBI, 1e-9),
    "jacobi-substeps-2": ({**JACOBI, "simulation.substeps": 2}, 1e-9),
    "gauss-seidel": ({"simulation.coupling": "gauss-seidel"}, 1e-9),
    "monolithic": ({"simulation.solver": "monolithic"}, 1e-5),
}

ENGINES = ["generated", "interpreted",
           pytest.param("compiled", marks=pytest.mark.needs_cc)]


def results_csv(figure2_yaml: Path, folder: Path, overrides: dict) -> Path:
    diagram = cosim.load(figure2_yaml, {**overrides, "simulation.error_estimate": "none"})
    results = cosim.run(diagram)
    assert results.summary["status"] == "ok"
    path = folder / f"results-{len(list(folder.iterdir()))}.csv"
    results.write_csv(path)
    return path


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def table(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path) as stream:
        names = stream.readline().strip().split(",")
    return names, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("expected, overrides", [
    ("continuous", {}), ("continuous, substeps 2", {"simulation.substeps": 2})])
def test_continuous_results_are_bitwise_what_they_were(figure2_yaml, tmp_path, engine,
                                                       expected, overrides):
    if engine != "generated" and overrides:
        pytest.skip("substeps: one engine is enough (the engines agree bitwise below)")
    path = results_csv(figure2_yaml, tmp_path, {**overrides, "simulation.engine": engine})
    assert digest(path) == DIGESTS[expected], f"{engine}, {overrides}: results.csv changed"


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["interpreted",
                                    pytest.param("compiled", marks=pytest.mark.needs_cc)])
def test_the_engines_agree_bitwise_with_the_held_input_coupling(figure2_yaml, tmp_path,
                                                                engine):
    generated = results_csv(figure2_yaml, tmp_path, {**JACOBI, "simulation.engine":
                                                     "generated"})
    other = results_csv(figure2_yaml, tmp_path, {**JACOBI, "simulation.engine": engine})
    assert digest(other) == digest(generated)


@pytest.mark.slow
@pytest.mark.parametrize("name", REFERENCED)
def test_blas_dependent_results_match_their_reference(figure2_yaml, tmp_path, name):
    overrides, tolerance = REFERENCED[name]
    names, values = table(results_csv(figure2_yaml, tmp_path, overrides))
    ref_names, reference = table(DATA / f"figure2-{name}.csv")
    assert names == ref_names
    thinned = values[::THIN]
    assert thinned.shape == reference.shape
    assert np.array_equal(thinned[:, 0], reference[:, 0])             # the times: exact
    scale = np.maximum(np.max(np.abs(reference), axis=0), 1e-12)
    worst = np.max(np.abs(thinned - reference) / scale, axis=0)
    assert np.all(worst <= tolerance), {n: f"{w:.2g}" for n, w in zip(names, worst)
                                        if w > tolerance}


@pytest.mark.slow
@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"),
                    reason="OPENBLAS_CORETYPE=Prescott names an x86-64 kernel")
@pytest.mark.skipif(os.environ.get("OPENBLAS_CORETYPE") is not None,
                    reason="already running under a chosen kernel")
def test_the_suite_passes_with_another_blas_kernel(repo_root):
    """This file's numeric tests again, in a process with OpenBLAS's generic Prescott
    kernel and one thread (on this project's machine that kernel moves the last bits of
    the held-input couplings and of LSODA: measured above)."""
    environment = {**os.environ, "OPENBLAS_CORETYPE": "Prescott", "OPENBLAS_NUM_THREADS": "1",
                   "PYTHONPATH": str(repo_root)}
    done = subprocess.run([sys.executable, "-m", "pytest", __file__, "-q", "-p", "no:cacheprovider",
                           "-k", "not another_blas_kernel", "-m", "not needs_cc"],
                          cwd=repo_root, env=environment, capture_output=True, text=True,
                          timeout=1800)
    assert done.returncode == 0, done.stdout[-3000:]


def write_references(figure2_yaml: Path) -> None:
    """Take the references again (after an intended change; say so in the commit)."""
    import tempfile

    DATA.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as folder:
        for name, (overrides, _) in REFERENCED.items():
            path = results_csv(figure2_yaml, Path(folder), overrides)
            lines = path.read_text().splitlines()
            (DATA / f"figure2-{name}.csv").write_text(
                "\n".join([lines[0], *lines[1::THIN]]) + "\n")


if __name__ == "__main__" and sys.argv[1:] == ["--write-references"]:
    write_references(Path(__file__).parents[2] / "diagrams" / "figure2.yaml")
