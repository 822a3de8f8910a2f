"""transport_delay and the jumps of its input: a step at an event inside the run is kept
sharp (both sides stored, never interpolated across) and delivered as an event at
t + delay, on the interpreted, generated and compiled engines alike; a zero-order hold's
staircase is delayed exactly; a step into a loop closed through the delay against scipy's
method of steps; too many jumps at once stop the run, saying so."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import cosim

T_STEP, TAU, PERIOD = 0.2503, 0.1, 0.01

STEP = f"""simulation: {{t_end: 1.0, step: {PERIOD}, error_estimate: none}}
blocks:
  src: {{type: step, time: {T_STEP}, initial: 0.0, final: 1.0}}
  delay: {{type: transport_delay, delay: {TAU}, history_step: {PERIOD}}}
  area: {{type: integrator, x0: 0.0}}
connections: [[src.y, delay.u], [delay.y, area.u]]
"""


def run_on(text: str, engine: str) -> cosim.Results:
    run = cosim.run(cosim.diagram_from_text(text, overrides={"simulation.engine": engine}))
    assert run.summary["engine"] == engine and run.summary["status"] == "ok"
    return run


def check_step(run) -> None:
    """The output jumps at t_step + tau exactly (two rows there), and its integral is
    exact: 1 - (t_step + tau) over [0, 1]."""
    jumps = [e for e in run.events if e[1] == "delay"]
    assert len(jumps) == 1 and jumps[0][3] == "delayed_jump"
    assert abs(jumps[0][0] - (T_STEP + TAU)) < 1e-12
    t, y = run.time, run["delay.y[0]"]
    at = np.flatnonzero(np.abs(t - (T_STEP + TAU)) < 1e-12)
    assert len(at) == 2 and list(y[at]) == [0.0, 1.0]
    assert np.all(y[t < T_STEP + TAU - 1e-12] == 0.0)
    assert np.all(y[t > T_STEP + TAU + 1e-12] == 1.0)
    assert abs(run["area.y[0]"][-1] - (1.0 - (T_STEP + TAU))) < 1e-12


@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_a_step_inside_the_run_comes_out_sharp_at_t_plus_delay(engine):
    check_step(run_on(STEP, engine))


@pytest.mark.needs_cc
@pytest.mark.slow
def test_the_compiled_engine_delays_the_step_as_the_others_do():
    compiled, interpreted = run_on(STEP, "compiled"), run_on(STEP, "interpreted")
    check_step(compiled)
    assert len(compiled.time) == len(interpreted.time)
    assert np.max(np.abs(compiled.time - interpreted.time)) < 1e-12
    assert np.max(np.abs(compiled["area.y[0]"] - interpreted["area.y[0]"])) < 1e-12
    assert [(b, k, f) for _, b, k, f in compiled.events] == \
        [(b, k, f) for _, b, k, f in interpreted.events]


def test_interpreted_and_generated_agree_exactly_events_included():
    generated, interpreted = run_on(STEP, "generated"), run_on(STEP, "interpreted")
    assert np.array_equal(generated.time, interpreted.time)
    for name in ("delay.y[0]", "area.y[0]"):
        assert np.array_equal(generated[name], interpreted[name])
    assert generated.events == interpreted.events


HOLD = """simulation: {t_end: 1.0, step: 0.01, error_estimate: none}
blocks:
  src: {type: sine, amplitude: 1.0, frequency: 3.0, bias: 0.2}
  hold: {type: zero_order_hold, sample_time: 0.05}
  delay: {type: transport_delay, delay: 0.13, history_step: 0.01}
