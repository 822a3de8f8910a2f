"""A subsystem's ports as aliases of the flat diagram's signals in ``Results[...]`` (in
memory and read back from a run folder), in ``Results.unit`` and in ``cosim plot``:
outputs name the inner output they map, inputs the output that feeds them; slices
compose; nested subsystems' aliases too."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.output.results import Results
from tests.unit.loading.test_subsystems import CONTROLLER, LOOP, write

NESTED = """
simulation: {t_end: 1.0, step: 0.01}
blocks:
  r: {type: constant, value: [1.0, 2.0]}
  outer:
    type: subsystem
    blocks:
      inner:
        type: subsystem
        blocks: {g: {type: gain, k: [2.0, 3.0]}}
        inputs: {u: g.u}
        outputs: {y: g.y, second: "g.y[1]"}
      h: {type: gain, k: [1.0, 1.0]}
    connections: [[inner.y, h.u]]
    inputs: {u: inner.u}
    outputs: {y: h.y, inner_y: inner.y, tail: "inner.y[1:2]"}
connections: [[r.y, outer.u]]
"""


@pytest.fixture()
def loop(tmp_path):
    write(tmp_path, "controller.yaml", CONTROLLER)
    return write(tmp_path, "loop.yaml", LOOP)


def test_a_subsystems_ports_are_results_names(loop, tmp_path, cli):
    diagram = cosim.load(loop)
    assert diagram.aliases == {"ctrl1.u": "ctrl1.pi.y", "ctrl1.r": "r.y", "ctrl1.y": "plant.y"}
    results = cosim.run(diagram)
    assert "ctrl1.pi.y" in results.signals and "ctrl1.u" not in results.signals
    np.testing.assert_array_equal(results["ctrl1.u"], results["ctrl1.pi.y"])
    np.testing.assert_array_equal(results["ctrl1.u[0]"], results["ctrl1.pi.y[0]"])
    np.testing.assert_array_equal(results["ctrl1.y[0]"], results["plant.y[0]"])   # an input
    assert "ctrl1.u" in results and "ctrl1.nothing" not in results
    assert results.unit("ctrl1.u") == results.unit("ctrl1.pi.y")
    # read back from the run folder: summary.json keeps the aliases
    folder = tmp_path / "run"
    assert cli("run", loop, "--out", folder, "-q")[0] == 0
    again = Results.read(folder)
    assert again.aliases == diagram.aliases
    np.testing.assert_array_equal(again["ctrl1.u[0]"], again["ctrl1.pi.y[0]"])
    np.testing.assert_allclose(again["ctrl1.u[0]"], results["ctrl1.pi.y[0]"], rtol=1e-5)


def test_nested_aliases_and_slices_compose(tmp_path):
    diagram = cosim.load(write(tmp_path, "nested.yaml", NESTED))
    results = cosim.run(diagram)
    g = results["outer.inner.g.y"]
    assert np.all(g == [2.0, 6.0])
    np.testing.assert_array_equal(results["outer.inner_y"], g)          # an alias of an alias
    np.testing.assert_array_equal(results["outer.inner.second"], g[:, 1])
    np.testing.assert_array_equal(results["outer.tail"], g[:, 1])        # one element: 1-D
    np.testing.assert_array_equal(results["outer.inner_y[1]"], g[:, 1])
    np.testing.assert_array_equal(results["outer.y"], results["outer.h.y"])
    np.testing.assert_array_equal(results["outer.u"], results["r.y"])


def test_cosim_plot_draws_an_alias(cli, loop, tmp_path):
    folder = tmp_path / "run"
    code, _, err = cli("run", loop, "--out", folder, "-q")
    assert code == 0, err
    code, out, err = cli("plot", folder, "ctrl1.u", "ctrl1.y[0]", "-o", tmp_path / "p.png")
    assert code == 0, err
    assert (tmp_path / "p.png").stat().st_size > 1000
    code, _, err = cli("plot", folder, "ctrl1.nothing", "-o", tmp_path / "q.png")
    assert code == 2 and "ctrl1.nothing" in err and "\n" not in err.strip()
