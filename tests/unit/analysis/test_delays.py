"""Transport delays in linear analysis: the Pade model (python-control's pade on the same
loop built by hand), the exact frequency response and margins against the closed form of
L(j w) = (kp + ki / (j w)) / (j w + 1) e^(-j w tau), and the delay margin checked on the
closed loop (analytically, and by running the diagram just inside and just outside it)."""
from __future__ import annotations

from pathlib import Path

import control
import numpy as np
import pytest
from scipy.optimize import brentq

import cosim
from cosim.analysis.delays import ExactLoop
from cosim.analysis.loop import loop_report
from cosim.analysis.model import linear_model

EXAMPLE = Path(__file__).resolve().parents[3] / "examples" / "delay_pi_loop.yaml"
KP, KI, TAU = 0.6, 0.5, 0.5


def L_exact(w, tau=TAU):
    s = 1j * np.asarray(w, dtype=float)
    return (KP + KI / s) / (s + 1.0) * np.exp(-s * tau)


def closed_form_margins():
    wgc = brentq(lambda w: abs(L_exact(w)) - 1.0, 1e-3, 10.0, xtol=1e-15)
    pm = 180.0 + np.degrees(np.angle(L_exact(wgc)))
    # the phase (unwrapped): atan2 of the PI, the lag, the delay
    phase = lambda w: -np.arctan2(KI / w, KP) - np.arctan(w) - w * TAU    # noqa: E731
    wpc = brentq(lambda w: phase(w) + np.pi, 0.1, 10.0, xtol=1e-15)
    return {"gain_crossover_rad_s": wgc, "phase_margin_deg": pm,
            "phase_crossover_rad_s": wpc, "gain_margin": 1.0 / abs(L_exact(wpc)),
            "delay_margin_s": np.radians(pm) / wgc}


@pytest.fixture(scope="module")
def report():
    return loop_report(cosim.load(EXAMPLE), "pi.y")


def test_the_margins_are_the_exact_delays(report):
    (element,), expected = report[0]["elements"], closed_form_margins()
    for key, value in expected.items():
        assert element[key] == pytest.approx(value, rel=1e-9), key
    assert "exact e^(-tau s)" in report[0]["notes"][-1]


def test_the_plotted_response_is_exact(report):
    (_, loop), = report[1]
    assert isinstance(loop, ExactLoop)
    w = np.logspace(-2, 1.5, 50)
    # the pid block's derivative filter (n = 100, kd = 0) is exactly absent
    assert np.max(np.abs(loop.response(w) - L_exact(w)) / np.abs(L_exact(w))) < 1e-12


def test_the_state_space_model_holds_the_pade_approximant(report):
    diagram = cosim.load(EXAMPLE)
    model = linear_model(diagram, [], ["pi.y"])
    assert model.how["sensor"] == "Pade (3, 3) of exp(-0.5 s)"
    s = control.TransferFunction.s
    pade = control.tf(*control.pade(TAU, 3))
    L = (KP + KI / s) / (s + 1) * pade
    gm, pm, wpc, wgc = control.margin(L)
    (element,) = report[0]["elements"]
    assert element["margins_pade"]["phase_margin_deg"] == pytest.approx(pm, rel=1e-9)
    assert element["margins_pade"]["gain_margin"] == pytest.approx(gm, rel=1e-9)
    # the third-order Pade is close to the exact delay at the crossover, not equal
    assert abs(element["margins_pade"]["phase_margin_deg"] - element["phase_margin_deg"]) \
        < 1e-3


def test_the_delay_margin_puts_a_closed_loop_pole_on_the_axis(report):
    (element,) = report[0]["elements"]
    w, extra = element["gain_crossover_rad_s"], element["delay_margin_s"]
    assert abs(1.0 + L_exact(w, TAU + extra)) < 1e-9       # 1 + L = 0 at s = j w


@pytest.mark.slow
def test_the_diagram_decays_inside_the_delay_margin_and_grows_outside():
    (element,) = loop_report(cosim.load(EXAMPLE), "pi.y")[0]["elements"]
    extra = element["delay_margin_s"]
    swings = []
    for factor in (0.9, 1.1):
        delay = TAU + factor * extra
        diagram = cosim.load(EXAMPLE, {"simulation.step": 0.01, "simulation.t_end": 60.0,
                                       "simulation.error_estimate": "none",
                                       "sensor.history_step": 0.01, "sensor.delay": delay})
        run = cosim.run(diagram)
        e = run["plant.y[0]"] - 1.0
        swings.append((np.max(np.abs(e[(run.time > 20) & (run.time < 30)])),
                       np.max(np.abs(e[run.time > 50]))))
    (early_in, late_in), (early_out, late_out) = swings
    assert late_in < 0.7 * early_in            # inside the margin: the swing decays
    assert late_out > 1.3 * early_out          # outside: it grows
