"""The stability predictor with co-simulation FMUs: a split two-mass oscillator as two
FMUs exported by the project's own export (FMI 2 CS, canGetAndSetFMUState), identified by
their state get/set (cosim.analysis.cs_fmu_map), against the native blocks' maps (derived by
hand in test_stability.py) and against where real runs of the FMUs diverge."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import cosim
from cosim.analysis.stability import largest_stable_step, stability_report, step_map
from cosim.cli.main import main
from cosim.core.errors import LinearizationError
from tests.unit.analysis.test_stability import TWO_MASSES

pytestmark = pytest.mark.needs_cc

FMUS = """
simulation: {{t_end: 10.0, step: 0.01, coupling: {coupling}, error_estimate: none}}
blocks:
  mass1: {{type: fmu, path: {folder}/mass1.fmu, interface: cs, inputs: {{u: ['mass1.u[0]']}},
          outputs: {{y: ['mass1.y[0]']}}{extra}}}
  mass2: {{type: fmu, path: {folder}/mass2.fmu, interface: cs, inputs: {{u: ['mass2.u[0]']}},
          outputs: {{y: ['mass2.y[0]']}}{extra}}}
connections:
  - [mass2.y, mass1.u]
  - [mass1.y, mass2.u]
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """mass1 (x0 = [1, 0]) and mass2 of TWO_MASSES, each exported as an FMI 2 CS FMU."""
    folder = tmp_path_factory.mktemp("masses")
    native = cosim.diagram_from_text(TWO_MASSES.format(coupling="jacobi"))
    try:
        for name in ("mass1", "mass2"):
            cosim.export_fmu(native, [name], folder / f"{name}.fmu", fmi_version="2",
                             interface="cs")
    except cosim.CosimError as error:
        pytest.skip(f"cannot export the FMUs: {error}")
    return folder


def fmus(folder, coupling="jacobi", extrapolation=None, path=None) -> cosim.Diagram:
    extra = "" if extrapolation is None else f", extrapolation: {extrapolation}"
    text = FMUS.format(coupling=coupling, folder=folder, extra=extra)
    if path is None:
        return cosim.diagram_from_text(text)
    path.write_text(text)
    return cosim.load(str(path))


def native(coupling="jacobi") -> cosim.Diagram:
    return cosim.diagram_from_text(TWO_MASSES.format(coupling=coupling))


@pytest.mark.parametrize("h", [0.02, 0.05, 0.09])
def test_jacobi_map_of_the_fmus_has_the_native_blocks_spectrum(folder, h):
    """Two CS FMUs with Jacobi coupling are the native Jacobi split (each FMU's doStep is its
    block's exact ZOH): the identified map has the same eigenvalues (the coordinates of the
    FMUs' states differ), whose map test_stability.py derives by hand."""
    found = step_map(fmus(folder), step=h)
    reference = step_map(native(), step=h)
    assert [order for _, order, _ in found.identified] == [2, 2]
    assert all(fit < 1e-8 for _, _, fit in found.identified)
    ours = np.sort_complex(np.linalg.eigvals(found.phi))
    theirs = np.sort_complex(np.linalg.eigvals(reference.phi))
    assert ours == pytest.approx(theirs, abs=1e-8)
    assert found.model_radius is None                      # no equations to compare with


def test_extrapolation_order_is_part_of_the_map(folder):
    """Continuous coupling: order 0 holds the inputs (the Jacobi map, 4 states); orders 1
    and 2 add one and two past points of each FMU's input and output to the state."""
    h = 0.05
    held = step_map(fmus(folder, "continuous", 0), step=h)
    linear = step_map(fmus(folder, "continuous", 1), step=h)
    quadratic = step_map(fmus(folder, "continuous", 2), step=h)
    assert held.phi.shape == (4, 4) and linear.phi.shape == (8, 8)
    assert quadratic.phi.shape == (12, 12)
    assert held.spectral_radius == pytest.approx(step_map(native(), step=h).spectral_radius,
                                                 rel=1e-10)
    assert linear.spectral_radius != pytest.approx(held.spectral_radius, rel=1e-4)


def _grows(diagram, h: float, horizon: float = 600.0) -> bool:
    """Whether a run of the master at step h grows (its amplitude over the last quarter
    above that over the quarter before)."""
    settings = dataclasses.replace(diagram.settings, step=h, t_end=h * round(horizon / h))
    results = cosim.run(dataclasses.replace(diagram, settings=settings))
    if results.status != "ok":
        return True
    y = np.abs(np.asarray(results["mass1.y"]).reshape(-1))
    n = len(y) // 4
    return bool(y[-n:].max() > y[-2 * n:-n].max())


def _boundary(diagram, low: float, high: float) -> float:
    """The runs' own boundary between low (decays) and high (grows), to 1e-4 s."""
    assert not _grows(diagram, low) and _grows(diagram, high)
    while high - low > 1e-4:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if not _grows(diagram, middle) else (low, middle)
    return low


@pytest.mark.slow
@pytest.mark.parametrize("coupling, extrapolation", [("jacobi", None), ("continuous", 1),
                                                     ("continuous", 2)])
def test_predicts_where_the_fmu_split_oscillator_diverges(folder, coupling, extrapolation):
    diagram = fmus(folder, coupling, extrapolation)
    predicted = largest_stable_step(diagram)
    assert step_map(diagram, step=0.95 * predicted).verdict == "stable"
    assert step_map(diagram, step=1.05 * predicted).verdict == "unstable"
    measured = _boundary(diagram, 0.01, 0.3)
    assert abs(predicted - measured) <= 0.05 * measured, (predicted, measured)
    # measured (load 8-9): jacobi 0.081328 s predicted, the runs' boundary 0.081296..0.081396;
    # extrapolation 1: 0.181094 against 0.181055..0.181155; 2: 0.270469 against
    # 0.270547..0.270647 s
    assert abs(predicted - measured) <= 0.005 * measured, (predicted, measured)


def test_validate_stability_names_the_identified_fmus(folder, tmp_path, capsys):
    path = tmp_path / "fmus.yaml"
    fmus(folder, path=path)
    assert main(["validate", str(path), "--stability"]) == 2       # runs their code
    err = capsys.readouterr().err
    assert "--stability steps the co-simulation FMU(s) mass1, mass2 to identify them, " \
           "which runs their native code: add --load" in err and err.count("\n") == 1
    assert main(["validate", str(path), "--stability", "--load"]) == 0
    out = capsys.readouterr().out
    assert "(against 1: no linearised model of the diagram to compare with)" in out
    assert "FMU 'mass1' identified by its state get/set: order 2" in out
    assert "stable; largest stable step 0.08" in out


def test_an_fmu_without_state_get_set_is_refused_with_the_reason(folder, tmp_path):
    import shutil
    import zipfile

    source = folder / "mass2.fmu"
    target = tmp_path / "mass2.fmu"
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w") as new:
        for item in old.infolist():
            data = old.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'canGetAndSetFMUstate="true"',
                                    b'canGetAndSetFMUstate="false"')
                assert b'canGetAndSetFMUstate="false"' in data
            new.writestr(item, data)
    shutil.copy(folder / "mass1.fmu", tmp_path / "mass1.fmu")
    diagram = fmus(tmp_path)
    with pytest.raises(LinearizationError, match="block 'mass2' .*does not declare "
                                                 "canGetAndSetFMUState"):
        stability_report(diagram)
