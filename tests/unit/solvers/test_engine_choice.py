"""Which engine runs a diagram, and why: chosen before any work, recorded in the summary."""
from __future__ import annotations

import pytest

import blocks
import cosim
from cosim.core.block import Block
from cosim.core.diagram import Diagram
from cosim.core.errors import DiagramError, SettingError
from cosim.core.settings import SimulationSettings
from cosim.solvers.run import choose_engine
from tests.helper_blocks import BranchesInPython, StateAndDirect


def lag_diagram(**settings) -> Diagram:
    d = Diagram(settings=SimulationSettings(t_end=0.1, step=0.01, **settings))
    d.add(blocks.Constant("one", value=[1.0]), blocks.TransferFunction("lag", cutoff=10.0))
    d.connect("one.y", "lag.u")
    return d


def opaque_diagram(**settings) -> Diagram:
    d = lag_diagram(**settings)
    d.add(BranchesInPython("opaque"))
    d.connect("lag.y", "opaque.u")
    return d


@pytest.mark.parametrize("make, settings, engine, reason", [
    (lag_diagram, {}, "generated", "every block's equations trace"),
    (lag_diagram, {"engine": "interpreted"}, "interpreted", "asked for by simulation.engine"),
    (lag_diagram, {"engine": "compiled"}, "compiled", "asked for by simulation.engine"),
    (lag_diagram, {"coupling": "gauss-seidel"}, "interpreted", "gauss-seidel coupling"),
    (lag_diagram, {"solver": "monolithic"}, "monolithic", "solver monolithic: scipy LSODA"),
    (opaque_diagram, {}, "interpreted", "block 'opaque' (branches_in_python)"),
])
def test_the_choice_and_its_reason(make, settings, engine, reason):
    diagram = make(**settings)
    choice = choose_engine(diagram, diagram.check())
    assert choice.engine == engine and reason in choice.reason
    summary = cosim.run(diagram).summary
    assert (summary["engine"], summary["engine_reason"]) == (choice.engine, choice.reason)


@pytest.mark.parametrize("engine", ["generated", "compiled"])
def test_an_engine_that_cannot_run_the_diagram_is_an_error_before_the_run(engine):
    diagram = opaque_diagram(engine=engine)
    with pytest.raises(DiagramError, match=f"engine: {engine} needs every block's equations, "
                                           f"but block 'opaque'"):
        cosim.run(diagram)


class BuiltinAbs(Block):
    """Uses Python's abs() on a signal: runs on floats, cannot be traced."""

    type_name = "builtin_abs_test"

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=["u"])

    def outputs(self, m, t, x, u):
        return [[abs(u[0][0])]]


def test_a_block_using_a_builtin_on_a_signal_runs_interpreted_and_says_why():
    diagram = lag_diagram()
    diagram.add(BuiltinAbs("absolute"))
    diagram.connect("lag.y", "absolute.u")
    choice = choose_engine(diagram, diagram.check())
    assert choice.engine == "interpreted"
    assert "block 'absolute' (builtin_abs_test)" in choice.reason and "m.abs" in choice.reason
    assert cosim.run(diagram).summary["status"] == "ok"


@pytest.mark.parametrize("changes, named", [
    ({"engine": "generated", "coupling": "gauss-seidel"}, "'coupling' is gauss-seidel"),
    ({"engine": "compiled", "solver": "monolithic"}, "'solver' is monolithic"),
    ({"solver": "mono"}, "'solver' must be one of cosim, monolithic"),
    ({"engine": "fast"}, "'engine' must be one of generated, interpreted, compiled"),
])
def test_settings_changed_in_code_are_checked_by_run(changes, named):
    """Not only the YAML loader checks them: a diagram built or changed in code too."""
    diagram = lag_diagram()
    for key, value in changes.items():
        setattr(diagram.settings, key, value)
    with pytest.raises(SettingError, match=named):
        cosim.run(diagram)




def twice_diagram(**settings) -> Diagram:
    d = Diagram(settings=SimulationSettings(t_end=0.1, step=0.01, **settings))
    d.add(StateAndDirect("b"), blocks.Gain("g", k=[2.0]))
    d.connect("b.state", "g.u")
    d.connect("g.y", "b.u")
    return d


def test_a_block_evaluated_twice_runs_interpreted_or_compiled_not_generated():
    choice = choose_engine(twice_diagram(), twice_diagram().check())
    assert choice.engine == "interpreted" and "evaluated twice per step" in choice.reason
    with pytest.raises(DiagramError, match="use engine: compiled or interpreted"):
        cosim.run(twice_diagram(engine="generated"))


@pytest.mark.parametrize("settings, method", [
    ({}, "rk4 with 1 substep(s) per communication step over the continuous blocks' "
         "stacked state"),
    ({"coupling": "jacobi"}, "rk4 with 1 substep(s) per communication step; linear "
                             "blocks by their exact zero-order hold"),
    ({"substeps": 3}, "rk4 with 3 substep(s)"),
    ({"solver": "monolithic"}, "scipy LSODA, rtol 1e-08, atol 1e-10"),
])
def test_the_summary_says_how_the_states_were_integrated(settings, method):
    summary = cosim.run(lag_diagram(**settings)).summary
    assert method in summary["method"] and "coupling" in summary
