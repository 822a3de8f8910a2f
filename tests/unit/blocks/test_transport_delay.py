"""transport_delay: a delayed sine against the analytic one (to the interpolation's order),
a variable delay, a loop closed through the delay against scipy's solution of the delay
ODE by the method of steps, the engines against each other, and its parameter checks."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import cosim
from cosim.core.errors import CosimError

OMEGA, TAU = 3.0, 0.237


def sine_through_delay(step: float, engine: str = "generated", extra: str = "") -> str:
    chosen = f", engine: {engine}" if engine else ""
    return (f"simulation: {{t_end: 2.0, step: {step}, error_estimate: none"
            f"{chosen}{extra}}}\n"
            "blocks:\n"
            f"  src: {{type: sine, amplitude: 1.0, frequency: {OMEGA}}}\n"
            f"  delay: {{type: transport_delay, delay: {TAU}, history_step: {step}}}\n"
            "connections: [[src.y, delay.u]]\n")


def delayed_sine_error(step: float, engine: str = "generated") -> tuple[float, object]:
    run = cosim.run(cosim.diagram_from_text(sine_through_delay(step, engine)))
    t, y = run.time, run["delay.y[0]"]
    before = t < TAU
    assert np.all(y[before] == 0.0)        # initial until the history reaches t = 0
    # the kink of u at t = 0 (u = 0 before) is not interpolated across: no worse there
    return float(np.max(np.abs(y[~before] - np.sin(OMEGA * (t[~before] - TAU))))), run


def test_a_delayed_sine_is_the_analytic_one_to_the_interpolations_order():
    errors = [delayed_sine_error(h)[0] for h in (0.02, 0.01, 0.005)]
    # a cubic interpolation: error ~ C h^4 |u''''|; measured 1.5e-7, 1.6e-8, 1.1e-9
    assert errors[1] < 3e-8
    assert errors[0] / errors[1] > 8.0 and errors[1] / errors[2] > 8.0   # order > 3


def test_interpreted_and_generated_engines_agree_exactly_and_no_event_is_recorded():
    _, generated = delayed_sine_error(0.01, "generated")
    _, interpreted = delayed_sine_error(0.01, "interpreted")
    assert generated.summary["engine"] == "generated"
    assert interpreted.summary["engine"] == "interpreted"
    assert np.array_equal(generated["delay.y[0]"], interpreted["delay.y[0]"])
    assert len(generated.time) == 201 and not generated.events     # history, not events


def test_monolithic_solver_gives_the_delayed_sine():
    text = sine_through_delay(0.01, "", ", solver: monolithic, method: RK45, "
                                                   "rtol: 1.0e-10, atol: 1.0e-12")
    run = cosim.run(cosim.diagram_from_text(text))
    t, y = run.time, run["delay.y[0]"]
    late = t > TAU + 0.03
    assert np.max(np.abs(y[late] - np.sin(OMEGA * (t[late] - TAU)))) < 3e-8


@pytest.mark.needs_cc
@pytest.mark.slow                                   # two C compiles
def test_the_compiled_engine_gives_the_interpreted_numbers_and_no_event():
    _, compiled = delayed_sine_error(0.01, "compiled")
    _, interpreted = delayed_sine_error(0.01, "interpreted")
    assert compiled.summary["engine"] == "compiled"
    assert np.array_equal(compiled["delay.y[0]"], interpreted["delay.y[0]"])
    assert len(compiled.time) == 201 and not compiled.events       # history, not events
    variable = cosim.run(cosim.diagram_from_text(
        VARIABLE, overrides={"simulation.engine": "compiled"}))
    reference = cosim.run(cosim.diagram_from_text(
        VARIABLE, overrides={"simulation.engine": "interpreted"}))
    assert np.max(np.abs(variable["delay.y"] - reference["delay.y"])) < 1e-12


@pytest.mark.needs_cc
@pytest.mark.slow                                   # three C compiles (h, 2h, 8h)
def test_the_compiled_error_estimate_runs_its_own_coarser_delays():
    # the estimate's runs at 2h and 8h have their own blocks (history_step follows the
    # step): each is wired again, not run with the run's own blocks (which gave an
    # "unreliable" 0.3 on the compiled engine)
    text = LOOP.replace("t_end: 6.0, step: 0.001, error_estimate: none",
                        "t_end: 2.0, step: 0.002")
    estimates = {}
    for engine in ("generated", "compiled"):
        run = cosim.run(cosim.diagram_from_text(text, overrides={"simulation.engine": engine}))
        estimates[engine] = run.summary["error_estimate"]
        assert estimates[engine]["reliable"], engine
    assert estimates["compiled"]["max_abs_error"] == pytest.approx(
        estimates["generated"]["max_abs_error"], rel=1e-6, abs=1e-15)


VARIABLE = ("simulation: {t_end: 3.0, step: 0.005, error_estimate: none}\n"
            "blocks:\n"
            f"  src: {{type: sine, amplitude: [1.0, 2.0], frequency: {OMEGA}}}\n"
            "  tau: {type: sine, amplitude: 0.1, frequency: 1.0, bias: 0.3}\n"
            "  delay: {type: transport_delay, max_delay: 0.5, history_step: 0.005,"
            " initial: [0.0, 0.0]}\n"
            "connections: [[src.y, delay.u], [tau.y, delay.delay]]\n")


def test_a_variable_delay_follows_its_input():
    run = cosim.run(cosim.diagram_from_text(VARIABLE))
    assert run.summary["engine"] == "generated"
    t = run.time
    late = t > 0.5
    shifted = t[late] - (0.3 + 0.1 * np.sin(t[late]))
    assert np.max(np.abs(run["delay.y[0]"][late] - np.sin(OMEGA * shifted))) < 1e-8
    assert np.max(np.abs(run["delay.y[1]"][late] - 2.0 * np.sin(OMEGA * shifted))) < 2e-8
    # the generated code chooses among all 101 intervals with m.where, the interpreted
    # engine computes the one directly: the same numbers
    interpreted = cosim.run(cosim.diagram_from_text(
        VARIABLE, overrides={"simulation.engine": "interpreted"}))
    assert np.array_equal(run["delay.y"], interpreted["delay.y"])


LOOP = """simulation: {t_end: 6.0, step: 0.001, error_estimate: none}
blocks:
  r: {type: constant, value: [1.0]}
  e: {type: sum, signs: "+-", size: 1}
  k: {type: gain, k: 1.5}
  plant: {type: first_order, k: 1.0, tau: 1.0, y0: 0.0}
  sensor: {type: transport_delay, delay: 0.5, history_step: 0.001}
