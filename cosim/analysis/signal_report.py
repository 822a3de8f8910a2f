"""The report of ``cosim analyze DIAGRAM --input ... --output ... [--loop-at ...]``.

``model_report`` describes a ``LinearModel``: operating point, how each block was
linearised, the poles, and per input-to-output channel the zeros, DC gain, stability and
step response (rise and settling times); ``write_signal_report`` writes ``report.json``,
``report.md``, ``bode.png``, ``nyquist.png`` and ``step.png`` (and with a loop, its
margins in both reports and the Nyquist curve of L against -1).
"""
from __future__ import annotations

from pathlib import Path

import control
import numpy as np

from cosim.analysis.interconnect import LinearModel
from cosim.analysis.linearize import OperatingPoint
from cosim.analysis.lti import step_times
from cosim.analysis.report import _complex_text, _fmt, _pyplot, write_json


def _pairs(values) -> list[list[float]]:
    return [[float(np.real(v)), float(np.imag(v))] for v in np.atleast_1d(values)]


def _stable(system) -> bool:
    poles = control.poles(system)
    if system.isdtime(strict=True):
        return bool(np.all(np.abs(poles) < 1.0))
    return bool(np.all(np.real(poles) < 0.0))


def _siso(system, i: int, o: int):
    return control.ss(system.A, np.asarray(system.B)[:, [i]], np.asarray(system.C)[[o], :],
                      np.asarray(system.D)[[o]][:, [i]], system.dt)


def _dc_gain(system) -> float | None:
    try:
        with np.errstate(all="ignore"):
            value = complex(np.squeeze(control.dcgain(system)))
    except (ValueError, np.linalg.LinAlgError):
        return None
    return float(value.real) if np.isfinite(value.real) and abs(value.imag) < 1e-12 else None


def _step(system) -> dict:
    if not _stable(system):
        return {"rise_time_s": None, "settling_time_s": None, "note": "unstable"}
    poles = control.poles(system)
    if system.isdtime(strict=True):
        slow = max([abs(p) for p in poles] + [0.0])
        n = 200 if slow < 1e-12 else int(min(1e5, max(200, 12.0 / -np.log(slow))))
        t = np.arange(n) * system.dt
    else:
        real = -np.real(poles[np.real(poles) < 0])
        t = np.linspace(0.0, 12.0 / real.min() if real.size else 10.0, 20001)
    response = control.step_response(system, t)
    y = np.asarray(response.outputs, dtype=float).reshape(-1)
    final = _dc_gain(system)
    return step_times(np.asarray(response.time), y, final if final is not None else y[-1])


def model_report(model: LinearModel, point: OperatingPoint, where: str) -> dict:
    """The report of a linear model (see module doc); ``where`` says how the point was had."""
    system = model.system
    channels = []
    if model.inputs:
        for i, name_in in enumerate(model.inputs):
            for o, name_out in enumerate(model.outputs):
                siso = _siso(system, i, o)
                channels.append({"input": name_in, "output": name_out,
                                 "zeros": _pairs(control.zeros(siso)) if siso.nstates else [],
                                 "dc_gain": _dc_gain(siso), "step": _step(siso)})
    return {
        "inputs": model.inputs, "outputs": model.outputs, "open_at": model.open_at,
        "operating_point": {"how": where, "t": point.t, "states": point.states},
        "time_domain": "discrete" if model.sample_time else "continuous",
        "sample_time_s": model.sample_time, "notes": model.notes,
        "linearised_by": model.how, "states": list(system.state_labels),
        "poles": _pairs(control.poles(system)) if system.nstates else [],
        "stable": _stable(system) if system.nstates else True,
        "channels": channels,
    }


def markdown(report: dict, loop: dict | None) -> str:
    """The report (and the loop's, if any) as Markdown."""
    lines = ["# Linear model", ""]
    point = report["operating_point"]
    lines += [f"- inputs: {', '.join(report['inputs']) or 'none'}; outputs: "
              f"{', '.join(report['outputs'])}; opened at: {', '.join(report['open_at']) or 'none'}",
              f"- operating point: {point['how']}, t = {point['t']:g} s",
              f"- {report['time_domain']}-time model"
              + (f", T = {report['sample_time_s']:g} s" if report["sample_time_s"] else "")
              + f"; {len(report['states'])} state(s); stable: {_fmt(report['stable'])}",
              f"- poles: {_complex_text(report['poles'])}"]
    lines += [f"- note: {n}" for n in report["notes"]]
    lines += ["", "| block | linearised by |", "|---|---|"]
    lines += [f"| {b} | {how} |" for b, how in report["linearised_by"].items()]
    for ch in report["channels"]:
        lines += ["", f"## {ch['input']} -> {ch['output']}", "",
                  f"- zeros: {_complex_text(ch['zeros'])}; DC gain: {_fmt(ch['dc_gain'], 10)}",
                  f"- step: rise time (10-90 %) {_fmt(ch['step']['rise_time_s'])} s, "
                  f"settling time (2 %) {_fmt(ch['step']['settling_time_s'])} s"]
    if loop:
        lines += ["", f"# Loop at {loop['loop_at']}", "", f"Sign convention: "
                  f"{loop['sign_convention']}. Closed loop as wired: stable "
                  f"{_fmt(loop['closed_loop_stable'])}; poles "
                  f"{_complex_text(loop['closed_loop_poles'])}.", "",
                  "| element | GM (dB) | phase crossover (rad/s) | PM (deg) | gain crossover "
                  "(rad/s) | delay margin (s) | Ms | Ms at (rad/s) |",
                  "|---|---|---|---|---|---|---|---|"]
        for e in loop["elements"]:
            lines.append(f"| {e['signal']} | {_fmt(e['gain_margin_db'], 6)} | "
                         f"{_fmt(e['phase_crossover_rad_s'], 6)} | "
                         f"{_fmt(e['phase_margin_deg'], 6)} | {_fmt(e['gain_crossover_rad_s'], 6)} | "
                         f"{_fmt(e['delay_margin_s'], 6)} | {_fmt(e['sensitivity_peak_ms'], 6)} | "
                         f"{_fmt(e['sensitivity_peak_rad_s'], 6)} |")
    return "\n".join(lines) + "\n"


