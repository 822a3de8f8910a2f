"""Cost against the number of blocks: a chain of N blocks, N = 10, 30, 100, 300, 1000.

constant 1 -> gain 1 -> lag 10/(s+10) -> gain 1 -> lag ... (N blocks after the constant,
alternating gain and first-order lag), 1 ms steps, the last block's output recorded. For
each N and each of cosim's generated loop (the default), the interpreted master and
compiled mode (after a warm-up run that compiles and caches the library), prints the
median loop time (summary wall_time_s) and the per-block per-step cost in ns:
loop time / (N x steps). The step count shrinks with N (about 100 000 block-steps a run) so
the large chains stay short. The last column is the spread of the chain's final output
between the three modes (same method and step, so it should be rounding, ~1e-15).

    python benchmarks/bench_chain.py [--runs 3] [--sizes 10 30 100 300 1000]

With ``--compile`` it measures instead what a first compiled run costs (issue 26): for each
N, ``--runs`` runs of the chain (100 steps) on the compiled engine each with an empty
cache (a fresh ``$COSIM_CACHE``), the median of the whole ``cosim.run`` call and of the C
compiler's part of it (wall and the compiler processes' CPU time), the process's own CPU
time in the call (tracing, emitting the C, the run), and the ratio of each
size's time to the previous size's:

    python benchmarks/bench_chain.py --compile --runs 5 --sizes 1000 3000

With ``--build`` it measures what building the generated Python loop costs: for each N,
the median over ``--runs`` of the first ``cosim.run`` call of the chain (100 steps) on the
generated engine less its loop (tracing, code generation, Python's compile, the results):

    python benchmarks/bench_chain.py --build --runs 5 --sizes 10 1000 3000
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import cosim  # noqa: E402
from cosim.loading.loader import diagram_from_text  # noqa: E402

STEP = 1e-3            # s
BLOCK_STEPS = 100_000  # N x steps per run
MODES = {
    "generated loop": {},
    "interpreted": {"simulation.engine": "interpreted"},
    "compiled": {"simulation.engine": "compiled"},
}


def chain_yaml(n: int, steps: int) -> str:
    """The chain diagram as YAML text."""
    lines = [f"title: chain of {n} blocks", "simulation:", f"  t_end: {steps * STEP!r}",
             f"  step: {STEP!r}", "blocks:", "  source: {type: constant, value: [1.0]}"]
    connections, previous = [], "source.y"
    for i in range(n):
        if i % 2 == 0:
            lines.append(f"  b{i}: {{type: gain, k: [1.0]}}")
            connections.append(f"  - [{previous}, b{i}.u]")
        else:
            lines.append(f"  b{i}: {{type: transfer_function, cutoff: 10.0, gain: 1.0, size: 1}}")
            connections.append(f"  - [{previous}, b{i}.u]")
        previous = f"b{i}.y"
    return "\n".join(lines + ["connections:"] + connections + [f"record: [{previous}]", ""])


def measure(n: int, overrides: dict, runs: int) -> tuple[float, float]:
    """Median loop time (s) and the last recorded output of the chain's final block."""
    steps = max(100, BLOCK_STEPS // n)
    text = chain_yaml(n, steps)
    times, last = [], None
    for _ in range(runs):
        results = cosim.run(diagram_from_text(text, overrides=overrides))
        times.append(results.summary["wall_time_s"])
        last = float(results[f"b{n - 1}.y"][-1][0])
    return statistics.median(times), last


def children_cpu() -> float:
    """CPU time (s) of this process's finished children (the C compiler)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def measure_compile(n: int, runs: int) -> tuple[float, float, float, float]:
    """Medians over ``runs`` cold-cache compiled runs of the N-chain (100 steps): the whole
    cosim.run call (s), the compiler's wall time in it (s), the compiler's CPU time (s),
    this process's own CPU time in the call (s: tracing, C emission, the run)."""
    from cosim.codegen import toolchain
    from cosim.solvers import compiled
    original = toolchain.compile_shared_library
    spent: list[float] = []

    def timed(*args, **kwargs):
        started = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            spent.append(time.perf_counter() - started)

    compiled.compile_shared_library = timed
    text = chain_yaml(n, 100)
    calls, compiler, cpu, own = [], [], [], []
    try:
        for _ in range(runs):
            with tempfile.TemporaryDirectory() as cache:
                os.environ["COSIM_CACHE"] = cache
                diagram = diagram_from_text(text, overrides={"simulation.engine": "compiled",
                                                             "simulation.error_estimate":
                                                             "none"})
                spent.clear()
                before, own_before = children_cpu(), time.process_time()
                started = time.perf_counter()
                results = cosim.run(diagram)
                calls.append(time.perf_counter() - started)
                own.append(time.process_time() - own_before)
                assert results.summary["status"] == "ok" and len(spent) == 1
                compiler.append(spent[0])
                cpu.append(children_cpu() - before)
    finally:
        compiled.compile_shared_library = original
    return (statistics.median(calls), statistics.median(compiler), statistics.median(cpu),
            statistics.median(own))


def main_compile(args) -> None:
    print(f"compiled chain, cold cache, median of {args.runs} runs (load average "
          f"{os.getloadavg()[0]:.2f} at the start)")
    print(f"{'N':>6s} {'run call s':>11s} {'cc wall s':>10s} {'cc cpu s':>9s} "
          f"{'py cpu s':>9s} {'call ratio':>11s} {'cpu ratio':>10s}")
    previous = None
    for n in args.sizes:
        call, wall, cpu, own = measure_compile(n, args.runs)
        ratios = ("" if previous is None else
                  f"{call / previous[0]:11.2f} {cpu / previous[1]:10.2f}")
        print(f"{n:6d} {call:11.2f} {wall:10.2f} {cpu:9.2f} {own:9.2f} {ratios}", flush=True)
        previous = (call, cpu)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


def main_build(args) -> None:
    print(f"generated loop build, median of {args.runs} runs (load average "
          f"{os.getloadavg()[0]:.2f} at the start)")
    print(f"{'N':>6s} {'call s':>8s} {'loop s':>8s} {'build s':>8s}")
    for n in args.sizes:
        calls, loops = [], []
        for _ in range(args.runs):
            diagram = diagram_from_text(chain_yaml(n, 100), overrides={
                "simulation.error_estimate": "none"})
            started = time.perf_counter()
            results = cosim.run(diagram)
            calls.append(time.perf_counter() - started)
            loops.append(results.summary["wall_time_s"])
            assert results.summary["engine"] == "generated", results.summary["engine"]
        call, loop = statistics.median(calls), statistics.median(loops)
        print(f"{n:6d} {call:8.3f} {loop:8.3f} {call - loop:8.3f}", flush=True)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 30, 100, 300, 1000])
    parser.add_argument("--compile", action="store_true",
                        help="the first compiled run's cost (cold cache) instead")
    parser.add_argument("--build", action="store_true",
                        help="the generated Python loop's build time instead")
    args = parser.parse_args()
    if args.build:
        main_build(args)
        return
    if args.compile:
        main_compile(args)
        return
    print(f"chain benchmark, median of {args.runs} runs, ns per block per step")
    print(f"{'N':>5s} {'steps':>6s} " + " ".join(f"{m:>16s}" for m in MODES)
          + f" {'last y agree':>13s}")
    for n in args.sizes:
        steps = max(100, BLOCK_STEPS // n)
        cosim.run(diagram_from_text(chain_yaml(n, steps), overrides=MODES["compiled"]))
        cells, finals = [], []
        for overrides in MODES.values():
            loop, last = measure(n, overrides, args.runs)
            cells.append(f"{1e9 * loop / (n * steps):16.0f}")
            finals.append(last)
        spread = max(finals) - min(finals)
        print(f"{n:5d} {steps:6d} " + " ".join(cells) + f" {spread:13.1e}")


if __name__ == "__main__":
    main()
