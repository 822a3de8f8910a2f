"""Hybrid diagrams on the interpreted, generated and compiled engines: wall time and agreement.

    PYTHONPATH=. python benchmarks/bench_hybrid_engines.py [--repeat 5] [--examples ball thermostat]

The six examples of tests/system/test_hybrid_engines.py (bouncing ball to 11.5 s, the
thermostat - a relay with hysteresis in a loop -, the discrete PI, the step at 0.2503 s, a
stop at the third impact, a saturating integrator), each at step 1 ms. Per engine, the
median of ``--repeat`` interleaved runs of: the loop's wall time
(``summary["wall_time_s"]``: the C loop alone on the compiled engine) and the whole
``cosim.run`` (set-up, tracing, the cached library's load, the error estimate's two extra
runs, the results); the ratios generated/compiled and the largest difference between the
compiled and interpreted engines' rows and event times. The load (``os.getloadavg``) is
printed before and after. The compiled library is compiled once before the timed runs
(a warm-up run per example), so the figures are for a cached library.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "system")]

from test_hybrid_engines import EXAMPLES, run  # noqa: E402

ENGINES = ("interpreted", "generated", "compiled")


def difference(a, b) -> float:
    """The largest difference between two runs' rows and event times."""
    if a.time.shape != b.time.shape:
        return float("inf")
    diff = max(float(np.max(np.abs(a[s] - b[s]))) for s in a.signals)
    return max([diff] + [abs(x[0] - y[0]) for x, y in zip(a.events, b.events)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--examples", nargs="*", default=sorted(EXAMPLES))
    args = parser.parse_args()
    print(f"load before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}; medians of "
          f"{args.repeat}")
    print(f"{'example':11s} {'rows':>6s} {'events':>6s} {'max|c-i|':>9s} | loop s: "
          f"{'interp':>7s} {'gen':>7s} {'comp':>7s} {'g/c':>6s} | whole run s: "
          f"{'interp':>7s} {'gen':>7s} {'comp':>7s} {'g/c':>6s}")
    for name in args.examples:
        run(EXAMPLES[name], "compiled")                 # compile (or load) the library
        loops: dict[str, list[float]] = {e: [] for e in ENGINES}
        wholes: dict[str, list[float]] = {e: [] for e in ENGINES}
        last = {}
        for _ in range(args.repeat):
            for engine in ENGINES:
                started = time.perf_counter()
                last[engine] = run(EXAMPLES[name], engine)
                wholes[engine].append(time.perf_counter() - started)
                loops[engine].append(last[engine].summary["wall_time_s"])
        a = last["compiled"]
        loop = {e: statistics.median(v) for e, v in loops.items()}
        whole = {e: statistics.median(v) for e, v in wholes.items()}
        print(f"{name:11s} {len(a.time):6d} {len(a.events):6d} "
              f"{difference(a, last['interpreted']):9.2g} |         "
              f"{loop['interpreted']:7.3f} {loop['generated']:7.3f} {loop['compiled']:7.4f} "
              f"{loop['generated'] / loop['compiled']:6.1f} |              "
              f"{whole['interpreted']:7.3f} {whole['generated']:7.3f} {whole['compiled']:7.3f} "
              f"{whole['generated'] / whole['compiled']:6.2f}")
    print(f"load after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
