"""The block contract's mistakes are BlockDefinitionErrors, found when a class is defined or
a block of it is built; its run hooks are declared on Block with harmless defaults."""
from __future__ import annotations

import pytest

from cosim.core.block import Block, Param
from cosim.core.errors import BlockDefinitionError


def test_a_parameter_declared_twice_is_refused_at_class_definition():
    with pytest.raises(BlockDefinitionError, match="parameter.*k declared twice"):
        class Twice(Block):                       # noqa: F841 (the definition is the test)
            type_name = "twice"
            params = (Param("k"), Param("k"))


def test_params_must_be_param_declarations():
    with pytest.raises(BlockDefinitionError, match="params must be a tuple of Param"):
        class Loose(Block):                       # noqa: F841
            type_name = "loose"
            params = ("k",)


class _Configurable(Block):
    """A block whose configure is given per test."""

    type_name = "configurable"
    how = staticmethod(lambda block: None)

    def configure(self):
        type(self).how(self)

    def outputs(self, m, t, x, u):
        return [[0.0] for _ in self.output_ports]


def _built_with(how):
    cls = type("Built", (_Configurable,), {"how": staticmethod(how)})
    return cls("b")


def test_a_port_name_used_twice_is_refused():
    def how(block):
        block.add_input("u", 1)
        block.add_output("u", 1)
    with pytest.raises(BlockDefinitionError, match="block 'b'.*port name.*u used twice"):
        _built_with(how)


def test_feedthrough_on_an_unknown_input_is_refused():
    def how(block):
        block.add_input("u", 1)
        block.add_output("y", 1, depends_on=["v"])
    with pytest.raises(BlockDefinitionError, match="output 'y' depends_on unknown input.*v"):
        _built_with(how)


def test_a_port_of_size_zero_is_refused():
    with pytest.raises(BlockDefinitionError, match="port 'y' has size 0"):
        _built_with(lambda block: block.add_output("y", 0))


def test_a_self_stepping_block_must_implement_advance():
    class Stepper(_Configurable):
        self_stepping = True
    with pytest.raises(BlockDefinitionError, match="self_stepping block must implement advance"):
        Stepper("s")


def test_run_hooks_are_declared_with_defaults():
    block = _built_with(lambda b: b.add_output("y", 1))
    assert block.self_stepping is False
    assert block.start(0.0, 1e-3) is None and block.stop() is None
    with pytest.raises(NotImplementedError):
        block.advance(0.0, 1e-3, [])


class _Equations(Block):
    """One input, one output of size 2, one state: equations given per test."""

    type_name = "equations_test"
    how = staticmethod(lambda block, x, u: [[0.0, 0.0]])
    rates = staticmethod(lambda block, x, u: [0.0])
    reads_undeclared = False

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 2)
        self.initial_state = [0.0]

    def outputs(self, m, t, x, u):
        return type(self).how(self, x, u)

    def derivatives(self, m, t, x, u):
        return type(self).rates(self, x, u)


def _diagram_with(**equations):
    import blocks
    from cosim.core.diagram import Diagram
    from cosim.core.settings import SimulationSettings
    cls = type("WithEquations", (_Equations,), {k: staticmethod(v) for k, v in equations.items()})
    d = Diagram(settings=SimulationSettings(t_end=0.1, step=0.01))
    d.add(blocks.Constant("one", value=[1.0]), cls("b"))
    d.connect("one.y", "b.u")
    return d


@pytest.mark.parametrize("equations, message", [
    ({"how": lambda b, x, u: [[0.0]]}, "outputs\\(\\) returns 1 value\\(s\\) for port 'y', "
                                       "which has size 2"),
    ({"how": lambda b, x, u: [[0.0, 0.0], [1.0]]}, "outputs\\(\\) returns 2 port\\(s\\)"),
    ({"rates": lambda b, x, u: [0.0, 1.0]}, "derivatives\\(\\) returns 2 value\\(s\\) for a state "
                                            "of size 1"),
    ({"how": lambda b, x, u: [[u[0][0], 0.0]]}, "output 'y' reads u but does not declare it"),
])
def test_equations_that_contradict_the_declarations_are_refused_before_the_run(equations,
                                                                               message):
    import cosim
    with pytest.raises(BlockDefinitionError, match="block 'b' \\(equations_test\\): " + message):
        cosim.run(_diagram_with(**equations))


def test_a_block_without_configure_or_equations_is_named():
    class Bare(Block):
        type_name = "bare"
    with pytest.raises(BlockDefinitionError, match="must implement configure"):
        Bare("x")

    class NoOutputs(Block):
        type_name = "no_outputs"

        def configure(self):
            self.add_output("y", 1)
    with pytest.raises(BlockDefinitionError, match="must implement outputs"):
        NoOutputs("x")

    class NoDerivatives(NoOutputs):
        def configure(self):
            self.add_output("y", 1)
            self.initial_state = [0.0]

        def outputs(self, m, t, x, u):
            return [[x[0]]]
    with pytest.raises(BlockDefinitionError, match="must implement derivatives"):
        NoDerivatives("x")
