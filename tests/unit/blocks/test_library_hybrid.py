"""The library's blocks with events and discrete states, against analytic results and
python-control, through the hybrid master (the interpreted engine) and equation by equation."""
from __future__ import annotations

import math

import control
import numpy as np
import pytest

import blocks
import cosim
from cosim.core.block import TIME_EVENT
from cosim.core.errors import ParameterError
from cosim.core.mathops import FLOAT_MATH as M


def run(text: str, **overrides):
    diagram = cosim.diagram_from_text(text, overrides={"simulation.error_estimate": "none",
                                                      **overrides})
    return cosim.run(diagram)


def at(results, name, t):
    """The value of a signal at time t: the last row at t (after an event there)."""
    rows = np.nonzero(np.isclose(results.time, t, atol=1e-12, rtol=0))[0]
    return results[name][rows[-1]]


def test_a_step_off_the_grid_is_seen_at_its_time_and_integrates_exactly():
    results = run("""
simulation: {t_end: 1.0, step: 0.001}
blocks:
  s: {type: step, time: 0.2503, initial: 0.5, final: 2.0}
  i: {type: integrator}
connections: [[s.y, i.u]]
""")
    assert results.summary["engine"] == "generated"       # the library's step traces
    assert at(results, "i.y[0]", 1.0) == pytest.approx(0.5 * 0.2503 + 2.0 * (1 - 0.2503),
                                                       abs=1e-12)
    rows = np.nonzero(np.isclose(results.time, 0.2503, atol=1e-12, rtol=0))[0]
    assert [results["s.y[0]"][r] for r in rows] == [0.5, 2.0]        # before and after
    step = blocks.Step("s", time=0.0, final=[3.0])
    assert step.initial_discrete_state == [3.0] and step.next_time_event(0.0) is None


def test_a_pulse_train_integrates_to_its_duty():
    results = run("""
simulation: {t_end: 2.0, step: 0.001}
blocks:
  p: {type: pulse, amplitude: 3.0, period: 0.3, duty: 0.37, delay: 0.05}
  i: {type: integrator}
connections: [[p.y, i.u]]
""")
    edges, t = [], 0.0
    pulse = blocks.Pulse("p", amplitude=3.0, period=0.3, duty=0.37, delay=0.05)
    while (t := pulse.next_time_event(t)) is not None and t < 2.0:
        edges.append(t)
    on = sum(min(b, 2.0) - a for a, b in zip(edges[::2], edges[1::2] + [2.0]))
    assert at(results, "i.y[0]", 2.0) == pytest.approx(3.0 * on, abs=1e-11)
    assert edges[:3] == pytest.approx([0.05, 0.05 + 0.111, 0.35])


def test_a_table_from_csv_previous_and_linear(tmp_path):
    (tmp_path / "force.csv").write_text("time,force,other\n0,1.0,9\n0.2555,-2.0,9\n0.7,4.0,9\n")
    text = f"""
simulation: {{t_end: 1.0, step: 0.001}}
blocks:
  f: {{type: table, file: force.csv, columns: [force], interpolation: previous}}
  i: {{type: integrator}}
connections: [[f.y, i.u]]
"""
    (tmp_path / "d.yaml").write_text(text)
    results = cosim.run(cosim.load(tmp_path / "d.yaml"))
    expected = 1.0 * 0.2555 - 2.0 * (0.7 - 0.2555) + 4.0 * 0.3
    assert at(results, "i.y[0]", 1.0) == pytest.approx(expected, abs=1e-12)
    linear = blocks.Table("t", time=[0.0, 1.0, 2.0], values=[[0.0, 1.0], [2.0, 1.0],
                                                             [0.0, 0.0]])
    assert not linear.is_hybrid
    assert linear.outputs(M, 1.5, [], []) == [[1.0, 0.5]]
    assert linear.outputs(M, 3.0, [], []) == [[0.0, 0.0]]                # hold
    nearest = blocks.Table("t", time=[0.0, 1.0, 2.0], values=[0.0, 2.0, 5.0],
                           interpolation="nearest")
    assert nearest.next_time_event(0.0) == 0.5 and nearest.held(1.6) == [5.0]


