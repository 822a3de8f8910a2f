"""Results as a user sees them outside the arrays: units (summary.json, Results.units,
plot labels), the short repr and the HTML repr, to_dict, reading a run folder back, and the
zoomed steady-state panel of the plots."""
from __future__ import annotations

import gzip
import json

import matplotlib.image
import numpy as np
import pytest

import cosim
from cosim.output.plots import steady_state_start, unit_label
from cosim.output.results import Results

SHORT = {"simulation.t_end": 6.0}


@pytest.fixture(scope="module")
def figure2_run(figure2_yaml, tmp_path_factory):
    """figure2 over 6 s, written by cosim run: (results, folder)."""
    from cosim.cli.main import main
    folder = tmp_path_factory.mktemp("figure2")
    assert main(["run", str(figure2_yaml), "--out", str(folder), "-q",
                 "--set", "simulation.t_end=6", "--plots"]) == 0
    return Results.read(folder), folder


def test_summary_json_carries_each_signals_unit(figure2_run):
    _, folder = figure2_run
    units = json.loads((folder / "summary.json").read_text())["units"]
    assert units["time"] == "s"
    assert units["plant.q"] == "rad" and units["plant.qdot"] == "rad/s"
    assert units["estimator.p_hat"] == "kg"
    assert units["actuator.y"] == "N.m"          # no unit of its own: that of plant.tau
    assert units["torque.y"] == "N.m"            # units: {y: N.m} in figure2.yaml


def test_reading_a_run_folder_gives_back_the_arrays(figure2_yaml, figure2_run):
    read, _ = figure2_run
    results = cosim.run(cosim.load(figure2_yaml, SHORT))
    assert list(read.signals) == list(results.signals)
    np.testing.assert_allclose(read.time, results.time)
    # cosim run writes 6 significant digits by default (--precision exact: every bit,
    # tests/unit/cli/test_cli.py)
    np.testing.assert_allclose(read["plant.q"], results["plant.q"], rtol=5e-6, atol=1e-300)
    assert read.unit("plant.q[1]") == "rad" and read.status == "ok"


def test_repr_is_short_and_names_signals_with_units(figure2_run):
    results, _ = figure2_run
    text = repr(results)
    assert len(text) < 300, text
    assert text.startswith("<Results ok: 0..6 s, 6001 samples")
    assert "plant.q[2] rad" in text and "... 2 more" in text


def test_html_repr_shows_status_span_units_and_metrics(figure2_run):
    results, _ = figure2_run
    html = results._repr_html_()
    assert "ok" in html and "0..6 s" in html
    assert "<td style='text-align:left'>rad/s</td>" in html
    assert "max_abs_error_after_5s" in html and "final_p_hat" in html
    assert "(largest, in " in html and "by step halving" in html
    assert len(html) < 6000


def test_to_dict_has_time_first_and_every_signal(figure2_run):
    results, _ = figure2_run
    arrays = results.to_dict()
    assert list(arrays)[0] == "time" and set(arrays) - {"time"} == set(results.signals)
    assert arrays["plant.q"] is results.signals["plant.q"]


def test_reading_a_folder_without_results_is_a_run_folder_error(tmp_path):
    with pytest.raises(cosim.RunFolderError, match="no results.csv"):
        Results.read(tmp_path)
    (tmp_path / "results.csv").write_text("t,x\n1,2\n")
    with pytest.raises(cosim.RunFolderError, match="'time' column"):
        Results.read(tmp_path)


def test_steady_state_start_only_where_the_transient_hides_it():
    time = np.linspace(0, 20, 2001)
    hidden = np.where(time < 1, 0.03 * np.exp(-time), 3e-4 * np.sin(time))
    assert steady_state_start(time, hidden) == 5.0
    assert steady_state_start(time, np.sin(time)) is None


def test_run_plots_get_a_zoomed_panel_and_unit_labels(figure2_run):
    results, folder = figure2_run
    assert unit_label(results, ["reference.qbar"]) == "(rad)"
    assert unit_label(results, ["reference.qbar", "plant.qdot"]) == ""
    height, width, _ = matplotlib.image.imread(folder / "tracking.png").shape
    assert (width, height) == (770, 616)           # 7 x 5.6 in at 110 dpi: two panels


def test_results_csv_metadata_gives_each_columns_unit_in_csvw(figure2_run):
    """results.csv.gz-metadata.json (W3C CSV on the Web): one column per header name, in
    the header's order, torque.y in N.m; the table itself keeps one header line."""
    _, folder = figure2_run
    lines = gzip.decompress((folder / "results.csv.gz").read_bytes()).decode().splitlines()
    header = lines[0].split(",")
    metadata = json.loads((folder / "results.csv.gz-metadata.json").read_text())
    assert metadata["@context"] == "http://www.w3.org/ns/csvw"
    assert metadata["url"] == "results.csv.gz"
    columns = metadata["tableSchema"]["columns"]
    assert [c["titles"] for c in columns] == header
    unit = {c["titles"]: c["schema:unitText"] for c in columns}
    assert unit["time"] == "s" and unit["torque.y[0]"] == "N.m" and unit["torque.y[1]"] == "N.m"
    assert unit["plant.q[1]"] == "rad" and unit["plant.qdot[0]"] == "rad/s"
    summary = json.loads((folder / "summary.json").read_text())["units"]
    for name in header[1:]:                       # the same units as summary.json's
        assert unit[name] == summary[name.split("[")[0]], name
    float(lines[1].split(",")[0])                 # data


def test_results_read_takes_units_from_the_metadata_without_a_summary(figure2_run, tmp_path):
    _, folder = figure2_run
    for name in ("results.csv.gz", "results.csv.gz-metadata.json"):
        (tmp_path / name).write_bytes((folder / name).read_bytes())
    read = Results.read(tmp_path)                 # no summary.json
    assert read.summary == {}
    assert read.unit("torque.y") == "N.m" and read.unit("plant.q[0]") == "rad"
    (tmp_path / "results.csv.gz-metadata.json").write_text("{not json")
    assert Results.read(tmp_path).units == {}     # broken metadata: read without units
