"""FMU blocks on the fast engines: figure2 with the actuator as a CS FMU against native
figure2, and an ME Van der Pol FMU in cosim against fmpy's own CVode.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_fmu_engines.py [--repeat 5]
        [--figure2-generated]     # only part 1's generated engine (native against CS FMU)

Needs fmus/actuator.fmu (``.venv/bin/python fmus/build.py``) and a C compiler (the Van der
Pol test FMU of tests/fmus/ is built here). Every figure is the median of --repeat runs
taken in interleaved rounds (the machine is shared: its load drifts, interleaving spreads
the drift over all measurements), each the run's own wall time of its loop
(``summary["wall_time_s"]``; fmpy's: the whole simulate_fmu call, less its start-up,
measured as a 1-step run). Ratios are of medians of the same rounds.

1. figure2.yaml (native) against figure2-fmu-actuator.yaml (the actuator a CS FMU), 20 s
   at 1 ms, on the generated, compiled (library cached by a warm-up run) and interpreted
   engines; the FMU block's cost per step is the difference over 20000 steps (the native
   actuator's inlined cost is not subtracted);
2. the ME Van der Pol FMU of tests/fmus/ (mu = 1, x0 = 2), 20 s at 1 ms: cosim generated
   and compiled (RK4, the FMU joined to the continuous system; the compiled library cached
   by a warm-up run) and interpreted against
   fmpy.simulate_fmu with CVode (output every 1 ms), at fmpy's default relative tolerance
   and at 1e-10; each result's error at the 1 ms points against scipy's LSODA at rtol
   1e-12 on the same equations; and the whole calls, compiled cosim.run (load, FMU start,
   loop, results) against fmpy.simulate_fmu with its start-up.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from fmu_helpers import build_fmu  # noqa: E402

import cosim  # noqa: E402

VDP = """
simulation: {{t_end: {t_end}, step: 0.001, error_estimate: none{engine}}}
blocks:
  zero: {{type: constant, value: [0.0]}}
  vdp:
    type: fmu
    path: van_der_pol_me.fmu
    interface: me
    inputs: {{u: [u]}}
    outputs: {{x: [x], v: [v]}}
    parameters: {{mu: 1.0}}
connections:
  - [zero.y, vdp.u]