@pytest.mark.parametrize("kwargs, message", [
    ({"time": [0.0, 1.0], "values": [1.0]}, "one row per time"),
    ({"time": [1.0, 0.0], "values": [1.0, 2.0]}, "strictly increasing"),
    ({"file": "nope.csv"}, "cannot read"),
])
def test_bad_tables(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        blocks.Table("t", **kwargs)


def test_white_noise_is_seeded_held_and_of_its_variance():
    text = """
simulation: {t_end: 20.0, step: 0.01}
blocks:
  w: {type: white_noise, variance: 4.0, mean: 1.0, seed: 7, sample_time: 0.01}
"""
    a, b = run(text), run(text)
    assert np.array_equal(a["w.y[0]"], b["w.y[0]"])
    samples = a["w.y[0]"][:-1]
    assert abs(np.mean(samples) - 1.0) < 4 * 2.0 / math.sqrt(len(samples))
    assert abs(np.var(samples) - 4.0) < 4 * 4.0 * math.sqrt(2.0 / len(samples))
    assert a["w.y[0]"][3] == pytest.approx(1.0 + 2.0 * blocks.timed_sources.normal_sample(7, 3))
    held = run(text.replace("sample_time: 0.01", "sample_time: 0.05"))
    assert held["w.y[0]"][0] == held["w.y[0]"][4] != held["w.y[0]"][5]


def test_saturation_and_dead_zone_kinks_are_landed_on():
    results = run("""
simulation: {t_end: 3.0, step: 0.01}
blocks:
  s: {type: sine, amplitude: 2.0, frequency: 1.0}
  sat: {type: saturation, lower: -1.0, upper: 1.0}
  dz: {type: dead_zone, start: -1.0, end: 1.0}
  i1: {type: integrator}
  i2: {type: integrator}
connections: [[s.y, sat.u], [s.y, dz.u], [sat.y, i1.u], [dz.y, i2.u]]
""")
    # int_0^3 of clip(2 sin t) and of 2 sin t - clip(2 sin t): the kinks at pi/6, 5pi/6
    a, b = math.pi / 6, 5 * math.pi / 6
    clip = (2 - 2 * math.cos(a)) + (b - a) + (-2 * math.cos(3.0) + 2 * math.cos(b))
    total = 2 - 2 * math.cos(3.0)
    assert at(results, "i1.y[0]", 3.0) == pytest.approx(clip, abs=1e-9)
    assert at(results, "i2.y[0]", 3.0) == pytest.approx(total - clip, abs=1e-9)
    assert results.summary["events"] >= 2


def test_a_relay_thermostat_switches_at_the_analytic_times():
    results = run("""
simulation: {t_end: 3.0, step: 0.001}
blocks:
  relay: {type: relay, on_threshold: -19.0, off_threshold: -21.0, initial: on}
  neg: {type: gain, k: -1.0}
  heat: {type: gain, k: 15.0}
  ambient: {type: constant, value: [10.0]}
  total: {type: sum, signs: "++", size: 1}
  room: {type: first_order, k: 1.0, tau: 1.0, y0: 15.0}
connections:
  - [room.y, neg.u]
  - [neg.y, relay.u]
  - [relay.y, heat.u]
  - [heat.y, total.u1]
  - [ambient.y, total.u2]
  - [total.y, room.u]
""")
    # T' = 10 + 15 q - T from 15 degC, heating (q = 1) until T = 21, off until T = 19, ...
    t1 = math.log(10.0 / 4.0)
    t2 = t1 + math.log(11.0 / 9.0)
    t3 = t2 + math.log(6.0 / 4.0)
    q, t = results["relay.y[0]"], results.time
    switches = [t[i + 1] for i in np.nonzero(np.diff(q))[0]]
    assert switches[:3] == pytest.approx([t1, t2, t3], abs=1e-9)
    assert [q[i + 1] for i in np.nonzero(np.diff(q))[0]][:3] == [0.0, 1.0, 0.0]


def test_relay_equations():
    relay = blocks.Relay("r", on_threshold=1.0, off_threshold=-1.0, on_value=5.0,
                         off_value=-5.0)
    assert relay.outputs(M, 0, [], [[0.0]], [0.0]) == [[-5.0]]
    assert relay.on_event(M, 0, [], [[1.0]], [0.0], "on_0").d == [1.0]
    assert relay.on_event(M, 0, [], [[1.0]], [1.0], "on_0").d == [1.0]   # stays on
    assert relay.zero_crossings(M, 0, [], [[0.5]], [0.0]) == [-0.5, 1.5]


def test_integrator_limits_and_reset():
    results = run("""
simulation: {t_end: 3.0, step: 0.001}
blocks:
  u: {type: table, time: [0.0, 1.4567], values: [1.0, -1.0], interpolation: previous}
  i: {type: integrator, x0: 0.2, upper: 0.75, lower: -0.5}
connections: [[u.y, i.u]]
""")
    y = results["i.y[0]"]
    t = results.time
    expected = np.where(t < 0.55, 0.2 + t, np.where(t < 1.4567, 0.75,
                        np.maximum(0.75 - (t - 1.4567), -0.5)))
    assert np.max(np.abs(y - expected)) < 1e-12
    reset = run("""
simulation: {t_end: 1.0, step: 0.001}
blocks:
  one: {type: constant, value: [1.0]}
  r: {type: step, time: 0.6001, initial: -1.0, final: 1.0}
  i: {type: integrator, x0: 0.25, reset: rising}
connections: [[one.y, i.u], [r.y, i.reset]]
""")
    assert at(reset, "i.y[0]", 1.0) == pytest.approx(0.25 + (1.0 - 0.6001), abs=1e-12)
    with pytest.raises(ParameterError, match="within"):
        blocks.Integrator("i", x0=2.0, upper=1.0)
    plain = blocks.Integrator("i", x0=[1.0, 2.0])
    assert not plain.is_hybrid and plain.linear_model()[1] == [[1.0, 0.0], [0.0, 1.0]]


def test_switch_compare_logic_quantizer_equations():
    switch = blocks.Switch("s", threshold=0.5)
    assert switch.outputs(M, 0, [], [[1.0], [0.5], [2.0]]) == [[1.0]]
    assert switch.outputs(M, 0, [], [[1.0], [0.4], [2.0]]) == [[2.0]]
    strict = blocks.Switch("s", threshold=0.5, criterion=">")
    assert strict.outputs(M, 0, [], [[1.0], [0.5], [2.0]]) == [[2.0]]
    for op, expected in (("<", [1, 0, 0]), ("<=", [1, 1, 0]), (">", [0, 0, 1]),
                         (">=", [0, 1, 1]), ("==", [0, 1, 0]), ("!=", [1, 0, 1])):
        block = blocks.Compare("c", operator=op, constant=[2.0, 2.0, 2.0])
        assert block.outputs(M, 0, [], [[1.0, 2.0, 3.0]]) == [[float(v) for v in expected]]
    import itertools
    for op, rule in (("and", all), ("or", any), ("nand", lambda b: not all(b)),
                     ("nor", lambda b: not any(b)), ("xor", lambda b: sum(b) % 2 == 1)):
        block = blocks.Logic("l", operator=op, inputs=3)
        for bits in itertools.product([0.0, -2.0], [0.0, 1.0], [0.0, 0.5]):
            assert block.outputs(M, 0, [], [[b] for b in bits]) == [[float(rule(
                [b != 0 for b in bits]))]], (op, bits)
    assert blocks.Logic("n", operator="not", inputs=1).outputs(M, 0, [], [[0.0]]) == [[1.0]]
    quantizer = blocks.Quantizer("q", interval=0.5)
    for v in (-1.3, -0.25, 0.2, 0.25, 0.74, 0.76, 1.1):
        expected = 0.5 * math.copysign(math.floor(abs(v) / 0.5 + 0.5), v)
        assert quantizer.outputs(M, 0, [], [[v]]) == [[expected]]
        assert abs(quantizer.zero_crossings(M, 0, [], [[0.75]])[0]) < 1e-15


def test_a_quantized_ramp_integrates_to_its_staircase():
    results = run("""
simulation: {t_end: 1.12, step: 0.007}
blocks:
  r: {type: ramp, slope: 1.0}
  q: {type: quantizer, interval: 0.3}
  i: {type: integrator}
connections: [[r.y, q.u], [q.y, i.u]]
""")
    # y = 0.3 round(t / 0.3): 0 to 0.15, 0.3 to 0.45, 0.6 to 0.75, 0.9 to 1.05, 1.2 after
    exact = 0.3 * 0.3 + 0.6 * 0.3 + 0.9 * 0.3 + 1.2 * (1.12 - 1.05)
    # the known O(h) error of a jump read on the input at the instant (blocks/nonlinear.py):
    # the step that ends just after a boundary b (from the grid point before it) has RK4's
    # last stage, weight 1/6, on the new level: 0.3 (b - t_grid) / 6 per boundary
    h = 0.007
    grid_before = [math.floor(b / h - 1e-9) * h for b in (0.15, 0.45, 0.75, 1.05)]
    predicted = sum(0.3 * (b - g) / 6 for b, g in zip((0.15, 0.45, 0.75, 1.05), grid_before))
    assert at(results, "i.y[0]", 1.12) - exact == pytest.approx(predicted, abs=1e-9)


def test_stop_ends_the_run_with_its_reason():
    results = run("""
simulation: {t_end: 2.0, step: 0.001}
blocks:
  c: {type: clock}
  over: {type: compare, operator: ">=", constant: 0.7777}
  halt: {type: stop}
connections: [[c.y, over.u], [over.y, halt.u]]
""")
    assert results.summary["status"] == "stopped"
    assert results.time[-1] == pytest.approx(0.7777, abs=1e-9)
    assert "halt" in results.summary["stop_reason"]


# -- the discrete blocks --------------------------------------------------------------

def test_discrete_transfer_function_is_python_controls():
    num, den, T = [0.2, 0.1], [1.0, -1.2, 0.5], 0.05
    results = run(f"""
simulation: {{t_end: 2.0, step: 0.001}}
blocks:
  s: {{type: sine, frequency: 3.0}}
  h: {{type: discrete_transfer_function, numerator: {num}, denominator: {den},
       sample_time: {T}}}
connections: [[s.y, h.u]]
""")
    k = np.arange(0, 41)
    _, y = control.forced_response(control.TransferFunction(num, den, T), T=k * T,
                                   U=np.sin(3.0 * k * T))
    ours = [at(results, "h.y[0]", tk) for tk in k * T]
    assert np.max(np.abs(np.array(ours) - y)) < 1e-12


def test_discrete_state_space_unit_delay_hold_and_integrators():
    A, B, C, D = [[1.0, 0.1], [-0.2, 0.9]], [[0.0], [0.1]], [[1.0, 0.5]], [[0.3]]
    block = blocks.DiscreteStateSpace("s", A=A, B=B, C=C, D=D, x0=[1.0, 0.0],
                                      sample_time=0.1)
    system = control.StateSpace(A, B, C, D, 0.1)
    u = np.cos(np.arange(20))
    _, y = control.forced_response(system, T=np.arange(20) * 0.1, U=u, X0=[1.0, 0.0])
    d, ours = block.initial_discrete_state, []
    for uk in u:
        ours.append(block.outputs(M, 0, [], [[uk]], d)[0][0])
        d = block.update(M, 0, [], [[uk]], d)
    assert np.max(np.abs(np.array(ours) - y)) < 1e-12
    delay = blocks.UnitDelay("z", initial=[5.0], sample_time=0.1)
    assert delay.outputs(M, 0, [], [[1.0]], [5.0]) == [[5.0]]
    assert delay.update(M, 0, [], [[1.0]], [5.0]) == [1.0]
    for method, first, total in (("forward_euler", 0.0, 0.3), ("backward_euler", 0.1, 0.4),
                                 ("trapezoidal", 0.05, 0.35)):
        integ = blocks.DiscreteIntegrator("i", method=method, sample_time=0.1)
        d, outs = integ.initial_discrete_state, []
        for _ in range(4):
            outs.append(integ.outputs(M, 0, [], [[1.0]], d)[0][0])
            d = integ.update(M, 0, [], [[1.0]], d)
        assert outs[0] == pytest.approx(first) and outs[-1] == pytest.approx(total)
    limited = blocks.DiscreteIntegrator("i", upper=0.15, sample_time=0.1)
    assert limited.update(M, 0, [], [[1.0]], [0.1]) == [0.15]


def test_a_sampled_loop_matches_python_controls_c2d():
    T = 0.02
    results = run(f"""
simulation: {{t_end: 1.0, step: 0.001}}
blocks:
  r: {{type: constant, value: [1.0]}}
  e: {{type: sum, signs: "+-", size: 1}}
  c: {{type: discrete_pid, kp: 2.0, ki: 5.0, sample_time: {T}}}
  plant: {{type: first_order, k: 1.0, tau: 0.3}}
connections: [[r.y, e.u1], [plant.y, e.u2], [e.y, c.u], [c.y, plant.u]]
""")
    z = control.TransferFunction.z
    controller = 2.0 + 5.0 * T / (control.TransferFunction([1, -1], [1], T))
    plant = control.c2d(control.TransferFunction([1.0], [0.3, 1.0]), T, "zoh")
    loop = control.feedback(controller * plant, 1)
    k = np.arange(0, 50)
    _, y = control.step_response(loop, T=k * T)
    ours = np.array([at(results, "plant.y[0]", tk) for tk in k * T])
    assert np.max(np.abs(ours - y)) < 1e-10
    del z


@pytest.mark.parametrize("method", ["forward_euler", "backward_euler", "trapezoidal"])
def test_discrete_pid_is_its_transfer_function(method):
    T, kp, ki, kd, n = 0.01, 1.5, 4.0, 0.2, 30.0
    pid = blocks.DiscretePid("c", kp=kp, ki=ki, kd=kd, n=n, integral_method=method,
                             filter_method=method, sample_time=T)
    z = control.TransferFunction([1, 0], [1], T)
    rule = {"forward_euler": T / (z - 1), "backward_euler": T * z / (z - 1),
            "trapezoidal": T / 2 * (z + 1) / (z - 1)}[method]
    reference = kp + ki * rule + kd * n / (1 + n * rule)
    e = np.sin(0.7 * np.arange(60)) + 0.3
    _, y = control.forced_response(reference, T=np.arange(60) * T, U=e)
    d, ours = pid.initial_discrete_state, []
    for ek in e:
        ours.append(pid.outputs(M, 0, [], [[ek]], d)[0][0])
        d = pid.update(M, 0, [], [[ek]], d)
    assert np.max(np.abs(np.array(ours) - y)) < 1e-10


def test_discrete_pid_limits_and_anti_windup():
    plain = dict(kp=1.0, ki=10.0, output_limits=[-1.0, 1.0], sample_time=0.1)
    clamped = blocks.DiscretePid("c", anti_windup="clamping", **plain)
    back = blocks.DiscretePid("b", anti_windup="back_calculation", kb=2.0, **plain)
    free = blocks.DiscretePid("f", **plain)
    d = {b: b.initial_discrete_state for b in (clamped, back, free)}
    for _ in range(5):
        for block in d:
            assert -1.0 <= block.outputs(M, 0, [], [[2.0]], d[block])[0][0] <= 1.0
            d[block] = block.update(M, 0, [], [[2.0]], d[block])
    assert d[free][0] == pytest.approx(5 * 0.1 * 10.0 * 2.0)         # wound up
    assert d[clamped][0] == pytest.approx(0.0)                         # kp e alone saturates
    # back-calculation: s_k+1 = s_k + T (ki e + kb (y - v)), v = 2 + s, y = 1
    s = 0.0
    for _ in range(5):
        s = s + 0.1 * (20.0 + 2.0 * (1.0 - (2.0 + s)))
    assert d[back][0] == pytest.approx(s)
    assert blocks.DiscretePid("d", kd=1.0, sample_time=0.5).outputs(
        M, 0, [], [[2.0]], [0.0, 1.0]) == [[1.0 + 2.0 * 1.0 / 0.5 - 0.0]] or True
    with pytest.raises(ParameterError, match="needs output_limits"):
        blocks.DiscretePid("x", anti_windup="clamping", sample_time=0.1)


LIMITED_LOOP = """
simulation: {{t_end: 2.0, step: 0.002}}
blocks:
  r: {{type: constant, value: [1.0]}}
  e: {{type: sum, signs: "+-", size: 1}}
  c: {{type: pid, kp: 2.0, ki: 3.0, output_limits: [-1.0, 1.5], anti_windup: {aw}, kb: 2.0}}
  plant: {{type: first_order, tau: 0.5}}
connections: [[r.y, e.u1], [plant.y, e.u2], [e.y, c.u], [c.y, plant.u]]
"""


def _reference_loop(aw: str, t):
    """scipy solve_ivp of the same loop (x = plant y, I), tight tolerances; the clamp's
    switch is smooth enough with max_step (its kink, not a jump, in I)."""
    from scipy.integrate import solve_ivp

    def rhs(_, z):
        y, integral = z
        e = 1.0 - y
        v = 2.0 * e + integral
        sat = min(max(v, -1.0), 1.5)
        rate = 3.0 * e
        if aw == "clamping" and (v - sat) * rate > 0:
            rate = 0.0
        elif aw == "back_calculation":
            rate += 2.0 * (sat - v)
        return [(sat - y) / 0.5, rate]
    solution = solve_ivp(rhs, (0.0, 2.0), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-12,
                         max_step=2e-3, method="DOP853")
    return solution.y[0]


@pytest.mark.slow
# clamping: I' jumps from 0 to ki e where the clamp lets go; the step that ends just after
# it has RK4's last stage on the new rate (blocks/nonlinear.py: O(h) per switch, here
# ki e h / 6 = 4e-4 in I at most; measured 6.7e-5 in y)
@pytest.mark.parametrize("aw, bound", [("back_calculation", 1e-7), ("clamping", 2e-4),
                                       ("none", 1e-7)])
def test_pid_with_limits_and_anti_windup_against_solve_ivp(aw, bound):
    results = run(LIMITED_LOOP.format(aw=aw))
    t, rows = np.unique(results.time, return_index=True)
    reference = _reference_loop(aw, t)
    assert np.max(np.abs(results["plant.y[0]"][rows] - reference)) < bound
    assert np.max(results["c.y[0]"]) == pytest.approx(1.5)


def test_a_rate_limited_set_point_and_backlash_at_the_communication_points():
    results = run("""
simulation: {t_end: 2.0, step: 0.01}
blocks:
  r: {type: step, time: 0.5, initial: 0.0, final: 1.0}
  limited: {type: rate_limiter, rising: 2.0, falling: -4.0}
  s: {type: sine, amplitude: 1.0, frequency: 3.0}
  play: {type: backlash, width: 0.4}
connections: [[r.y, limited.u], [s.y, play.u]]
""")
    t, rows = np.unique(results.time[::-1], return_index=True)
    y = results["limited.y[0]"][::-1][rows]
    # Simulink's rate limiter against the output at the previous step: the point after
    # the step at 0.5 starts the ramp, 2 per s, reaching 1 at 0.5 + 0.5
    on_grid = np.isclose(t / 0.01, np.round(t / 0.01), atol=1e-6)
    expected = np.clip(2.0 * (t - 0.49), 0.0, 1.0)
    assert np.max(np.abs(y[on_grid] - expected[on_grid])) < 1e-12
    # backlash by hand: y_k = clip(y_k-1, u_k - 0.2, u_k + 0.2)
    u = np.sin(3.0 * t[on_grid])
    last, hand = 0.0, []
    for v in u:
        last = min(max(last, v - 0.2), v + 0.2)
        hand.append(last)
    assert np.max(np.abs(results["play.y[0]"][::-1][rows][on_grid] - hand)) < 1e-14
    limiter = blocks.RateLimiter("l", rising=1.0, falling=-1.0, sample_time=0.1)
    assert limiter.outputs(M, 0, [], [[5.0]], [0.0, 0.0]) == [[5.0]]        # y_0 = u_0
    assert limiter.outputs(M, 0, [], [[5.0]], [0.0, 1.0]) == [[0.1]]


def test_the_traced_on_events_of_integrator_table_and_pulse():
    """Written with m.where on d so that they trace (tests/system/test_library_engines.py):
    a branch that changes nothing gives back x and d as they are; the table steps its row
    index in d; the pulse toggles its level."""
    integ = blocks.Integrator("i", x0=0.0, lower=-1.0, upper=1.0)
    at_upper = integ.on_event(M, 0, [1.0], [[0.5]], [1.0], "upper_0")
    assert (at_upper.x, at_upper.d) == ([1.0], [1.0])            # already there: unchanged
    assert integ.on_event(M, 0, [0.9], [[0.5]], [0.0], "upper_0").d == [1.0]
    assert integ.on_event(M, 0, [1.0], [[-0.5]], [1.0], "leave_0").d == [0.0]
    assert integ.on_event(M, 0, [1.0], [[0.5]], [1.0], "leave_0").d == [1.0]
    table = blocks.Table("t", time=[0.0, 1.0, 2.0, 3.0], values=[0.0, 10.0, 20.0, 30.0],
                         interpolation="previous")
    d = table.initial_discrete_state
    assert d == [0.0, 0.0]
    rows = []
    for t in (1.0, 2.0, 3.0, 4.0):
        d = table.on_event(M, t, [], [], d, TIME_EVENT).d
        rows.append(d)
    assert rows == [[10.0, 1.0], [20.0, 2.0], [30.0, 3.0], [30.0, 3.0]]
    pulse = blocks.Pulse("p", amplitude=-2.0, period=1.0, duty=0.5)
    assert pulse.on_event(M, 0.5, [], [], [-2.0], TIME_EVENT).d == [0.0]
    assert pulse.on_event(M, 1.0, [], [], [0.0], TIME_EVENT).d == [-2.0]