connections:
  - [r.y, e.u1]
  - [sensor.y, e.u2]
  - [e.y, k.u]
  - [k.y, plant.u]
  - [plant.y, sensor.u]
"""


def method_of_steps(tau: float, gain: float, t_end: float):
    """x' = -x + gain (1 - x(t - tau)), x = 0 for t <= 0: solve_ivp interval by interval,
    x(t - tau) from the previous interval's dense output."""
    pieces, x0, start = [], 0.0, 0.0
    while start < t_end - 1e-12:
        end = min(start + tau, t_end)
        previous = pieces[-1] if pieces else None

        def rhs(t, x, previous=previous):
            past = 0.0 if previous is None else previous.sol(t - tau)[0]
            return [-x[0] + gain * (1.0 - past)]
        piece = solve_ivp(rhs, (start, end), [x0], method="DOP853", rtol=1e-12, atol=1e-13,
                          dense_output=True)
        pieces.append(piece)
        x0, start = piece.y[0, -1], end

    def x(t):
        index = np.minimum((np.asarray(t) / tau).astype(int), len(pieces) - 1)
        return np.array([pieces[i].sol(s)[0] for i, s in zip(index, np.asarray(t))])
    return x


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_a_loop_closed_through_the_delay_is_the_delay_odes_solution(engine):
    diagram = cosim.diagram_from_text(LOOP, overrides={"simulation.engine": engine})
    diagram.check()                     # no algebraic loop: the delay has no feedthrough
    run = cosim.run(diagram)
    reference = method_of_steps(0.5, 1.5, 6.0)(run.time)
    # measured 7.0e-11 at t = 1 s (RK4 and the cubic; the jump of x'' at t = tau, which
    # the cubic does interpolate across, costs most: 5.6e-10 at h = 2 ms, 8.8e-12 at 0.5 ms)
    assert np.max(np.abs(run["plant.y[0]"] - reference)) < 5e-10
    assert np.max(np.abs(run["sensor.y[0]"][run.time <= 0.5 - 0.002])) == 0.0


@pytest.mark.parametrize("entry, message", [
    ("{type: transport_delay, delay: 0.001, history_step: 0.01}",
     "delay.*must be >= history_step"),
    ("{type: transport_delay, max_delay: 0.005, history_step: 0.01}",
     "max_delay.*must be >= history_step"),
    ("{type: transport_delay, delay: 2000.0, history_step: 0.001}", "at most 100000"),
])
def test_bad_parameters_are_errors_naming_them(entry, message):
    text = ("simulation: {t_end: 1.0, step: 0.01}\nblocks:\n  src: {type: constant, value: [1.0]}\n"
            f"  delay: {entry}\nconnections: [[src.y, delay.u]]\n")
    with pytest.raises(CosimError, match=message):
        cosim.diagram_from_text(text)


