"""Per-communication-step cost of an FMU block, against a native block and raw fmpy calls.

    .venv/bin/python benchmarks/bench_fmu_overhead.py [--steps 20000] [--repeat 5]

Builds the test FMUs of tests/fmus/ (C, compiled here) and times, on the interpreted
master (medians of --repeat runs):

1. constant -> native transfer_function (1 state, exact ZOH): the native baseline;
2. constant -> CS FMU filter_cs (the same filter, exact ZOH inside doStep);
3. the FMI calls alone that one CS step needs (fmi2SetReal, fmi2DoStep, fmi2GetReal via
   fmpy's ctypes wrappers, pre-allocated buffers), in a bare Python loop;
4. the same three calls through fmpy's convenient API (setReal/doStep/getReal);
5. constant -> ME FMU bouncing ball (RK4, 1 substep: 4 derivative + 1 indicator calls);
6. figure2.yaml against figure2-fmu-actuator.yaml (if fmus/actuator.fmu exists).

and a diagram of the constant source alone (the master's own cost). An FMU block's cost
per step is (2) minus the source alone; the part that is not the FMI calls is that minus (3).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from fmu_helpers import build_fmu  # noqa: E402

import cosim  # noqa: E402

FILTER = """
simulation: {{t_end: {t_end}, step: 0.001, engine: interpreted}}
blocks:
  src: {{type: constant, value: [1.0]}}
  f: {block}
connections: [[src.y, f.u]]
"""
EMPTY = """
simulation: {{t_end: {t_end}, step: 0.001, engine: interpreted}}
blocks:
  src: {{type: constant, value: [1.0]}}
"""
NATIVE = "{type: transfer_function, numerator: [1.0], denominator: [0.01, 1.0]}"
CS = "{type: fmu, path: filter_cs.fmu, inputs: {u: [u]}, outputs: {y: [y]}}"
ME = "{type: fmu, path: bouncing_ball_me.fmu, inputs: {u: [a_ext]}, outputs: {y: [h]}}"


def run_seconds(path: Path, overrides=None) -> float:
    """Wall time of the master's loop (the run's own measurement), in s."""
    results = cosim.run(cosim.load(path, overrides))
    assert results.summary["status"] == "ok", results.summary
    return results.summary["wall_time_s"]


def medians(measures: dict, repeat: int) -> dict:
    """Median seconds of each measurement, taken in interleaved rounds (the box is shared,
    so its load drifts; interleaving spreads the drift over all of them)."""
    samples = {name: [] for name in measures}
    for _ in range(repeat):
        for name, fn in measures.items():
            samples[name].append(fn())
    return {name: statistics.median(values) for name, values in samples.items()}


def raw_calls(fmu_path: Path, steps: int, convenient: bool) -> float:
    """Seconds for ``steps`` set/doStep/get cycles straight through fmpy."""
    import ctypes

    import fmpy
    from fmpy.fmi2 import FMU2Slave

    md = fmpy.read_model_description(str(fmu_path))
    folder = fmpy.extract(str(fmu_path), str(fmu_path.parent / f"unzipped-{convenient}"))
    fmu = FMU2Slave(guid=md.guid, modelIdentifier=md.coSimulation.modelIdentifier,
                    unzipDirectory=folder, instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    c = fmu.component
    vin, vout = (ctypes.c_uint32 * 1)(0), (ctypes.c_uint32 * 1)(1)
    bin_, bout = (ctypes.c_double * 1)(), (ctypes.c_double * 1)()
    h = 0.001
    started = time.perf_counter()
    if convenient:
        for k in range(steps):
            fmu.setReal([0], [1.0])
            fmu.doStep(k * h, h)
            fmu.getReal([1])
    else:
        set_real, do_step, get_real = fmu.fmi2SetReal, fmu.fmi2DoStep, fmu.fmi2GetReal
        for k in range(steps):
            bin_[:] = [1.0]
            set_real(c, vin, 1, bin_)
            do_step(c, k * h, h, 1)
            get_real(c, vout, 1, bout)
            bout[:]
    elapsed = time.perf_counter() - started
    fmu.terminate()
    fmu.freeInstance()
    return elapsed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    n, repeat = args.steps, args.repeat
    us = lambda seconds: 1e6 * seconds / n
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        build_fmu("filter_cs", folder)
        build_fmu("bouncing_ball_me", folder)
        paths = {"empty": folder / "empty.yaml"}
        paths["empty"].write_text(EMPTY.format(t_end=n * 0.001))
        for name, block in (("native", NATIVE), ("cs", CS), ("me", ME)):
            paths[name] = folder / f"{name}.yaml"
            paths[name].write_text(FILTER.format(t_end=n * 0.001, block=block))
        measures = {name: (lambda p=path: run_seconds(p)) for name, path in paths.items()}
        fmu = folder / "filter_cs.fmu"
        measures["raw"] = lambda: raw_calls(fmu, n, False)
        measures["easy"] = lambda: raw_calls(fmu, n, True)
        t = medians(measures, repeat)
    print(f"{n} steps, medians of {repeat} interleaved runs, microseconds per step:")
    print(f"  constant source alone (the master)    {us(t['empty']):8.2f}")
    print(f"  + native transfer_function block      {us(t['native']):8.2f}")
    print(f"  + CS FMU block (filter_cs)            {us(t['cs']):8.2f}")
    print(f"  + ME FMU block (bouncing ball, RK4)   {us(t['me']):8.2f}")
    print(f"  raw FMI calls of a CS step (ctypes)   {us(t['raw']):8.2f}")
    print(f"  same via fmpy setReal/doStep/getReal  {us(t['easy']):8.2f}")
    print(f"  => a CS FMU block costs per step      {us(t['cs'] - t['empty']):8.2f}"
          f"  (a native block: {us(t['native'] - t['empty']):.2f})")
    print(f"  => of which not FMI calls             {us(t['cs'] - t['empty'] - t['raw']):8.2f}")
    actuator = ROOT / "fmus" / "actuator.fmu"
    if actuator.exists():
        settings = {"simulation.engine": "interpreted"}
        t = medians({"fig": lambda: run_seconds(ROOT / "diagrams" / "figure2.yaml", settings),
                     "swap": lambda: run_seconds(ROOT / "diagrams" / "figure2-fmu-actuator.yaml",
                                                 settings)}, repeat)
        fig, swap = t["fig"], t["swap"]
        steps = 20000
        print(f"figure2 (interpreted) {fig:.3f} s, with the actuator FMU {swap:.3f} s: "
              f"{1e6 * (swap - fig) / steps:.2f} us per step more ({steps} steps)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
