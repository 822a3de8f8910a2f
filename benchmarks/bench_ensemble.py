"""Ensembles (issue 26): N Monte Carlo cases of Figure 2 (20 s at 1 ms, metrics only) by
``cosim sweep --batch``, against N x the compiled single run's loop time / cores.

Measured in one run, so the ratios share the machine's load:

- the compiled single run's loop (``summary["wall_time_s"]``: the C loop alone, no
  start-up, no error estimate), median over ``--singles`` cases of the same draws;
- ``cosim.run_batch`` in this process (one core): the wall time per case of
  ``--local`` cases, loading and building included (the library already compiled);
- ``cosim sweep --sample N --batch B`` on a local cluster of ``--workers`` processes, as a
  user runs it (a fresh process: import, cluster start, each worker's load of the
  diagram, the table written): its wall time, and the target ratio
  wall / (N x single loop / workers);
- a check: the sweep's metrics of the first ``--check`` cases equal those of single
  runs of the same values (exactly).

Repeated ``--repeat`` times (medians printed); the load average before and after. On a
loaded machine the wall times are the load's: the CPU times (``--cpu-rounds``: thread CPU
of the single loop, the batch loop and run_batch; the sweep's own and its workers' CPU)
give the per-case ratio, and the sweep's CPU / workers its wall on free cores.

    python benchmarks/bench_ensemble.py [--cases 10000] [--batch 250] [--repeat 1]
"""
from __future__ import annotations

import argparse
import csv
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FIGURE2 = ROOT / "diagrams" / "figure2.yaml"
DRAWS = ["--uniform", "plant.m1=0.5,1.5", "--uniform", "plant.m2=0.5,1.5"]
FIXED = {"simulation.error_estimate": "none"}


def _cases(n: int, seed: int) -> list[dict]:
    """The sweep's own draws (cosim.sweep.cases), so both measure the same cases."""
    from cosim.sweep.cases import SweepPlan
    plan = SweepPlan(uniform=[("plant.m1", 0.5, 1.5), ("plant.m2", 0.5, 1.5)], samples=n,
                     seed=seed)
    return plan.cases()


def single_loops(cases: list[dict]) -> list[float]:
    """The compiled single run's loop time (s) of each case."""
    import cosim
    settings = {**FIXED, "simulation.engine": "compiled"}
    cosim.run(FIGURE2, {**settings, **cases[0]})            # compiled once, not timed
    return [cosim.run(FIGURE2, {**settings, **case}).summary["wall_time_s"]
            for case in cases]


def local_batch(cases: list[dict], batch: int) -> float:
    """run_batch's wall time per case in this process (s)."""
    import cosim
    cosim.run_batch(FIGURE2, cases[:2], FIXED, metrics_only=True)   # compiled, loaded
    started = time.perf_counter()
    cosim.run_batch(FIGURE2, cases, FIXED, metrics_only=True, batch_size=batch)
    return (time.perf_counter() - started) / len(cases)


def cpu_per_case(cases: list[dict], batch: int, rounds: int) -> tuple[float, float, float]:
    """CPU times (s, this thread's: what the load does not inflate) of the compiled single
    run's C loop (median over the cases), of the batch loop per case, and of the whole
    ``run_batch`` call per case, ``rounds`` times alternated (medians): the loops' timers
    (``perf_counter`` in both modules) read ``thread_time`` here."""
    import types

    import cosim
    import cosim.solvers.compiled as single
    import cosim.solvers.compiled_batch as batched
    settings = {**FIXED, "simulation.engine": "compiled"}
    cosim.run(FIGURE2, {**settings, **cases[0]})
    cosim.run_batch(FIGURE2, cases[:2], FIXED, metrics_only=True)
    thread_clock = types.SimpleNamespace(perf_counter=time.thread_time)
    saved = single.clock, batched.clock
    single.clock = batched.clock = thread_clock
    loops, batch_loops, wholes = [], [], []
    try:
        for _ in range(rounds):
            loops += [cosim.run(FIGURE2, {**settings, **case}).summary["wall_time_s"]
                      for case in cases[:5]]
            started = time.thread_time()
            results = cosim.run_batch(FIGURE2, cases, FIXED, metrics_only=True,
                                      batch_size=batch)
            wholes.append((time.thread_time() - started) / len(cases))
            batch_loops.append(statistics.median(r.summary["wall_time_s"] for r in results))
    finally:
        single.clock, batched.clock = saved
    return statistics.median(loops), statistics.median(batch_loops), statistics.median(wholes)


