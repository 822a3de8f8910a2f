"""FMU blocks on the generated and compiled engines: the generated continuous loop calls
them (CS FMUs with their extrapolation, ME FMUs joined to the continuous system), the
compiled loop calls a CS FMU's C functions and joins ME FMUs without events to its RK4,
and all give the interpreted engine's numbers exactly (the same calls in the same order,
the same floating-point operations); a failing FMU stops them as it stops the interpreted
engine.

The FMUs are built from tests/fmus/ (C): filter_cs (CS, error injection), van_der_pol_me
(ME, no events, error injection), bouncing_ball_me (ME with a state event), lag_me (ME, its
output fed through from its input).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import cosim
from cosim.cli.main import main
from cosim.core.errors import DiagramError
from cosim.solvers.run import choose_engine
from tests.fmu_helpers import build_fmus, compiler, load_written

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]

#: a CS FMU in a loop with native continuous blocks: the lag reads the FMU's outputs at
#: every RK4 stage (its extrapolation), the FMU reads the lag's output (fed back)
CS_LOOP = """
simulation: {{t_end: 0.5, step: 0.001, substeps: {substeps}{engine}}}
blocks:
  src: {{type: disturbance, form: sine, amplitude: [1.5], frequency: 7.0, size: 1}}
  mix: {{type: sum, signs: "+-", size: 1}}
  f:
    type: fmu
    path: filter_cs.fmu
    inputs: {{u: [u]}}
    outputs: {{y: [y], yd: [yd]}}
    parameters: {{k: 2.0, T: 0.02, d: 0.5{fail}}}
    extrapolation: {order}
  lag: {{type: transfer_function, numerator: [0.5], denominator: [0.05, 1.0]}}
connections:
  - [src.d, mix.u1]
  - [lag.y, mix.u2]
  - [mix.y, f.u]
  - [f.y, lag.u]
"""

#: the same without the output yd, which filter_cs feeds through from u: the compiled loop
#: calls only FMUs whose outputs do not depend on their inputs at the same time
CS_LOOP_Y = CS_LOOP.replace(", yd: [yd]", "")

#: an ME FMU joined to the continuous system, forced by a native lag of its own output
ME_LOOP = """
simulation: {{t_end: 0.5, step: 0.001, substeps: {substeps}{engine}}}
blocks:
  lag: {{type: transfer_function, numerator: [0.3], denominator: [0.1, 1.0]}}
  vdp:
    type: fmu
    path: van_der_pol_me.fmu
    interface: me
    inputs: {{u: [u]}}
    outputs: {{x: [x], v: [v]}}
    parameters: {{mu: 1.5{fail}}}
connections:
  - [vdp.x, lag.u]
  - [lag.y, vdp.u]
"""

BALL = """
simulation: {t_end: 0.5, step: 0.001}
blocks:
  push: {type: constant, value: [0.0]}
  ball:
    type: fmu
    path: bouncing_ball_me.fmu
    interface: me
    inputs: {a: [a_ext]}
    outputs: {h: [h], v: [v]}
connections:
  - [push.y, ball.a]
"""


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    return build_fmus(tmp_path_factory.mktemp("fmus"), "filter_cs", "van_der_pol_me",
                      "bouncing_ball_me", "lag_me")


def diagram(fmus: Path, template: str, engine: str | None = None, substeps: int = 1,
            order: int = 1, fail: str = "", name: str = "d.yaml"):
    text = template.format(substeps=substeps, order=order, fail=fail,
                           engine=f", engine: {engine}" if engine else "")
    return load_written(fmus, text, name)


def both_engines(fmus: Path, template: str, other: str = "generated", **options):
    """The interpreted and the ``other`` engine's run of the same diagram."""
    return [cosim.run(diagram(fmus, template, engine, **options))
            for engine in ("interpreted", other)]


def assert_same_numbers(interpreted, generated, engine: str = "generated") -> None:
    assert generated.summary["engine"] == engine
    assert np.array_equal(interpreted.time, generated.time)
    for name, values in interpreted.signals.items():
        assert np.array_equal(values, generated.signals[name]), name
    without_wall_time = lambda run: {k: v for k, v in (run.summary.get("error_estimate")
                                                        or {}).items() if k != "wall_time_s"}
    assert without_wall_time(interpreted) == without_wall_time(generated)  # the h/2 run too