"""


def medians(measures: dict, repeat: int) -> dict:
    """Median seconds of each measurement over ``repeat`` interleaved rounds."""
    samples: dict[str, list[float]] = {name: [] for name in measures}
    for _ in range(repeat):
        for name, measure in measures.items():
            samples[name].append(measure())
    return {name: statistics.median(values) for name, values in samples.items()}


def loop_seconds(path: Path, overrides: dict) -> float:
    results = cosim.run(cosim.load(path, {"simulation.error_estimate": "none", **overrides}))
    assert results.summary["status"] == "ok", results.summary
    return results.summary["wall_time_s"]


def whole_seconds(function) -> float:
    """Wall time of a whole call (loading, start-up, results), in seconds."""
    started = time.perf_counter()
    function()
    return time.perf_counter() - started


def figure2(repeat: int, engines: tuple[str, ...] = ("generated", "compiled",
                                                     "interpreted")) -> None:
    diagrams = ROOT / "diagrams"
    native, fmu = diagrams / "figure2.yaml", diagrams / "figure2-fmu-actuator.yaml"
    if "compiled" in engines:
        for path in (native, fmu):                 # compile and cache both libraries
            loop_seconds(path, {"simulation.engine": "compiled", "simulation.t_end": 0.01})
    else:                                          # warm-up: imports, the FMU's cache
        for path in (native, fmu):
            loop_seconds(path, {"simulation.engine": engines[0], "simulation.t_end": 0.01})
    measures = {}
    for engine in engines:
        for name, path in (("native", native), ("fmu", fmu)):
            measures[f"{name} {engine}"] = (
                lambda p=path, e=engine: loop_seconds(p, {"simulation.engine": e}))
    t = medians(measures, repeat)
    steps = 20000
    print("figure2, 20 s at 1 ms (20000 steps), loop wall time, medians:")
    for engine in engines:
        a, b = t[f"native {engine}"], t[f"fmu {engine}"]
        print(f"  {engine:11s}: native {a:.4f} s, actuator as CS FMU {b:.4f} s: ratio "
              f"{b / a:.2f}, the FMU block {1e6 * (b - a) / steps:.2f} us/step more")
    if "interpreted" in engines and "generated" in engines:
        print(f"  the FMU diagram: generated / native generated = "
              f"{t['fmu generated'] / t['native generated']:.2f}; interpreted / generated "
              f"= {t['fmu interpreted'] / t['fmu generated']:.2f}")


def van_der_pol_reference(times: np.ndarray) -> np.ndarray:
    """x(t) of x'' - (1 - x^2) x' + x = 0, x(0) = 2, x'(0) = 0 by LSODA at rtol 1e-12."""
    from scipy.integrate import solve_ivp
    solution = solve_ivp(lambda t, y: [y[1], (1.0 - y[0] ** 2) * y[1] - y[0]],
                         (times[0], times[-1]), [2.0, 0.0], method="LSODA", t_eval=times,
                         rtol=1e-12, atol=1e-14)
    return solution.y[0]


def van_der_pol(repeat: int, folder: Path) -> None:
    import fmpy
    fmu = build_fmu("van_der_pol_me", folder)
    engines = ("generated", "compiled", "interpreted")
    for name in engines:
        engine = "" if name == "generated" else f", engine: {name}"
        (folder / f"vdp-{name}.yaml").write_text(VDP.format(t_end=20.0, engine=engine))
    cosim.run(cosim.load(folder / "vdp-compiled.yaml"))       # warm-up: builds the library

    def fmpy_run(stop: float, tolerance: float | None):
        return fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode",
                                 stop_time=stop, output_interval=0.001, output=["x"],
                                 start_values={"mu": 1.0}, relative_tolerance=tolerance)

    def fmpy_seconds(tolerance: float | None) -> float:
        started = time.perf_counter()
        fmpy_run(20.0, tolerance)
        whole = time.perf_counter() - started
        started = time.perf_counter()
        fmpy_run(0.001, tolerance)                 # its start-up: extract, load, set up
        return whole - (time.perf_counter() - started)

    t = medians({**{name: (lambda name=name: loop_seconds(folder / f"vdp-{name}.yaml", {}))
                    for name in engines},
                 "fmpy": lambda: fmpy_seconds(None),
                 "fmpy tight": lambda: fmpy_seconds(1e-10),
                 "compiled whole": lambda: whole_seconds(
                     lambda: cosim.run(cosim.load(folder / "vdp-compiled.yaml"))),
                 "fmpy whole": lambda: whole_seconds(lambda: fmpy_run(20.0, None))}, repeat)
    ours = cosim.run(cosim.load(folder / "vdp-generated.yaml"))
    error_ours = float(np.max(np.abs(ours["vdp.x"][:, 0] - van_der_pol_reference(ours.time))))
    compiled = cosim.run(cosim.load(folder / "vdp-compiled.yaml"))
    same = all(np.array_equal(compiled[name], ours[name]) for name in ("vdp.x", "vdp.v"))
    errors = {}
    for name, tolerance in (("fmpy", None), ("fmpy tight", 1e-10)):
        theirs = fmpy_run(20.0, tolerance)
        errors[name] = float(np.max(np.abs(theirs["x"]
                                           - van_der_pol_reference(theirs["time"]))))
    print("ME Van der Pol FMU, 20 s, output every 1 ms, medians:")
    print(f"  cosim generated (RK4, h = 1 ms)   {t['generated']:.3f} s, max |x - x_ref| "
          f"{error_ours:.1e}")
    print(f"  cosim compiled (RK4, h = 1 ms)    {t['compiled']:.4f} s, the generated "
          f"numbers bit for bit: {same}")
    print(f"  cosim interpreted                 {t['interpreted']:.3f} s")
    for name, words in (("fmpy", "default rtol"), ("fmpy tight", "rtol 1e-10")):
        print(f"  fmpy CVode, {words:12s}          {t[name]:.3f} s (start-up removed), "
              f"max |x - x_ref| {errors[name]:.1e}; cosim generated / it = "
              f"{t['generated'] / t[name]:.2f}, compiled / it = "
              f"{t['compiled'] / t[name]:.3f}")
    print(f"  whole calls (load, start-up, results): cosim.run compiled (library cached) "
          f"{t['compiled whole']:.3f} s, fmpy.simulate_fmu CVode default rtol "
          f"{t['fmpy whole']:.3f} s; ratio {t['compiled whole'] / t['fmpy whole']:.2f}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--figure2-generated", action="store_true",
                        help="only figure2 native against the CS FMU, generated engine")
    args = parser.parse_args()
    import os
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} at the start")
    if (ROOT / "fmus" / "actuator.fmu").exists():
        figure2(args.repeat, ("generated",) if args.figure2_generated
                else ("generated", "compiled", "interpreted"))
    else:
        print("fmus/actuator.fmu is missing: run .venv/bin/python fmus/build.py")
    if not args.figure2_generated:
        with tempfile.TemporaryDirectory() as tmp:
            van_der_pol(args.repeat, Path(tmp))
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
