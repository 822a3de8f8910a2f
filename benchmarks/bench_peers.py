"""Figure 2 (law 4, phi 0.1, actuator, from rest, 0..20 s, 1 ms) in cosim and in its peers.

One process, one run: cosim's generated loop (the default), cosim's interpreted master,
compiled mode (timed after a warm-up run that fills the compile cache), the monolithic
scipy LSODA solve (the accuracy reference), the hand-written C loop of
benchmarks/c_floor/figure2_loop.c (the floor, built once with cc -O2), and each installed
peer of benchmarks/peer_models (bdsim, python-control, PathSim; skipped with a note when
missing). Median of --runs runs for cosim and the C floor, of --peer-runs for the peers.

Columns: "loop" is the simulation loop alone (cosim's summary wall_time_s, the C program's
own clock_gettime median); "call" is the whole call (cosim.run, the peer's simulate(), for
the C floor the same as loop); loop/C and call/C are ratios to the C floor's loop; max |dq| is max over 5..20 s and both
joints of |q - q_ref| (rad), q_ref from LSODA at rtol 1e-12.

    python benchmarks/bench_peers.py [--runs 5] [--peer-runs 3] [--skip-peers]
"""
from __future__ import annotations

import argparse
import contextlib
import io
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import cosim  # noqa: E402
from benchmarks.peer_models import bdsim_model, control_model, pathsim_model  # noqa: E402

FIGURE2 = HERE.parent / "diagrams" / "figure2.yaml"
C_SOURCE = HERE / "c_floor" / "figure2_loop.c"
NO_ESTIMATE = {"simulation.error_estimate": "none"}
OURS = {
    "cosim generated loop (default)": {},
    "cosim generated, no error estimate": NO_ESTIMATE,
    "cosim generated, jacobi (held)": {"simulation.coupling": "jacobi", **NO_ESTIMATE},
    "cosim interpreted master": {"simulation.engine": "interpreted"},
    "cosim compiled": {"simulation.engine": "compiled"},
    "monolithic scipy LSODA": {"simulation.solver": "monolithic"},
}
#: the accuracy reference (not timed): LSODA at rtol 1e-12, its own error ~1e-12 rad
TIGHT = {"simulation.solver": "monolithic", "simulation.rtol": 1e-12, "simulation.atol": 1e-14}
PEERS = {"bdsim": bdsim_model, "python-control": control_model, "PathSim": pathsim_model}


def run_ours(overrides: dict, runs: int) -> dict:
    """Median loop and call time (s) of cosim.run on Figure 2 with ``overrides``; t, q."""
    loops, calls, results = [], [], None
    for _ in range(runs):
        diagram = cosim.load(FIGURE2, overrides)
        started = time.perf_counter()
        results = cosim.run(diagram)
        calls.append(time.perf_counter() - started)
        loops.append(results.summary["wall_time_s"])
    return {"loop": statistics.median(loops), "call": statistics.median(calls),
            "t": np.asarray(results.time), "q": np.asarray(results["plant.q"]), "runs": runs}


def run_c_floor(runs: int, folder: Path) -> dict:
    """Compile the C loop once (cc -O2) and run it; its own median over ``runs`` repeats."""
    binary, trace = folder / "figure2_loop", folder / "trace.csv"
    subprocess.run(["cc", "-O2", "-o", str(binary), str(C_SOURCE), "-lm"], check=True)
    output = subprocess.run([str(binary), str(runs), str(trace)], check=True,
                            capture_output=True, text=True).stdout
    loop = float(output.split()[1])
    data = np.loadtxt(trace, delimiter=",")
    return {"loop": loop, "call": loop, "t": data[:, 0], "q": data[:, 1:], "runs": runs,
            "printout": output}


def run_peer(module, runs: int, **options) -> dict:
    """Median time of the peer's simulate() (its chatter to stdout suppressed); t, q."""
    calls, t, q = [], None, None
    for _ in range(runs):
        with contextlib.redirect_stdout(io.StringIO()):
            started = time.perf_counter()
            t, q = module.simulate(**options)
            calls.append(time.perf_counter() - started)
    median = statistics.median(calls)
    return {"loop": median, "call": median, "t": t, "q": q, "runs": runs}


def deviation(result: dict, reference: dict) -> float:
    """max |q - q_ref| over 5..20 s (rad), the result interpolated onto the reference grid."""
    t_ref, late = reference["t"], reference["t"] >= 5.0
    q = np.column_stack([np.interp(t_ref, result["t"], result["q"][:, j]) for j in range(2)])
    return float(np.max(np.abs(q - reference["q"])[late]))


def table(measured: dict, floor: float, reference: dict) -> str:
    lines = [f"{'run':32s} {'runs':>4s} {'loop (s)':>9s} {'call (s)':>9s} "
             f"{'loop/C':>7s} {'call/C':>7s} {'max |dq| 5..20 s':>17s}"]
    for name, r in measured.items():
        if "skipped" in r:
            lines.append(f"{name:32s} skipped: {r['skipped']}")
            continue
        lines.append(f"{name:32s} {r['runs']:4d} {r['loop']:9.4f} {r['call']:9.4f} "
                     f"{r['loop'] / floor:7.1f} {r['call'] / floor:7.1f} {deviation(r, reference):17.2e}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="runs of ours and the C floor")
    parser.add_argument("--peer-runs", type=int, default=3, help="runs of each peer")
    parser.add_argument("--skip-peers", action="store_true")
    args = parser.parse_args()
    print("load average before:", os.getloadavg())
    cosim.run(cosim.load(FIGURE2, OURS["cosim compiled"]))   # warm the compile cache
    measured = {name: run_ours(overrides, args.runs) for name, overrides in OURS.items()}
    with tempfile.TemporaryDirectory() as folder:
        measured["C floor (cc -O2)"] = run_c_floor(args.runs, Path(folder))
    print(measured["C floor (cc -O2)"]["printout"], end="")
    for name, module in PEERS.items():
        if args.skip_peers:
            measured[name] = {"skipped": "--skip-peers"}
        elif not module.available():
            measured[name] = {"skipped": "not installed (pip install -e '.[bench]')"}
        else:
            measured[name] = run_peer(module, args.peer_runs)
    floor = measured["C floor (cc -O2)"]["call"]
    reference = run_ours(TIGHT, 1)
    print("\nFigure 2, 20 s at 1 ms; medians; ratios to the C floor; deviation from LSODA "
          "at rtol 1e-12 (the call of the default run includes its error estimate, a run "
          "at h/2)")
    print(table(measured, floor, reference))
    print("load average after:", os.getloadavg())


if __name__ == "__main__":
    main()
