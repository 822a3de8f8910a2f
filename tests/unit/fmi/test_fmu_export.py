"""FMU export: validity (fmpy and fmu-manipulation-toolbox), numbers against the Python
blocks, the FMI functions' behaviour (instances, reset, state, errors) and export errors.

The exported FMUs of diagrams/figure2.yaml are driven the way the cosim master drives an
FMU: at each communication point t_k = k h, set the inputs the Python blocks received in a
master run, read the outputs, doStep(t_k, h). Same integrator and operations, so the CS
outputs must match the master's to 1e-10 (measured: bit for bit).
"""
from __future__ import annotations

import ctypes
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    defaultCallbacks,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

import cosim
from cosim.core.block import Block
from cosim.core.diagram import Diagram
from cosim.core.errors import ExportError
from cosim.core.mathops import FLOAT_MATH
from cosim.fmi.exporter.package import export_fmu
from cosim.loading.loader import load_diagram
from tests.helper_blocks import BranchesInPython

GROUPS = {"actuator": ["actuator"], "arm": ["plant"],
          "controller": ["reference", "adaptive_law", "vsc", "estimator"]}
T_END = 1.0


# The tests that use `built` are marked slow and needs_cc: its six exports compile C, 3-5 s
# on a 2-core machine (whichever of them runs first pays it).
@pytest.fixture(scope="module")
def built(figure2_yaml, tmp_path_factory):
    """The three FMUs of the recipe, FMI 2 and 3, CS + ME: {(name, version): path}."""
    folder = tmp_path_factory.mktemp("fmus")
    diagram = load_diagram(figure2_yaml)
    return {(name, v): export_fmu(diagram, blocks, folder / f"{name}{v}.fmu", v, "both").path
            for name, blocks in GROUPS.items() for v in ("2", "3")}


@pytest.fixture(scope="module")
def master_run(figure2_yaml):
    """A master run of figure2 recording every output, and its wiring."""
    # Jacobi: the master holds each block's inputs over the step, as a CS FMU's doStep does
    diagram = load_diagram(figure2_yaml, {"simulation.t_end": T_END,
                                          "simulation.coupling": "jacobi"})
    diagram.record = None
    return cosim.run(diagram), diagram.check(), diagram.settings.step


def input_signal(results, wiring, name: str) -> np.ndarray:
    """What the master fed the input ``<block>.<port>[i]``."""
    block_port, element = name.rsplit("[", 1)
    block, port = block_port.split(".")
    i = wiring.names.index(block)
    source = wiring.sources[i][wiring.blocks[i].input_index(port)]
    source_port = wiring.blocks[source.block].output_ports[source.port]
    column = list(range(source_port.size))[source.elements][int(element[:-1])]
    return results[f"{wiring.names[source.block]}.{source_port.name}"][:, column]


