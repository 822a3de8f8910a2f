"""Which engine runs a diagram with hybrid blocks, and what is refused before any work."""
from __future__ import annotations

import pytest

from cosim.core.block import Block, Param
from cosim.core.errors import DiagramError
from cosim.solvers.run import check_before_run, choose_engine
from tests.hybrid_blocks import BouncingBall, DiscretePI, FirstOrder, Integrator, diagram


def test_a_hybrid_diagram_runs_on_the_interpreted_engine_with_the_reason():
    d = diagram(BouncingBall("ball"))
    choice = choose_engine(d, d.check())
    assert choice.engine == "interpreted" and "'ball'" in choice.reason
    assert "Python state generated code cannot keep" in choice.reason   # it counts impacts


def test_a_diagram_without_hybrid_blocks_keeps_the_generated_engine():
    d = diagram(Integrator("i"), Integrator("j"), connections=[("j.y", "i.u"),
                                                              ("i.y", "j.u")])
    assert choose_engine(d, d.check()).engine == "generated"


@pytest.mark.parametrize("setting, value, words", [
    ("engine", "generated", "engine: generated needs every block's equations"),
    ("engine", "compiled", "engine: compiled runs a hybrid diagram in C from every block"),
    ("method", "adams", "method adams"),
])
def test_what_cannot_run_hybrid_blocks_is_refused_naming_the_block(setting, value, words):
    extra = {"solver": "monolithic"} if setting == "method" else {}
    d = diagram(BouncingBall("ball"), **{setting: value}, **extra)
    with pytest.raises(DiagramError, match=words) as raised:
        check_before_run(d, d.check())
    assert "block 'ball'" in str(raised.value)


class NoPeriod(DiscretePI):
    type_name = "test_no_period"
    params = DiscretePI.params

    def configure(self):
        super().configure()
        self.sample_time = None


def test_a_discrete_block_needs_a_sample_time_from_itself_or_its_entry():
    d = diagram(FirstOrder("plant"), NoPeriod("pi"),
                connections=[("plant.y", "pi.y"), ("pi.u", "plant.u")])
    with pytest.raises(DiagramError, match="has update but no sample_time"):
        check_before_run(d, d.check())


def test_a_discrete_block_with_its_own_sample_time_refuses_the_option():
    from cosim.core.block_options import BlockOptions
    d = diagram(FirstOrder("plant"), DiscretePI("pi"),
                connections=[("plant.y", "pi.y"), ("pi.u", "plant.u")])
    d.options["pi"] = BlockOptions(sample_time=0.02)
    with pytest.raises(DiagramError, match="sets its own sample_time"):
        check_before_run(d, d.check())


def test_the_option_gives_a_discrete_block_its_period_off_the_grid():
    import cosim
    from cosim.core.block_options import BlockOptions
    d = diagram(FirstOrder("plant"), NoPeriod("pi"),
                connections=[("plant.y", "pi.y"), ("pi.u", "plant.u")], t_end=0.01)
    d.options["pi"] = BlockOptions(sample_time=2.5e-3)
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    u = results["pi.u[0]"]
    assert u[2] == u[1] != u[3]            # instants at 0, 2.5, 5, 7.5 ms


class Kinked(Block):
    """A block whose crossing exists only to end the step at a kink (no on_event)."""

    type_name = "test_kinked"
    params = (Param("at", "float", default=0.5),)

    def configure(self):
        self.add_output("y", 1, depends_on=[])
        self.add_zero_crossing("kink")

    def outputs(self, m, t, x, u):
        return [[m.fabs(t - self.p.at) if hasattr(m, "fabs") else abs(t - self.p.at)]]

    def zero_crossings(self, m, t, x, u):
        return [t - self.p.at]


def test_a_crossing_without_on_event_only_cuts_the_step():
    import cosim
    results = cosim.run(diagram(Kinked("k"), t_end=1.0))
    assert results.summary["status"] == "ok"
    assert [e[3] for e in results.events] == ["kink"]


def test_a_hybrid_output_reading_an_undeclared_input_is_refused():
    from cosim.core.errors import BlockDefinitionError
    from tests.hybrid_blocks import Relay

    class Leaky(Relay):
        type_name = "test_leaky_relay"

        def outputs(self, m, t, x, u, d):
            return [[d[0] + 1e-3 * u[0][0]]]
    d = diagram(FirstOrder("plant"), Leaky("relay"),
                connections=[("plant.y", "relay.u"), ("relay.y", "plant.u")])
    with pytest.raises(BlockDefinitionError, match="output 'y' reads u but does not declare"):
        check_before_run(d, d.check())


def test_a_hybrid_block_that_branches_in_python_is_not_checked_but_runs():
    import cosim
    from tests.hybrid_blocks import Toggle
    d = diagram(Toggle("toggle"), t_end=0.01)
    assert check_before_run(d, d.check())[0].engine == "interpreted"
    assert cosim.run(d).summary["status"] == "ok"


class SelfStepping(Block):
    """Stands for an FMU: a block that steps itself."""

    type_name = "test_self_stepping"
    self_stepping = True

    def configure(self):
        self.add_output("y", 1, depends_on=[])

    def outputs(self, m, t, x, u):
        return [[0.0]]

    def advance(self, t, h, u):
        pass


def test_a_block_stepping_itself_beside_a_hybrid_block_runs_interpreted():
    import cosim
    d = diagram(BouncingBall("ball"), SelfStepping("fmu"), t_end=0.01)
    assert check_before_run(d, d.check())[0].engine == "interpreted"
    assert cosim.run(d).summary["status"] == "ok"


def test_an_fmu_beside_a_hybrid_block_is_refused_by_the_monolithic_solver():
    d = diagram(BouncingBall("ball"), SelfStepping("fmu"), solver="monolithic")
    with pytest.raises(DiagramError, match="block 'fmu' steps itself .* block 'ball' is "
                                           "hybrid: the monolithic solver"):
        check_before_run(d, d.check())


def test_step_control_with_a_hybrid_block_runs_on_the_hybrid_master():
    import cosim
    from cosim.core.settings import StepControl
    d = diagram(BouncingBall("ball"), step_control=StepControl(tolerance=1e-6),
                engine="interpreted", t_end=2.0)
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    assert results.summary["step_control"]["steps"] > 0
    assert len(results.events) == 1
