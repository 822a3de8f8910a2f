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
"""
from __future__ import annotations

import argparse
import statistics
import sys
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 30, 100, 300, 1000])
    args = parser.parse_args()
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