class Driver:
    """An FMU instance (FMI 2 or 3, CS) with the calls the tests need, and its log."""

    def __init__(self, path: Path, name: str = "instance", unzipped: str | None = None):
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self.log: list[str] = []
        self.fmi2 = self.md.fmiVersion == "2.0"
        cls = FMU2Slave if self.fmi2 else FMU3Slave
        self.fmu = cls(guid=self.md.guid, unzipDirectory=unzipped or extract(path),
                       modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        if self.fmi2:
            self.callbacks = fmi2CallbackFunctions()
            self.callbacks.logger = fmi2CallbackLoggerTYPE(
                lambda env, inst, status, cat, msg: self.log.append(msg.decode()))
            self.callbacks.allocateMemory = defaultCallbacks.allocateMemory
            self.callbacks.freeMemory = defaultCallbacks.freeMemory
            self.fmu.instantiate(callbacks=self.callbacks)
        else:
            self.fmu.instantiate(logMessage=lambda env, status, cat, msg:
                                 self.log.append(msg.decode()))
        self.start()

    def start(self, parameters: dict | None = None) -> None:
        if self.fmi2:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        if parameters:
            self.set(parameters)
        self.fmu.exitInitializationMode()

    def set(self, values: dict) -> None:
        setter = self.fmu.setReal if self.fmi2 else self.fmu.setFloat64
        setter([self.vr[n] for n in values], list(values.values()))

    def get(self, names) -> list[float]:
        getter = self.fmu.getReal if self.fmi2 else self.fmu.getFloat64
        return getter([self.vr[n] for n in names])

    def step(self, t: float, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def run(self, inputs: np.ndarray, h: float, steps: int) -> np.ndarray:
        """Outputs at t_0 .. t_steps with the inputs row k held over step k."""
        rows = []
        for k in range(steps + 1):
            if self.inputs:
                self.set(dict(zip(self.inputs, inputs[k])))
            rows.append(self.get(self.outputs))
            if k < steps:
                self.step(k * h, h)
        return np.array(rows)

    def reset(self) -> None:
        self.fmu.reset()
        self.start()

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def master_inputs(driver: Driver, master_run) -> np.ndarray:
    results, wiring, _ = master_run
    if not driver.inputs:
        return np.zeros((len(results.time), 0))
    return np.array([input_signal(results, wiring, n) for n in driver.inputs]).T


def master_outputs(driver: Driver, master_run) -> np.ndarray:
    results, _, _ = master_run
    return np.array([results[n.rsplit("[", 1)[0]][:, int(n.rsplit("[", 1)[1][:-1])]
                     for n in driver.outputs]).T


# -- validity ---------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.needs_cc
@pytest.mark.needs_fmutool
@pytest.mark.parametrize("name", sorted(GROUPS))
@pytest.mark.parametrize("version", ["2", "3"])
def test_recipe_fmus_are_valid(built, name, version):
    path = built[(name, version)]
    assert validate_fmu(str(path)) == []
    check_with_fmutool(path, version)


@pytest.mark.needs_cc
@pytest.mark.needs_fmutool
@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("interface", ["cs", "me"])
def test_single_interface_fmus_are_valid(figure2_yaml, tmp_path, version, interface):
    path = export_fmu(load_diagram(figure2_yaml), ["plant"], tmp_path / "arm.fmu", version,
                      interface).path
    assert validate_fmu(str(path)) == []
    check_with_fmutool(path, version)
    md = read_model_description(path)
    assert (md.coSimulation is not None) == (interface == "cs")
    assert (md.modelExchange is not None) == (interface == "me")


def check_with_fmutool(path: Path, version: str) -> None:
    tool = shutil.which("fmutool", path=str(Path(sys.executable).parent)) or shutil.which("fmutool")
    assert tool, "fmutool (package fmu-manipulation-toolbox, the test extra) is not installed"
    result = subprocess.run([tool, "-input", str(path), "-check"], capture_output=True,
                            text=True, timeout=120)
    text = result.stdout + result.stderr
    assert result.returncode == 0, text
    assert f"compliant with FMI-{version}.0" in text, text
    assert not [line for line in text.splitlines() if line.startswith("ERROR")], text


@pytest.mark.slow
@pytest.mark.needs_cc
def test_zip_layout_and_sources(built):
    for (name, version), path in built.items():
        with zipfile.ZipFile(path) as archive:
            files = set(archive.namelist())
        platform = "linux64" if version == "2" else "x86_64-linux"
        assert {"modelDescription.xml", f"binaries/{platform}/{name}{version}.so",
                "sources/model.c", "sources/model.h", "sources/cosim_runtime.c",
                "documentation/index.html"} <= files
        assert ("sources/buildDescription.xml" in files) == (version == "3")
        assert not any(f.startswith(("/", ".")) or "\\" in f for f in files)


@pytest.mark.slow
@pytest.mark.needs_cc
def test_binary_exports_only_fmi_functions_and_links_only_libc_libm(built, tmp_path):
    library = tmp_path / "arm.so"
    with zipfile.ZipFile(built[("arm", "2")]) as archive:
        library.write_bytes(archive.read("binaries/linux64/arm2.so"))
    nm = shutil.which("nm")
    if nm:
        symbols = subprocess.run([nm, "-D", "--defined-only", str(library)], capture_output=True,
                                 text=True).stdout.split()
        exported = [s for s in symbols if s.startswith(("fmi", "model", "cosim"))]
        assert exported and all(s.startswith("fmi2") for s in exported)
        assert "fmi2GetRealOutputDerivatives" in exported and "fmi2GetDerivatives" in exported
    needed = subprocess.run(["ldd", str(library)], capture_output=True, text=True).stdout
    libraries = {line.split()[0] for line in needed.splitlines() if "=>" in line}
    assert libraries <= {"libc.so.6", "libm.so.6"}, libraries


@pytest.mark.slow
@pytest.mark.needs_cc
def test_variable_names_and_parameters(built):
    md = read_model_description(built[("controller", "2")])
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["vsc.phi[1]"].causality == "parameter"
    assert float(by_name["vsc.phi[1]"].start) == 0.1
    assert float(by_name["estimator.sigma0"].start) == 5.0
    assert by_name["estimator.p0[0]"].variability == "fixed"       # sets the initial state
    assert by_name["reference.q[0]"].causality == "input"          # fed from outside
    assert "adaptive_law.qr_dot[0]" not in by_name                 # fed inside the group
    assert by_name["estimator.p_hat[1]"].causality == "output"
    # feedthrough is element-wise: reference.qbar[0] = q[0] - qd[0], nothing else
    qbar = next(u for u in md.outputs if u.variable.name == "reference.qbar[0]")
    assert sorted(v.name for v in qbar.dependencies) == ["reference.q[0]", "reference.qd[0]"]
    p_hat = next(u for u in md.outputs if u.variable.name == "estimator.p_hat[0]")
    assert [v.name for v in p_hat.dependencies] == ["estimator.state[0]"]   # no feedthrough


# -- numbers ----------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.needs_cc
@pytest.mark.parametrize("name", sorted(GROUPS))
@pytest.mark.parametrize("version", ["2", "3"])
def test_cs_matches_the_python_blocks(built, master_run, name, version):
    driver = Driver(built[(name, version)])
    _, _, h = master_run
    expected = master_outputs(driver, master_run)
    got = driver.run(master_inputs(driver, master_run), h, len(expected) - 1)
    driver.close()
    assert np.max(np.abs(got - expected)) <= 1e-10


@pytest.mark.slow
@pytest.mark.needs_cc
@pytest.mark.parametrize("version", ["2", "3"])
def test_actuator_step_response(built, version):
    names = ["actuator.u[0]", "actuator.u[1]"]
    signal = np.array([(0.0, 1.0, 1.0), (0.2, 1.0, 1.0)],
                      dtype=[("time", float)] + [(n, float) for n in names])
    path = str(built[("actuator", version)])
    cs = simulate_fmu(path, fmi_type="CoSimulation", stop_time=0.2, output_interval=1e-3,
                      step_size=1e-3, input=signal, output=["actuator.y[0]", "actuator.y[1]"])
    exact = 1.0 - np.exp(-100.0 * cs["time"])
    for port in ("actuator.y[0]", "actuator.y[1]"):       # ZOH of a step is exact
        assert np.max(np.abs(cs[port] - exact)) < 1e-12
    me = simulate_fmu(path, fmi_type="ModelExchange", stop_time=0.2, output_interval=1e-3,
                      input=signal, relative_tolerance=1e-10, output=["actuator.y[0]"])
    assert np.max(np.abs(me["actuator.y[0]"] - (1.0 - np.exp(-100.0 * me["time"])))) < 1e-7


@pytest.mark.slow
@pytest.mark.needs_cc
@pytest.mark.parametrize("version", ["2", "3"])
def test_arm_me_with_fmpy_solver_matches_a_tight_python_solve(figure2_yaml, built, version):
    """CVode at rtol 1e-10 vs scipy's DOP853 at 1e-12 on the Python derivatives: measured
    5.5e-9 rad; 1e-7 leaves room for the solver's global error, not for a wrong equation."""
    arm = load_diagram(figure2_yaml).blocks["plant"]
    tau, d = [1.0, -0.5], [0.2, 0.1]
    names = ["plant.tau[0]", "plant.tau[1]", "plant.d[0]", "plant.d[1]"]
    signal = np.array([(0.0, *tau, *d), (2.0, *tau, *d)],
                      dtype=[("time", float)] + [(n, float) for n in names])
    result = simulate_fmu(str(built[("arm", version)]), fmi_type="ModelExchange", stop_time=2.0,
                          output_interval=0.01, input=signal, relative_tolerance=1e-10,
                          output=["plant.q[0]", "plant.q[1]", "plant.qdot[0]"])
    reference = solve_ivp(lambda t, x: arm.derivatives(FLOAT_MATH, t, list(x), [tau, d]),
                          (0.0, 2.0), arm.initial_state, method="DOP853", rtol=1e-12,
                          atol=1e-12, dense_output=True).sol(result["time"])
    for k, name in enumerate(["plant.q[0]", "plant.q[1]", "plant.qdot[0]"]):
        assert np.max(np.abs(result[name] - reference[k])) < 1e-7


@pytest.mark.slow
@pytest.mark.needs_cc
@pytest.mark.parametrize("version", ["2", "3"])
def test_controller_me_with_fmpy_solver_matches_a_tight_python_solve(figure2_yaml, built, version):
    """Inputs held over 50 ms intervals (given to fmpy as steps, so its solver restarts at
    each): P-hat from CVode at rtol 1e-10 vs DOP853 at 1e-12 on the Python blocks, interval
    by interval. Measured 1e-9 to 1e-8 (kg); 1e-7 is the solver's error budget."""
    blocks = {n: load_diagram(figure2_yaml).blocks[n] for n in GROUPS["controller"]}
    knots = np.arange(0.0, 1.0 + 1e-9, 0.05)
    held = {"q": [0.3 * np.sin(knots), 0.2 * np.cos(2 * knots)],
            "qdot": [0.3 * np.cos(knots), -0.4 * np.sin(2 * knots)],
            "qd": [np.sin(knots), 0.1 * np.sin(3 * knots)],
            "qd_dot": [np.cos(knots), 0.3 * np.cos(3 * knots)],
            "qd_ddot": [-np.sin(knots), -0.9 * np.sin(3 * knots)]}
    columns = {f"reference.{port}[{i}]": v[i] for port, v in held.items() for i in range(2)}
    columns.update({f"adaptive_law.{port}[{i}]": held[port][i] for port in ("q", "qdot")
                    for i in range(2)})
    rows = [0] + [k for k in range(1, len(knots)) for _ in (0, 1)]   # a step at each knot
    values = [0] + [k - 1 + j for k in range(1, len(knots)) for j in (0, 1)]
    signal = np.zeros(len(rows), dtype=[("time", float)] + [(n, float) for n in columns])
    signal["time"] = knots[rows]
    for name, column in columns.items():
        signal[name] = column[values]
    result = simulate_fmu(str(built[("controller", version)]), fmi_type="ModelExchange",
                          stop_time=1.0, output_interval=0.05, input=signal,
                          relative_tolerance=1e-10, record_events=False,
                          output=["estimator.p_hat[0]", "estimator.p_hat[1]"])
    m = FLOAT_MATH

    def rhs(k):
        at = [[float(row[k]) for row in held[port]] for port in held]

        def f(t, p_hat):
            _, qr_dot, qr_ddot, s = blocks["reference"].outputs(m, t, [], at)
            _, y = blocks["adaptive_law"].outputs(m, t, [], [at[0], at[1], qr_dot, qr_ddot,
                                                              list(p_hat)])
            return blocks["estimator"].derivatives(m, t, list(p_hat), [y, s])
        return f

    p_hat, reference = list(blocks["estimator"].initial_state), []
    for k in range(len(knots)):
        reference.append(p_hat)
        if k + 1 < len(knots):
            p_hat = list(solve_ivp(rhs(k), (knots[k], knots[k + 1]), p_hat, method="DOP853",
                                   rtol=1e-12, atol=1e-12).y[:, -1])
    reference = np.array(reference)
    assert np.allclose(result["time"], knots)
    for i in range(2):
        assert np.max(np.abs(result[f"estimator.p_hat[{i}]"] - reference[:, i])) < 1e-7


@pytest.mark.slow
@pytest.mark.needs_cc
def test_me_derivatives_equal_the_python_blocks(figure2_yaml, built):
    """getDerivatives of the controller (internal wiring composed) at random points."""
    path = built[("controller", "2")]
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.enterContinuousTimeMode()
    diagram = load_diagram(figure2_yaml)
    blocks = {n: diagram.blocks[n] for n in GROUPS["controller"]}
    rng = np.random.default_rng(4)
    m = FLOAT_MATH
    for _ in range(5):
        q, qdot, qd, qd_dot, qd_ddot = (list(rng.normal(size=2)) for _ in range(5))
        p_hat = list(rng.uniform(0.5, 2.5, size=2))
        x = (ctypes.c_double * 2)(*p_hat)
        fmu.setContinuousStates(x, 2)
        values = {}
        for port, v in (("q", q), ("qdot", qdot), ("qd", qd), ("qd_dot", qd_dot),
                        ("qd_ddot", qd_ddot)):
            values.update({f"reference.{port}[{i}]": v[i] for i in range(2)})
        values.update({f"adaptive_law.q[{i}]": q[i] for i in range(2)})
        values.update({f"adaptive_law.qdot[{i}]": qdot[i] for i in range(2)})
        fmu.setReal([vr[n] for n in values], list(values.values()))
        _, qr_dot, qr_ddot, s = blocks["reference"].outputs(m, 0.0, [], [q, qdot, qd, qd_dot,
                                                                       qd_ddot])
        tau, y = blocks["adaptive_law"].outputs(m, 0.0, [], [q, qdot, qr_dot, qr_ddot, p_hat])
        expected = blocks["estimator"].derivatives(m, 0.0, p_hat, [y, s])
        dx = (ctypes.c_double * 2)()
        fmu.getDerivatives(dx, 2)
        got = list(dx)
        assert np.allclose(got, expected, rtol=1e-14, atol=1e-14)
        vsc = blocks["vsc"].outputs(m, 0.0, [], [s])[0]
        assert np.allclose(fmu.getReal([vr["vsc.tau[0]"], vr["adaptive_law.tau[1]"]]),
                           [vsc[0], tau[1]], rtol=1e-14, atol=1e-14)
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.slow
@pytest.mark.needs_cc
def test_another_step_size_uses_the_runtime_matrix_exponential(built):
    """doStep with h other than the diagram's recomputes the ZOH matrices in C."""
    driver = Driver(built[("actuator", "2")])
    driver.set({"actuator.u[0]": 1.0, "actuator.u[1]": -2.0})
    driver.step(0.0, 0.0137)
    y = driver.get(["actuator.y[0]", "actuator.y[1]"])
    driver.close()
    exact = 1.0 - np.exp(-100.0 * 0.0137)
    assert y == pytest.approx([exact, -2.0 * exact], rel=1e-13)


# -- FMI behaviour ----------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.needs_cc
def test_two_instances_at_once_keep_their_own_state(built, master_run):
    path = built[("arm", "2")]
    unzipped = extract(path)
    _, _, h = master_run
    single = Driver(path, "single", unzipped)
    inputs = master_inputs(single, master_run)[:201]
    alone = single.run(inputs, h, 200)
    single.close()
    a, b = Driver(path, "a", unzipped), Driver(path, "b", unzipped)
    b.fmu.reset()
    b.start({"plant.m2": 2.0})
    rows_a, rows_b = [], []
    for k in range(201):                     # interleaved, in one process
        for driver, rows in ((a, rows_a), (b, rows_b)):
            driver.set(dict(zip(driver.inputs, inputs[k])))
            rows.append(driver.get(driver.outputs))
            if k < 200:
                driver.step(k * h, h)
    a.close()
    b.close()
    assert np.array_equal(np.array(rows_a), alone)
    assert np.max(np.abs(np.array(rows_b) - alone)) > 1e-3    # the heavier arm moves otherwise


@pytest.mark.slow
@pytest.mark.needs_cc
def test_reset_starts_over(built, master_run):
    driver = Driver(built[("controller", "3")])
    _, _, h = master_run
    inputs = master_inputs(driver, master_run)
    first = driver.run(inputs, h, 100)
    driver.reset()
    second = driver.run(inputs, h, 100)
    driver.close()
    assert np.array_equal(first, second)


@pytest.mark.slow
@pytest.mark.needs_cc
@pytest.mark.parametrize("version", ["2", "3"])
def test_fmu_state_get_set_and_serialise_round_trip(built, master_run, version):
    driver = Driver(built[("controller", version)])
    _, _, h = master_run
    inputs = master_inputs(driver, master_run)
    fmu = driver.fmu
    driver.run(inputs[:51], h, 50)             # at t = 50 h... one more step below
    driver.step(50 * h, h)
    state = fmu.getFMUstate() if driver.fmi2 else fmu.getFMUState()
    serialize = fmu.serializeFMUstate if driver.fmi2 else fmu.serializeFMUState
    deserialize = fmu.deSerializeFMUstate if driver.fmi2 else fmu.deserializeFMUState
    restore = fmu.setFMUstate if driver.fmi2 else fmu.setFMUState
    data = serialize(state)

    def continue_from(k0: int) -> np.ndarray:
        rows = []
        for k in range(k0, k0 + 50):
            driver.set(dict(zip(driver.inputs, inputs[k])))
            rows.append(driver.get(driver.outputs))
            driver.step(k * h, h)
        return np.array(rows)

    reference = continue_from(51)
    restore(state)
    assert np.array_equal(continue_from(51), reference)
    restore(deserialize(data))
    assert np.array_equal(continue_from(51), reference)
    with pytest.raises(FMICallException):
        deserialize(bytes(len(data)))
    assert any("not a state of this FMU" in line for line in driver.log)
    (fmu.freeFMUstate if driver.fmi2 else fmu.freeFMUState)(state)
    driver.close()


@pytest.mark.slow
@pytest.mark.needs_cc
@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_input_is_an_error_with_a_message(built, version, bad):
    driver = Driver(built[("arm", version)])
    with pytest.raises(FMICallException):
        driver.set({"plant.tau[1]": bad})
    assert any("input plant.tau[1]" in line and "not finite" in line for line in driver.log)
    with pytest.raises(FMICallException):           # the instance is now in the error state
        driver.step(0.0, 1e-3)
    driver.reset()                                   # ... until reset
    driver.step(0.0, 1e-3)
    driver.close()


@pytest.mark.slow
@pytest.mark.needs_cc
@pytest.mark.parametrize("version", ["2", "3"])
def test_do_step_at_the_wrong_time_is_an_error(built, version):
    driver = Driver(built[("actuator", version)])
    driver.step(0.0, 1e-3)
    with pytest.raises(FMICallException):
        driver.step(0.5, 1e-3)
    assert any("wrong time" in line and "t = 0.001" in line for line in driver.log)
    driver.fmu.freeInstance()


@pytest.mark.slow
@pytest.mark.needs_cc
def test_a_state_that_becomes_nan_is_an_error(built):
    driver = Driver(built[("controller", "2")])
    driver.set({"reference.q[0]": 1e300, "reference.qdot[0]": 1e300,
                "adaptive_law.qdot[0]": 1e300, "adaptive_law.qdot[1]": 1e300})
    with pytest.raises(FMICallException):
        driver.step(0.0, 1e-3)
    assert any("doStep from t = 0" in line and "became" in line for line in driver.log)
    driver.fmu.freeInstance()


@pytest.mark.slow
@pytest.mark.needs_cc
def test_fmpy_compile_rebuilds_from_the_sources(built, tmp_path):
    """The sources/ (FMI 3: with buildDescription.xml) rebuild with fmpy's CMake build."""
    pytest.importorskip("fmpy.build")
    if not (shutil.which("cmake", path=str(Path(sys.executable).parent)) or shutil.which("cmake")):
        pytest.skip("cmake is not installed")
    from fmpy.build import build_platform_binary
    unzipped = tmp_path / "arm"
    with zipfile.ZipFile(built[("arm", "3")]) as archive:
        archive.extractall(unzipped)
    binary = unzipped / "binaries" / "x86_64-linux" / "arm3.so"
    binary.unlink()
    (tmp_path / "build").mkdir()
    build_platform_binary(unzipped, build_dir=tmp_path / "build")
    assert binary.is_file()
    driver = Driver(built[("arm", "3")], unzipped=str(unzipped))
    driver.set({"plant.tau[0]": 1.0})
    driver.step(0.0, 1e-3)
    assert driver.get(["plant.qdot[0]"])[0] != 0.0
    driver.close()


# -- export errors ----------------------------------------------------------------------
class SelfStepping(Block):
    type_name = "self_stepping_test"
    self_stepping = True

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1)

    def outputs(self, m, t, x, u):
        return [[0.0]]

    def advance(self, t, h, u):
        pass




def _diagram_with(block: Block) -> Diagram:
    from blocks import Constant
    diagram = Diagram().add(Constant("source", value=[1.0]), block)
    return diagram.connect("source.y", f"{block.name}.u")


@pytest.mark.parametrize("block, words", [
    (SelfStepping("imported"), "'imported' steps itself"),
    (BranchesInPython("switch"), "'switch' (branches_in_python)"),
])
def test_blocks_that_cannot_be_exported_are_named(tmp_path, block, words):
    with pytest.raises(ExportError) as error:
        export_fmu(_diagram_with(block), ["source", block.name], tmp_path / "x.fmu")
    assert words in str(error.value) and "cannot export" in str(error.value)
    assert not (tmp_path / "x.fmu").exists()


@pytest.mark.needs_cc
def test_cli_exports(figure2_yaml, cli, tmp_path):
    out = tmp_path / "act.fmu"
    code, stdout, _ = cli("export-fmu", figure2_yaml, "--block", "actuator", "-o", out,
                          "--interface", "cs", "--fmi", "3")
    assert code == 0 and out.is_file()
    assert "FMI 3 CS, blocks actuator: 2 inputs, 2 outputs" in stdout


@pytest.mark.parametrize("args, message", [
    (["--block", "nosuch"], "unknown block(s) 'nosuch'"),
    (["--block", "actuator", "--fmi", "4"], "--fmi: invalid choice"),
])
def test_cli_bad_input_is_one_line(figure2_yaml, cli, tmp_path, args, message):
    code, _, stderr = cli("export-fmu", figure2_yaml, *args, "-o", tmp_path / "x.fmu")
    assert code == 2
    assert message in stderr and len(stderr.strip().splitlines()) == 1


def test_no_c_compiler_is_a_clear_error(figure2_yaml, cli, tmp_path, monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))          # no cc, gcc or clang here
    code, _, stderr = cli("export-fmu", figure2_yaml, "--block", "actuator",
                          "-o", tmp_path / "a.fmu")
    assert code == 2
    assert "no C compiler found" in stderr and len(stderr.strip().splitlines()) == 1
    monkeypatch.setenv("CC", "/nonexistent/cc")
    code, _, stderr = cli("export-fmu", figure2_yaml, "--block", "actuator",
                          "-o", tmp_path / "a.fmu")
    assert code == 2 and "CC='/nonexistent/cc' is not on PATH" in stderr


@pytest.mark.slow
@pytest.mark.needs_cc
def test_an_imported_fmu_cannot_be_exported(diagrams_dir, built, cli, tmp_path):
    """The swap-in diagram with the exported actuator imported back as an `fmu` block."""
    text = (diagrams_dir / "figure2-fmu-actuator.yaml").read_text()
    assert "../fmus/actuator.fmu" in text
    diagram = tmp_path / "swap.yaml"
    diagram.write_text(text.replace("../fmus/actuator.fmu", str(built[("actuator", "2")])))
    code, _, stderr = cli("export-fmu", diagram, "--block", "actuator", "--block", "plant",
                          "-o", tmp_path / "x.fmu")
    assert code == 2
    assert "cannot export: block 'actuator' steps itself (an FMU)" in stderr
    assert len(stderr.strip().splitlines()) == 1
