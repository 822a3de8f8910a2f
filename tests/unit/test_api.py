"""The Python API: load or build a diagram, override values, run, read arrays by name."""
from __future__ import annotations

import numpy as np
import pytest

import blocks
import cosim


def test_load_override_and_run(figure2_yaml):
    diagram = cosim.load(figure2_yaml, {"vsc.phi": 10, "simulation.t_end": 0.5})
    assert diagram.blocks["vsc"].p.phi == [10.0, 10.0]
    results = cosim.run(diagram)
    assert results.summary["status"] == "ok"
    assert results["plant.q"].shape == (501, 2)
    assert np.array_equal(results["plant.q[1]"], results["plant.q"][:, 1])
    assert results["reference.qbar"][0].tolist() == [0.0, 0.0]
    with pytest.raises(KeyError, match="not recorded"):
        results["vsc.tau"]


def test_build_a_diagram_in_code():
    diagram = cosim.Diagram()
    diagram.add(blocks.Constant("one", value=[1.0]),
                blocks.TransferFunction("lag", cutoff=10.0))
    diagram.connect("one.y", "lag.u")
    diagram.settings.t_end = 0.3
    results = cosim.run(diagram)
    # RK4 at h a = 0.01: about t a e^(-t a) (h a)^4 / 120 = 1.2e-11 from the exact step
    assert results["lag.y[0]"][-1] == pytest.approx(1 - np.exp(-3.0), abs=2e-11)


def test_diagram_from_text_and_slices():
    diagram = cosim.diagram_from_text("""
        simulation: {t_end: 0.01, step: 0.01}
        blocks:
          v: {type: constant, value: [1.0, 2.0, 3.0]}
          g: {type: gain, k: [10.0]}
        connections:
          - ["v.y[1]", g.u]          # quote slices inside [ ]
        record: [g.y, "v.y[0:2]"]
    """.replace("\n        ", "\n"))
    results = cosim.run(diagram)
    assert results["g.y[0]"].tolist() == [20.0, 20.0]
    assert results["v.y[0:2]"].shape == (2, 2)


def test_errors_are_exceptions_with_their_types():
    with pytest.raises(cosim.ParameterError) as error:
        blocks.TwoLinkArm("plant", m1=-1.0)
    assert error.value.block == "plant" and error.value.parameter == "m1"
    diagram = cosim.Diagram().add(blocks.Gain("g", k=[1.0]))
    with pytest.raises(cosim.DiagramError, match="input g.u is not connected"):
        diagram.check()


def test_signals_of_metrics_and_plots_are_recorded_even_if_not_listed(tmp_path):
    diagram = cosim.diagram_from_text("""
simulation: {t_end: 0.02, step: 0.01}
blocks:
  v: {type: constant, value: [1.0, 2.0]}
  g: {type: gain, k: [3.0, 4.0]}
connections:
  - [v.y, g.u]
record: [v.y]
metrics:
  final_g: {signal: "g.y[1]", op: final}
plots:
  out: {signals: [g.y]}
""")
    results = cosim.run(diagram)
    assert results.summary["metrics"]["final_g"] == [8.0]
    cosim.write_outputs(results, diagram, tmp_path)
    assert (tmp_path / "out.png").exists()
