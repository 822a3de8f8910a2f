"""Writing ``cosim analyze`` results: report.json, report.md and the PNG plots.

Block analysis: ``bode.png`` (gain and phase of each channel, continuous solid, the
zero-order-hold discretisation dashed up to the Nyquist frequency pi/h, the analysis
frequencies marked) and ``step.png``. Loop study: ``loop_bandwidth.png`` (smallest actuator
cut-off versus phi) and ``loop_margins.png`` (phase margin versus cut-off, per phi).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import control
import numpy as np

from cosim.output.results import jsonable


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _clean(value: Any) -> Any:
    """JSON has no inf or NaN: write them as null."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (float, np.floating)) and not np.isfinite(value):
        return None
    return value


def write_json(report: dict, path: Path) -> None:
    """Write a report as JSON."""
    path.write_text(json.dumps(_clean(report), indent=2, default=jsonable) + "\n")


def _fmt(value: Any, digits: int = 6) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float, np.floating)):
        return "inf" if not np.isfinite(value) else f"{value:.{digits}g}"
    return str(value)


def _complex_text(pairs: list) -> str:
    if not pairs:
        return "none"
    return ", ".join(f"{re:.6g}" + (f" {'+' if im >= 0 else '-'} {abs(im):.6g}j" if im else "")
                     for re, im in pairs)


