"""Hybrid diagrams on the interpreted and generated engines: loop wall time and agreement.

    PYTHONPATH=. python benchmarks/bench_hybrid_engines.py [--repeat 5]

The six examples of tests/system/test_hybrid_engines.py (bouncing ball to 11.5 s, the
thermostat, the discrete PI, the step at 0.2503 s, a stop at the third impact, a
saturating integrator), each at step 1 ms: the median loop wall time
(``summary["wall_time_s"]``) of ``--repeat`` interleaved runs per engine, their ratio, the
largest difference between the engines' rows and event times.
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "system")]

from test_hybrid_engines import EXAMPLES, run  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    print(f"{'example':11s} {'rows':>6s} {'events':>6s} {'max|gen-int|':>12s} "
          f"{'interpreted':>11s} {'generated':>9s} {'ratio':>5s}")
    for name in sorted(EXAMPLES):
        samples: dict[str, list[float]] = {"interpreted": [], "generated": []}
        last = {}
        for _ in range(args.repeat):
            for engine in samples:
                last[engine] = run(EXAMPLES[name], engine)
                samples[engine].append(last[engine].summary["wall_time_s"])
        a, b = last["generated"], last["interpreted"]
        diff = max(float(np.max(np.abs(a[s] - b[s]))) for s in a.signals)
        diff = max([diff] + [abs(x[0] - y[0]) for x, y in zip(a.events, b.events)])
        ti, tg = (statistics.median(samples[e]) for e in ("interpreted", "generated"))
        print(f"{name:11s} {len(a.time):6d} {len(a.events):6d} {diff:12.3g} "
              f"{ti:10.3f}s {tg:8.3f}s {ti / tg:5.2f}")


if __name__ == "__main__":
    main()
