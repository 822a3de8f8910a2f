"""cosim validate: the evaluation order, the engine and why, and feedthrough declarations
checked against what each block's equations read."""
from __future__ import annotations

import pytest

from cosim.core.block import Block
from cosim.loading import library


class HiddenRead(Block):
    """Declares y independent of u, but its equations read u: a wrong schedule."""

    type_name = "hidden_read_test"

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1)

    def outputs(self, m, t, x, u):
        return [[2.0 * u[0][0]]]


class OverDeclared(Block):
    """Declares y fed through from u, but never reads u: harmless, reported as a note."""

    type_name = "over_declared_test"

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=["u"])

    def outputs(self, m, t, x, u):
        return [[1.0]]


@pytest.fixture
def with_test_blocks(monkeypatch):
    """The library with the two test block types added."""
    classes = library.library_classes()
    classes.update({HiddenRead.type_name: HiddenRead, OverDeclared.type_name: OverDeclared})
    monkeypatch.setattr(library, "library_classes", lambda: classes)


DIAGRAM = """
simulation: {{t_end: 0.1, step: 0.01}}
blocks:
  source: {{type: constant, value: [1.0]}}
  b: {{type: {kind}}}
connections:
  - [source.y, b.u]
"""


def test_figure2_prints_order_and_engine(cli, figure2_yaml):
    code, out, err = cli("validate", figure2_yaml)
    assert code == 0, err
    assert "evaluation order: trajectory -> " in out
    assert "solver: cosim; engine: generated (every block's equations trace)" in out


def test_an_undeclared_read_is_exit_2_naming_block_output_and_input(cli, write_yaml,
                                                                    with_test_blocks):
    code, out, err = cli("validate", write_yaml(DIAGRAM.format(kind="hidden_read_test")))
    assert code == 2
    assert err.count("\n") == 1 and "diagram.yaml" in err
    assert ("block 'b' (hidden_read_test): output 'y' reads u but does not declare it in "
            "depends_on") in err


def test_a_declared_but_unread_input_is_a_note(cli, write_yaml, with_test_blocks):
    code, out, err = cli("validate", write_yaml(DIAGRAM.format(kind="over_declared_test")))
    assert code == 0, err
    assert "note: block 'b' (over_declared_test): output 'y' declares depends_on u but never " \
           "reads it" in out


@pytest.mark.parametrize("settings, expected", [
    ("engine: generated, coupling: gauss-seidel", "'engine' 'generated' runs Jacobi coupling "
                                                  "only, but 'coupling' is gauss-seidel"),
    ("engine: compiled, solver: monolithic", "'engine' 'compiled' is an engine of solver: "
                                             "cosim, but 'solver' is monolithic"),
    ("loop: interpreted", "'loop' was replaced: write simulation.engine"),
    ("compiled: true", "'compiled' was replaced: write simulation.engine: compiled"),
])
def test_engine_settings_that_contradict_are_exit_2_with_file_and_line(cli, write_yaml,
                                                                       settings, expected):
    path = write_yaml(f"""
        title: contradiction
        simulation: {{t_end: 0.1, step: 0.01, {settings}}}
        blocks:
          source: {{type: constant, value: [1.0]}}
        """)
    code, out, err = cli("validate", path)
    assert code == 2
    assert err.startswith(f"cosim: error: {path}:2: simulation: ") and expected in err
    assert err.count("\n") == 1


def test_a_bad_setting_given_by_set_is_named_as_set(cli, figure2_yaml):
    """The value is not on a line of the file: the message says it came from --set."""
    code, out, err = cli("validate", figure2_yaml, "--set", "simulation.step=-1")
    assert code == 2
    assert err.startswith(f"cosim: error: {figure2_yaml}: --set simulation.step: simulation: "
                          f"'step' must be > 0")


def test_engine_and_compiled_flags_together_are_refused(cli, figure2_yaml, tmp_path):
    code, out, err = cli("run", figure2_yaml, "--engine", "interpreted", "--compiled",
                         "--out", tmp_path / "out")
    assert code == 2 and err.count("\n") == 1
    assert "--compiled: not allowed with argument --engine" in err
    assert not (tmp_path / "out").exists()