@pytest.mark.parametrize("substeps, order", [(1, 1), (2, 1), (1, 2), (1, 0)])
def test_cs_fmu_on_the_generated_loop_gives_the_interpreted_numbers(fmus, substeps, order):
    interpreted, generated = both_engines(fmus, CS_LOOP, substeps=substeps, order=order)
    assert interpreted.summary["status"] == generated.summary["status"] == "ok"
    assert np.max(np.abs(generated["lag.y"])) > 0.1          # the loop did something
    assert_same_numbers(interpreted, generated)


@pytest.mark.parametrize("substeps", [1, 3])
def test_me_fmu_joined_on_the_generated_loop_gives_the_interpreted_numbers(fmus, substeps):
    interpreted, generated = both_engines(fmus, ME_LOOP, substeps=substeps)
    assert interpreted.summary["status"] == generated.summary["status"] == "ok"
    assert abs(generated["vdp.x"][-1, 0] - 2.0) > 0.1           # it moved
    assert_same_numbers(interpreted, generated)


def test_engine_choice_for_fmu_diagrams(fmus):
    for template in (CS_LOOP, ME_LOOP):
        d = diagram(fmus, template)
        choice = choose_engine(d, d.check())
        assert choice.engine == "generated"
        assert "called from the generated loop" in choice.reason
        assert ("'f'" if template is CS_LOOP else "'vdp'") in choice.reason
        assert cosim.run(d).summary["engine"] == "generated"


def test_an_me_fmu_with_event_indicators_runs_interpreted_and_says_why(fmus):
    d = load_written(fmus, BALL, "ball.yaml")
    choice = choose_engine(d, d.check())
    assert choice.engine == "interpreted"
    assert "block 'ball' (fmu) has event indicators" in choice.reason
    with pytest.raises(DiagramError, match="engine: generated needs every block's "
                                           "equations, but block 'ball'"):
        cosim.run(load_written(fmus, BALL.replace("step: 0.001", "step: 0.001, engine: "
                                                  "generated"), "ball-generated.yaml"))


JACOBI_CS = CS_LOOP.replace("    extrapolation: {order}\n", "").replace(
    "substeps: {substeps}", "substeps: {substeps}, coupling: jacobi")


@pytest.mark.parametrize("substeps", [1, 2])
def test_jacobi_with_a_cs_fmu_on_the_generated_loop_gives_the_interpreted_numbers(fmus,
                                                                                   substeps):
    d = diagram(fmus, JACOBI_CS, substeps=substeps)
    assert choose_engine(d, d.check()).engine == "generated"
    interpreted, generated = both_engines(fmus, JACOBI_CS, substeps=substeps)
    assert interpreted.summary["status"] == generated.summary["status"] == "ok"
    assert_same_numbers(interpreted, generated)


def test_jacobi_with_an_me_fmu_stays_interpreted(fmus):
    text = ME_LOOP.replace("substeps: {substeps}", "substeps: {substeps}, coupling: jacobi")
    d = diagram(fmus, text, name="jacobi-me.yaml")
    choice = choose_engine(d, d.check())
    assert choice.engine == "interpreted" and "co-simulation FMUs also on jacobi" \
        in choice.reason


@pytest.mark.parametrize("substeps, order", [(1, 1), (2, 1), (1, 2), (1, 0)])
def test_cs_fmu_on_the_compiled_loop_gives_the_interpreted_numbers(fmus, substeps, order):
    interpreted, compiled = both_engines(fmus, CS_LOOP_Y, "compiled", substeps=substeps,
                                         order=order)
    assert interpreted.summary["status"] == compiled.summary["status"] == "ok"
    assert_same_numbers(interpreted, compiled, "compiled")


def test_compiled_refuses_a_cs_fmu_that_feeds_through(fmus):
    with pytest.raises(DiagramError, match="block 'f' is a co-simulation FMU that feeds "
                                           "inputs through to outputs"):
        cosim.run(diagram(fmus, CS_LOOP, "compiled"))


@pytest.mark.parametrize("substeps", [1, 3])
def test_me_fmu_joined_on_the_compiled_loop_gives_the_interpreted_numbers(fmus, substeps):
    interpreted, compiled = both_engines(fmus, ME_LOOP, "compiled", substeps=substeps)
    assert interpreted.summary["status"] == compiled.summary["status"] == "ok"
    assert abs(compiled["vdp.x"][-1, 0] - 2.0) > 0.1            # it moved
    assert np.max(np.abs(compiled["lag.y"])) > 0.1              # and fed the lag
    assert_same_numbers(interpreted, compiled, "compiled")


