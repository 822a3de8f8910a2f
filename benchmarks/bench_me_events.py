"""The cost of a model-exchange FMU's event at every step (issue 25, cause 8): the test
FMUs tests/fmus/stair_state_me.c (a state and a counter; it joins the continuous system)
and stair_me.c (no state; it steps itself), with ``period`` the step (a time event at
every step) against a period of 1e6 s (no event), on the interpreted engine (the one that
handles FMU events).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_me_events.py [--t-end 2]
        [--repeat 5] [--stages c|python]

Builds the two FMUs with the C compiler into a temporary folder. The runs alternate
--repeat times in this one process; each figure is a median: the run's loop wall time
(``summary["wall_time_s"]``) and the CPU time of the ``cosim.run`` call; the cost per event
is the difference over the steps. ``--stages python``: the joined FMU through the ctypes
stage calls of cosim/fmi/importer/me_stages.py (``COSIM_ME_STAGES=python``), what the
interpreted engine called before (the Python methods of the block, bound by its plan).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import cosim  # noqa: E402
from tests.fmu_helpers import build_fmus  # noqa: E402

STEP = 1e-3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-end", type=float, default=2.0)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--stages", default="c", choices=["c", "python"])
    args = parser.parse_args()
    if args.stages == "python":
        os.environ["COSIM_ME_STAGES"] = "python"
    folder = Path(tempfile.mkdtemp(prefix="bench_me_events"))
    build_fmus(folder, "stair_me", "stair_state_me")
    steps = round(args.t_end / STEP)
    print(f"interpreted engine ({args.stages} stage calls), {steps} steps, medians of "
          f"{args.repeat} alternating runs")
    for model in ("stair_state_me", "stair_me"):
        walls = {STEP: [], 1e6: []}
        cpus = {STEP: [], 1e6: []}
        for _ in range(args.repeat):
            for period in walls:
                path = folder / f"{model}-{period}.yaml"
                path.write_text(f"simulation: {{t_end: {args.t_end}, step: {STEP}, "
                                f"error_estimate: none, engine: interpreted}}\n"
                                f"blocks:\n  s: {{type: fmu, path: {model}.fmu, "
                                f"parameters: {{period: {period}}}}}\n")
                diagram = cosim.load(path)
                started = time.process_time()
                run = cosim.run(diagram)
                cpus[period].append(time.process_time() - started)
                assert run.summary["status"] == "ok", run.summary.get("message")
                walls[period].append(run.summary["wall_time_s"])
        wall = {p: statistics.median(v) for p, v in walls.items()}
        cpu = {p: statistics.median(v) for p, v in cpus.items()}
        print(f"{model}: an event every step: wall {wall[STEP]:.3f} s, CPU {cpu[STEP]:.3f} s; "
              f"no event: wall {wall[1e6]:.3f} s, CPU {cpu[1e6]:.3f} s; per step "
              f"{1e6 * wall[STEP] / steps:.0f} us wall ({1e6 * cpu[STEP] / steps:.0f} us CPU), "
              f"of which the event {1e6 * (wall[STEP] - wall[1e6]) / steps:.0f} us wall "
              f"({1e6 * (cpu[STEP] - cpu[1e6]) / steps:.0f} us CPU)")


if __name__ == "__main__":
    main()
