"""`cosim inspect FILE.fmu`: the listing, and bad files in one line (exit 2)."""
from __future__ import annotations

from pathlib import Path

import pytest

from cosim.cli.main import main
from tests.fmu_helpers import build_fmus, compiler

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return build_fmus(tmp_path_factory.mktemp("inspect"), "filter_cs", "bouncing_ball_me")


def test_model_exchange_listing(folder, capsys):
    assert main(["inspect", str(folder / "bouncing_ball_me.fmu")]) == 0
    out = capsys.readouterr().out
    assert "interface me (Model Exchange)" in out and "interface cs" not in out
    assert "continuous states: 2, event indicators: 1" in out
    assert "inputs (1):" in out and "outputs (2):" in out and "parameters (6):" in out
    assert 'outputs: {y: ["h", "v"]}' in out


def test_inspect_reports_a_bad_file_in_one_line(folder, capsys):
    (folder / "text.fmu").write_text("this is not an FMU\n")
    assert main(["inspect", str(folder / "text.fmu")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "text.fmu: is not an FMU (not a zip archive)" in err[0]


def test_inspect_lists_variables_and_capabilities(folder, capsys):
    assert main(["inspect", str(folder / "filter_cs.fmu")]) == 0
    out = capsys.readouterr().out
    assert "FMI 2.0, model 'filter_cs'" in out
    assert "interface cs (Co-Simulation)" in out and "canHandleVariableCommunicationStepSize" in out
    assert "default experiment: startTime=0, stopTime=1, stepSize=0.001" in out
    assert "u  Real [N.m] = 0  (continuous)  filter input" in out
    assert "T  Real [s] = 0.01  (fixed)  time constant" in out


def test_the_pasted_block_finds_the_fmu_from_the_yaml_folder(folder, capsys, tmp_path):
    """The pasted path is absolute by default, or relative to --relative-to (the YAML's
    folder): a diagram written there with the pasted block loads the FMU."""
    fmu = folder / "filter_cs.fmu"
    assert main(["inspect", str(fmu)]) == 0
    pasted = [line for line in capsys.readouterr().out.splitlines() if "path:" in line]
    assert pasted == [f"      path: {fmu.resolve()}"]
    yaml_folder = tmp_path / "elsewhere" / "diagrams"
    yaml_folder.mkdir(parents=True)
    assert main(["inspect", str(fmu), "--relative-to", str(yaml_folder)]) == 0
    line = next(line for line in capsys.readouterr().out.splitlines() if "path:" in line)
    relative = line.split("path:", 1)[1].strip()
    assert not relative.startswith("/")
    assert (yaml_folder / relative).resolve() == fmu.resolve()


def test_relative_to_must_be_a_folder(folder, capsys, tmp_path):
    code = main(["inspect", str(folder / "filter_cs.fmu"), "--relative-to",
                 str(tmp_path / "missing")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "not a folder" in err


SCHEDULED_ONLY = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="clocked" instantiationToken="{x}">
  <ScheduledExecution modelIdentifier="clocked"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="y" valueReference="1" causality="output" variability="discrete"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1"/>
  </ModelStructure>
</fmiModelDescription>
"""


def test_a_scheduled_execution_only_fmu_is_named_as_such(tmp_path, capsys):
    """Inspect pastes no block for it (it pasted `interface: cs`), and a diagram using it is
    one line saying Scheduled Execution is what it offers and cosim does not run."""
    import zipfile

    with zipfile.ZipFile(tmp_path / "se.fmu", "w") as archive:
        archive.writestr("modelDescription.xml", SCHEDULED_ONLY)
    assert main(["inspect", str(tmp_path / "se.fmu")]) == 0
    out = capsys.readouterr().out
    assert "interface:" not in out and "no block to paste" in out
    (tmp_path / "se.yaml").write_text("simulation: {t_end: 1, step: 0.1}\n"
                                      "blocks:\n  s: {type: fmu, path: se.fmu}\n")
    assert main(["validate", str(tmp_path / "se.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "se.yaml:3:" in err
    assert "offers only Scheduled Execution, which cosim does not run" in err
