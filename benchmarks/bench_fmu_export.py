"""FMU export: build time, agreement with the Python blocks, and doStep cost.

    .venv/bin/python benchmarks/bench_fmu_export.py [T_END]

For each FMU of fmus/build.py (built here into a temporary folder): the export time (trace,
generate, compile, package), the largest |FMU - Python| over a figure2 master run of T_END s
(default 20) when the FMU is driven with the inputs the Python blocks received (CS), and
the median wall time of one fmpy doStep (with set/get of the ports). ME: the arm under
constant torque by fmpy's CVode (rtol 1e-10) against scipy DOP853 (rtol 1e-12).
"""
from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import cosim  # noqa: E402
from cosim.core.mathops import FLOAT_MATH  # noqa: E402
from cosim.fmi.exporter.package import export_fmu  # noqa: E402
from cosim.loading.loader import load_diagram  # noqa: E402

FIGURE2 = ROOT / "diagrams" / "figure2.yaml"
GROUPS = {"actuator": ["actuator"], "arm": ["plant"],
          "controller": ["reference", "adaptive_law", "vsc", "estimator"]}


def source_of(results, wiring, name: str) -> np.ndarray:
    block_port, element = name.rsplit("[", 1)
    block, port = block_port.split(".")
    i = wiring.names.index(block)
    src = wiring.sources[i][wiring.blocks[i].input_index(port)]
    out = wiring.blocks[src.block].output_ports[src.port]
    column = list(range(out.size))[src.elements][int(element[:-1])]
    return results[f"{wiring.names[src.block]}.{out.name}"][:, column]


def drive(path: Path, results, wiring, h: float) -> tuple[float, float]:
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins = [v.name for v in md.modelVariables if v.causality == "input"]
    outs = [v.name for v in md.modelVariables if v.causality == "output"]
    fmi2 = md.fmiVersion == "2.0"
    fmu = (FMU2Slave if fmi2 else FMU3Slave)(guid=md.guid, unzipDirectory=extract(path),
                                             modelIdentifier=md.coSimulation.modelIdentifier,
                                             instanceName="bench")
    fmu.instantiate()
    if fmi2:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    else:
        fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    get, put = (fmu.getReal, fmu.setReal) if fmi2 else (fmu.getFloat64, fmu.setFloat64)
    u = np.array([source_of(results, wiring, n) for n in ins]).T
    y = np.array([results[n.rsplit("[", 1)[0]][:, int(n.rsplit("[", 1)[1][:-1])]
                  for n in outs]).T
    in_refs, out_refs = [vr[n] for n in ins], [vr[n] for n in outs]
    worst, costs = 0.0, []
    for k in range(len(results.time)):
        started = time.perf_counter()
        if ins:
            put(in_refs, list(u[k]))
        got = get(out_refs)
        if k + 1 < len(results.time):
            fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        costs.append(time.perf_counter() - started)
        worst = max(worst, float(np.max(np.abs(np.array(got) - y[k]))))
    fmu.terminate()
    fmu.freeInstance()
    return worst, statistics.median(costs)


def arm_me_error(path: Path) -> float:
    arm = load_diagram(FIGURE2).blocks["plant"]
    tau, d = [1.0, -0.5], [0.2, 0.1]
    names = ["plant.tau[0]", "plant.tau[1]", "plant.d[0]", "plant.d[1]"]
    signal = np.array([(0.0, *tau, *d), (2.0, *tau, *d)],
                      dtype=[("time", float)] + [(n, float) for n in names])
    r = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=2.0, output_interval=0.01,
                     input=signal, relative_tolerance=1e-10, output=["plant.q[0]", "plant.q[1]"])
    ref = solve_ivp(lambda t, x: arm.derivatives(FLOAT_MATH, t, list(x), [tau, d]), (0, 2),
                    arm.initial_state, method="DOP853", rtol=1e-12, atol=1e-12,
                    dense_output=True).sol(r["time"])
    return float(max(np.max(np.abs(r["plant.q[0]"] - ref[0])),
                     np.max(np.abs(r["plant.q[1]"] - ref[1]))))


def main() -> None:
    t_end = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
    diagram = load_diagram(FIGURE2, {"simulation.t_end": t_end})
    diagram.record = None
    results = cosim.run(diagram)
    wiring, h = diagram.check(), diagram.settings.step
    with tempfile.TemporaryDirectory() as folder:
        for version in ("2", "3"):
            for name, blocks in GROUPS.items():
                path = Path(folder) / f"{name}{version}.fmu"
                started = time.perf_counter()
                export_fmu(load_diagram(FIGURE2), blocks, path, version, "both")
                built = time.perf_counter() - started
                worst, step = drive(path, results, wiring, h)
                print(f"FMI {version} {name:10s}: export {built:5.2f} s, CS max |FMU - Python| "
                      f"= {worst:.3g} over {len(results.time)} points, set+get+doStep "
                      f"{step * 1e6:6.1f} us (median)")
                if name == "arm":
                    print(f"FMI {version} arm ME (CVode rtol 1e-10) vs DOP853: "
                          f"max |q error| = {arm_me_error(path):.3g} rad")


if __name__ == "__main__":
    main()
