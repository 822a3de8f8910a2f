"""The benchmark's hand-written C loop computes the same Figure 2 run as cosim's master.

Same equations, Jacobi coupling, RK4 and ZOH at 1 ms: only floating-point rounding (a
different order of operations) may separate them, so 1e-12 rad over 20 s.
"""
import shutil
import subprocess

import numpy as np
import pytest

import cosim


@pytest.mark.needs_cc
@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler (cc)")
def test_c_floor_equals_master(repo_root, figure2_yaml, tmp_path):
    binary, trace = tmp_path / "figure2_loop", tmp_path / "trace.csv"
    source = repo_root / "benchmarks" / "c_floor" / "figure2_loop.c"
    subprocess.run(["cc", "-O2", "-o", str(binary), str(source), "-lm"], check=True)
    out = subprocess.run([str(binary), "1", str(trace)], check=True, capture_output=True,
                         text=True).stdout
    assert out.startswith("loop_time_median_s")
    c_run = np.loadtxt(trace, delimiter=",")
    results = cosim.run(cosim.load(figure2_yaml))
    assert np.allclose(c_run[:, 0], results.time, atol=1e-9, rtol=0)
    assert np.max(np.abs(c_run[:, 1:] - np.asarray(results["plant.q"]))) < 1e-12
