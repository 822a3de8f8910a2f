"""The loop transfer at a signal and its margins: ``cosim analyze --loop-at SIGNAL``.

Sign convention (Simulink Control Design's ``getLoopTransfer`` with sign -1, and what
python-control's ``margin`` expects): the loop is opened at the signal, a signal w injected
downstream of the opening, the signal measured upstream of it: y = T w. As wired the loop
closes with w = y (positive feedback through the diagram's own signs), so the loop
transfer for negative feedback is

    L(s) = -T(s),    closed loop  (1 + L)^-1,

and a loop with a sum ``+-`` in it gives L = C G, as written in textbooks. A vector signal
is opened one element at a time, the others closed (loop-at-a-time margins).

Margins of each L (``control.stability_margins``): gain margin and phase crossover, phase
margin and gain crossover, delay margin = PM / w_gc (s; the smallest over the gain
crossovers with positive PM), sensitivity peak Ms = max |1/(1 + L)| = 1 / (the Nyquist
curve's distance to -1).
"""
from __future__ import annotations

from typing import Sequence

import control
import numpy as np

from cosim.analysis.delays import (ExactLoop, cut_delays, delay_blocks, exact_margins,
                                   frequency_grid)
from cosim.analysis.interconnect import LinearModel
from cosim.analysis.linearize import OperatingPoint
from cosim.analysis.model import linear_model
from cosim.core.diagram import Diagram


def _value(x) -> float | None:
    x = float(x)
    return x if np.isfinite(x) else None


def margins(L: control.StateSpace | control.TransferFunction) -> dict:
    """Gain, phase and delay margins, crossovers and Ms of the loop transfer L (SISO)."""
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(L)
    _, pms, _, _, wgcs, _ = control.stability_margins(L, returnall=True)
    delays = [np.radians(p) / w for p, w in zip(np.atleast_1d(pms), np.atleast_1d(wgcs))
              if w > 0 and p > 0]
    return {
        "gain_margin": _value(gm),
        "gain_margin_db": _value(20 * np.log10(gm)) if gm and np.isfinite(gm) else None,
        "phase_crossover_rad_s": _value(wpc),
        "phase_margin_deg": _value(pm),
        "gain_crossover_rad_s": _value(wgc),
        "gain_crossovers_rad_s": [float(w) for w in np.atleast_1d(wgcs)],
        "delay_margin_s": float(min(delays)) if delays else None,
        "stability_margin": _value(sm),
        "sensitivity_peak_ms": _value(1.0 / sm) if sm and np.isfinite(sm) else None,
        "sensitivity_peak_rad_s": _value(wms),
    }


def loop_transfers(diagram: Diagram, signal: str, point: OperatingPoint | None = None,
                   open_at: Sequence[str] = ()) -> list[tuple[str, LinearModel]]:
    """(element, model of L) for each element of ``signal`` (L = -T, see module doc)."""
    whole = linear_model(diagram, [signal], [signal], [signal, *open_at], point)
    result = []
    for name in whole.outputs:
        model = linear_model(diagram, [name], [name], [name, *open_at], point)
        model.system = -model.system
        result.append((name, model))
    return result


def exact_loop(cut):
    """L(j omega) = -T(j omega) of a loop's DelayCut, exact (a function of omega)."""
    return lambda omega: -cut.response(omega)[:, 0, 0]


def closed_loop(diagram: Diagram, signal: str, point: OperatingPoint | None = None
                ) -> control.StateSpace:
    """The closed loop as wired (the diagram's poles), observed at ``signal``."""
    return linear_model(diagram, [], [signal], [], point).system


def loop_report(diagram: Diagram, signal: str, point: OperatingPoint | None = None,
                open_at: Sequence[str] = ()) -> tuple[dict, list]:
    """The report of the loop at ``signal``: per element, L's poles and zeros, margins, and
    the closed loop's stability; and the (element, L) pairs for the plots (with transport
    delays: margins of the exact e^(-tau s), L an ``ExactLoop`` for the plots)."""
    loops = loop_transfers(diagram, signal, point, open_at)
    closed = closed_loop(diagram, signal, point)
    poles = control.poles(closed)
    discrete = closed.isdtime(strict=True)
    stable = bool(np.all(np.abs(poles) < 1.0)) if discrete else bool(np.all(np.real(poles) < 0))
    elements, curves = [], []
    delays = delay_blocks(diagram)
    for name, model in loops:
        L = model.system
        element = {"signal": name, "states": L.nstates,
                   "poles": _pairs(control.poles(L)), "zeros": _pairs(control.zeros(L)),
                   **margins(L)}
        if delays:                   # margins of e^(-tau s) itself; the Pade model's apart
            cut = cut_delays(diagram, [name], [name], [name, *open_at], point)
            element = {**element, "margins_pade": margins(L),
                       **exact_margins(exact_loop(cut), frequency_grid(cut))}
            curves.append((name, ExactLoop(L, exact_loop(cut), cut.taus)))
        else:
            curves.append((name, L))
        elements.append(element)
    report = {
        "loop_at": signal, "sign_convention": "L = -T (T: opened signal's response to an "
        "injection there); closed loop 1/(1+L); elements opened one at a time",
        "sample_time_s": loops[0][1].sample_time if loops else None,
        "closed_loop_poles": _pairs(poles), "closed_loop_stable": stable,
        "elements": elements, "notes": loops[0][1].notes if loops else [],
        "how": loops[0][1].how if loops else {},
    }
    if delays:
        report["notes"] = report["notes"] + [
            f"transport delay(s) {', '.join(delays)}: the margins, crossovers and Ms are of "
            f"the exact e^(-tau s) (cosim.analysis.delays); poles, zeros and the step "
            f"response are of the Pade model ('how'), whose margins are 'margins_pade'"]
    return report, curves


def _pairs(values) -> list[list[float]]:
    return [[float(np.real(v)), float(np.imag(v))] for v in np.atleast_1d(values)]
