"""Start-up cost: process wall time of ``import cosim``, ``cosim --help`` and ``cosim validate``.

Each command runs in a fresh Python process (``sys.executable``, so the venv's), --runs
times; the median and the spread are printed, with which heavy libraries the import
pulled in (python-control, matplotlib, scipy, dask). Targets (issue 12): import under
0.3 s, --help under 0.5 s, validate of figure2 under 1 s.

    python benchmarks/bench_startup.py [--runs 5]
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FIGURE2 = ROOT / "diagrams" / "figure2.yaml"
COSIM = Path(sys.executable).parent / "cosim"     # the console script installed beside python
HEAVY = ("control", "matplotlib", "scipy", "dask", "distributed", "fmpy")
COMMANDS = {
    "python -c 'import cosim'": [sys.executable, "-c", "import cosim"],
    "python -c 'from cosim.core import Block'": [sys.executable, "-c",
                                                 "from cosim.core import Block"],
    "cosim --help": [str(COSIM), "--help"],
    "cosim validate diagrams/figure2.yaml": [str(COSIM), "validate", str(FIGURE2)],
}


def wall_times(command: list[str], runs: int) -> list[float]:
    """Process wall times (s) of ``runs`` runs of ``command``."""
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        subprocess.run(command, cwd=ROOT, check=True, capture_output=True)
        times.append(time.perf_counter() - started)
    return times


def heavy_imports() -> list[str]:
    """Which of HEAVY a plain ``import cosim`` loads."""
    probe = ("import sys, cosim; print(' '.join(m for m in %r if m in sys.modules))" % (HEAVY,))
    result = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, check=True,
                            capture_output=True, text=True)
    return result.stdout.split()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    print(f"{'command':44s} {'median s':>9s} {'min s':>7s} {'max s':>7s}")
    for label, command in COMMANDS.items():
        try:
            times = wall_times(command, args.runs)
        except subprocess.CalledProcessError:
            print(f"{label:44s} {'(fails)':>9s}")
            continue
        print(f"{label:44s} {statistics.median(times):9.3f} {min(times):7.3f} {max(times):7.3f}")
    print("heavy libraries loaded by 'import cosim':", ", ".join(heavy_imports()) or "none")


if __name__ == "__main__":
    main()
