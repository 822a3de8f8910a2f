"""cosim reproduce: configurations read off the paper diagrams, the files written, and the
command's errors. (The runs against the monolithic solve are system tests:
tests/system/test_reproduce_vs_monolithic.py.)

Horizons are shortened (5.5 s: the metrics' window from 5 s is not empty) to keep the
suite quick.
"""
import json
import math

import numpy as np
import pytest

import cosim
from cosim.cli.main import main
from cosim.core.errors import ReproduceError
from cosim.output.results import Results
from cosim.paper.configurations import CONFIGURATIONS, PAPER_DIAGRAMS
from cosim.paper.reproduce import (
    ReproduceOptions,
    describe,
    reproduce,
    s_averages,
    select,
    trajectory_start,
)

# The paper's table (paper-notes.md, "What the paper simulated"), written out independently
PAPER_TABLE = {4: ("switching_sigma", None, False), 5: ("switching_sigma", None, True),
               6: ("continuous_vsc", 0.1, False), 7: ("continuous_vsc", 10.0, False),
               8: ("continuous_vsc", 0.1, True), 9: ("continuous_vsc", 10.0, True),
               10: ("combination", 0.1, False), 11: ("combination", 10.0, False),
               12: ("combination", 0.1, True), 13: ("combination", 10.0, True)}
QUIET = dict(say=lambda line: None)


def load(name: str, **overrides) -> cosim.Diagram:
    return cosim.load(PAPER_DIAGRAMS / f"{name}.yaml", overrides)


# -- the diagrams ----------------------------------------------------------------------------
@pytest.mark.parametrize("config", CONFIGURATIONS, ids=lambda c: c.name)
def test_each_diagram_is_the_configuration_the_paper_names(config):
    diagram = load(config.name)
    described = describe(diagram)
    if config.figure is None:
        assert (described["law"], described["phi"]) == ("discontinuous", None)
        assert described["actuator"] == config.name.endswith("_actuator")
    else:
        assert (described["law"], described["phi"], described["actuator"]) \
            == PAPER_TABLE[config.figure]
    feeds_plant = next(c.source for c in diagram.connections
                       if (c.target.block, c.target.port) == ("plant", "tau"))
    assert feeds_plant.block == ("actuator" if described["actuator"] else "torque")
    assert "reference.s" in diagram.record


def test_select_by_figure_name_and_comma_list():
    assert [c.figure for c in select(["4", "fig10", "6,7"])] == [4, 6, 7, 10]
    assert [c.name for c in select(["discontinuous"])] == ["discontinuous"]
    assert len(select([])) == 12
    with pytest.raises(ReproduceError, match="--only '3'"):
        select(["3"])


def test_trajectory_start_is_qd_and_its_rate_at_zero():
    # (6.3): qd(0) = 0; qd'(0) = (cos 0 + 0.3 cos 0, 0.2 cos 0 + 0.4 cos 0) = (1.3, 0.6)
    q0, qdot0 = trajectory_start(load("fig10_combination_phi0.1"))
    assert q0 == pytest.approx([0.0, 0.0], abs=1e-15)
    assert qdot0 == pytest.approx([1.3, 0.6], rel=1e-15)


def test_s_averages_of_a_constant_s():
    time = np.linspace(0.0, 10.0, 11)
    s = np.tile([0.5, -1.0], (11, 1))
    s[:5] = 100.0                                      # before 5 s: left out
    results = Results(time=time, signals={"reference.s": s})
    kd_s, kphi_s = s_averages(results, [2.0, 2.0], [2.0, 2.0], [0.1, 0.1])
    assert kd_s == pytest.approx(2 * 0.25 + 2 * 1.0)
    assert kphi_s == pytest.approx(22 * 0.25 + 22 * 1.0)
    assert s_averages(results, [2.0, 2.0], [2.0, 2.0], None)[1] is None
    assert s_averages(results, [2.0, 2.0], [2.0, 2.0], None, after=11.0) == (None, None)


def test_monolithic_skips_the_discontinuous_law(tmp_path):
    reproduction = reproduce(ReproduceOptions(out=tmp_path, solver="monolithic", t_end=0.01,
                                              only=["discontinuous"]), **QUIET)
    entry = reproduction.entries[0]
    assert entry["status"] == "skipped" and "stiff" in entry["message"]
    assert not (tmp_path / "fig_discontinuous.png").exists()


# -- the arm on the trajectory ---------------------------------------------------------------
def test_init_trajectory_starts_with_s_zero(tmp_path):
    reproduction = reproduce(ReproduceOptions(out=tmp_path, init="trajectory", t_end=0.01,
                                              only=["10"], write_runs=False), **QUIET)
    results = reproduction.outcomes[0].results
    assert results["plant.qdot"][0] == pytest.approx([1.3, 0.6])
    assert results["reference.s"][0] == pytest.approx([0.0, 0.0], abs=1e-15)
    assert json.loads((tmp_path / "claims.json").read_text())["settings"]["init"] \
        == "trajectory"


# -- what is written ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    lines = []
    reproduction = reproduce(ReproduceOptions(out=out, t_end=5.5, only=["4", "5", "9"]),
                             say=lines.append)
    return out, reproduction, lines


ENTRY_FIELDS = {"figure", "law", "phi", "actuator", "status", "diverged_at",
                "max_abs_error_after_5s", "rms_error", "final_p_hat", "mean_s_kd_s",
                "mean_s_kphi_s", "bound", "slotine_bound"}


