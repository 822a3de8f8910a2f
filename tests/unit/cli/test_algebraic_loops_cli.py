"""The algebraic-loop option at the command line: validate shows the loop groups, run
solves them (diagrams/algebraic-loop.yaml against its analytic invariant), a loop without a
solution is exit 4 naming the loop and the time, a wrong option value is exit 2."""
from __future__ import annotations

import gzip
import json

import numpy as np
import pytest

NO_SOLUTION = """
    simulation: {t_end: 1.0, step: 0.1, algebraic_loops: solve}
    blocks:
      u: {type: constant, value: [1.0]}
      s: {type: sum, signs: "++", size: 1}
    connections:
      - [u.y, s.u1]
      - [s.y, s.u2]
    """


@pytest.fixture
def example(repo_root):
    return repo_root / "diagrams" / "algebraic-loop.yaml"


def test_validate_prints_the_loop_group_and_the_engine(cli, example):
    code, out, err = cli("validate", example)
    assert code == 0, err
    assert "evaluation order: plant -> [z, cube]" in out
    assert ("algebraic loop 1: loop through blocks z, cube (z.y, cube.y): solved by Newton "
            "iteration, Jacobian from the traced equations") in out
    assert "engine: interpreted (the interpreted engine solves the algebraic loop" in out


def test_run_solves_the_example_against_its_invariant(cli, example, tmp_path):
    # every digit (cosim run writes 6 significant digits by default): the invariant to 1e-8
    code, out, err = cli("run", example, "--out", tmp_path, "--precision", "exact")
    assert code == 0, err
    lines = gzip.open(tmp_path / "results.csv.gz", "rt").read().splitlines()
    header = lines[0].split(",")
    data = np.loadtxt(lines[1:], delimiter=",")
    t, z = data[:, header.index("time")], data[:, header.index("z.y[0]")]
    assert len(t) == 201 and z[-1] < 0.5
    assert np.max(np.abs(np.log(z) + 1.5 * z ** 2 + t - 1.5)) < 1e-8
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["engine"] == "interpreted" and summary["status"] == "ok"


def test_the_default_refuses_the_example_and_names_the_option(cli, example):
    code, _, err = cli("validate", example, "--set", "simulation.algebraic_loops=refuse")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "algebraic loop through blocks cube, z" in err
    assert "set simulation.algebraic_loops: solve" in err


def test_a_loop_without_solution_is_exit_4_naming_the_loop_and_the_time(cli, write_yaml,
                                                                       tmp_path):
    path = write_yaml(NO_SOLUTION)
    code, _, err = cli("run", path, "--out", tmp_path / "out")
    assert code == 4
    assert "t = 0 s: algebraic loop through blocks s (s.y) not solved: its Jacobian is " \
           "singular" in err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["block"] == "s"


def test_a_wrong_option_value_is_exit_2_with_file_and_line(cli, write_yaml):
    path = write_yaml("""
        simulation:
          t_end: 1.0
          algebraic_loops: newton
        blocks:
          u: {type: constant, value: [1.0]}
        """)
    code, _, err = cli("validate", path)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert f"{path}:3:" in lines[0]
    assert "'algebraic_loops' must be one of refuse, solve, got 'newton'" in lines[0]


def test_an_engine_that_does_not_solve_loops_is_exit_2(cli, example):
    code, _, err = cli("validate", example, "--set", "simulation.engine=compiled")
    assert code == 2
    assert "engine: compiled does not solve algebraic loops" in err
