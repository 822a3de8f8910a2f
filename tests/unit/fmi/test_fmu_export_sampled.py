"""FMU export of blocks with master options (issue 25, "Export"): a continuous block
sampled by its entry's ``sample_time`` option would lose its sampling in an FMU, and is
refused with one line naming the file, the block's line and the block, before anything is
compiled (exit status 2); so is ``extrapolation``."""
from __future__ import annotations

CHAIN = """\
simulation: {t_end: 1.0, step: 0.01, coupling: continuous, error_estimate: none}
blocks:
  source: {type: disturbance, form: sine, amplitude: 2.0, frequency: 3.0, size: 1}
  lag: {type: transfer_function, cutoff: 5.0, size: 1}
  scale: {type: gain, k: 3.0, size: 1, sample_time: 0.02}
connections:
  - [source.d, lag.u]
  - [lag.y, scale.u]
"""


def test_a_sampled_continuous_block_is_refused_in_one_line(tmp_path, cli):
    yaml = tmp_path / "sampled.yaml"
    yaml.write_text(CHAIN)
    out = tmp_path / "x.fmu"
    code, _, err = cli("export-fmu", yaml, "--block", "lag", "--block", "scale", "-o", out)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert f"{yaml}:5: block 'scale' (gain): its sample_time option (0.02 s) cannot be " \
           f"exported: an FMU would run the block continuously" in err, err
    assert not out.exists()


def test_a_block_without_the_option_still_exports_beside_it(tmp_path, cli):
    """Only the sampled block is refused: its neighbour exports (no compiler needed to get
    past the check; compiling is covered elsewhere), so check the check alone."""
    from cosim.fmi.exporter.package import check_master_options
    from cosim.loading.loader import load_diagram
    yaml = tmp_path / "sampled.yaml"
    yaml.write_text(CHAIN)
    check_master_options(load_diagram(yaml), ["source", "lag"])       # no error


def test_extrapolation_is_refused_in_one_line(tmp_path, cli):
    from cosim.core.block_options import BlockOptions
    from cosim.core.errors import ExportError
    from cosim.fmi.exporter.package import check_master_options
    from cosim.loading.loader import load_diagram
    yaml = tmp_path / "chain.yaml"
    yaml.write_text(CHAIN.replace(", sample_time: 0.02", ""))
    diagram = load_diagram(yaml)
    diagram.options["lag"] = BlockOptions(extrapolation=0)
    try:
        check_master_options(diagram, ["lag"])
    except ExportError as error:
        assert str(error).startswith(f"{yaml}:4: block 'lag' (transfer_function): its "
                                     f"extrapolation option"), error
    else:
        raise AssertionError("extrapolation was not refused")


def test_a_hybrid_block_that_cannot_be_traced_is_refused_by_name(tmp_path):
    """The issue's ball counting its impacts in Python (``self.impacts += 1``) cannot be
    generated: refused before compiling, naming the block (it used to be exported as its
    continuous part alone, falling through the floor)."""
    import pytest

    from cosim.core.errors import ExportError
    from cosim.fmi.exporter.package import export_fmu
    from tests.hybrid_blocks import BouncingBall, diagram
    with pytest.raises(ExportError, match=r"cannot export: .*'ball' \(test_bouncing_ball\)"):
        export_fmu(diagram(BouncingBall("ball")), ["ball"], tmp_path / "ball.fmu")
    assert not (tmp_path / "ball.fmu").exists()
