"""Time of the whole reproduction: ``cosim reproduce`` as a user runs it.

Runs the command ``--runs`` times (default 3) in a fresh process each, into a temporary
folder, and prints per run: the process wall time (start-up, imports and writing the
results, figures and report included), its CPU time, and the time spent running the 12
configurations (``run_time_s`` of claims.json); then the medians. The target is a wall
time under 60 s for the whole command. On a shared machine the wall time depends on the
load; the CPU time of the process is printed beside it.

    python benchmarks/bench_reproduce.py [--runs 3] [--solver cosim]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COSIM = Path(sys.executable).with_name("cosim")


def one_run(extra: list[str]) -> dict[str, float]:
    """Wall, CPU (user + system of the child), running and writing times of one command, s."""
    with tempfile.TemporaryDirectory() as out:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        started = time.perf_counter()
        subprocess.run([str(COSIM), "reproduce", "--out", out] + extra, check=True, cwd=ROOT,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       env={**os.environ, "MPLBACKEND": "Agg"})
        wall = time.perf_counter() - started
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        settings = json.loads((Path(out) / "claims.json").read_text())["settings"]
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall": wall, "cpu": cpu, "running": settings["run_time_s"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--solver", default="cosim")
    args = parser.parse_args()
    runs = []
    print(f"cosim reproduce --solver {args.solver}, {args.runs} runs, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.1f}")
    for i in range(args.runs):
        result = one_run(["--solver", args.solver])
        runs.append(result)
        print(f"  run {i + 1}: wall {result['wall']:6.1f} s  cpu {result['cpu']:6.1f} s  "
              f"running the configurations {result['running']:6.1f} s")
    median = {key: statistics.median(r[key] for r in runs) for key in runs[0]}
    print(f"median: wall {median['wall']:.1f} s, cpu {median['cpu']:.1f} s, running "
          f"{median['running']:.1f} s; target wall < 60 s: "
          f"{'met' if median['wall'] < 60 else 'NOT met'}")


if __name__ == "__main__":
    main()
