"""The stability predictor with model-exchange FMUs (cosim.analysis.me_fmu_map): mass2 of
the split two-mass oscillator exported by the project's own export as an ME FMU (FMI 2 and
FMI 3, with directional derivatives) swapped in for the native block: the master's map has
the native diagram's spectral radius, and the same largest stable step; with the
directional derivatives withheld, finite differences give the same."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import cosim
from cosim.analysis import fmu_jacobian
from cosim.analysis.stability import largest_stable_step, stability_report, step_map
from cosim.cli.main import main
from cosim.core.errors import LinearizationError
from tests.unit.analysis.test_stability import TWO_MASSES

pytestmark = pytest.mark.needs_cc

SWAPPED = """
simulation: {{t_end: 10.0, step: 0.01, coupling: {coupling}, error_estimate: none}}
blocks:
  mass1: {{type: state_space, A: [[0.0, 1.0], [-20.0, -0.4]], B: [[0.0], [10.0]],
          C: [[1.0, 0.0]], x0: [1.0, 0.0]}}
  mass2: {{type: fmu, path: {path}, interface: me, inputs: {{u: ['mass2.u[0]']}},
          outputs: {{y: ['mass2.y[0]']}}{extra}}}
connections:
  - [mass2.y, mass1.u]
  - [mass1.y, mass2.u]
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """mass2 of TWO_MASSES exported as an ME FMU, FMI 2 and FMI 3."""
    folder = tmp_path_factory.mktemp("me-masses")
    native = cosim.diagram_from_text(TWO_MASSES.format(coupling="continuous"))
    try:
        for version in ("2", "3"):
            cosim.export_fmu(native, ["mass2"], folder / f"mass2-{version}.fmu",
                             fmi_version=version, interface="me")
    except cosim.CosimError as error:
        pytest.skip(f"cannot export the FMU: {error}")
    return folder


def swapped(folder, version="2", coupling="continuous", extra="") -> cosim.Diagram:
    return cosim.diagram_from_text(SWAPPED.format(
        coupling=coupling, path=folder / f"mass2-{version}.fmu", extra=extra))


def native(coupling="continuous") -> cosim.Diagram:
    return cosim.diagram_from_text(TWO_MASSES.format(coupling=coupling))


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("h", [0.05, 0.2, 0.4])
def test_me_fmu_swapped_in_has_the_native_spectral_radius(folder, version, h):
    """The FMU's states join the map through its directional derivatives, integrated by
    the master's RK4: the same radius as the native diagram (and the same exact flow)."""
    found = step_map(swapped(folder, version), step=h)
    reference = step_map(native(), step=h)
    assert found.linearised == [("mass2", "directional derivatives")]
    assert found.phi.shape == (4, 4)
    assert found.spectral_radius == pytest.approx(reference.spectral_radius, rel=1e-6)
    ours = np.sort_complex(np.linalg.eigvals(found.phi))
    theirs = np.sort_complex(np.linalg.eigvals(reference.phi))
    assert ours == pytest.approx(theirs, abs=1e-6)
    assert found.model_radius == pytest.approx(reference.model_radius, rel=1e-9)
    assert found.verdict == reference.verdict


def test_finite_differences_when_the_fmu_gives_no_directional_derivatives(folder,
                                                                          monkeypatch):
    monkeypatch.setattr(fmu_jacobian, "provides_directional_derivatives", lambda block: False)
    found = step_map(swapped(folder), step=0.2)
    reference = step_map(native(), step=0.2)
    assert found.linearised == [("mass2", "finite differences")]
    assert found.spectral_radius == pytest.approx(reference.spectral_radius, rel=1e-6)


def test_held_input_coupling(folder):
    """Jacobi: the FMU steps itself by RK4 (substeps 1, the diagram's), and the map
    integrates its linearisation the same way (mass1, native, by its zero-order hold): the
    real run's envelope grows per step by the map's spectral radius."""
    h = 0.05
    found = step_map(swapped(folder, coupling="jacobi"), step=h)
    assert found.linearised == [("mass2", "directional derivatives")]
    diagram = swapped(folder, coupling="jacobi")
    settings = dataclasses.replace(diagram.settings, step=h, t_end=40.0)
    results = cosim.run(dataclasses.replace(diagram, settings=settings))
    y = np.abs(np.asarray(results["mass1.y"], dtype=float).ravel())
    k = len(y) // 2
    # the envelope's growth per step over the second half against the radius
    growth = (np.max(y[-40:]) / np.max(y[k - 40:k])) ** (1.0 / (len(y) - k))
    assert growth == pytest.approx(found.spectral_radius, rel=2e-3)


@pytest.mark.slow
@pytest.mark.parametrize("version", ["2", "3"])
def test_largest_stable_step_is_the_native_diagrams(folder, version):
    ours = largest_stable_step(swapped(folder, version))
    theirs = largest_stable_step(native())
    assert ours == pytest.approx(theirs, rel=1e-6)


def test_report_and_validate_name_how_the_fmu_was_linearised(folder, tmp_path, capsys):
    report = stability_report(swapped(folder), search=False)
    assert report["linearised_fmus"] == [{"block": "mass2",
                                          "jacobians": "directional derivatives"}]
    path = tmp_path / "swapped.yaml"
    path.write_text(SWAPPED.format(coupling="continuous", path=folder / "mass2-2.fmu",
                                   extra=""))
    assert main(["validate", str(path), "--stability"]) == 2
    err = capsys.readouterr().err
    assert "linearises the model-exchange FMU(s) mass2" in err and "add --load" in err
    assert main(["validate", str(path), "--stability", "--load"]) == 0
    out = capsys.readouterr().out
    assert "FMU 'mass2' linearised by its directional derivatives" in out


def test_fmu_integrated_by_bdf_is_refused(folder):
    with pytest.raises(LinearizationError, match="integrated by bdf"):
        step_map(swapped(folder, extra=", integrator: bdf"))


def test_substeps_other_than_the_diagrams_on_jacobi_are_refused(folder):
    with pytest.raises(LinearizationError, match="substeps 4"):
        step_map(swapped(folder, coupling="jacobi", extra=", substeps: 4"))


def test_at_an_operating_time_the_master_runs_the_fmu_there(folder):
    """OperatingPoint(t=T) without states, continuous coupling: the master runs the diagram
    with the FMU joined to T; the point has the native run's states there (1e-9), and the
    map the native map's radius at that point. operating_point_at does not record an ME
    FMU's states (it raised an AttributeError before): a clear error. On jacobi the FMU
    integrates its states itself: refused."""
    from cosim.analysis.linearize import OperatingPoint, operating_point_at
    from cosim.analysis.me_fmu_map import linearised_diagram

    _, how, point = linearised_diagram(swapped(folder), OperatingPoint(t=1.0))
    reference = operating_point_at(native(), 1.0)
    assert point.t == pytest.approx(1.0)
    for name in ("mass1", "mass2"):
        assert point.states[name] == pytest.approx(reference.states[name], abs=1e-9)
    assert abs(reference.states["mass2"][0]) > 1e-2            # it has moved
    found = step_map(swapped(folder), OperatingPoint(t=1.0), step=0.2)
    assert found.spectral_radius == pytest.approx(
        step_map(native(), reference, step=0.2).spectral_radius, rel=1e-6)
    with pytest.raises(LinearizationError, match="does not record its states"):
        operating_point_at(swapped(folder), 1.0)
    with pytest.raises(LinearizationError, match="integrates it itself"):
        step_map(swapped(folder, coupling="jacobi"), OperatingPoint(t=1.0))