def sweep(n: int, batch: int, workers: int, seed: int,
          folder: Path) -> tuple[float, float, Counter]:
    """``cosim sweep --batch`` in a fresh process: wall time (s), the CPU time (s) of it
    and its workers (its children, reaped when the cluster closes), and statuses."""
    command = [sys.executable, "-m", "cosim", "sweep", str(FIGURE2), "--sample", str(n),
               *DRAWS, "--seed", str(seed), "--batch", str(batch), "--workers", str(workers),
               "--set", "simulation.error_estimate=none", "--out", str(folder), "--force"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    if done.returncode != 0:
        print(done.stderr)
        raise SystemExit(done.returncode)
    with open(folder / "results.csv") as table:
        rows = list(csv.DictReader(table))
    return wall, cpu, Counter(row["status"] for row in rows)


def check(folder: Path, cases: list[dict], count: int) -> int:
    """How many of the first ``count`` cases' metrics differ from single runs'."""
    import cosim
    with open(folder / "results.csv") as table:
        rows = {int(r["case"]): r for r in csv.DictReader(table)}
    differ = 0
    for i in range(count):
        single = cosim.run(FIGURE2, {**FIXED, **cases[i]}).summary["metrics"]
        for name, values in single.items():
            for k, value in enumerate(values):
                differ += float(rows[i][f"{name}[{k}]"]) != value
    return differ


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10000)
    parser.add_argument("--batch", type=int, default=250)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--singles", type=int, default=5)
    parser.add_argument("--local", type=int, default=100)
    parser.add_argument("--check", type=int, default=3)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--cpu-rounds", type=int, default=0,
                        help="also measure CPU times per case (thread_time), this many "
                             "rounds alternated; with --cases 0 only that")
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    load_start = os.getloadavg()
    print(f"load average at the start {load_start[0]:.2f} {load_start[1]:.2f}; "
          f"{args.cases} cases of figure2 (20 s at 1 ms, metrics only), --batch "
          f"{args.batch}, {args.workers} workers")
    cases = _cases(max(args.cases, args.local), args.seed)
    loop_cpu = None
    if args.cpu_rounds:
        loop, batch_loop, whole = cpu_per_case(cases[:args.local], args.batch,
                                               args.cpu_rounds)
        print(f"CPU: compiled single run's loop {loop * 1e3:.2f} ms; batch loop "
              f"{batch_loop * 1e3:.2f} ms a case ({batch_loop / loop:.2f}x); run_batch "
              f"{whole * 1e3:.2f} ms a case ({whole / loop:.2f}x the single loop); "
              f"{args.local} cases, batches of {args.batch}")
        loop_cpu = loop
    if not args.cases:
        load_end = os.getloadavg()
        print(f"load average at the end {load_end[0]:.2f} {load_end[1]:.2f}")
        return
    loops, locals_, walls, cpus = [], [], [], []
    with tempfile.TemporaryDirectory() as scratch:
        for _ in range(args.repeat):
            loops += single_loops(cases[:args.singles])
            locals_.append(local_batch(cases[:args.local], args.batch))
            wall, cpu, statuses = sweep(args.cases, args.batch, args.workers, args.seed,
                                        Path(scratch) / "sweep")
            walls.append(wall)
            cpus.append(cpu)
        differ = check(Path(scratch) / "sweep", cases, args.check)
    loop = statistics.median(loops)
    local = statistics.median(locals_)
    wall = statistics.median(walls)
    ideal = args.cases * loop / args.workers
    print(f"compiled single run's loop: median {loop * 1e3:.1f} ms ({len(loops)} runs)")
    print(f"run_batch in one process: {local * 1e3:.1f} ms a case "
          f"({local / loop:.2f}x the single loop)")
    print(f"sweep --batch: {wall:.1f} s wall for {args.cases} cases ({dict(statuses)}); "
          f"N x loop / workers = {ideal:.1f} s; ratio {wall / ideal:.2f}")
    print(f"sweep --batch CPU time (the sweep and its workers): {statistics.median(cpus):.1f} s, "
          f"{statistics.median(cpus) / args.cases * 1e3:.1f} ms a case")
    cpu = statistics.median(cpus)
    print(f"sweep --batch CPU / workers (its wall on {args.workers} free cores): "
          f"{cpu / args.workers:.1f} s")
    if loop_cpu:
        print(f"sweep --batch CPU a case / the single loop's CPU: "
              f"{cpu / args.cases / loop_cpu:.2f}x (start-up, workers and table included)")
    print(f"metrics of the first {args.check} cases against single runs: {differ} differ")
    load_end = os.getloadavg()
    print(f"load average at the end {load_end[0]:.2f} {load_end[1]:.2f}")


if __name__ == "__main__":
    main()
