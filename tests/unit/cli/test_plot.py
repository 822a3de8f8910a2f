"""cosim plot: recorded signals of finished runs drawn without running again (one run,
overlaid runs, the difference of two), the window and the log axis, and bad requests as
one line and exit 2 before anything is drawn."""
from __future__ import annotations

import matplotlib.image
import numpy as np
import pytest

from cosim.cli.main import main
from cosim.output.results import Results
from cosim.output.viewer import difference

FAST = "simulation.t_end=3"


@pytest.fixture(scope="module")
def runs(figure2_yaml, tmp_path_factory):
    """Two finished runs of figure2 (phi 0.1 and phi 1, 3 s): their folders."""
    root = tmp_path_factory.mktemp("runs")
    for name, phi in (("a", 0.1), ("b", 1.0)):
        assert main(["run", str(figure2_yaml), "--out", str(root / name), "-q",
                     "--set", FAST, "--set", f"vsc.phi={phi}"]) == 0
    return root / "a", root / "b"


def image_size(path) -> tuple[int, int]:
    height, width = matplotlib.image.imread(path).shape[:2]
    return width, height


def test_one_signal_of_one_run(cli, runs):
    a, _ = runs
    code, out, err = cli("plot", a, "reference.qbar")
    assert code == 0, err
    path = a / "plot-reference.qbar.png"
    assert out.strip() == f"plot {path}" and image_size(path) == (770, 418)   # 7 x 3.8 in at 110 dpi


def test_signals_of_two_units_get_two_panels(cli, runs, tmp_path):
    a, _ = runs
    out = tmp_path / "two.png"
    assert cli("plot", a, "plant.q[0]", "plant.qdot", "-o", out)[0] == 0
    assert image_size(out) == (770, 704)           # 7 x (1.2 + 2 x 2.6) in at 110 dpi


def test_overlay_window_log_and_svg(cli, runs, tmp_path):
    a, b = runs
    out = tmp_path / "overlay.svg"
    code, _, err = cli("plot", a, "reference.qbar", "--overlay", b, "--from", "1", "--to",
                       "2.5", "--log", "-o", out)
    assert code == 0, err
    text = out.read_text()
    assert "a: reference.qbar[0]" in text and "b: reference.qbar[1]" in text


def test_diff_of_two_runs(cli, runs, tmp_path):
    a, b = runs
    out = tmp_path / "diff.png"
    code, _, err = cli("plot", "--diff", a, b, "plant.q", "-o", out)
    assert code == 0 and out.stat().st_size > 10_000, err
    ra, rb = Results.read(a), Results.read(b)
    assert np.abs(difference(ra, rb, "plant.q")).max() > 1e-4     # phi changes q
    np.testing.assert_array_equal(difference(ra, ra, "plant.q"), 0.0)


def test_diff_interpolates_onto_the_first_runs_times():
    t = np.linspace(0.0, 1.0, 11)
    a = Results(time=t, signals={"x.y": (2 * t)[:, None]})
    b = Results(time=np.linspace(0.0, 1.0, 3), signals={"x.y": np.array([[0.0], [0.5], [1.0]])})
    np.testing.assert_allclose(difference(a, b, "x.y")[:, 0], t)


@pytest.mark.parametrize("extra, problem", [
    (["nope.x"], "signal 'nope.x' was not recorded (recorded: plant.q"),
    (["plant.q", "--from", "2", "--to", "1"], "--from 2 must be less than --to 1"),
    (["plant.q", "--from", "30"], "no samples with --from 30"),
    (["plant.q", "-o", "x.gif"], "expected a .png, .svg or .pdf"),
    ([], "expected RUN_FOLDER SIGNAL..."),
])
def test_bad_requests_are_one_line_exit_2(cli, runs, extra, problem):
    a, _ = runs
    code, out, err = cli("plot", a, *extra)
    assert code == 2 and problem in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not list(a.glob("*.gif"))


def test_a_folder_that_is_not_a_run(cli, tmp_path):
    code, _, err = cli("plot", tmp_path, "plant.q")
    assert code == 2 and f"{tmp_path}: not a run folder (no results.csv" in err
