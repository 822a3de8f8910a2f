"""Transport delays in linear analysis: the exact frequency response with e^(-tau s).

A state-space model holds a delay only as its Pade approximant (``cosim.analysis.jacobians``:
poles, zeros and step responses use it). Frequency responses need no approximation: the
diagram is linearised with every delay block cut out (an injection ``v`` at its output, a
measurement ``z`` of its input), a rational model

    [y; z] = [[G_yw, G_yv], [G_zw, G_zv]] [w; v],    v = Delta(s) z,
    Delta(s) = diag(e^(-tau_i s)),

and the loop through the delays is closed at each frequency (a linear fractional
transformation, exact):

    T(j w) = G_yw + G_yv Delta (I - G_zv Delta)^-1 G_zw.

``exact_margins`` finds the gain and phase crossovers of L(j w) = -T(j w) on a dense
logarithmic grid, each refined by brentq, so the phase of the delay is exact (it falls
without bound: there are phase crossovers at every frequency where the phase passes
-180 - k 360 deg; the gain margin is the smallest 1/|L| among them).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from cosim.analysis.linearize import OperatingPoint
from cosim.core.diagram import Diagram


@dataclass
class DelayCut:
    """The delays of a diagram cut out: the rational model G (a LinearModel) from the
    inputs and the delay outputs to the outputs and the delay inputs, and the delays."""

    model: object                     # LinearModel: inputs w + v, outputs y + z
    taus: list[float]                 # s, one per delay channel (element)
    n_w: int
    n_y: int

    def response(self, omega: Sequence[float]) -> np.ndarray:
        """T(j omega), shape (len(omega), n_y, n_w): exact, with e^(-j omega tau)."""
        omega = np.asarray(omega, dtype=float)
        system = self.model.system
        G = np.asarray(system(1j * omega))          # (outputs, inputs, len(omega))
        if G.ndim == 2:
            G = G[:, :, None]
        n_w, n_y, taus = self.n_w, self.n_y, np.asarray(self.taus)
        result = np.empty((len(omega), n_y, n_w), dtype=complex)
        for k, w in enumerate(omega):
            g = G[:, :, k]
            delta = np.diag(np.exp(-1j * w * taus))
            Gyw, Gyv = g[:n_y, :n_w], g[:n_y, n_w:]
            Gzw, Gzv = g[n_y:, :n_w], g[n_y:, n_w:]
            inner = np.linalg.solve(np.eye(len(taus)) - Gzv @ delta, Gzw)
            result[k] = Gyw + Gyv @ delta @ inner
        return result


class ExactLoop:
    """A loop transfer for the plots: its Pade model (``pade``, for the frequency grid) and
    its exact response ``response(omega) -> L(j omega)``."""

    def __init__(self, pade, response, taus: Sequence[float]):
        self.pade = pade
        self.response = response
        self.taus = list(taus)

    def top_frequency(self) -> float:
        """Where the plots stop (rad/s): 30 / tau, the delay's phase at -1700 deg (past
        it, a phase sampled on a plot's grid would alias)."""
        return 30.0 / min(self.taus)


def delay_blocks(diagram: Diagram) -> list[str]:
    """The names of the diagram's transport delays (blocks with ``transport_delay``)."""
    return [name for name, block in diagram.blocks.items()
            if callable(getattr(block, "transport_delay", None))]


def cut_delays(diagram: Diagram, inputs: Sequence[str], outputs: Sequence[str],
               open_at: Sequence[str] = (), point: OperatingPoint | None = None
               ) -> DelayCut | None:
    """The diagram's delays cut out (module docstring), or None if it has none."""
    from cosim.analysis.interconnect import block_inputs, operating_values
    from cosim.analysis.model import linear_model

    names = delay_blocks(diagram)
    if not names:
        return None
    wiring = diagram.check()
    point = point or OperatingPoint(t=diagram.settings.t_start)
    _, values = operating_values(wiring, point)
    v_at, z_at, taus = [], [], []
    for name in names:
        i = wiring.names.index(name)
        block = wiring.blocks[i]
        tau = block.transport_delay(block_inputs(wiring, point, values, i))
        source = wiring.sources[i][0]
        port = wiring.blocks[source.block].output_ports[source.port]
        elements = list(range(port.size))[source.elements]
        for e, k in enumerate(elements):
            v_at.append(f"{name}.y[{e}]")
            z_at.append(f"{wiring.names[source.block]}.{port.name}[{k}]")
            taus.append(tau)
    plain_in = _elements(diagram, wiring, inputs)
    plain_out = _elements(diagram, wiring, outputs)
    model = linear_model(diagram, plain_in + v_at, plain_out + z_at,
                         list(open_at) + v_at, point)
    return DelayCut(model, taus, len(plain_in), len(plain_out))


