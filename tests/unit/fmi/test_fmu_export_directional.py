"""Exported FMUs' directional derivatives (fmi2GetDirectionalDerivative /
fmi3GetDirectionalDerivative), computed from the traced equations
(cosim.codegen.c_jacobian): declared, equal to finite differences of the same FMU, covered
by the ModelStructure dependencies, and giving `cosim analyze` the native diagram's linear
model when the FMU is swapped in.

The FMUs are figure2.yaml's arm (the plant: nonlinear, 4 states, 4 inputs) and its
controller (reference, adaptive law, vsc, estimator: sat, switching sigma), FMI 2 and 3.
"""
from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from cosim.fmi.exporter.package import export_fmu
from cosim.loading.loader import load_diagram

pytestmark = [pytest.mark.needs_cc, pytest.mark.slow]

GROUPS = {"arm": ["plant"], "controller": ["reference", "adaptive_law", "vsc", "estimator"]}


@pytest.fixture(scope="module")
def exported(figure2_yaml, tmp_path_factory):
    """{(group, version): ExportedFmu} of the two groups, FMI 2 and 3, CS + ME."""
    folder = tmp_path_factory.mktemp("directional")
    diagram = load_diagram(figure2_yaml)
    return {(name, v): export_fmu(diagram, blocks, folder / f"{name}{v}.fmu", v, "both")
            for name, blocks in GROUPS.items() for v in ("2", "3")}


def description(path: Path) -> ElementTree.Element:
    with zipfile.ZipFile(path) as archive:
        return ElementTree.fromstring(archive.read("modelDescription.xml"))


class MeInstance:
    """An FMI 2 or 3 model-exchange instance (fmpy) in continuous-time mode, with the
    value references of its states, derivatives, inputs and outputs."""

    def __init__(self, path: Path, version: str, folder: Path):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Model
        from fmpy.fmi3 import FMU3Model

        md = read_model_description(str(path))
        self.version = version
        self.inputs = [v.valueReference for v in md.modelVariables if v.causality == "input"]
        self.outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
        self.states = [d.variable.derivative.valueReference for d in md.derivatives]
        self.derivatives = [d.variable.valueReference for d in md.derivatives]
        unzipped = extract(str(path), str(folder))
        kind = FMU2Model if version == "2" else FMU3Model
        self.fmu = kind(guid=md.guid, unzipDirectory=unzipped,
                        modelIdentifier=md.modelExchange.modelIdentifier,
                        instanceName="dd")
        self.fmu.instantiate()
        if version == "2":
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
            self.fmu.enterContinuousTimeMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
            self.fmu.exitInitializationMode()
            self.fmu.enterContinuousTimeMode()

    def set_point(self, t: float, x: np.ndarray, u: np.ndarray) -> None:
        self.fmu.setTime(t)
        if len(x):
            import ctypes
            values = (ctypes.c_double * len(x))(*map(float, x))
            self.fmu.setContinuousStates(values, len(x))
        if len(u):
            setter = self.fmu.setReal if self.version == "2" else self.fmu.setFloat64
            setter(self.inputs, list(map(float, u)))

    def unknowns(self) -> np.ndarray:
        """[y; dx] at the point set."""
        getter = self.fmu.getReal if self.version == "2" else self.fmu.getFloat64
        return np.array(getter(self.outputs + self.derivatives), dtype=float)

    def directional(self, knowns: list[int], seed: list[float]) -> np.ndarray:
        unknowns = self.outputs + self.derivatives
        if self.version == "2":
            return np.array(self.fmu.getDirectionalDerivative(unknowns, knowns, seed))
        return np.array(self.fmu.getDirectionalDerivative(unknowns, knowns, seed,
                                                          len(unknowns)))

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def operating_point(instance: MeInstance, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (rng.uniform(-0.8, 0.8, len(instance.states)),
            rng.uniform(-0.8, 0.8, len(instance.inputs)))


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", sorted(GROUPS))
def test_the_fmu_declares_directional_derivatives(exported, name, version):
    root = description(exported[(name, version)].path)
    flag = "providesDirectionalDerivative" if version == "2" else "providesDirectionalDerivatives"
    for interface in ("ModelExchange", "CoSimulation"):
        assert root.find(interface).get(flag) == "true"


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", sorted(GROUPS))
def test_the_fmu_is_valid_for_fmpy(exported, name, version):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(exported[(name, version)].path)) == []


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", sorted(GROUPS))
def test_directional_derivatives_equal_finite_differences(exported, name, version, tmp_path):
    """Each column d[y; dx]/d known (a state or an input) against central differences of the
    same FMU at three random points; a seed of several knowns is the sum of their columns."""
    check_against_differences(MeInstance(exported[(name, version)].path, version, tmp_path))


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", ["ball", "thermostat"])
def test_a_hybrid_export_s_directional_derivatives_equal_finite_differences(name, version,
                                                                            tmp_path):
    """A hybrid group (the bouncing ball; the room and its relay, whose mode is a discrete
    state): the same, between events (the discrete states and held outputs constant)."""
    from tests.unit.fmi.test_fmu_export_hybrid import CASES

    make, blocks, _, _ = CASES[name]
    fmu = export_fmu(make(), blocks, tmp_path / f"{name}{version}.fmu", version, "me")
    root = description(fmu.path)
    flag = "providesDirectionalDerivative" if version == "2" else "providesDirectionalDerivatives"
    assert root.find("ModelExchange").get(flag) == "true"
    check_against_differences(MeInstance(fmu.path, version, tmp_path))