#: the Van der Pol ME FMU alone (its input held at zero by a constant)
ME_ALONE = """
simulation: {{t_end: 0.5, step: 0.001, substeps: {substeps}{engine}}}
blocks:
  zero: {{type: constant, value: [0.0]}}
  vdp:
    type: fmu
    path: van_der_pol_me.fmu
    interface: me
    inputs: {{u: [u]}}
    outputs: {{x: [x], v: [v]}}
connections:
  - [zero.y, vdp.u]
"""

#: a CS FMU and an ME FMU in one diagram: the CS loop, and the lag forcing the ME FMU
CS_AND_ME = CS_LOOP_Y.replace("connections:", """  vdp:
    type: fmu
    path: van_der_pol_me.fmu
    interface: me
    inputs: {{u: [u]}}
    outputs: {{x: [x], v: [v]}}
  g: {{type: gain, k: 0.2}}
connections:
  - [lag.y, g.u]
  - [g.y, vdp.u]""")


def test_an_me_fmu_alone_on_the_compiled_loop_gives_the_interpreted_numbers(fmus):
    interpreted, compiled = both_engines(fmus, ME_ALONE, "compiled")
    assert compiled.summary["status"] == "ok"
    assert_same_numbers(interpreted, compiled, "compiled")


@pytest.mark.parametrize("substeps", [1, 2])
def test_cs_and_me_fmus_together_on_the_compiled_loop(fmus, substeps):
    interpreted, compiled = both_engines(fmus, CS_AND_ME, "compiled", substeps=substeps)
    assert compiled.summary["status"] == "ok"
    assert np.max(np.abs(compiled["vdp.v"])) > 0.1
    assert_same_numbers(interpreted, compiled, "compiled")


#: an ME FMU whose output feeds through from its input (lag_me: y = x + d u) in a loop
#: closed by a native lag: its inputs must be set before its outputs are read, at every stage
ME_FED = """
simulation: {{t_end: 0.5, step: 0.001, substeps: {substeps}{engine}}}
blocks:
  src: {{type: disturbance, form: sine, amplitude: [1.5], frequency: 7.0, size: 1}}
  mix: {{type: sum, signs: "+-", size: 1}}
  f:
    type: fmu
    path: lag_me.fmu
    interface: me
    inputs: {{u: [u]}}
    outputs: {{y: [y]}}
    parameters: {{d: 0.5}}
  lag: {{type: transfer_function, numerator: [0.5], denominator: [0.05, 1.0]}}
connections:
  - [src.d, mix.u1]
  - [lag.y, mix.u2]
  - [mix.y, f.u]
  - [f.y, lag.u]
"""


@pytest.mark.parametrize("substeps", [1, 3])
def test_an_me_fmu_that_feeds_through_on_the_compiled_loop(fmus, substeps):
    interpreted, compiled = both_engines(fmus, ME_FED, "compiled", substeps=substeps)
    assert compiled.summary["status"] == "ok"
    assert np.max(np.abs(compiled["lag.y"])) > 0.1
    assert_same_numbers(interpreted, compiled, "compiled")


def me_fed_with(fmus: Path, engine: str, parameter: str):
    """ME_FED's run on ``engine`` with lag_me's ``parameter`` (a time) set to 0.2 s."""
    text = ME_FED.replace("{{d: 0.5}}", f"{{{{d: 0.5, {parameter}: 0.2}}}}")
    return cosim.run(diagram(fmus, text, engine))


@pytest.mark.parametrize("engine", ["generated", "compiled"])
def test_an_me_fmu_asking_to_terminate_stops_the_fast_loops_as_the_interpreted(fmus, engine):
    interpreted = me_fed_with(fmus, "interpreted", "terminate_time")
    fast = me_fed_with(fmus, engine, "terminate_time")
    s = fast.summary
    assert s["status"] == "stopped" and s["failed_at"] == pytest.approx(0.201)
    assert "FMU lag_me.fmu asked to terminate the simulation" in s["message"]
    for key in ("status", "block", "failed_at", "message", "points"):
        assert s[key] == interpreted.summary[key], key
    assert_same_numbers(interpreted, fast, engine)


