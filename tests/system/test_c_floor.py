"""The benchmark's hand-written C loop computes the same Figure 2 run as cosim's master.

The master's default is the continuous coupling: the arm, the estimator and the actuator
integrated together as one ODE by one classic RK4 step per 1 ms, every output evaluated
again at each stage. benchmarks/c_floor/figure2_loop.c writes that scheme by hand (one
derivatives() over the stacked state, the same RK4 formulas as cosim.core.methods), so
only floating-point rounding may separate the two. It does, in three places where the C
loop writes what a person would write: 0.3 cos 3t and 0.9 sin 3t where the trajectory
block multiplies a*w = 0.1*3 = 0.30000000000000004 and a*w*w, and 2/(1+t) where the
disturbance block computes 2*(1/(1+t)).
Measured (2026-12-16, cc -O2, gcc 12.2, glibc, x86-64): max |q_C - q_master| = 1.7e-16
rad over the 20001 points, 59 % of them bit-identical (with those three written as the
blocks do, all 20001 are); the generated, compiled and interpreted engines give the same
q. The closed loop does not amplify rounding, so 1e-12 rad leaves a margin of four orders
for another compiler or libm, while a difference of scheme fails by far: the old Jacobi
floor (inputs held over the step, the actuator by its ZOH) is 2.9e-3 rad away.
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
    assert results.summary["coupling"] == "continuous"
    assert np.allclose(c_run[:, 0], results.time, atol=1e-9, rtol=0)
    assert np.max(np.abs(c_run[:, 1:] - np.asarray(results["plant.q"]))) < 1e-12
