"""Linear analysis of a block with python-control: the report behind ``cosim analyze``.

For a linear block (``transfer_function``, ``state_space``: its ``linear_model()``) or any block
linearised about an operating point (``cosim.analysis.linearize``), per input-to-output channel:

* poles and zeros (rad/s), DC gain, bandwidth: the first frequency where the gain falls
  to 1/sqrt(2) of the DC gain (the half-power point, -3.01 dB; ``control.bandwidth``);
* gain and phase at given frequencies (by default those of the diagram's desired
  trajectory), and what the zero-order-hold discretisation at the communication step h
  does to them (``control.c2d(..., "zoh")``: poles exp(p h), phase at e^{jwh});
* step response: 10-90 % rise time and 2 % settling time, relative to the DC gain,
  interpolated between samples of the exact step response.

``linearize`` (re-exported from ``cosim.analysis.linearize``) is the Python API for linearising
any block, group or the closed loop; ``cosim.paper.loop_margins`` analyses the paper's loop.
"""
from __future__ import annotations

from typing import Sequence

import control
import numpy as np

from cosim.analysis.linearize import OperatingPoint, linearize, linearize_block  # noqa: F401 (API)
from cosim.core.diagram import Diagram
from cosim.core.errors import DiagramError, NotLinearError

__all__ = ["NotLinearError", "analyze_block", "channel_report", "linearize", "linearize_block",
           "OperatingPoint", "block_system", "step_times"]

HALF_POWER_DB = 20.0 * np.log10(1.0 / np.sqrt(2.0))




def block_system(diagram: Diagram, name: str,
                 point: OperatingPoint | None = None) -> tuple[control.StateSpace, str]:
    """The block's linear system and how it was obtained (``exact`` or ``linearised``)."""
    if name not in diagram.blocks:
        raise DiagramError(f"unknown block '{name}' (blocks: {', '.join(diagram.blocks)})")
    block = diagram.blocks[name]
    system = linear_system(block)
    if point is None:
        if system is None:
            raise NotLinearError(f"block '{name}' ({block.type_name}) is not linear: give an "
                                 f"operating point (--at T, or --state/--input) to linearise "
                                 f"it")
        return _sampled(diagram, name, control.ss(system), "exact")
    return _sampled(diagram, name, linearize(diagram, [name], point=point), "linearised")


def _sampled(diagram: Diagram, name: str, system: control.StateSpace,
             how: str) -> tuple[control.StateSpace, str]:
    """A sampled block (``sample_time`` T) as the discrete-time system the master runs: its
    zero-order-hold discretisation at T (inputs held from one sample to the next)."""
    options = diagram.options_of(name)
    if not options.sampled:
        return system, how
    discrete = control.c2d(system, options.sample_time, method="zoh")
    return control.ss(discrete.A, discrete.B, discrete.C, discrete.D, options.sample_time,
                      inputs=system.input_labels, outputs=system.output_labels,
                      states=system.state_labels), how


def desired_frequencies(diagram: Diagram) -> list[float]:
    """The distinct positive frequencies (rad/s) of the diagram's sinusoid trajectories."""
    found = set()
    for block in diagram.blocks.values():
        if block.type_name == "sinusoid_trajectory":
            found.update(abs(w) for row in block.p.frequencies for w in row if w != 0.0)
    return sorted(found)


def linear_system(block) -> control.StateSpace | None:
    """The block's ``linear_model()`` as a python-control system, or None if it has none."""
    model = block.linear_model()
    if model is None:
        return None
    return control.ss(*(np.asarray(M, dtype=float) for M in model))


def channel_system(block) -> control.StateSpace | None:
    """The one SISO channel of a block whose channels are identical (a transfer_function
    of size > 1 declares it as ``channel = (numerator, denominator)``), else None."""
    channel = getattr(block, "channel", None)
    return None if channel is None else control.ss(control.tf(*channel))


def _complex_list(values) -> list[list[float]]:
    return [[float(np.real(v)), float(np.imag(v))] for v in np.atleast_1d(values)]