@pytest.mark.parametrize("engine", ["generated", "compiled"])
def test_an_me_fmu_asking_for_event_mode_stops_the_fast_loops(fmus, engine):
    assert me_fed_with(fmus, "interpreted", "enter_time").summary["status"] == "ok"
    s = me_fed_with(fmus, engine, "enter_time").summary
    assert s["status"] == "failed" and s["block"] == "f"
    assert s["failed_at"] == pytest.approx(0.201) and s["points"] == 201
    assert (f"the FMU asked for event mode at completedIntegratorStep; the {engine} engine "
            f"handles no FMU events (use simulation.engine: interpreted)") in s["message"]


def test_compiled_refuses_two_me_fmus_that_feed_through(fmus):
    text = ME_FED.replace("  lag: {{", """  f2:
    type: fmu
    path: lag_me.fmu
    interface: me
    inputs: {{u: [u]}}
    outputs: {{y: [y]}}
  lag: {{""").replace("  - [f.y, lag.u]", "  - [f.y, f2.u]\n  - [f2.y, lag.u]")
    with pytest.raises(DiagramError, match="block 'f' and 'f2' are model-exchange FMUs that "
                                           "feed inputs through to outputs; the compiled "
                                           "loop orders one such FMU only"):
        cosim.run(diagram(fmus, text, "compiled"))