connections: [[src.y, hold.u], [hold.y, delay.u]]
"""


@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_a_held_staircase_is_delayed_exactly(engine):
    """Each step of the hold (at its sample instants, no event) is a jump: the delayed
    output is the staircase itself, shifted by 0.13 s (never a cubic across a step)."""
    run = run_on(HOLD, engine)
    t, y = run.time, run["delay.y[0]"]
    steps = [e[0] for e in run.events if e[1] == "delay"]
    assert len(steps) == 17                 # holds at 0.05 .. 0.85 reach the output by 1 s
    assert np.max(np.abs(np.array(steps) - (0.05 * np.arange(1, 18) + 0.13))) < 1e-12
    assert np.all(np.diff(t) >= 0)
    assert [int(np.sum(t == s)) for s in steps] == [2] * 17     # two rows at each step
    # the last row at a time holds the hold's sample k, k the steps delivered by then
    # (the k-th at the float of 0.05 k + 0.13); before t_start + tau, initial (0)
    shifted = t - 0.13
    last = np.r_[np.diff(t) > 0, True]
    k = np.searchsorted(np.array(steps), t, side="right").astype(float)
    expected = np.where(shifted < -1e-12, 0.0, 0.2 + np.sin(3.0 * 0.05 * k))
    assert np.max(np.abs((y - expected)[last])) < 1e-12
    before = np.r_[np.diff(t) == 0, False]   # the row just before each step: the old one
    assert np.max(np.abs(y[before] - (0.2 + np.sin(3.0 * 0.05 * (k[before] - 1))))) < 1e-12


LOOP = f"""simulation: {{t_end: 1.5, step: 0.002, error_estimate: none}}
blocks:
  r: {{type: step, time: {T_STEP}, initial: 0.0, final: 1.0}}
  e: {{type: sum, signs: "+-", size: 1}}
  delay: {{type: transport_delay, delay: {TAU}, history_step: 0.002}}
  plant: {{type: first_order, k: 1.0, tau: 1.0, y0: 0.0}}
connections: [[r.y, e.u1], [plant.y, e.u2], [e.y, delay.u], [delay.y, plant.u]]
"""


def method_of_steps(t_end: float):
    """x' = -x + r(t - tau) - x(t - tau), x = 0 until t_step + tau (r the step), solved
    by solve_ivp one delay interval at a time, the last interval's dense solution giving
    x(t - tau)."""
    start = T_STEP + TAU
    pieces, t0 = [], start
    while t0 < t_end:
        t1 = min(t0 + TAU, t_end)
        past = pieces[-1] if pieces else None

        def f(t, x, past=past):
            lagged = 0.0 if past is None else float(past(t - TAU)[0])
            return [-x[0] + 1.0 - lagged]
        x0 = [0.0] if past is None else [float(past(t0)[0])]
        solution = solve_ivp(f, (t0, t1), x0, method="DOP853", rtol=1e-13, atol=1e-15,
                             dense_output=True)
        pieces.append(solution.sol)
        t0 = t1

    def x(t: float) -> float:
        if t <= start:
            return 0.0
        k = min(int((t - start) / TAU), len(pieces) - 1)
        return float(pieces[k](t)[0])
    return x


@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_a_step_into_a_loop_closed_through_the_delay_is_the_method_of_steps(engine):
    """The input e = r - x jumps once (the step), delivered sharp at t_step + tau; x has a
    kink there, so e does, and the cubic interpolates across that kink one delay later
    (a kink is no event of the input): second order there, measured 1.41e-7 at
    h = T = 2 ms and 3.4e-8 at 1 ms, at t = t_step + 2 tau. (Before the jumps were kept,
    the step itself was spread over a history step: an O(T) error.)"""
    run = run_on(LOOP, engine)
    x = method_of_steps(1.5)
    t, y = run.time, run["plant.y[0]"]
    error = max(abs(y[i] - x(t[i])) for i in range(len(t)))
    assert error < 3e-7
    early = t < T_STEP + 2 * TAU - 0.003      # before the kink reaches the output: exact
    assert max(abs(y[i] - x(t[i])) for i in np.flatnonzero(early)) < 1e-12
    assert y[-1] > 0.4                                 # the loop did move
    assert [e[0] for e in run.events if e[1] == "delay"] == \
        pytest.approx([T_STEP + TAU], abs=1e-12)


THERMOSTAT = """simulation: {t_end: 5.0, step: 0.01, error_estimate: none}
blocks:
  sp: {type: constant, value: [1.0]}
  e: {type: sum, signs: "+-", size: 1}
  relay: {type: relay, on_threshold: 0.1, off_threshold: -0.1, on_value: 2.0,
          off_value: 0.0, initial: on}
  heater: {type: transport_delay, delay: 0.3, history_step: 0.01, initial: 2.0}
  room: {type: first_order, k: 1.0, tau: 1.0, y0: 0.0}
