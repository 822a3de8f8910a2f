"""Every hybrid library block type runs on the interpreted, the generated and the compiled
engine with the same results: a small diagram of each, same rows (times and every signal
to 1e-10), same events, same status (white_noise too: its counter-based draws trace; its
own bit-for-bit test is tests/unit/blocks/test_white_noise.py)."""
from __future__ import annotations

import numpy as np
import pytest

import cosim

SIM = "simulation: {t_end: 2.0, step: 0.01, error_estimate: none}\n"

#: a wave through a block and into an integrator (so that the block's switches matter)
WAVE = ("  wave: {type: sine, amplitude: 1.5, frequency: 3.7, bias: 0.1}\n"
        "  i: {type: integrator}\n")


def through(block: str, ports=("u",), out="y") -> str:
    """A diagram: the wave into each of the block's ``ports``, its output integrated."""
    wires = "".join(f"  - [wave.y, b.{p}]\n" for p in ports)
    return (SIM + "blocks:\n" + WAVE + f"  b: {block}\n" + "connections:\n" + wires
            + f"  - [b.{out}, i.u]\n")


def source(block: str, integrator: str = "{type: integrator}") -> str:
    """A diagram: the source block integrated."""
    return SIM + f"blocks:\n  b: {block}\n  i: {integrator}\nconnections: [[b.y, i.u]]\n"


DIAGRAMS = {
    "step": source("{type: step, time: 0.2503, initial: 0.5, final: 2.0}"),
    "pulse": source("{type: pulse, amplitude: 3.0, period: 0.3, duty: 0.37, delay: 0.05}"),
    "table previous": source("{type: table, time: [0.0, 0.33, 1.0, 1.5], values: [1.0, -2.0, "
                             "0.5, 4.0], interpolation: previous}"),
    "table nearest": source("{type: table, time: [-0.5, 0.3, 0.77, 1.2, 1.9], values: [[1.0, "
                            "2.0], [-2.0, 0.0], [0.5, 1.0], [4.0, 3.0], [0.0, -1.0]], "
                            "interpolation: nearest}", "{type: integrator, x0: [0.0, 0.0]}"),
    "saturation": through("{type: saturation, lower: -0.8, upper: 1.0}"),
    "dead_zone": through("{type: dead_zone, start: -0.5, end: 0.5}"),
    "relay": through("{type: relay, on_threshold: 0.5, off_threshold: -0.5, on_value: 1.0, "
                     "off_value: -1.0}"),
    "lookup_table previous": through("{type: lookup_table, breakpoints: [-1.0, 0.0, 0.5, "
                                     "1.2], values: [1.0, 0.0, 2.0, -1.0], interpolation: "
                                     "previous}"),
    "lookup_table nearest": through("{type: lookup_table, breakpoints: [-1.0, 0.0, 0.5, "
                                    "1.2], values: [1.0, 0.0, 2.0, -1.0], interpolation: "
                                    "nearest}"),
    "lookup_table_2d nearest": through("{type: lookup_table_2d, row_breakpoints: [-1.0, 0.5, "
                                       "1.0], column_breakpoints: [0.0, 1.0], table: [[1.0, "
                                       "2.0], [0.0, -1.0], [3.0, 0.5]], interpolation: "
                                       "nearest}", ports=("u1", "u2")),
    "quantizer": through("{type: quantizer, interval: 0.5}"),
    "switch": through("{type: switch, criterion: '>=', threshold: 0.2}",
                      ports=("u1", "control", "u2")),
    "compare": through("{type: compare, operator: '>=', constant: 0.5}"),
    "logic": through("{type: logic, operator: xor, inputs: 2}", ports=("u1", "u2")),
    "rate_limiter": through("{type: rate_limiter, rising: 1.0, falling: -2.0}"),
    "backlash": through("{type: backlash, width: 0.2, initial: 0.0}"),
    "integrator limits": through("{type: integrator, x0: 0.0, lower: -0.3, upper: 0.4}"),
    "integrator reset": through("{type: integrator, x0: 0.2, reset: either}",
                                ports=("u", "reset")),
    "integrator limits reset x0": through("{type: integrator, x0: 0.0, lower: -0.3, upper: "
                                          "0.4, reset: rising, external_x0: true}",
                                          ports=("u", "reset", "x0")),
    "pid limits": through("{type: pid, kp: 2.0, ki: 3.0, kd: 0.1, n: 100.0, output_limits: "
                          "[-1.0, 1.0]}"),
    "pid clamping": through("{type: pid, kp: 2.0, ki: 3.0, kd: 0.1, n: 100.0, output_limits: "
                            "[-1.0, 1.0], anti_windup: clamping}"),
    "pid back_calculation": through("{type: pid, kp: 2.0, ki: 3.0, output_limits: [-1.0, "
                                    "1.0], anti_windup: back_calculation, kb: 2.0}"),
    "discrete_integrator": through("{type: discrete_integrator, method: trapezoidal, "
                                   "sample_time: 0.1}"),
    "discrete_pid": through("{type: discrete_pid, kp: 1.0, ki: 2.0, kd: 0.1, n: 20.0, "
                            "sample_time: 0.05}"),
    "discrete_state_space": through("{type: discrete_state_space, A: [[1.0, 0.1], [0.0, "
                                    "0.9]], B: [[0.0], [0.1]], C: [[1.0, 0.0]], "
                                    "sample_time: 0.1}"),
    "discrete_transfer_function": through("{type: discrete_transfer_function, numerator: "
                                          "[0.5], denominator: [1.0, -0.5], sample_time: "
                                          "0.1}"),
    "unit_delay": through("{type: unit_delay, sample_time: 0.1, initial: 0.3}"),
    # its samples are quiet time events (no event recorded); the wave's u(0) = 0.1 is not
    # `initial`, so the first sample, at t_start, matters on every engine
    "transport_delay": through("{type: transport_delay, delay: 0.25, initial: -0.4}"),
    "transport_delay_start_step": source("{type: step, time: 0.0, initial: 0.0, final: 1.0}")
    .replace("  i: {type: integrator}", "  d: {type: transport_delay, delay: 0.25}\n"
             "  i: {type: integrator}").replace("[[b.y, i.u]]", "[[b.y, d.u], [d.y, i.u]]"),
    "zero_order_hold": through("{type: zero_order_hold, sample_time: 0.07}"),
    "stop": (SIM + "blocks:\n" + WAVE + "  c: {type: compare, operator: '>=', constant: 0.3}\n"
             "  b: {type: stop}\n"
             "connections: [[wave.y, i.u], [i.y, c.u], [c.y, b.u]]\n"),
}