def test_compiled_refuses_an_me_fmu_with_event_indicators(fmus, capsys):
    message = ("engine: compiled needs every block's equations, but block 'ball' (fmu) has "
               "event indicators, whose events only the interpreted engine's event "
               "integrator locates")
    text = BALL.replace("step: 0.001}", "step: 0.001, engine: compiled}")
    with pytest.raises(DiagramError, match=re.escape(message)):
        cosim.run(load_written(fmus, text, "ball.yaml"))
    capsys.readouterr()
    assert main(["run", str(fmus / "ball.yaml"), "--out", str(fmus / "out-ball")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def generated_sources(monkeypatch) -> list[str]:
    """The sources of the loops the generated engine compiles from now on."""
    from cosim.solvers import generated
    sources, compile_loop = [], generated._compile

    def spy(*args, **kwargs):
        loop = compile_loop(*args, **kwargs)
        sources.append(loop.source)
        return loop
    monkeypatch.setattr(generated, "_compile", spy)
    return sources


@pytest.mark.parametrize("template", [CS_LOOP, CS_LOOP_Y])
def test_a_real_cs_fmu_is_called_directly_by_the_generated_loop(fmus, monkeypatch, template):
    """Every port Real, no events: the generated loop writes the FMI calls inline (its
    fed-through input set before GetReal in CS_LOOP, SetReal skipped when the inputs are
    the last set, doStep), not the block's methods; the numbers are the interpreted's."""
    sources = generated_sources(monkeypatch)
    interpreted, generated = both_engines(fmus, template)
    assert_same_numbers(interpreted, generated)
    source = sources[0]
    assert "fmi2GetReal" in source and "fmi2DoStep" in source
    assert "outputs_flat_" not in source and "advance_flat_" not in source
    assert source.count("= d2_set(") == (2 if template is CS_LOOP else 1)


def test_a_typed_cs_fmu_is_called_through_its_methods(fmus, monkeypatch):
    sources = generated_sources(monkeypatch)
    assert cosim.run(typed(fmus, "cs")).summary["status"] == "ok"         # below: types2
    assert "advance_flat_" in sources[0] and "_set(" not in sources[0]


@pytest.mark.parametrize("engine", ["generated", "compiled"])
def test_a_cs_fmu_failing_midway_in_the_fast_loops(fmus, engine):
    interpreted, fast = both_engines(fmus, CS_LOOP_Y, engine, fail=", fail_time: 0.2")
    s = fast.summary
    assert s["status"] == "failed" and s["block"] == "f"
    assert s["failed_at"] == pytest.approx(0.2)
    assert "fail_time = 0.2 s reached" in s["message"]
    for key in ("status", "block", "failed_at", "message", "points"):
        assert s[key] == interpreted.summary[key], key
    assert_same_numbers(interpreted, fast, engine)          # the rows computed are kept


@pytest.mark.parametrize("engine", ["generated", "compiled"])
def test_an_me_fmu_failing_midway_in_the_fast_loops(fmus, engine):
    interpreted, fast = both_engines(fmus, ME_LOOP, engine, fail=", fail_time: 0.25")
    s = fast.summary
    assert s["status"] == "failed" and s["block"] == "vdp"
    assert 0.25 <= s["failed_at"] <= 0.251
    assert "fmi2GetDerivatives" in s["message"] and "failed on purpose" in s["message"]
    for key in ("status", "block", "failed_at", "message", "points"):
        assert s[key] == interpreted.summary[key], key
    assert_same_numbers(interpreted, fast, engine)


# -- typed FMU variables (tests/fmus/types2.c: Real, Integer, Enumeration, Boolean) -------
def typed(fmus: Path, interface: str, engine: str | None = None):
    from tests.unit.fmi.test_fmu_types import TYPES2
    text = TYPES2.format(interface=interface, coupling="continuous", substeps=1,
                         u_form="sine" if interface == "cs" else "constant")
    if engine is not None:
        text = text.replace("coupling: continuous", f"coupling: continuous, engine: {engine}")
    if interface == "cs":     # inputs held: an extrapolated step is no Boolean or Integer
        text = text.replace("    path: types2.fmu\n", "    path: types2.fmu\n    extrapolation: 0\n")
    build_fmus(fmus, "types2")
    return load_written(fmus, text, f"types2-{interface}-{engine}.yaml")


def test_a_typed_cs_fmu_on_the_generated_loop_gives_the_interpreted_numbers(fmus):
    d = typed(fmus, "cs")
    assert choose_engine(d, d.check()).engine == "generated"
    interpreted = cosim.run(typed(fmus, "cs", "interpreted"))
    generated = cosim.run(d)
    assert interpreted.summary["status"] == generated.summary["status"] == "ok"
    assert generated["f.discrete_out"][-1].tolist() == [-2.0, 2.0, 0.0]
    assert_same_numbers(interpreted, generated)


def test_an_me_fmu_with_discrete_inputs_stays_interpreted(fmus):
    d = typed(fmus, "me")
    choice = choose_engine(d, d.check())
    assert choice.engine == "interpreted" and "has discrete inputs (n_in" in choice.reason


@pytest.mark.parametrize("interface, message", [
    ("cs", "block 'f' is not an FMI 2 co-simulation FMU of continuous Float64 ports"),
    ("me", "block 'f' (fmu) has discrete inputs (n_in, mode_in, b_in)")])
def test_compiled_refuses_an_fmu_with_typed_ports(fmus, capsys, interface, message):
    with pytest.raises(DiagramError, match=re.escape(message)):
        cosim.run(typed(fmus, interface, "compiled"))
    capsys.readouterr()
    path = fmus / f"types2-{interface}-compiled.yaml"
    assert main(["run", str(path), "--out", str(fmus / f"out-{interface}")]) == 2
    assert message in capsys.readouterr().err


def test_an_me_fmu_with_a_time_event_runs_interpreted_by_default(fmus):
    """The time event is known only once the FMU is initialized: the default engine
    (generated) stops before its first step and the run starts again interpreted, with the
    reason; the numbers are the interpreted engine's."""
    default = cosim.run(diagram(fmus, ME_LOOP, fail=", time_event: 0.2"))
    interpreted = cosim.run(diagram(fmus, ME_LOOP, "interpreted", fail=", time_event: 0.2"))
    assert default.summary["status"] == "ok" and default.summary["engine"] == "interpreted"
    assert "time event at 0.2 s, which only the interpreted engine handles" in \
        default.summary["engine_reason"]
    assert_same_numbers(interpreted, default, engine="interpreted")


@pytest.mark.parametrize("engine", ["generated", "compiled"])
def test_an_me_fmu_with_a_time_event_on_the_fast_engine_asked_for(fmus, engine):
    run = cosim.run(diagram(fmus, ME_LOOP, engine, fail=", time_event: 0.2"))
    assert run.summary["status"] == "failed" and run.summary["points"] == 0
    assert run.summary["engine"] == engine
    assert "block 'vdp'" in run.summary["message"]
    assert "time event at 0.2 s" in run.summary["message"]


@pytest.mark.parametrize("engine", ["interpreted", "generated", "compiled"])
def test_an_me_fmu_asking_to_terminate_names_the_time(fmus, engine):
    """completedIntegratorStep asks to terminate after 0.25 s: the failure's time is the
    FMU's (the end of the step that completed), not the start of the run."""
    run = cosim.run(diagram(fmus, ME_LOOP, engine, fail=", terminate_time: 0.25"))
    assert run.summary["status"] == "stopped"         # a normal end, not a failure
    assert "asked to terminate" in run.summary["message"]
    assert run.summary["engine"] == engine
    assert abs(run.summary["t_end"] - 0.25) <= 0.0015, run.summary["t_end"]
    assert "t = 0.251 s" in run.summary["message"], run.summary["message"]