def test_claims_json_has_every_field(written):
    out, _, _ = written
    document = json.loads((out / "claims.json").read_text())
    assert [e["figure"] for e in document["configurations"]] == [4, 5, 9]
    for entry in document["configurations"]:
        assert ENTRY_FIELDS <= set(entry)
    assert [c["id"] for c in document["claims"]] == [1, 2, 3, 4, 5, 6]
    assert {c["holds"] for c in document["claims"]} <= {True, False, None}
    claim_4 = document["claims"][3]
    assert claim_4["holds"] is not None            # Figs 4 and 5 were run
    assert document["claims"][0]["holds"] is None  # Fig 10 was not
    fig4 = document["configurations"][0]
    assert fig4["bound"] == pytest.approx(4.0) and fig4["slotine_bound"] is None
    assert fig4["bound_holds"] == (fig4["mean_s_kd_s"] <= 4.0)


def test_figures_runs_report_and_progress(written):
    out, reproduction, lines = written
    for name in ("fig04.png", "fig05.png", "fig09.png", "report.md",
                 "fig04_switching_sigma/results.csv", "fig04_switching_sigma/summary.json"):
        assert (out / name).is_file(), name
    report = (out / "report.md").read_text()
    assert "| 9 | continuous VSC | 10 | yes | diverged at" in report
    assert "### Claim 4:" in report and "![Figure 4" in report
    assert len(lines) == 3 and lines[0].startswith("[ 1/3] Figure 4")
    assert "diverged at t =" in lines[2]


# -- the command ---------------------------------------------------------------------------
def test_command_runs_and_prints_claims(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--only", "10", "--t-end", "5.5"]) == 0
    printed = capsys.readouterr().out
    assert "[ 1/1] Figure 10" in printed and "claim 1: not evaluated" in printed
    assert (tmp_path / "fig10.png").is_file()


@pytest.mark.parametrize("argv, message", [
    (["--only", "3"], "--only '3': no such configuration"),
    (["--init", "sideways"], "invalid choice: 'sideways'"),
    (["--t-end", "-1"], "'t_end' must be greater than t_start"),
    (["--step", "0"], "'step' must be > 0"),
    (["--solver", "euler"], "invalid choice: 'euler'"),
])
def test_command_bad_input_is_one_line(tmp_path, capsys, argv, message):
    assert main(["reproduce", "--out", str(tmp_path)] + argv) == 2
    error = capsys.readouterr().err
    assert message in error and error.count("\n") == 1 and "Traceback" not in error


def test_command_out_is_a_file(tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("")
    assert main(["reproduce", "--out", str(target)]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err


def test_no_infinite_numbers_in_claims_json(written):
    out, _, _ = written
    text = (out / "claims.json").read_text()

    def not_json(constant):            # NaN, Infinity, -Infinity: not valid JSON numbers
        raise AssertionError(f"claims.json holds {constant}")
    json.loads(text, parse_constant=not_json)
    assert all(not (isinstance(v, float) and math.isinf(v))
               for e in json.loads(text)["configurations"] for v in e.values())


def test_an_interrupted_reproduction_writes_what_ran_and_exits_130(tmp_path, capsys,
                                                                   monkeypatch):
    """Ctrl-C in the second configuration's loop: the first is complete, the second keeps
    its rows with status interrupted, no third runs, the report is written, exit 130."""
    import cosim.paper.reproduce as reproduce_module

    real_run, calls = reproduce_module.run, []

    def run_then_interrupt(diagram, progress=None):
        calls.append(diagram.file)
        diagram.settings.engine = "generated"      # a loop that reports its progress

        def interrupt(done):
            if len(calls) == 2 and 0.5 <= done < 1.0:
                raise KeyboardInterrupt
        return real_run(diagram, progress=interrupt)

    monkeypatch.setattr(reproduce_module, "run", run_then_interrupt)
    out = tmp_path / "paper"
    code = main(["reproduce", "--out", str(out), "--only", "10,11,12", "--t-end", "0.5"])
    err = capsys.readouterr().err
    assert code == 130 and "interrupted by SIGINT after 2 configuration(s)" in err
    assert len(calls) == 2
    claims = json.loads((out / "claims.json").read_text())
    statuses = [c["status"] for c in claims["configurations"]]
    assert statuses == ["ok", "interrupted"]
    second = json.loads((out / "fig11_combination_phi10" / "summary.json").read_text())
    assert (out / "report.md").exists() and not (out / "fig12_combination_phi0.1_actuator"
                                                 ).exists()
    assert second["status"] == "interrupted" and 0 < second["t_end"] < 0.5


class _Ran(Exception):
    """Raised by the stand-in for the run: only its arguments are checked."""


@pytest.mark.parametrize("progress", [True, False])
def test_a_progress_bar_only_when_asked(monkeypatch, progress):
    """cosim reproduce -q (or stderr not a terminal) draws no progress bar, however long a
    configuration runs (it drew one after 2 s under load, and -q printed it)."""
    import cosim.paper.reproduce as module
    from cosim.paper.configurations import ReproduceOptions
    from cosim.paper.reproduce import run_configuration

    def stand_in(diagram, progress=None):
        raise _Ran(progress)

    monkeypatch.setattr(module, "run", stand_in)
    config = next(c for c in CONFIGURATIONS if c.label)      # any configuration that runs
    with pytest.raises(_Ran) as ran:
        run_configuration(config, ReproduceOptions(progress=progress))
    assert (ran.value.args[0] is not None) == progress
