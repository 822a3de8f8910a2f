"""Linearising a model-exchange FMU: by its directional derivatives when it provides them,
else by finite differences, said in the report (tests/fmus/lag_me.c: x' = (u - x)/T,
y = x + d u, with exact directional derivatives)."""
from __future__ import annotations

from pathlib import Path

import control
import numpy as np
import pytest

from tests.fmu_helpers import build_fmu, compiler, load_written, model_xml

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]

T_LAG, D = 0.1, 0.5

LOOP = """
simulation: {t_end: 1.0, step: 0.001}
blocks:
  ref: {type: constant, value: [1.0]}
  mix: {type: sum, signs: "+-", size: 1}
  f:
    type: fmu
    path: FILE
    interface: me
    inputs: {u: [u]}
    outputs: {y: [y]}
  k: {type: transfer_function, numerator: [2.0], denominator: [0.05, 1.0]}
connections:
  - [ref.y, mix.u1]
  - [k.y, mix.u2]
  - [mix.y, f.u]
  - [f.y, k.u]
"""


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("fmus")
    xml = model_xml("lag_me")
    build_fmu("lag_me", folder)
    provides = xml.replace('<ModelExchange modelIdentifier="lag_me"/>',
                           '<ModelExchange modelIdentifier="lag_me" '
                           'providesDirectionalDerivative="true"/>')
    assert provides != xml
    build_fmu("lag_me", folder, xml=provides, name="lag_dd")
    return folder


def hand_built():
    """The FMU's own linear model."""
    return control.ss([[-1 / T_LAG]], [[1 / T_LAG]], [[1.0]], [[D]])


@pytest.mark.parametrize("file, how", [("lag_dd.fmu", "directional derivatives"),
                                       ("lag_me.fmu", "finite differences")])
def test_me_fmu_jacobians_by_directional_derivatives_or_differences(fmus, file, how):
    from cosim.analysis.model import linear_model

    diagram = load_written(fmus, LOOP.replace("FILE", file), name=f"{file}.yaml")
    model = linear_model(diagram, ["mix.y"], ["f.y"], ["mix.y"])
    assert model.how["f"] == how
    lag = hand_built()
    tolerance = 1e-15 if how == "directional derivatives" else 1e-7
    for w in (0.0, 3.0, 30.0):
        assert complex(model.system(1j * w)) == pytest.approx(complex(lag(1j * w)),
                                                              rel=tolerance, abs=tolerance)
    noted = any("finite differences" in n for n in model.notes)
    assert noted == (how == "finite differences")
    # the closed loop (feedback through k = 2/(0.05 s + 1) and the sum): y = lag (r - k y)
    closed = linear_model(diagram, ["ref.y"], ["f.y"])
    expected = control.feedback(lag, control.tf([2.0], [0.05, 1.0]))
    assert control.poles(closed.system) == pytest.approx(control.poles(expected), rel=1e-7)
    assert diagram.blocks["f"].instance is None          # stopped again


def test_directional_derivatives_give_the_exact_matrices(fmus):
    from cosim.analysis.model import linear_model

    diagram = load_written(fmus, LOOP.replace("FILE", "lag_dd.fmu"), name="exact.yaml")
    model = linear_model(diagram, ["mix.y"], ["f.y"], ["mix.y"])
    # the FMU's state first (diagram order), then k's (canonical form of 2/(0.05 s + 1):
    # x' = -20 x + f.y, f.y = x_f + d u): exact, as the FMU's derivatives are
    assert model.system.state_labels[0] == "f/x[0]"
    assert np.asarray(model.system.A).tolist() == [[-1 / T_LAG, 0.0], [1.0, -20.0]]
    assert np.asarray(model.system.B)[:, 0].tolist() == [1 / T_LAG, D]
    assert np.asarray(model.system.D).tolist() == [[D]]


@pytest.fixture(scope="module")
def fmus3(tmp_path_factory) -> Path:
    """tests/fmus/lag3_me.c (FMI 3 ME, exact fmi3GetDirectionalDerivative), with and without
    providesDirectionalDerivatives."""
    import fmpy

    folder = tmp_path_factory.mktemp("fmus3")
    xml = model_xml("lag3_me")
    build_fmu("lag3_me", folder, platform=fmpy.platform_tuple)
    silent = xml.replace(' providesDirectionalDerivatives="true"', "")
    assert silent != xml
    build_fmu("lag3_me", folder, xml=silent, platform=fmpy.platform_tuple, name="lag3_fd")
    return folder


@pytest.mark.parametrize("file, how", [("lag3_me.fmu", "directional derivatives"),
                                       ("lag3_fd.fmu", "finite differences")])
def test_fmi3_me_fmu_jacobians_by_fmi3_directional_derivatives(fmus3, file, how):
    """FMI 3's fmi3GetDirectionalDerivative on a hand-written test FMU, the FMI 3 counterpart
    of lag_me.c (the project's own exports: tests/unit/fmi/test_fmu_export_directional.py)."""
    from cosim.analysis.model import linear_model

    diagram = load_written(fmus3, LOOP.replace("FILE", file), name=f"{file}.yaml")
    model = linear_model(diagram, ["mix.y"], ["f.y"], ["mix.y"])
    assert model.how["f"] == how
    if how == "directional derivatives":           # exact, as the FMU's are
        assert np.asarray(model.system.A).tolist() == [[-1 / T_LAG, 0.0], [1.0, -20.0]]
        assert np.asarray(model.system.B)[:, 0].tolist() == [1 / T_LAG, D]
        assert np.asarray(model.system.D).tolist() == [[D]]
    lag = hand_built()
    tolerance = 1e-15 if how == "directional derivatives" else 1e-7
    for w in (0.0, 3.0, 30.0):
        assert complex(model.system(1j * w)) == pytest.approx(complex(lag(1j * w)),
                                                              rel=tolerance, abs=tolerance)
    closed = linear_model(diagram, ["ref.y"], ["f.y"])
    expected = control.feedback(lag, control.tf([2.0], [0.05, 1.0]))
    assert control.poles(closed.system) == pytest.approx(control.poles(expected), rel=1e-7)
    assert diagram.blocks["f"].instance is None
