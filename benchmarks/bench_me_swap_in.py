"""The model-exchange swap-in: figure2 with the actuator as an ME FMU
(figure2-fmu-actuator.yaml, ``actuator.interface: me``) against native figure2, on one
engine (the default, generated, unless --engine), and the FMU's cost per step (the
difference of the loops' wall times over the steps).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_me_swap_in.py [--t-end 5]
        [--repeat 5] [--engine generated|compiled|interpreted] [--stages c|python]

Needs fmus/actuator.fmu (``.venv/bin/python fmus/build.py``). The two runs alternate
--repeat times in this one process; each figure is the median of the run's own loop time
(``summary["wall_time_s"]``), of the CPU time of the whole ``cosim.run`` call (loading
excluded; this process's, so a loaded machine shows less in it than in the wall time) and
of the loop's CPU time (the run's CPU time less that of the same diagram run for one step:
start, tracing, FMU instantiation taken out); the ratios are of the medians. ``--stages python`` makes the generated engine call the ME FMU
through the ctypes stage calls (``COSIM_ME_STAGES=python``) instead of the C extension of
cosim/fmi/importer/me_stages_c.py. Issue 25's target: <= 1.5x.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import cosim  # noqa: E402
from cosim.loading.loader import load_diagram  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-end", type=float, default=5.0)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--engine", default="generated",
                        choices=["generated", "compiled", "interpreted"])
    parser.add_argument("--stages", default="c", choices=["c", "python"])
    args = parser.parse_args()
    if args.stages == "python":
        os.environ["COSIM_ME_STAGES"] = "python"
    cases = {"native": ("figure2.yaml", {}),
             "me": ("figure2-fmu-actuator.yaml", {"actuator.interface": "me"})}
    walls: dict[str, list[float]] = {name: [] for name in cases}
    cpus: dict[str, list[float]] = {name: [] for name in cases}
    loops: dict[str, list[float]] = {name: [] for name in cases}

    def timed(file: str, overrides: dict, t_end: float):
        diagram = load_diagram(ROOT / "diagrams" / file,
                               {"simulation.t_end": t_end, "simulation.engine": args.engine,
                                "simulation.error_estimate": "none", **overrides})
        started = time.process_time()
        run = cosim.run(diagram)
        cpu = time.process_time() - started
        assert run.summary["status"] == "ok", run.summary.get("message")
        assert run.summary["engine"] == args.engine, run.summary["engine"]
        return run, cpu

    for _ in range(args.repeat):
        for name, (file, overrides) in cases.items():
            run, cpu = timed(file, overrides, args.t_end)
            _, start_cpu = timed(file, overrides, 1e-3)
            cpus[name].append(cpu)
            loops[name].append(cpu - start_cpu)
            walls[name].append(run.summary["wall_time_s"])
    native, me = (statistics.median(walls[name]) for name in ("native", "me"))
    cpu_native, cpu_me = (statistics.median(cpus[name]) for name in ("native", "me"))
    loop_native, loop_me = (statistics.median(loops[name]) for name in ("native", "me"))
    steps = round(args.t_end / 1e-3)
    print(f"{args.engine} engine ({args.stages} stage calls), {steps} steps, medians of "
          f"{args.repeat} alternating runs")
    print(f"loop wall time: native {native:.3f} s, ME swap-in {me:.3f} s, ratio "
          f"{me / native:.2f}x; the ME FMU's cost {1e6 * (me - native) / steps:.0f} us "
          f"per step")
    print(f"run CPU time:   native {cpu_native:.3f} s, ME swap-in {cpu_me:.3f} s, ratio "
          f"{cpu_me / cpu_native:.2f}x")
    print(f"loop CPU time:  native {loop_native:.3f} s, ME swap-in {loop_me:.3f} s, ratio "
          f"{loop_me / loop_native:.2f}x (the run's CPU less a one-step run's)")


if __name__ == "__main__":
    main()
