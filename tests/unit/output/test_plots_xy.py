"""Plots of paths in the plane (``kind: xy``), beside the unchanged time plots."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import cosim  # noqa: E402
from cosim.output.plots import plot_paths  # noqa: E402

DIAGRAM = """
    simulation: {t_end: 6.3, step: 0.01}
    blocks:
      path: {type: cartesian_trajectory, centre: [1.0, 0.6], radius: 0.3}
      hand: {type: forward_kinematics}
      inverse: {type: inverse_kinematics}
    connections:
      - [path.xd, inverse.xd]
      - [path.xd_dot, inverse.xd_dot]
      - [path.xd_ddot, inverse.xd_ddot]
      - [inverse.qd, hand.q]
    plots:
      path:
        kind: xy
        x: ["path.xd[0]", "hand.x[0]"]
        y: ["path.xd[1]", "hand.x[1]"]
        labels: [desired, actual]
        xlabel: "x (m)"
      speed: {signals: [path.xd_dot], ylabel: "m/s"}
    """


def test_xy_plot_draws_y_against_x(write_yaml, tmp_path):
    diagram = cosim.load(write_yaml(DIAGRAM))
    assert diagram.plots["path"]["x"] == ["path.xd[0]", "hand.x[0]"]
    assert "kind" not in diagram.plots["speed"]              # time plots as before
    results = cosim.run(diagram)
    written = cosim.write_outputs(results, diagram, tmp_path / "out")
    assert {p.name for p in written} >= {"path.png", "speed.png"}
    assert all(p.stat().st_size > 1000 for p in written if p.suffix == ".png")
    figure, axes = plt.subplots()
    plot_paths(axes, results, diagram.plots["path"]["x"], diagram.plots["path"]["y"],
               ["desired", "actual"])
    desired, actual = axes.lines
    assert np.array_equal(desired.get_xdata(), results["path.xd[0]"])
    assert np.array_equal(actual.get_ydata(), results["hand.x[1]"])
    assert desired.get_label() == "desired"
    plt.close(figure)


@pytest.mark.parametrize("entry, problem", [
    ('{kind: xy, x: ["path.xd[0]"]}',
     "plots: 'bad' (kind xy) needs 'y': a signal or a list of signals like block.port[0]"),
    ('{kind: xy, x: ["path.xd[0]", "hand.x[0]"], y: ["path.xd[1]"]}',
     "plots: 'bad': 'x' has 2 signal(s), 'y' has 1; they are drawn in pairs"),
    ('{kind: xy, x: path.xd, y: "hand.x[1]"}',
     "plots: 'bad': 'path.xd' has more than one element; an xy plot takes one element per "
     "axis, like path.xd[0]"),
    ('{kind: xy, x: "path.xd[0]", y: "hand.y[0]"}',
     "plots: 'bad': signal 'hand.y[0]': block 'hand' (forward_kinematics) has no output "
     "port 'y'"),
    ('{kind: polar, signals: [path.xd]}', "plots: 'bad': kind must be time or xy, got 'polar'"),
    ('{kind: xy, x: "path.xd[0]", y: "path.xd[1]", colour: red}',
     "plots: 'bad' has unknown key(s) colour"),
])
def test_bad_xy_plot_is_one_located_line(write_yaml, cli, entry, problem):
    text = DIAGRAM.replace("      speed: {signals: [path.xd_dot], ylabel: \"m/s\"}",
                           f"      bad: {entry}")
    path = write_yaml(text)
    code, out, err = cli("validate", path)
    assert code == 2 and out == ""
    assert err.count("\n") == 1
    assert err.startswith(f"cosim: error: {path}:")
    assert problem in err