# -- block report -------------------------------------------------------------------------
def block_markdown(report: dict) -> str:
    """A block report as Markdown."""
    lines = [f"# Linear analysis of block `{report['block']}` ({report['type']})", ""]
    model = "its exact linear model" if report["model"] == "exact" else \
        f"a numerical linearisation at t = {report['operating_point']['t']:g} s"
    lines.append(f"Model: {model}; {report['states']} state(s), inputs "
                 f"{', '.join(report['inputs'])}, outputs {', '.join(report['outputs'])}.")
    if report.get("sample_time_s"):
        lines.append(f"Sampled every T = {report['sample_time_s']:g} s: the discrete-time model "
                     f"the master runs (zero-order hold of the block at T); poles are in z.")
    if report.get("identical_channels"):
        lines.append(f"The {report['identical_channels']} channels are identical; one is shown.")
    lines += ["", f"Poles: {_complex_text(report['poles'])}", ""]
    for ch in report["channels"]:
        lines += [f"## {ch['input']} -> {ch['output']}", "",
                  f"- poles: {_complex_text(ch['poles'])} "
                  f"{'(z)' if report.get('sample_time_s') else 'rad/s'}; zeros: "
                  f"{_complex_text(ch['zeros'])}",
                  f"- DC gain: {_fmt(ch['dc_gain'], 10)}; bandwidth (half power, -3.01 dB): "
                  f"{_fmt(ch['bandwidth_rad_s'], 10)} rad/s; stable: {_fmt(ch['stable'])}",
                  f"- step: rise time (10-90 %) {_fmt(ch['step']['rise_time_s'])} s, settling "
                  f"time (2 %) {_fmt(ch['step']['settling_time_s'])} s"]
        if "discrete" in ch:
            lines.append(f"- zero-order hold at h = {ch['discrete']['step_s']:g} s: discrete "
                         f"poles {_complex_text(ch['discrete']['poles'])}")
        lines += ["", "| w (rad/s) | gain | gain (dB) | phase (deg) | phase (rad) | "
                      "ZOH phase change (deg) | -w h/2 (deg) |",
                  "|---|---|---|---|---|---|---|"]
        for row in ch["at_frequencies"]:
            lines.append(f"| {row['w_rad_s']:g} | {_fmt(row['gain'], 8)} | "
                         f"{_fmt(row['gain_db'], 5)} | {_fmt(row['phase_deg'], 8)} | "
                         f"{_fmt(row['phase_rad'], 10)} | "
                         f"{_fmt(row.get('zoh_phase_change_deg'), 5)} | "
                         f"{_fmt(row.get('half_step_delay_deg'), 5)} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def _response(system, w: np.ndarray) -> np.ndarray:
    """Complex SISO response at the frequencies w (rad/s), continuous or discrete."""
    response = control.frequency_response(system, w)
    return np.asarray(response.magnitude).reshape(-1) * np.exp(
        1j * np.asarray(response.phase).reshape(-1))


def plot_bode(channels: list, frequencies: list[float], step: float | None, path: Path) -> None:
    """Bode plot of a linear block, as PNG."""
    plt = _pyplot()
    poles = np.concatenate([np.abs(control.poles(s)) for _, _, s in channels] + [np.ones(1)])
    poles = poles[poles > 0]
    w = np.logspace(np.log10(min(poles.min(), min(frequencies, default=1.0)) / 100),
                    np.log10(max(poles.max(), max(frequencies, default=1.0)) * 100), 600)
    figure, (gain_axes, phase_axes) = plt.subplots(2, 1, figsize=(7, 5.5), dpi=110, sharex=True)
    for k, (i, o, system) in enumerate(channels[:8]):
        values = _response(system, w)
        color = f"C{k % 10}"
        gain_axes.semilogx(w, 20 * np.log10(np.abs(values)), color=color, label=f"{i} -> {o}")
        phase_axes.semilogx(w, np.degrees(np.unwrap(np.angle(values))), color=color)
        if step:
            discrete = control.c2d(system, step, method="zoh")
            wd = w[w < np.pi / step]
            zvalues = _response(discrete, wd)
            gain_axes.semilogx(wd, 20 * np.log10(np.abs(zvalues)), "--", color=color,
                               label=f"ZOH, h = {step:g} s" if k == 0 else None)
            phase_axes.semilogx(wd, np.degrees(np.unwrap(np.angle(zvalues))), "--", color=color)
    for x in frequencies:
        for axes in (gain_axes, phase_axes):
            axes.axvline(x, color="0.6", linestyle=":", linewidth=0.8)
    gain_axes.set_ylabel("gain (dB)")
    phase_axes.set_ylabel("phase (deg)")
    phase_axes.set_xlabel("frequency (rad/s); dotted: analysis frequencies")
    gain_axes.legend(fontsize=7, loc="best")
    for axes in (gain_axes, phase_axes):
        axes.grid(True, alpha=0.3)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def plot_step(channels: list, report: dict, path: Path) -> None:
    """Step response of a linear block, as PNG."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7, 3.6), dpi=110)
    step = report.get("step_s")
    for k, ((i, o, system), ch) in enumerate(zip(channels[:8], report["channels"])):
        if not ch["stable"]:
            continue
        poles = np.real(control.poles(system))
        if system.isdtime(strict=True):             # a sampled block: its own samples
            horizon = 200 * system.dt
        else:
            horizon = 8.0 / np.min(-poles) if poles.size else 1.0
        t = np.arange(0.0, horizon, system.dt) if system.isdtime(strict=True) else \
            np.linspace(0.0, horizon, 2000)
        response = control.step_response(system, t)
        axes.plot(t, np.asarray(response.outputs).reshape(-1), color=f"C{k % 10}",
                  label=f"{i} -> {o}")
        if step and horizon / step < 1e5:
            discrete = control.c2d(system, step, method="zoh")
            td = np.arange(0.0, horizon, step)
            yd = np.asarray(control.step_response(discrete, td).outputs).reshape(-1)
            axes.step(td, yd, where="post", linestyle="--", color=f"C{k % 10}", linewidth=0.8,
                      label=f"ZOH, h = {step:g} s" if k == 0 else None)
    axes.set_xlabel("time (s)")
    axes.set_ylabel("step response")
    axes.grid(True, alpha=0.3)
    if axes.get_legend_handles_labels()[0]:
        axes.legend(fontsize=7, loc="best")
    else:
        axes.text(0.5, 0.5, "unstable: no step response", ha="center", transform=axes.transAxes)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def write_block_report(report: dict, channels: list, frequencies: list[float],
                       folder: Path) -> list[Path]:
    """report.json, report.md, bode.png, step.png in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / "report.json", folder / "report.md", folder / "bode.png",
             folder / "step.png"]
    write_json(report, paths[0])
    paths[1].write_text(block_markdown(report))
    plot_bode(channels, frequencies, report.get("step_s"), paths[2])
    plot_step(channels, report, paths[3])
    return paths


