"""One compile for many cases (issue 26): a sweep of figure2 over vsc.phi x plant.m2 on the
compiled engine, with an empty C cache, counts the C compiles it made.

Tunable parameters are run-time values of the compiled loop (``cosim.solvers.compiled``:
the library's sources, its cache key, hold no parameter values), so the whole sweep
should compile once; each worker process finds the library the first one built (a lock
keeps two workers from compiling it together). The compiles are counted as the compiled
libraries in the fresh ``$COSIM_CACHE`` (each compile makes one; the workers are other
processes, so the in-process counter ``cosim.codegen.toolchain.COMPILES`` cannot see
them). Prints the cases, their statuses, the compiles, the sweep's wall time and the load.

    python benchmarks/bench_sweep_compile.py [--phi 20] [--m2 10] [--t-end 20]
"""
from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FIGURE2 = ROOT / "diagrams" / "figure2.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--phi", type=int, default=20, help="values of vsc.phi")
    parser.add_argument("--m2", type=int, default=10, help="values of plant.m2")
    parser.add_argument("--t-end", type=float, default=20.0)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    phis = [round(0.02 + 0.02 * k, 4) for k in range(args.phi)]
    masses = [round(0.6 + 0.1 * k, 4) for k in range(args.m2)]
    print(f"load average at the start {os.getloadavg()[0]:.2f}; {len(phis)} x {len(masses)} "
          f"cases, t_end {args.t_end:g} s, engine compiled, {args.workers} workers")
    with tempfile.TemporaryDirectory() as scratch:
        cache = Path(scratch) / "cache"
        env = {**os.environ, "COSIM_CACHE": str(cache)}
        command = [sys.executable, "-m", "cosim", "sweep", str(FIGURE2), "--out",
                   str(Path(scratch) / "sweep"), "--workers", str(args.workers),
                   "--grid", "vsc.phi=" + ",".join(map(str, phis)),
                   "--grid", "plant.m2=" + ",".join(map(str, masses)),
                   "--set", "simulation.engine=compiled",
                   "--set", f"simulation.t_end={args.t_end}",
                   "--set", "simulation.error_estimate=none"]
        started = time.perf_counter()
        done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - started
        if done.returncode != 0:
            print(done.stderr)
            raise SystemExit(done.returncode)
        with open(Path(scratch) / "sweep" / "results.csv") as table:
            statuses = Counter(row["status"] for row in csv.DictReader(table))
        libraries = [p for p in cache.iterdir() if (p / "diagram.so").exists()]
    print(f"cases: {sum(statuses.values())} ({dict(statuses)}); C compiles: {len(libraries)}; "
          f"sweep wall {wall:.1f} s ({wall / sum(statuses.values()):.3f} s a case)")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
