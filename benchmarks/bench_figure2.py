"""Wall time of diagrams/figure2.yaml (20 s, 1 ms, actuator, from rest) on each solver.

Prints the median of N runs (default 5) of: the co-simulation master with its generated
loop, the same master interpreted (block methods called each step), and the monolithic
scipy LSODA solve (rtol 1e-8); plus each one's deviation in q from the monolithic solve
over 5..20 s. Times are the run's own loop (summary wall_time_s) and the whole
cosim.run call (loading excluded).

    python benchmarks/bench_figure2.py [--runs 5]
"""
from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import cosim

FIGURE2 = Path(__file__).resolve().parent.parent / "diagrams" / "figure2.yaml"
CASES = {
    "cosim master, generated loop": {},
    "cosim master, interpreted": {"simulation.loop": "interpreted"},
    "monolithic LSODA rtol 1e-8": {"simulation.solver": "monolithic"},
}


def measure(overrides: dict, runs: int):
    loop_times, call_times, results = [], [], None
    for _ in range(runs):
        diagram = cosim.load(FIGURE2, overrides)
        started = time.perf_counter()
        results = cosim.run(diagram)
        call_times.append(time.perf_counter() - started)
        loop_times.append(results.summary["wall_time_s"])
    return statistics.median(loop_times), statistics.median(call_times), results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    measured = {name: measure(overrides, args.runs) for name, overrides in CASES.items()}
    reference = measured["monolithic LSODA rtol 1e-8"][2]
    late = reference.time >= 5.0
    print(f"figure2.yaml, 20 s at 1 ms, median of {args.runs} runs")
    print(f"{'solver':34s} {'loop (s)':>9s} {'run() (s)':>10s} {'max |dq| 5..20 s':>18s}")
    for name, (loop_time, call_time, results) in measured.items():
        deviation = np.max(np.abs(results["plant.q"] - reference["plant.q"])[late])
        print(f"{name:34s} {loop_time:9.3f} {call_time:10.3f} {deviation:18.2e}")


if __name__ == "__main__":
    main()