def test_the_error_estimates_coarser_runs_sample_the_history_at_their_step():
    from cosim.solvers.error_estimate import _with_step
    diagram = cosim.diagram_from_text(LOOP.replace("t_end: 6.0", "t_end: 1.0"))
    double = _with_step(diagram, 2.0)
    assert double.blocks["sensor"].p.history_step == 0.002
    assert diagram.blocks["sensor"].p.history_step == 0.001      # the run's own: unchanged
    own, coarse = cosim.run(diagram), cosim.run(double)
    # with the history still at h, the samples' time events cut every 2h step in two: the
    # "2h" run was the h run exactly, and the estimate 0
    assert np.max(np.abs(own["plant.y[0]"][::2] - coarse["plant.y[0]"])) > 1e-12


def test_diagram_set_rebuilds_a_block_with_unset_optional_parameters():
    diagram = cosim.diagram_from_text(LOOP)
    diagram.set("sensor.delay", 0.6)              # max_delay unset (None): stays unset
    assert diagram.blocks["sensor"].p.delay == 0.6
    assert diagram.blocks["sensor"].p.max_delay is None


def test_history_step_is_the_diagrams_step_in_yaml_and_required_in_python():
    from blocks import TransportDelay
    text = ("simulation: {t_end: 1.0, step: 0.004}\nblocks:\n  src: {type: constant, value: [1.0]}\n"
            "  delay: {type: transport_delay, delay: 0.5}\nconnections: [[src.y, delay.u]]\n")
    assert cosim.diagram_from_text(text).blocks["delay"].p.history_step == 0.004
    with pytest.raises(CosimError, match="history_step"):
        TransportDelay("delay", delay=0.5)


def test_the_error_estimate_of_a_loop_with_a_finer_history_is_not_zero():
    # history_step 1 ms < step 2 ms: the samples cut both runs into 1 ms segments; with
    # the history kept at 1 ms in the 2h run the two runs were the same (plant.y
    # bit-identical, estimate 0.0) while the error is 7e-11. The 2h run now samples at
    # 2 ms: estimate 1.6e-10 (order 2 assumed for the kinked interpolation; the observed
    # order is 3, so it is 2.3x over)
    text = LOOP.replace("t_end: 6.0, step: 0.001, error_estimate: none",
                        "t_end: 2.0, step: 0.002")
    run = cosim.run(cosim.diagram_from_text(text))
    true = np.max(np.abs(run["plant.y[0]"] - method_of_steps(0.5, 1.5, 2.0)(run.time)))
    estimate = run.summary["error_estimate"]["signals"]["plant.y"]
    assert 1e-11 < true < 1e-10
    assert true <= estimate < 5.0 * true


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_the_input_at_t_start_is_the_first_sample(engine):
    # u(0) = 0.5 + 0 != initial = 0: the first sample is u(t_start) itself, so y is the
    # delayed input from t = tau on, the first interval included (with u(0) taken as
    # initial it was off by up to 0.5 on (tau, tau + T))
    text = sine_through_delay(0.01, engine).replace(
        f"frequency: {OMEGA}}}", f"frequency: {OMEGA}, bias: 0.5}}")
    run = cosim.run(cosim.diagram_from_text(text))
    t, y = run.time, run["delay.y[0]"]
    before = t < TAU
    assert np.all(y[before] == 0.0)
    first = (t >= TAU) & (t < TAU + 0.01)
    assert first.any()
    exact = 0.5 + np.sin(OMEGA * (t[~before] - TAU))
    assert np.max(np.abs(y[~before] - exact)) < 3e-8


STEP_AT_START = ("simulation: {t_end: 1.0, step: 0.01, error_estimate: none}\nblocks:\n"
                 "  s: {type: step, time: 0.0, initial: 0.0, final: 1.0}\n"
                 "  d: {type: transport_delay, delay: 0.25}\n  i: {type: integrator}\n"
                 "connections: [[s.y, d.u], [d.y, i.u]]\n")


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_a_step_at_t_start_through_the_delay_is_exact(engine):
    # u jumps from initial = 0 to u(t_start) = 1 at t_start: y is 0 until tau and 1 from
    # it (its value at tau is u(t_start)), and the integral max(t - tau, 0) is exact: the
    # last RK4 stage of the step ending at tau reads the left limit, 0 (it read 1 and the
    # integral was off by T/6 = 1.7e-3)
    run = cosim.run(cosim.diagram_from_text(
        STEP_AT_START, overrides={"simulation.engine": engine}))
    t = run.time
    assert np.max(np.abs(run["d.y[0]"] - (t >= 0.25 - 1e-12))) == 0.0
    assert np.max(np.abs(run["i.y[0]"] - np.maximum(t - 0.25, 0.0))) < 1e-12