def _finite(value) -> float | None:
    value = complex(value)
    if not np.isfinite(value.real) or abs(value.imag) > 1e-12 * max(1.0, abs(value.real)):
        return None
    return float(value.real)


def step_times(t: np.ndarray, y: np.ndarray, final: float, settle: float = 0.02
               ) -> dict[str, float | None]:
    """Rise time (10-90 % of ``final``) and settling time (within ``settle`` of it), s,
    linearly interpolated between the samples (t, y)."""
    if final == 0.0 or not np.isfinite(final):
        return {"rise_time_s": None, "settling_time_s": None}
    r = np.asarray(y, dtype=float) / final

    def first_reach(level: float) -> float | None:
        k = np.nonzero(r >= level)[0]
        if not k.size:
            return None
        k = int(k[0])
        if k == 0:
            return float(t[0])
        return float(t[k - 1] + (level - r[k - 1]) * (t[k] - t[k - 1]) / (r[k] - r[k - 1]))

    low, high = first_reach(0.1), first_reach(0.9)
    outside = np.nonzero(np.abs(r - 1.0) > settle)[0]
    if not outside.size:
        settling = float(t[0])
    elif outside[-1] == len(r) - 1:
        settling = None
    else:
        k = int(outside[-1])
        e0, e1 = abs(r[k] - 1.0), abs(r[k + 1] - 1.0)
        settling = float(t[k] + (e0 - settle) * (t[k + 1] - t[k]) / (e0 - e1))
    return {"rise_time_s": None if low is None or high is None else high - low,
            "settling_time_s": settling}


def _step_horizon(poles: np.ndarray) -> float:
    """A time long enough for a stable system's step response to settle (s)."""
    real = -np.real(poles[np.real(poles) < 0])
    if not real.size:
        return 10.0
    return float(12.0 / np.min(real))


def channel_report(system: control.StateSpace, frequencies: Sequence[float],
                   step: float | None) -> dict:
    """The report of one SISO channel (see module doc); ``step`` the ZOH step h (s)."""
    poles = control.poles(system)
    discrete = system.isdtime(strict=True)
    if discrete:           # a sampled block: already discrete-time, no further hold
        step = None
    stable = bool(np.all(np.abs(poles) < 1.0)) if discrete else bool(np.all(np.real(poles) < 0))
    integrating = np.any(np.abs(poles - 1.0) == 0) if discrete else np.any(np.abs(poles) == 0)
    dc = _finite(control.dcgain(system)) if not integrating else None
    report: dict = {"poles": _complex_list(poles), "zeros": _complex_list(control.zeros(system)),
                    "stable": stable, "dc_gain": dc}
    bandwidth = None
    if dc not in (None, 0.0):
        value = _discrete_bandwidth(system, dc) if discrete else \
            float(control.bandwidth(system, dbdrop=HALF_POWER_DB))
        bandwidth = value if value is not None and np.isfinite(value) else None
    report["bandwidth_rad_s"] = bandwidth
    report["at_frequencies"] = _at_frequencies(system, frequencies, step)
    report["step"] = _step(system, poles, dc) if stable else {
        "rise_time_s": None, "settling_time_s": None, "note": "unstable: no step response"}
    if step:
        discrete = control.c2d(system, step, method="zoh")
        report["discrete"] = {"step_s": step, "poles": _complex_list(control.poles(discrete))}
    return report


def _discrete_bandwidth(system, dc: float) -> float | None:
    """The first frequency (rad/s, below pi/T) where a discrete system's gain falls to
    |dc|/sqrt(2); None if it does not below the Nyquist frequency."""
    from scipy.optimize import brentq

    def excess(w: float) -> float:
        return abs(complex(system(np.exp(1j * w * system.dt)))) - abs(dc) / np.sqrt(2.0)

    grid = np.logspace(-6, 0, 600) * np.pi / system.dt
    values = [excess(w) for w in grid]
    for k in range(1, len(grid)):
        if values[k - 1] > 0 >= values[k]:
            return float(brentq(excess, grid[k - 1], grid[k], xtol=1e-14, rtol=1e-13))
    return None


