"""Scaling of ``cosim sweep``: a 40-case Figure 2 grid on 1 and on 2 Dask workers.

The grid is vsc.phi (10 values) x actuator.cutoff (4 values), each case figure2.yaml over
--t-end seconds (default 5). For each worker count, a LocalCluster is started (timed:
"start"), every worker imports cosim and runs one small case (timed with it: "warm-up"),
then the 40 cases are run with ``run_sweep`` on that cluster ("sweep": submit to the last
row written; "case": the median case's wall time in its worker; "busy": see ``measure``). The ratio is the 1-worker sweep time over the 2-worker one (2.0 is perfect).

This machine has 2 cores shared with other developers: the load average is printed before
and after, and the figures are only as good as the machine was quiet.

    python benchmarks/bench_sweep.py [--repeat 3] [--t-end 5]
"""
from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from cosim.sweep.cases import SweepPlan
from cosim.sweep.runner import dask_client, run_case, run_sweep

FIGURE2 = Path(__file__).resolve().parent.parent / "diagrams" / "figure2.yaml"
PLAN = SweepPlan(grid=[("vsc.phi", [0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50]),
                       ("actuator.cutoff", [20, 50, 100, 200])])


class Quiet:
    """A progress object that draws nothing."""

    def start(self, rows) -> None: ...
    def update(self, status: str) -> None: ...
    def close(self) -> None: ...


def measure(workers: int, t_end: float) -> tuple[float, float, float, float, float]:
    """(start s, warm-up s, sweep s, median case wall s, busy workers) for a fresh cluster.

    busy = sum of the cases' wall times / sweep time: how many cases ran at once on
    average. With 2 workers it is near 2 when Dask keeps both busy; if the cases then
    take longer each than with 1 worker, the cores were not free."""
    fixed = {"simulation.t_end": t_end}
    started = time.perf_counter()
    with dask_client(workers=workers) as client:
        up = time.perf_counter()
        client.run(run_case, str(FIGURE2), {"simulation.t_end": 0.01}, 0, {})
        warm = time.perf_counter()
        with tempfile.TemporaryDirectory() as folder:
            summary = run_sweep(FIGURE2, PLAN, Path(folder) / "sweep", fixed,
                                scheduler=client.scheduler.address, progress=Quiet())
            swept = time.perf_counter()
            from cosim.sweep.table import numbers, read_table
            _, rows = read_table(summary.table)
    assert summary.ok == len(rows) == 40, summary
    walls = numbers(rows, "wall_s")
    return up - started, warm - up, swept - warm, statistics.median(walls), \
        sum(walls) / (swept - warm)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--t-end", type=float, default=5.0)
    args = parser.parse_args()
    print(f"cores: {os.cpu_count()}, load average before: "
          f"{', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    results = {1: [], 2: []}
    for _ in range(args.repeat):
        for workers in (1, 2):                 # interleaved, so load drifts hit both
            results[workers].append(measure(workers, args.t_end))
    print(f"40 cases of figure2.yaml, t_end = {args.t_end:g} s, median of {args.repeat}")
    print(f"{'workers':>7s} {'start (s)':>10s} {'warm-up (s)':>12s} {'sweep (s)':>10s} "
          f"{'case (s)':>9s} {'busy':>5s}")
    medians = {}
    for workers, runs in results.items():
        medians[workers] = [statistics.median(column) for column in zip(*runs)]
        start, warm, sweep, case, busy = medians[workers]
        print(f"{workers:7d} {start:10.2f} {warm:12.2f} {sweep:10.2f} {case:9.3f} {busy:5.2f}")
    print(f"speed-up of the sweep, 1 worker / 2 workers: {medians[1][2] / medians[2][2]:.2f} "
          f"(each run: {', '.join(f'{a[2] / b[2]:.2f}' for a, b in zip(results[1], results[2]))})")
    print(f"load average after: {', '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
