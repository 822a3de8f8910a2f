"""The model-exchange swap-in on the default (generated) engine: figure2 with the actuator
as an ME FMU (figure2-fmu-actuator.yaml, ``actuator.interface: me``) against native
figure2, and the FMU's cost per step (the difference of the loops' wall times over the
steps).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_me_swap_in.py [--t-end 5]
        [--repeat 3]

Needs fmus/actuator.fmu (``.venv/bin/python fmus/build.py``). Each figure is the median of
--repeat interleaved rounds of the run's own loop time (``summary["wall_time_s"]``); the
ratio is of medians of the same rounds. Issue 25's target: <= 1.5x.
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import cosim  # noqa: E402
from cosim.loading.loader import load_diagram  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-end", type=float, default=5.0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    cases = {"native": ("figure2.yaml", {}),
             "me": ("figure2-fmu-actuator.yaml", {"actuator.interface": "me"})}
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(args.repeat):
        for name, (file, overrides) in cases.items():
            diagram = load_diagram(ROOT / "diagrams" / file,
                                   {"simulation.t_end": args.t_end,
                                    "simulation.error_estimate": "none", **overrides})
            run = cosim.run(diagram)
            assert run.summary["status"] == "ok", run.summary.get("message")
            times[name].append(run.summary["wall_time_s"])
    native, me = (statistics.median(times[name]) for name in ("native", "me"))
    steps = round(args.t_end / 1e-3)
    print(f"native {native:.3f} s, ME swap-in {me:.3f} s (generated engine, {steps} steps)")
    print(f"ratio {me / native:.2f}x; the ME FMU's cost {1e6 * (me - native) / steps:.0f} us "
          f"per step")


if __name__ == "__main__":
    main()