# -- loop report --------------------------------------------------------------------------
def loop_markdown(report: dict) -> str:
    """The loop study as Markdown."""
    h = report["step_s"]
    lines = ["# The loop opened at the actuator input", "",
             f"Actuator `{report['actuator']}` (input fed by `{report['command']}`), plant "
             f"`{report['plant']}` on the desired trajectory, estimates "
             f"{', '.join(report['frozen_estimators']) or '-'} frozen at "
             f"{report['true_parameters']}, disturbance held at 0, sat at slope d0/phi. "
             f"Worst case over {len(report['frozen_times_s'])} frozen times and over the "
             f"two joints (loop-at-a-time). `with_step_delay`: with a delay of one "
             f"communication step h = {h:g} s, as the co-simulation master closes the loop.",
             ""]
    for kind, rows in report["table"].items():
        lines += [f"## Margins ({kind})", "",
                  "| phi | cut-off (rad/s) | PM (deg) | crossover (rad/s) | GM (dB) | "
                  "GM down (dB) | stable |", "|---|---|---|---|---|---|---|"]
        for r in rows:
            lines.append(f"| {r['phi']:g} | {r['cutoff_rad_s']:g} | "
                         f"{_fmt(r['phase_margin_deg'], 4)} | {_fmt(r['crossover_rad_s'], 4)} | "
                         f"{_fmt(r['gain_margin_db'], 4)} | {_fmt(r['gain_reduction_db'], 4)} | "
                         f"{_fmt(r['stable'])} |")
        lines.append("")
    low, high = report["search_range_rad_s"]
    lines += [f"## Smallest actuator cut-off (rad/s, searched in {low:g} ... {high:g})", "",
              f"| phi | stable (continuous) | PM >= {report['target_pm_deg']:g} deg "
              f"(continuous) | stable (h delay) | PM >= {report['target_pm_deg']:g} deg "
              f"(h delay) |", "|---|---|---|---|---|"]
    delayed = {r["phi"]: r for r in report["smallest_cutoff"].get("with_step_delay", [])}
    for r in report["smallest_cutoff"].get("continuous", []):
        d = delayed.get(r["phi"], {})
        lines.append(f"| {r['phi']:g} | {_fmt(r['stable_rad_s'], 4)} | "
                     f"{_fmt(r['target_pm_rad_s'], 4)} | {_fmt(d.get('stable_rad_s'), 4)} | "
                     f"{_fmt(d.get('target_pm_rad_s'), 4)} |")
    lines += ["", "(- : none in the range)", ""]
    if report.get("checks"):
        lines += ["## Simulation checks (nonlinear diagram, cosim.run)", "",
                  "| phi | cut-off (rad/s) | predicted | outcome | max abs(S)/phi | "
                  "max abs(q - qd) (rad) | agrees |", "|---|---|---|---|---|---|---|"]
        for c in report["checks"]:
            outcome = c["outcome"] + (f" (at t = {c['t_reached_s']:g} s)"
                                      if c["outcome"] == "diverges" else "")
            lines.append(f"| {c['phi']:g} | {c['cutoff_rad_s']:.4g} | "
                         f"{'stable' if c['predicted_stable'] else 'unstable'} | {outcome} | "
                         f"{_fmt(c['max_s_over_phi'], 3)} | {_fmt(c['max_abs_error_rad'], 3)} | "
                         f"{_fmt(c['agrees'])} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def plot_loop(report: dict, folder: Path) -> list[Path]:
    """Plots of the loop study (margins, smallest bandwidth), as PNG."""
    plt = _pyplot()
    paths = [folder / "loop_bandwidth.png", folder / "loop_margins.png"]
    figure, axes = plt.subplots(figsize=(7, 4), dpi=110)
    styles = {"continuous": "-", "with_step_delay": "--"}
    for kind, rows in report["smallest_cutoff"].items():
        for key, marker, what in (("stable_rad_s", "o", "stable"),
                                  ("target_pm_rad_s", "s",
                                   f"PM >= {report['target_pm_deg']:g} deg")):
            points = [(r["phi"], r[key]) for r in rows if r[key] is not None]
            if points:
                x, y = zip(*points)
                axes.loglog(x, y, styles[kind], marker=marker,
                            label=f"{what}, {kind.replace('_', ' ')}")
    axes.set_xlabel("boundary layer phi (rad/s)")
    axes.set_ylabel("smallest actuator cut-off (rad/s)")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(paths[0])
    plt.close(figure)
    figure, axes = plt.subplots(figsize=(7, 4), dpi=110)
    for kind, rows in report["table"].items():
        for k, phi in enumerate(dict.fromkeys(r["phi"] for r in rows)):
            points = [(r["cutoff_rad_s"], r["phase_margin_deg"]) for r in rows
                      if r["phi"] == phi and r["phase_margin_deg"] is not None]
            if points:
                x, y = zip(*points)
                axes.semilogx(x, y, styles[kind], color=f"C{k % 10}", marker=".",
                              label=f"phi = {phi:g}" if kind == "continuous" else None)
    axes.axhline(report["target_pm_deg"], color="0.5", linestyle=":")
    axes.axhline(0.0, color="k", linewidth=0.8)
    axes.set_xlabel("actuator cut-off (rad/s); dashed: with one step h of delay")
    axes.set_ylabel("phase margin (deg)")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=7, ncol=2)
    figure.tight_layout()
    figure.savefig(paths[1])
    plt.close(figure)
    return paths


def write_loop_report(report: dict, folder: Path) -> list[Path]:
    """loop.json, loop.md and the two loop plots in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    write_json(report, folder / "loop.json")
    (folder / "loop.md").write_text(loop_markdown(report))
    return [folder / "loop.json", folder / "loop.md"] + plot_loop(report, folder)