def _grid(systems) -> np.ndarray:
    tops = [s.top_frequency() for s in systems if hasattr(s, "pade")]    # ExactLoops
    systems = [getattr(s, "pade", s) for s in systems]
    if tops:
        w = _grid(systems)
        return np.logspace(np.log10(w[0]), np.log10(min(w[-1], min(tops))), 800)
    magnitudes = [abs(p) for s in systems for p in np.atleast_1d(control.poles(s))
                  if s.nstates]
    if any(s.isdtime(strict=True) for s in systems):
        dt = next(s.dt for s in systems if s.isdtime(strict=True))
        return np.logspace(-3, np.log10(np.pi / dt), 800)
    magnitudes = [m for m in magnitudes if m > 0] or [1.0]
    return np.logspace(np.log10(min(magnitudes)) - 2, np.log10(max(magnitudes)) + 2, 800)


def _response(system, w: np.ndarray) -> np.ndarray:
    if hasattr(system, "pade"):                 # an ExactLoop: e^(-tau s) exact
        return np.asarray(system.response(w))
    r = control.frequency_response(system, w)
    return np.asarray(r.magnitude).reshape(-1) * np.exp(1j * np.asarray(r.phase).reshape(-1))


def plot_bode_nyquist(curves: list[tuple[str, object]], bode: Path, nyquist: Path,
                      loop: bool) -> None:
    """Bode and Nyquist plots of SISO systems (labels, systems), as PNG."""
    plt = _pyplot()
    w = _grid([s for _, s in curves])
    figure, (gain, phase) = plt.subplots(2, 1, figsize=(7, 5.5), dpi=110, sharex=True)
    figure2, axes = plt.subplots(figsize=(5.5, 5.5), dpi=110)
    for k, (label, system) in enumerate(curves[:8]):
        values = _response(system, w)
        gain.semilogx(w, 20 * np.log10(np.abs(values)), color=f"C{k}", label=label)
        phase.semilogx(w, np.degrees(np.unwrap(np.angle(values))), color=f"C{k}")
        axes.plot(values.real, values.imag, color=f"C{k}", label=label)
        axes.plot(values.real, -values.imag, color=f"C{k}", linestyle="--", linewidth=0.7)
    if loop:
        axes.plot([-1.0], [0.0], "r+", markersize=12)
        axes.set_xlim(-3, 3)
        axes.set_ylim(-3, 3)
    gain.set_ylabel("gain (dB)")
    phase.set_ylabel("phase (deg)")
    phase.set_xlabel("frequency (rad/s)")
    axes.set_xlabel("Re")
    axes.set_ylabel("Im")
    for a in (gain, phase, axes):
        a.grid(True, alpha=0.3)
    gain.legend(fontsize=7)
    axes.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(bode)
    figure2.tight_layout()
    figure2.savefig(nyquist)
    plt.close(figure)
    plt.close(figure2)


def plot_steps(model: LinearModel, path: Path) -> None:
    """Step responses of every channel of a stable model, as PNG."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7, 3.6), dpi=110)
    system = model.system
    drawn = False
    for i, name_in in enumerate(model.inputs):
        for o, name_out in enumerate(model.outputs):
            siso = _siso(system, i, o)
            if not _stable(siso) or (i * len(model.outputs) + o) >= 8:
                continue
            if siso.isdtime(strict=True):
                t = np.arange(400) * siso.dt
            else:
                real = -np.real(control.poles(siso))
                t = np.linspace(0.0, 8.0 / real.min() if real.size else 1.0, 2000)
            r = control.step_response(siso, t)
            axes.plot(r.time, np.asarray(r.outputs).reshape(-1), label=f"{name_in} -> {name_out}",
                      drawstyle="steps-post" if siso.isdtime(strict=True) else "default")
            drawn = True
    axes.set_xlabel("time (s)")
    axes.set_ylabel("step response")
    axes.grid(True, alpha=0.3)
    if drawn:
        axes.legend(fontsize=7)
    else:
        axes.text(0.5, 0.5, "unstable (or no input): no step response", ha="center",
                  transform=axes.transAxes)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def write_signal_report(report: dict, model: LinearModel, loop: dict | None,
                        loops: list, folder: Path) -> list[Path]:
    """report.json, report.md, bode.png, nyquist.png, step.png in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / n for n in ("report.json", "report.md", "bode.png", "nyquist.png",
                                  "step.png")]
    write_json({"model": report, "loop": loop}, paths[0])
    paths[1].write_text(markdown(report, loop))
    if loops:
        curves = [(f"L at {name}", system) for name, system in loops]
    else:
        curves = [(f"{i} -> {o}", _siso(model.system, a, b))
                  for a, i in enumerate(model.inputs) for b, o in enumerate(model.outputs)]
    if curves:
        plot_bode_nyquist(curves, paths[2], paths[3], bool(loops))
    else:
        paths = [p for p in paths if p.suffix != ".png" or p.name == "step.png"]
    plot_steps(model, folder / "step.png")
    return paths