def _at_frequencies(system, frequencies: Sequence[float], step: float | None) -> list[dict]:
    rows = []
    discrete = control.c2d(system, step, method="zoh") if step else None
    for w in frequencies:
        value = complex(system(np.exp(1j * w * system.dt) if system.isdtime(strict=True)
                               else 1j * w))
        row = {"w_rad_s": float(w), "gain": abs(value),
               "gain_db": float(20.0 * np.log10(abs(value))) if value else None,
               "phase_rad": float(np.angle(value)), "phase_deg": float(np.degrees(np.angle(value)))}
        if discrete is not None and w * step < np.pi:
            zvalue = complex(discrete(np.exp(1j * w * step)))
            row["discrete_gain"] = abs(zvalue)
            row["discrete_phase_rad"] = float(np.angle(zvalue))
            row["zoh_phase_change_deg"] = float(np.degrees(np.angle(zvalue / value)))
            row["half_step_delay_deg"] = float(-np.degrees(w * step / 2.0))
        rows.append(row)
    return rows


def _step(system, poles: np.ndarray, dc: float | None) -> dict:
    if system.isdtime(strict=True):
        slowest = max([abs(p) for p in poles] + [1e-300])
        t = np.arange(int(min(1e5, max(100, 12.0 / -np.log(slowest))))) * system.dt
    else:
        t = np.linspace(0.0, _step_horizon(poles), 40001)
    response = control.step_response(system, t)
    y = np.asarray(response.outputs, dtype=float).reshape(-1)
    return step_times(t, y, dc if dc is not None else float(y[-1]))


def _channels(system: control.StateSpace, block) -> list[tuple[str, str, control.StateSpace]]:
    """(input, output, SISO system) for each channel that is not identically zero; a
    transfer_function block's channels are identical, so only the first is kept."""
    channel = channel_system(block)
    if channel is not None and system.isdtime(strict=True):
        channel = control.c2d(channel, system.dt, method="zoh")
    if channel is not None and system.ninputs > 1:
        return [(system.input_labels[0], system.output_labels[0], channel)]
    probe = np.array([0.0, 1.0, 10.0, 100.0])
    if system.isdtime(strict=True):
        probe = np.exp(1j * probe * system.dt)
    channels = []
    for i in range(system.ninputs):
        for o in range(system.noutputs):
            siso = control.ss(system.A, np.asarray(system.B)[:, [i]],
                              np.asarray(system.C)[[o], :], np.asarray(system.D)[[o]][:, [i]],
                              system.dt)
            if np.all(np.abs([siso(w if system.isdtime(strict=True) else 1j * w)
                              for w in probe]) == 0.0):
                continue
            channels.append((system.input_labels[i], system.output_labels[o], siso))
    return channels


def analyze_block(diagram: Diagram, name: str, point: OperatingPoint | None = None,
                  frequencies: Sequence[float] | None = None,
                  step: float | None = None) -> tuple[dict, list]:
    """The report of block ``name`` and its (input, output, system) channels.

    ``frequencies`` default to the diagram's trajectory frequencies (else 1 rad/s); ``step``
    to the diagram's communication step.
    """
    system, how = block_system(diagram, name, point)
    block = diagram.blocks[name]
    if frequencies is None:
        frequencies = desired_frequencies(diagram) or [1.0]
    step = diagram.settings.step if step is None else step
    if system.isdtime(strict=True):
        step = None              # sampled: the report is of the discrete-time system itself
    channels = _channels(system, block)
    report = {
        "block": name, "type": block.type_name, "model": how,
        "operating_point": None if point is None else {
            "t": point.t, "states": point.states, "inputs": point.inputs},
        "states": system.nstates, "inputs": list(system.input_labels),
        "outputs": list(system.output_labels),
        "poles": _complex_list(control.poles(system)) if system.nstates else [],
        "step_s": step,
        "sample_time_s": system.dt if system.isdtime(strict=True) else None,
        "channels": [{"input": i, "output": o, **channel_report(s, frequencies, step)}
                     for i, o, s in channels],
    }
    if channel_system(block) is not None and system.ninputs > 1:
        report["identical_channels"] = system.ninputs
    return report, channels