def check_against_differences(instance: "MeInstance") -> None:
    try:
        knowns = instance.states + instance.inputs
        for seed in range(3):
            x, u = operating_point(instance, seed)
            t = 0.3 + seed
            columns = []
            for j, known in enumerate(knowns):
                instance.set_point(t, x, u)
                exact = instance.directional([known], [1.0])
                h = 1e-6 * max(1.0, abs(np.concatenate([x, u])[j]))
                sides = []
                for sign in (1.0, -1.0):
                    z = np.concatenate([x, u])
                    z[j] += sign * h
                    instance.set_point(t, z[:len(x)], z[len(x):])
                    sides.append(instance.unknowns())
                difference = (sides[0] - sides[1]) / (2 * h)
                scale = max(1.0, float(np.max(np.abs(difference))))
                assert np.max(np.abs(exact - difference)) <= 1e-6 * scale, (known, exact,
                                                                            difference)
                columns.append(exact)
            instance.set_point(t, x, u)
            weights = np.linspace(0.5, 1.5, len(knowns))
            combined = instance.directional(knowns, list(weights))
            assert combined == pytest.approx(np.array(columns).T @ weights, rel=1e-12,
                                             abs=1e-12)
    finally:
        instance.close()


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", sorted(GROUPS))
def test_dependencies_cover_every_non_zero_derivative(exported, name, version, tmp_path):
    """An entry d unknown / d known that is not zero at a point is listed in the unknown's
    ModelStructure dependencies (and every listed state or input is a known of the FMU)."""
    from fmpy import read_model_description

    path = exported[(name, version)].path
    md = read_model_description(str(path))
    listed = {}
    for unknown in md.outputs + md.derivatives:
        listed[unknown.variable.valueReference] = {d.valueReference
                                                   for d in unknown.dependencies or []}
    instance = MeInstance(path, version, tmp_path)
    try:
        x, u = operating_point(instance, 7)
        instance.set_point(0.7, x, u)
        unknowns = instance.outputs + instance.derivatives
        found = 0
        for known in instance.states + instance.inputs:
            column = instance.directional([known], [1.0])
            for vr, value in zip(unknowns, column):
                if value != 0.0:
                    found += 1
                    assert known in listed[vr], (vr, known)
        assert found > 0
    finally:
        instance.close()


SWAPPED = {"2": "arm2.fmu", "3": "arm3.fmu"}


@pytest.mark.parametrize("version", ["2", "3"])
def test_analyze_with_the_me_arm_swapped_in_gives_the_native_linear_model(
        exported, diagrams_dir, figure2_yaml, version, tmp_path):
    """figure2-fmu-plant.yaml with the arm as a model-exchange FMU: linear_model from the
    torque to q (and the closed loop from the disturbance) equals figure2.yaml's to 1e-9,
    the FMU linearised by its directional derivatives."""
    import shutil

    from cosim.analysis.model import linear_model

    shutil.copy(exported[("arm", version)].path, tmp_path / "arm.fmu")
    text = (diagrams_dir / "figure2-fmu-plant.yaml").read_text()
    text = text.replace("path: ../fmus/arm.fmu", f"path: {tmp_path / 'arm.fmu'}")
    text = text.replace("interface: cs", "interface: me")
    assert "interface: me" in text and str(tmp_path) in text
    swapped_file = tmp_path / "swapped.yaml"
    swapped_file.write_text(text)
    swapped, native = load_diagram(swapped_file), load_diagram(figure2_yaml)
    for inputs, outputs, opened in ((["actuator.y"], ["plant.q"], ["actuator.y"]),
                                    (["disturbance.d"], ["plant.q", "plant.qdot"], [])):
        theirs = linear_model(swapped, inputs, outputs, opened)
        ours = linear_model(native, inputs, outputs, opened)
        assert theirs.how["plant"] == "directional derivatives"
        assert sorted(np.linalg.eigvals(np.asarray(theirs.system.A)), key=_order) == \
            pytest.approx(sorted(np.linalg.eigvals(np.asarray(ours.system.A)), key=_order),
                          rel=1e-9, abs=1e-9)
        for w in (0.5, 5.0, 50.0):           # (the arm has integrators: no DC gain)
            a = np.asarray(theirs.system(1j * w))
            b = np.asarray(ours.system(1j * w))
            assert np.max(np.abs(a - b)) <= 1e-9 * max(1.0, float(np.max(np.abs(b))))


def _order(value: complex) -> tuple[float, float]:
    return (round(value.real, 6), round(value.imag, 6))