connections: [[sp.y, e.u1], [room.y, e.u2], [e.y, relay.u], [relay.y, heater.u],
              [heater.y, room.u]]
"""


def delayed_thermostat(t_end: float, delay: float = 0.3):
    """The thermostat's exact solution, segment by segment: between a relay switch and a
    delivered one (delay later) the heater is constant c and x = c + (x0 - c) e^-(t - t0);
    the relay switches off where x reaches 1.1 and on where it falls to 0.9. Returns the
    switch times, the knots (t, x) and x(t)."""
    t, x, on, switches, knots = 0.0, 0.0, True, [], [(0.0, 0.0)]
    history = [(-np.inf, 2.0)]                 # (time, relay output from then)

    def heater(time: float) -> float:
        return [v for s, v in history if s <= time - delay][-1]
    while t < t_end:
        c = heater(t + 1e-15)
        pending = [s + delay for s, _ in history if s + delay > t + 1e-15]
        nxt = min(pending + [t_end])
        level = 1.1 if on else 0.9               # x reaches it iff it lies between x and c
        ratio = (x - c) / (level - c) if level != c else -1.0
        hit = t + np.log(ratio) if ratio > 1.0 else np.inf
        if hit < nxt:
            x, t, on = level, hit, not on
            switches.append(t)
            history.append((t, 2.0 if on else 0.0))
        else:
            x, t = c + (x - c) * np.exp(-(nxt - t)), nxt
        knots.append((t, x))

    def value(time: float) -> float:
        k = max(i for i, (s, _) in enumerate(knots) if s <= time)
        t0, x0 = knots[k]
        c = heater(t0 + 1e-15)
        return c + (x0 - c) * np.exp(-(time - t0))
    return switches, value


@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_a_delayed_thermostat_is_its_exact_solution(engine):
    """The relay's switches are located crossings; the heater receives each one sharp,
    0.3 s later (its event), so x is the exact piecewise exponential to RK4's error."""
    run = run_on(THERMOSTAT, engine)
    switches, x = delayed_thermostat(5.0)
    relay = [e[0] for e in run.events if e[1] == "relay"]
    heater = [e[0] for e in run.events if e[1] == "heater"]
    assert len(relay) == len(switches) >= 6
    assert np.max(np.abs(np.array(relay) - switches)) < 1e-9
    assert np.max(np.abs(np.array(heater) - (np.array(relay[:len(heater)]) + 0.3))) < 1e-12
    assert len(heater) == sum(s + 0.3 <= 5.0 for s in switches)
    t, y = run.time, run["room.y[0]"]
    assert max(abs(y[i] - x(t[i])) for i in range(len(t))) < 1e-9


def test_more_jumps_than_max_jumps_stop_the_run_saying_so():
    text = ("simulation: {t_end: 1.0, step: 0.01, error_estimate: none}\n"
            "blocks:\n"
            "  src: {type: pulse, amplitude: 1.0, period: 0.04, duty: 0.5}\n"
            "  delay: {type: transport_delay, delay: 0.5, history_step: 0.01,"
            " max_jumps: 4}\n"
            "connections: [[src.y, delay.u]]\n")
    for engine in ("interpreted", "generated"):
        run = cosim.run(cosim.diagram_from_text(text, overrides={"simulation.engine": engine}))
        assert run.summary["status"] == "stopped"
        assert "max_jumps = 4" in run.summary["stop_reason"]
        assert run.time[-1] < 0.2      # at the edge that found every slot taken (0.1 s)


@pytest.mark.needs_cc
@pytest.mark.slow
def test_the_compiled_engine_stops_at_too_many_jumps_too():
    text = ("simulation: {t_end: 1.0, step: 0.01, error_estimate: none}\n"
            "blocks:\n"
            "  src: {type: pulse, amplitude: 1.0, period: 0.04, duty: 0.5}\n"
            "  delay: {type: transport_delay, delay: 0.5, history_step: 0.01,"
            " max_jumps: 4}\n"
            "connections: [[src.y, delay.u]]\n")
    run = cosim.run(cosim.diagram_from_text(text, overrides={"simulation.engine": "compiled"}))
    assert run.summary["status"] == "stopped"
    assert "max_jumps = 4" in run.summary["stop_reason"]
    assert run.time[-1] < 0.2