def run(text: str, engine: str | None):
    overrides = {} if engine is None else {"simulation.engine": engine}
    return cosim.run(cosim.diagram_from_text(text, overrides=overrides))


def assert_agree(a, b, tolerance: float = 1e-10) -> None:
    assert a.summary["status"] == b.summary["status"]
    assert a.time.shape == b.time.shape
    np.testing.assert_allclose(a.time, b.time, rtol=0, atol=tolerance)
    assert set(a.signals) == set(b.signals)
    for name in a.signals:
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=tolerance, err_msg=name)
    assert [e[1:] for e in a.events] == [e[1:] for e in b.events]
    np.testing.assert_allclose([e[0] for e in a.events], [e[0] for e in b.events],
                               rtol=0, atol=tolerance)


@pytest.mark.parametrize("name", sorted(DIAGRAMS))
def test_the_interpreted_and_generated_engines_agree(name):
    interpreted = run(DIAGRAMS[name], "interpreted")
    generated = run(DIAGRAMS[name], "generated")
    assert interpreted.summary["engine"] == "interpreted"
    assert generated.summary["engine"] == "generated"
    assert_agree(interpreted, generated)
    if not name.startswith(("discrete", "unit", "zero", "rate", "backlash", "transport")):
        assert len(interpreted.events) > 0                  # its events were exercised
    assert run(DIAGRAMS[name], None).summary["engine"] == "generated"   # the default


@pytest.mark.slow                       # a library compiled per diagram (2-5 s under load)
@pytest.mark.needs_cc
@pytest.mark.parametrize("name", sorted(DIAGRAMS))
def test_the_compiled_engine_agrees_with_the_interpreted_one(name):
    interpreted = run(DIAGRAMS[name], "interpreted")
    compiled = run(DIAGRAMS[name], "compiled")
    assert compiled.summary["engine"] == "compiled"
    assert_agree(interpreted, compiled)
    assert compiled.summary.get("stop_reason") == interpreted.summary.get("stop_reason")


def test_the_stop_diagram_stops():
    results = run(DIAGRAMS["stop"], "generated")
    assert results.summary["status"] == "stopped" and results.time[-1] < 2.0


def test_white_noise_runs_on_the_generated_engine_by_default():
    text = source("{type: white_noise, variance: 0.01, seed: 1, sample_time: 0.01}")
    assert run(text, None).summary["engine"] == "generated"
    assert_agree(run(text, "interpreted"), run(text, "generated"), tolerance=0.0)


@pytest.mark.needs_cc
def test_white_noise_draws_the_same_numbers_on_the_compiled_engine():
    text = source("{type: white_noise, variance: 0.01, seed: 1, sample_time: 0.01}")
    assert_agree(run(text, "interpreted"), run(text, "compiled"), tolerance=0.0)
