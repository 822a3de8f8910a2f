"""What a new user meets first: ``cosim --version``, ``cosim blocks`` listing every type
and the master's options, ``cosim validate x.ssp`` counting the FMUs' states."""
from __future__ import annotations

import pytest

import cosim


def test_version(cli):
    code, out, err = cli("--version")
    assert code == 0 and out.strip() == f"cosim {cosim.__version__}", err


def test_blocks_lists_fmu_ssp_and_the_master_options(cli):
    code, out, _ = cli("blocks")
    assert code == 0
    lines = out.splitlines()
    assert any(line.startswith("fmu (cosim): ") for line in lines)
    assert any(line.startswith("ssp (cosim): ") for line in lines)
    assert "master options" in out
    fmu = lines.index(next(line for line in lines if line.startswith("fmu (cosim): ")))
    assert lines[fmu + 1].strip().startswith("path (str)")        # with its parameters
    for option in ("sample_time (float) [s]", "sample_offset (float) [s] = 0.0",
                   "extrapolation (int) = 1"):
        assert option in out


@pytest.mark.slow
@pytest.mark.needs_cc
def test_validate_an_ssp_counts_the_states_inside_its_fmus(tmp_path, cli):
    from cosim.loading.loader import diagram_from_text
    from cosim.ssp.writer import export_ssp
    from tests.ssp_helpers import CHAIN_YAML

    ssp = export_ssp(diagram_from_text(CHAIN_YAML), tmp_path / "chain.ssp").path
    code, out, err = cli("validate", ssp)
    assert code == 0, err
    assert ", 1 state (1 of them inside FMUs);" in out, out      # was: 0 states
