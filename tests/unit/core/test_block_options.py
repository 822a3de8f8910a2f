"""The master's block options (sample_time, sample_offset, extrapolation): each wrong one is
exit 2 with one line naming the file, the option's line and the block."""
from __future__ import annotations

import pytest

import cosim
from cosim.core.block_options import BlockOptions, options_from_entry, whole_multiple
from cosim.core.errors import BlockOptionError

DIAGRAM = """
simulation: {{t_end: 0.1, step: 0.001{coupling}}}
blocks:
  one: {{type: constant, value: [1.0]}}
  lag:
    type: transfer_function
    cutoff: 10.0
    {option}
connections:
  - [one.y, lag.u]
"""


@pytest.mark.parametrize("option, message", [
    ("sample_time: 0.0015", "'sample_time' 0.0015 s is not a whole multiple of the "
                            "communication step 0.001 s"),
    ("sample_time: -0.01", "'sample_time' must be > 0"),
    ("sample_time: fast", "'sample_time' must be a finite number, got 'fast'"),
    ("sample_time: .inf", "'sample_time' must be a finite number, got inf"),
    ("sample_time: 0.000000000001", "'sample_time' 1e-12 s is not a whole multiple of the "
                                    "communication step 0.001 s"),
    ("sample_offset: 0.002", "'sample_offset' needs a sample_time"),
    ("extrapolation: 1", "'extrapolation' applies only to co-simulation FMUs"),
])
def test_a_wrong_option_names_file_line_and_block(cli, write_yaml, option, message):
    path = write_yaml(DIAGRAM.format(coupling="", option=option))
    code, _, err = cli("validate", path)
    assert code == 2 and err.count("\n") == 1, err
    assert f"{path}:7: block 'lag': {message}" in err


def test_an_offset_must_fit_the_step_and_the_period(cli, write_yaml):
    path = write_yaml(DIAGRAM.format(coupling="", option="sample_time: 0.01\n    "
                                                          "sample_offset: 0.0015"))
    code, _, err = cli("validate", path)
    assert code == 2 and f"{path}:8: block 'lag': 'sample_offset' 0.0015 s is not a whole " \
                         f"multiple" in err
    path = write_yaml(DIAGRAM.format(coupling="", option="sample_time: 0.01\n    "
                                                          "sample_offset: 0.01"))
    code, _, err = cli("validate", path)
    assert code == 2 and "must be >= 0 and less than the sample_time" in err


def test_sampling_needs_the_continuous_coupling(cli, write_yaml):
    path = write_yaml(DIAGRAM.format(coupling=", coupling: jacobi", option="sample_time: 0.01"))
    code, _, err = cli("run", path, "--out", str(path.parent / "out"))
    assert code == 2 and "needs coupling: continuous (coupling jacobi holds" in err
    assert not (path.parent / "out").exists()          # checked before any work


def test_a_sampled_block_cannot_run_compiled(write_yaml):
    path = write_yaml(DIAGRAM.format(coupling=", engine: compiled", option="sample_time: 0.01"))
    with pytest.raises(cosim.DiagramError, match="does not run sampled blocks yet"):
        cosim.run(cosim.load(path))


def test_options_built_in_code_are_checked_at_run():
    import blocks

    diagram = cosim.Diagram()
    diagram.add(blocks.Constant("one", value=[1.0]), blocks.TransferFunction("lag", cutoff=1.0))
    diagram.connect("one.y", "lag.u")
    diagram.options["lag"] = BlockOptions(sample_time=0.0025)
    with pytest.raises(BlockOptionError, match="not a whole multiple"):
        cosim.run(diagram)


def test_option_parsing_and_multiples():
    assert options_from_entry("b", {"sample_time": 0.01}) == BlockOptions(0.01, 0.0, None)
    assert options_from_entry("b", {"extrapolation": 2}).extrapolation == 2
    with pytest.raises(BlockOptionError, match="must be one of 0, 1, 2"):
        options_from_entry("b", {"extrapolation": 3})
    with pytest.raises(BlockOptionError, match="must be one of 0, 1, 2"):
        options_from_entry("b", {"extrapolation": True})
    with pytest.raises(BlockOptionError, match="must be one of 0, 1, 2"):
        options_from_entry("b", {"extrapolation": 1.0})
    assert whole_multiple(0.003, 0.001) == 3 and whole_multiple(0.0035, 0.001) is None


def test_the_monolithic_solver_refuses_sampled_blocks(cli, write_yaml):
    # it would integrate the block continuously: silently another system
    path = write_yaml(DIAGRAM.format(coupling=", solver: monolithic", option="sample_time: 0.01"))
    code, _, err = cli("validate", path)
    assert code == 2 and "needs solver: cosim (the monolithic solver" in err


@pytest.mark.parametrize("setting, message", [
    ("coupling: continous", "'coupling' must be one of continuous, jacobi, gauss-seidel, "
                            "got 'continous'"),
    ("error_estimate: richardsn", "'error_estimate' must be one of richardson, observed, "
                                  "halving, none, got 'richardsn'"),
])
def test_a_wrong_coupling_or_error_estimate_is_one_line(cli, write_yaml, setting, message):
    path = write_yaml(DIAGRAM.format(coupling=f", {setting}", option="size: 1"))
    code, _, err = cli("validate", path)
    assert code == 2 and err.count("\n") == 1 and f"{path}:1:" in err and message in err


def test_a_discrete_blocks_period_need_not_be_a_multiple_of_the_step():
    import pytest as _pytest

    from cosim.core.block_options import BlockOptions, check_options
    from cosim.core.errors import BlockOptionError
    options = BlockOptions(sample_time=3e-4, sample_offset=1e-4)
    check_options("pi", options, "discrete", 1e-3, "continuous")      # no error
    with _pytest.raises(BlockOptionError, match="not a whole multiple"):
        check_options("pi", options, "native", 1e-3, "continuous")
