"""What a user waits for (issue 26): ``cosim run diagrams/figure2.yaml`` as a whole, in a
fresh process with the defaults, against its loop and error estimate; ``cosim --help``;
writing 20 000 rows x 60 columns of results (csv, csv.gz, parquet); the size of figure2's results folder.

Each figure is the median of ``--runs`` (default 5); the ratios are of medians measured in
this one invocation. Wall times, and the CPU time of the child process (user + system),
which the other load on a shared machine moves less. The load average is printed at the
start and the end.

    python benchmarks/bench_whole_run.py [--runs 5]

Targets: the whole run <= 2x (loop + error estimate); the estimate <= 0.6x the loop;
writing 20 000 x 60 in <= 0.3 s; ``cosim --help`` <= 0.3 s; the folder <= 2 MB.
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
FIGURE2 = ROOT / "diagrams" / "figure2.yaml"
COSIM = [sys.executable, "-m", "cosim"]


def child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(command: list[str]) -> tuple[float, float]:
    """(wall s, CPU s) of one run of ``command`` in a fresh process."""
    before = child_cpu()
    started = time.perf_counter()
    subprocess.run(command, cwd=ROOT, check=True, capture_output=True)
    return time.perf_counter() - started, child_cpu() - before


def whole_runs(runs: int, extra: list[str]) -> dict[str, float]:
    """Medians over ``runs`` fresh ``cosim run figure2`` processes: the process (wall, CPU),
    the loop and the error estimate (summary.json's wall times), the folder's size."""
    walls, cpus, loops, estimates, sizes = [], [], [], [], []
    with tempfile.TemporaryDirectory() as scratch:
        for k in range(runs):
            out = Path(scratch) / f"run{k}"
            wall, cpu = timed(COSIM + ["run", str(FIGURE2), "--out", str(out), "-q", *extra])
            summary = json.loads((out / "summary.json").read_text())
            walls.append(wall)
            cpus.append(cpu)
            loops.append(summary["wall_time_s"])
            estimates.append(summary.get("error_estimate", {}).get("wall_time_s", 0.0))
            sizes.append(sum(p.stat().st_size for p in out.iterdir()))
    return {"wall": statistics.median(walls), "cpu": statistics.median(cpus),
            "loop": statistics.median(loops), "estimate": statistics.median(estimates),
            "bytes": statistics.median(sizes)}


def table_writing(runs: int, precision: int, table_format: str = "csv"
                  ) -> tuple[float, float, bool]:
    """Median wall and CPU time (s) to write 20 000 rows x 60 columns in ``table_format``
    (``cosim.output.tables.write_table``), and whether ``Results.read`` gives back exactly
    the numbers written (for csv formats: the values of their decimal text)."""
    import numpy as np
    sys.path.insert(0, str(ROOT))
    from cosim.output.results import Results
    from cosim.output.tables import TABLE_FILES, write_table
    rng = np.random.default_rng(0)
    results = Results(time=np.arange(20000) * 1e-3,
                      signals={f"b{i}.y": rng.standard_normal((20000, 1)) * 10.0 ** (i % 7 - 3)
                               for i in range(59)})
    times, cpus = [], []
    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / TABLE_FILES[table_format]
        for _ in range(runs):
            started, cpu = time.perf_counter(), time.process_time()
            write_table(results, path, table_format, precision)
            times.append(time.perf_counter() - started)
            cpus.append(time.process_time() - cpu)
        back = Results.read(scratch)
    if table_format == "parquet":
        expected = results.columns()[1]
    else:                                        # the decimal text's values
        expected = np.array([[float(f"%.{max(precision, 12) if j == 0 else precision}g" % v)
                              for j, v in enumerate(row)] for row in
                             results.columns()[1][::97].tolist()])
        back = Results(time=back.time[::97], signals={k: v[::97] for k, v in
                                                     back.signals.items()})
    exact = bool(np.array_equal(back.columns()[1], expected))
    return statistics.median(times), statistics.median(cpus), exact


def estimate_cost(runs: int) -> None:
    """In this process, interleaved: ``cosim.run(figure2)`` with ``error_estimate`` none,
    richardson (the default) and observed; the medians of the process's CPU time per call
    and of the loop's and the estimate's wall times (summary.json's); the estimate's cost
    as (CPU with it - CPU without) / CPU without, and as estimate / loop wall."""
    sys.path.insert(0, str(ROOT))
    import cosim
    methods = ("none", "richardson", "observed")
    cpu = {m: [] for m in methods}
    ratio = {m: [] for m in methods}
    for _ in range(runs):
        for method in methods:
            diagram = cosim.load(FIGURE2, {"simulation.error_estimate": method})
            started = time.process_time()
            results = cosim.run(diagram)
            cpu[method].append(time.process_time() - started)
            if method != "none":
                ratio[method].append(results.summary["error_estimate"]["wall_time_s"]
                                     / results.summary["wall_time_s"])
    base = statistics.median(cpu["none"])
    print(f"in-process cosim.run(figure2), median of {runs}: CPU without an estimate "
          f"{base:.3f} s")
    for method in methods[1:]:
        with_it = statistics.median(cpu[method])
        print(f"  {method}: CPU {with_it:.3f} s, estimate / run by CPU "
              f"{(with_it - base) / base:.2f}; estimate / loop by wall (median of the "
              f"ratios) {statistics.median(ratio[method]):.2f} (target <= 0.6)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--tables-only", action="store_true",
                        help="only the results table's writing (20 000 x 60)")
    parser.add_argument("--estimate-only", action="store_true",
                        help="only the error estimate's cost, in this process")
    args = parser.parse_args()
    if args.estimate_only:
        estimate_cost(args.runs)
        return
    env_note = os.environ.get("COSIM_CACHE", "(default cache)")
    print(f"load average at the start {os.getloadavg()[0]:.2f}; median of {args.runs}; "
          f"COSIM_CACHE {env_note}")
    if args.tables_only:
        tables(args.runs)
        return
    default = whole_runs(args.runs, [])
    print(f"cosim run figure2 (defaults): process {default['wall']:.3f} s wall, "
          f"{default['cpu']:.3f} s CPU; loop {default['loop']:.3f} s; error estimate "
          f"{default['estimate']:.3f} s; folder {default['bytes'] / 1e6:.2f} MB")
    inner = default["loop"] + default["estimate"]
    print(f"  whole / (loop + estimate) = {default['wall'] / inner:.2f} (target <= 2); "
          f"estimate / loop = {default['estimate'] / default['loop']:.2f} (target <= 0.6)")
    halving = whole_runs(args.runs, ["--set", "simulation.error_estimate=halving"])
    print(f"the same with error_estimate: halving (the former default): process "
          f"{halving['wall']:.3f} s; loop {halving['loop']:.3f} s; estimate "
          f"{halving['estimate']:.3f} s (estimate / loop "
          f"{halving['estimate'] / halving['loop']:.2f}); process CPU {halving['cpu']:.3f} s")
    plots = whole_runs(args.runs, ["--plots"])
    print(f"the same with --plots: process {plots['wall']:.3f} s wall, {plots['cpu']:.3f} s "
          f"CPU (+{plots['cpu'] - default['cpu']:.3f} s CPU over the default)")
    helps = [timed(COSIM + ["--help"]) for _ in range(args.runs)]
    bare = [timed([sys.executable, "-c", "pass"]) for _ in range(args.runs)]
    print(f"cosim --help: {statistics.median(w for w, _ in helps):.3f} s wall, "
          f"{statistics.median(c for _, c in helps):.3f} s CPU (python -c pass: "
          f"{statistics.median(w for w, _ in bare):.3f} s wall, "
          f"{statistics.median(c for _, c in bare):.3f} s CPU) (target <= 0.3)")
    estimate_cost(args.runs)
    tables(args.runs)


def tables(runs: int) -> None:
    for table_format, precision in (("csv", 6), ("csv", 12), ("csv", 17), ("csv.gz", 6),
                                    ("parquet", 17)):
        wall, cpu, exact = table_writing(runs, precision, table_format)
        print(f"writing 20000 x 60 as {table_format} at {precision} digits: {wall:.3f} s wall, "
              f"{cpu:.3f} s CPU; read back exactly: {exact} (target <= 0.3)")
    gzip_share(runs)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


def gzip_share(runs: int) -> None:
    """Of csv.gz at 6 digits (20 000 x 60): the CPU time (median) of the text alone
    (``Results.csv_bytes``, the C formatter where a compiler is found, else Python's %)
    and of each deflate at level 1 over those bytes (``cosim.output.tables.write_gzip``:
    ISA-L's where python-isal is installed, which is what csv.gz uses, and zlib's)."""
    import numpy as np
    sys.path.insert(0, str(ROOT))
    from cosim.output import float_text
    from cosim.output.results import Results
    from cosim.output.tables import deflate_module, write_gzip
    rng = np.random.default_rng(0)
    results = Results(time=np.arange(20000) * 1e-3,
                      signals={f"b{i}.y": rng.standard_normal((20000, 1)) * 10.0 ** (i % 7 - 3)
                               for i in range(59)})
    text = []
    for _ in range(runs):
        started = time.process_time()
        blocks = list(results.csv_bytes(6))
        text.append(time.process_time() - started)
    size = sum(len(b) for b in blocks)
    parts = []
    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / "t.csv.gz"
        for deflate in dict.fromkeys((deflate_module(), deflate_module(prefer_isal=False))):
            packing = []
            for _ in range(runs):
                started = time.process_time()
                write_gzip(blocks, path, deflate)
                packing.append(time.process_time() - started)
            parts.append(f"{deflate.__name__} level 1 {statistics.median(packing):.3f} s "
                         f"(-> {path.stat().st_size / 1e6:.2f} MB)")
    print(f"csv.gz at 6 digits, by part (CPU, median of {runs}): text "
          f"{statistics.median(text):.3f} s (C formatter: {float_text.library() is not None}, "
          f"{size / 1e6:.1f} MB); " + "; ".join(parts))


if __name__ == "__main__":
    main()