def _elements(diagram, wiring, signals: Sequence[str]) -> list[str]:
    """Each signal as its elements ``block.port[i]``."""
    from cosim.analysis.interconnect import Signals
    table = Signals.of(wiring)
    return [table.names[k] for text in signals
            for k in table.resolve(diagram, wiring, text, "signal")]


def frequency_grid(cut: DelayCut, points: int = 4000) -> np.ndarray:
    """A logarithmic grid (rad/s) over the model's poles and the delays' phase."""
    from control import poles
    magnitudes = [abs(p) for p in poles(cut.model.system) if abs(p) > 0]
    low = min(magnitudes + [1.0 / max(cut.taus)]) / 100.0
    high = max(magnitudes + [1.0 / min(cut.taus)]) * 100.0
    return np.logspace(np.log10(low), np.log10(high), points)


def exact_margins(loop, omega: np.ndarray) -> dict:
    """Gain and phase margins, crossovers and the delay margin of the SISO loop
    ``loop(omega) -> L(j omega)``, the phase unwrapped from the lowest frequency."""
    from scipy.optimize import brentq

    L = np.asarray(loop(omega))
    gain = np.abs(L)
    phase = np.unwrap(np.angle(L))

    def phase_at(w: float) -> float:          # unwrapped: continued from the grid
        k = int(np.clip(np.searchsorted(omega, w), 1, len(omega) - 1))
        value = np.angle(loop(np.array([w]))[0])
        return value + 2 * np.pi * np.round((phase[k] - value) / (2 * np.pi))

    crossings = []                            # gain crossovers |L| = 1
    for k in np.nonzero(np.diff(np.sign(gain - 1.0)))[0]:
        w = brentq(lambda v: abs(loop(np.array([v]))[0]) - 1.0, omega[k], omega[k + 1],
                   xtol=1e-14, rtol=1e-15)
        crossings.append((w, 180.0 + np.degrees(phase_at(w))))
    phase_crossings = []                      # phase = -180 - 360 k deg
    for k in range(len(omega) - 1):
        a, b = phase[k] + np.pi, phase[k + 1] + np.pi
        turns = np.floor(a / (2 * np.pi)), np.floor(b / (2 * np.pi))
        if turns[0] != turns[1]:
            target = max(turns) * 2 * np.pi - np.pi
            w = brentq(lambda v: phase_at(v) - target, omega[k], omega[k + 1],
                       xtol=1e-14, rtol=1e-15)
            phase_crossings.append((w, 1.0 / abs(loop(np.array([w]))[0])))
    gm = min(phase_crossings, key=lambda c: c[1]) if phase_crossings else None
    pm = min(crossings, key=lambda c: c[1]) if crossings else None
    delays = [np.radians(p) / w for w, p in crossings if p > 0]
    return {
        "gain_margin": float(gm[1]) if gm else None,
        "phase_crossover_rad_s": float(gm[0]) if gm else None,
        "phase_margin_deg": float(pm[1]) if pm else None,
        "gain_crossover_rad_s": float(pm[0]) if pm else None,
        "gain_crossovers_rad_s": [float(w) for w, _ in crossings],
        "delay_margin_s": float(min(delays)) if delays else None,
        "sensitivity_peak_ms": float(np.max(1.0 / np.abs(1.0 + L))),
        "sensitivity_peak_rad_s": float(omega[np.argmax(1.0 / np.abs(1.0 + L))]),
    }
