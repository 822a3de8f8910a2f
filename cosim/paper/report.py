"""What ``cosim reproduce`` writes: per-configuration results, the figures, ``claims.json``
and ``report.md``.

    <out>/fig04.png ... fig13.png      the paper's figures, numbered as in the paper
    <out>/fig_discontinuous*.png       the discontinuous law, not in the paper
    <out>/<configuration>/             results.csv and summary.json of each run
    <out>/claims.json                  configurations, claims (verdicts and evidence)
    <out>/report.md                    the same as a readable report, figures inline
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cosim.output.folder import write_atomic
from cosim.output.plots import plot_signals, steady_state_start, zoom_to_steady_state

if TYPE_CHECKING:
    from cosim.paper.configurations import Outcome, Reproduction

LAW_NAMES = {"discontinuous": "discontinuous VSC", "switching_sigma": "switching-sigma",
             "continuous_vsc": "continuous VSC", "combination": "combination"}


def figure_name(entry: dict[str, Any]) -> str:
    """fig04.png for the paper's Figure 4; fig_<name>.png for a run the paper did not show."""
    if entry.get("figure") is not None:
        return f"fig{entry['figure']:02d}.png"
    return f"fig_{entry['name']}.png"


def configuration_label(entry: dict[str, Any]) -> str:
    """'continuous VSC, phi = 0.1, with actuator'."""
    parts = [LAW_NAMES.get(entry["law"], entry["law"])]
    if entry.get("phi") is not None:
        parts.append(f"phi = {entry['phi']:g}")
    parts.append("with actuator" if entry.get("actuator") else "no actuator")
    return ", ".join(parts)


def write_reproduction(reproduction: "Reproduction", out: Path) -> list[Path]:
    """Write every file of a reproduction into ``out``; return the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for outcome in reproduction.outcomes:
        if outcome.results is None:
            continue
        if reproduction.options.write_runs:
            folder = out / outcome.config.name
            folder.mkdir(parents=True, exist_ok=True)
            write_atomic(folder / "results.csv", outcome.results.write_csv)
            write_atomic(folder / "summary.json", outcome.results.write_summary)
            written += [folder / "results.csv", folder / "summary.json"]
        if len(outcome.results.time) > 1:
            written.append(write_figure(outcome, out / figure_name(outcome.entry),
                                        reproduction.options.init))
    written.append(write_claims(reproduction, out / "claims.json"))
    written.append(write_report(reproduction, out / "report.md"))
    return written


# -- figures -------------------------------------------------------------------------------
def write_figure(outcome: "Outcome", path: Path, init: str) -> Path:
    """Joint position errors (joint 1 solid, joint 2 dotted) above the estimated parameters;
    between them the errors' steady state zoomed, where the start-up transient hides it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    entry, results = outcome.entry, outcome.results
    zoom = None if entry["status"] != "ok" else steady_state_start(
        results.time, results["reference.qbar"])
    if zoom is None:
        figure, (top, bottom) = plt.subplots(2, 1, figsize=(7, 5.6), dpi=100, sharex=True)
    else:
        figure, (top, middle, bottom) = plt.subplots(
            3, 1, figsize=(7, 7.6), dpi=100, gridspec_kw={"height_ratios": [1, 0.8, 1]})
        zoom_to_steady_state(middle, results, ["reference.qbar"], None, zoom,
                             "joint errors after t = {start:g} s, zoomed")
        middle.set_ylabel("q - qd (rad)")
        top.axvspan(zoom, results.time[-1], color="0.5", alpha=0.08, linewidth=0)
        top.sharex(bottom)
    plot_signals(top, results, ["reference.qbar"], ["joint 1", "joint 2"])
    top.set_ylabel("q - qd (rad)")
    plot_signals(bottom, results, ["estimator.p_hat"], ["m1-hat", "m2-hat"])
    bottom.set_ylabel("estimate (kg)")
    bottom.set_xlabel("time (s)")
    start = "arm from rest" if init == "rest" else "arm on the trajectory"
    heading = (f"Figure {entry['figure']}: " if entry.get("figure") is not None
               else "Not in the paper: ")
    top.set_title(f"{heading}{configuration_label(entry)} ({start})", fontsize=10)
    if entry["status"] != "ok" and entry.get("diverged_at") is not None:
        for axes in (top, bottom):
            axes.axvline(entry["diverged_at"], color="r", linewidth=0.8)
        top.text(0.02, 0.9, f"{entry['status']} at t = {entry['diverged_at']:.3g} s",
                 transform=top.transAxes, color="r", fontsize=9)
        _clip_to_sane(top, results["reference.qbar"])
        _clip_to_sane(bottom, results["estimator.p_hat"])
    figure.subplots_adjust(left=0.12 if zoom is None else 0.14, right=0.97, top=0.95,
                           bottom=0.09 if zoom is None else 0.07,
                           hspace=0.08 if zoom is None else 0.38)
    write_atomic(path, lambda temporary: figure.savefig(temporary, format="png"))
    plt.close(figure)
    return path


def _clip_to_sane(axes, values: np.ndarray, limit: float = 50.0) -> None:
    """Keep a diverging run's last samples from flattening the rest of the plot."""
    finite = np.abs(values[np.isfinite(values)])
    if finite.size and finite.max() > limit:
        axes.set_ylim(-limit, limit)


# -- claims.json ---------------------------------------------------------------------------
def settings_of(reproduction: "Reproduction") -> dict[str, Any]:
    """How the reproduction was run: init, t_end, step, solver, run time (s)."""
    options = reproduction.options
    first = next((o.entry for o in reproduction.outcomes if "t_end" in o.entry), {})
    return {"init": options.init, "t_end": first.get("t_end", options.t_end),
            "step": first.get("step", options.step),
            "solver": first.get("solver", options.solver or "cosim"),
            "run_time_s": round(reproduction.run_time_s, 3)}


def write_claims(reproduction: "Reproduction", path: Path) -> Path:
    """claims.json: settings, configurations, claims (no NaN or infinity)."""
    document = {"settings": settings_of(reproduction),
                "configurations": reproduction.entries, "claims": reproduction.claims}
    text = json.dumps(_finite(document), indent=2) + "\n"
    write_atomic(path, lambda temporary: temporary.write_text(text))
    return path


def _finite(value: Any) -> Any:
    """JSON without NaN or infinity: those become null."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


# -- report.md -----------------------------------------------------------------------------
def _pair(values: Any, digits: int = 3) -> str:
    if not values:
        return "-"
    if isinstance(values, (int, float)):
        values = [values]
    return ", ".join("-" if v is None else f"{v:.{digits}g}" for v in values)


def _status(entry: dict[str, Any]) -> str:
    if entry["status"] == "ok" or entry.get("diverged_at") is None:
        return entry["status"]
    return f"{entry['status']} at {entry['diverged_at']:.3g} s"


def configurations_table(entries: list[dict[str, Any]]) -> list[str]:
    """The configurations as a Markdown table (the one README shows)."""
    lines = ["| fig | law | phi | actuator | status | max abs error after 5 s (rad) | "
             "rms error (rad) | final P-hat (kg) |",
             "|---|---|---|---|---|---|---|---|"]
    for e in entries:
        phi = "-" if e.get("phi") is None else f"{e['phi']:g}"
        lines.append(f"| {e['figure'] if e.get('figure') is not None else '-'} | "
                     f"{LAW_NAMES.get(e['law'], e['law'])} | {phi} | "
                     f"{'yes' if e['actuator'] else 'no'} | {_status(e)} | "
                     f"{_pair(e.get('max_abs_error_after_5s'))} | {_pair(e.get('rms_error'))} | "
                     f"{_pair(e.get('final_p_hat'), 4)} |")
    return lines


def bounds_table(entries: list[dict[str, Any]]) -> list[str]:
    """The paper's bounds against the simulated means, as a Markdown table."""
    lines = ["| fig | law | phi | actuator | mean S'KdS | mean S'(Kd+d0/phi)S | paper's bound "
             "| within | Slotine (4.8) |", "|---|---|---|---|---|---|---|---|---|"]
    for e in entries:
        if e.get("bound") is None:
            continue
        phi = "-" if e.get("phi") is None else f"{e['phi']:g}"
        within = {True: "yes", False: "**no**", None: "-"}[e.get("bound_holds")]
        lines.append(f"| {e['figure'] if e.get('figure') is not None else '-'} | "
                     f"{LAW_NAMES[e['law']]} | {phi} | {'yes' if e['actuator'] else 'no'} | "
                     f"{_pair(e.get('mean_s_kd_s'), 4)} | {_pair(e.get('mean_s_kphi_s'), 4)} | "
                     f"{e['bound_equation']} {e['bound']:.4g} | {within} | "
                     f"{_pair(e.get('slotine_bound'), 4)} |")
    return lines


def claim_lines(claim: dict[str, Any]) -> list[str]:
    """One claim as Markdown: verdict, the paper's text, the measure, the evidence."""
    verdict = {True: "holds", False: "**does not hold**", None: "not evaluated"}[claim["holds"]]
    lines = [f"### Claim {claim['id']}: {verdict}", "", f"> {claim['text']}", "",
             f"Measured by: {claim['measure']}.", ""]
    for item in claim["evidence"]:
        lines.append(f"- {_evidence_text(item)}")
    return lines + [""]


def _run_text(run: dict[str, Any]) -> str:
    who = f"Fig {run['figure']}" if run.get("figure") is not None else run.get("name")
    if run["status"] != "ok":
        at = run.get("diverged_at")
        return f"{who} {run['status']}" + (f" at {at:.3g} s" if at is not None else "")
    error = run.get("tracking_error")
    return f"{who} {error:.3g} rad" if error is not None else f"{who} (no samples after 5 s)"


def _evidence_text(item: dict[str, Any]) -> str:
    mark = {True: "yes", False: "no"}
    if "not_evaluated" in item:
        return item["not_evaluated"]
    if "compared" in item:
        counted = "" if item.get("counted", True) else " (not in the paper; not counted)"
        runs = " vs ".join(_run_text(r) for r in item["runs"])
        ratio = "" if item.get("ratio") is None else f" (ratio {item['ratio']:.3g})"
        return f"{item['compared']}: {runs}{ratio}: {mark[item['holds']]}{counted}"
    if "estimate_error" in item:
        return (f"Fig {item['figure']} ({item['status']}): final P-hat "
                f"{_pair(item['final_p_hat'], 4)}, max |p - 1| = "
                f"{_pair(item['estimate_error'])}: {mark[item['holds']]}")
    if "drifts" in item:
        where = _status(item)
        return (f"Fig {item['figure']} {LAW_NAMES.get(item['law'], item['law'])} ({where}): "
                f"max |P-hat| after 5 s {_pair(item.get('max_abs_p_hat_after_5s'), 4)}, final "
                f"{_pair(item.get('final_p_hat'), 4)}: {'drifts' if item['drifts'] else 'bounded'}")
    if "threshold" in item:
        return f"{_run_text(item['run'])} (threshold {item['threshold']:g} rad): " \
               f"{mark[item['holds']]}"
    if "ratio_fig8_to_fig6" in item:
        ratio = item["ratio_fig8_to_fig6"]
        return f"for scale, without actuator {_run_text(item['run'])}" + (
            f"; Fig 8 / Fig 6 = {ratio:.3g}" if ratio is not None else "")
    return json.dumps(item)


def write_report(reproduction: "Reproduction", path: Path) -> Path:
    """report.md: settings, configurations, claims, bounds, figures inline."""
    settings = settings_of(reproduction)
    entries = reproduction.entries
    held = [c for c in reproduction.claims if c["holds"]]
    lines = ["# Reproduction of the paper's Section 6", "",
             f"Arm start: {settings['init']}; t_end {settings['t_end']} s; communication step "
             f"{settings['step']} s; solver {settings['solver']}; {len(entries)} configurations "
             f"run in {settings['run_time_s']:.1f} s.", "",
             f"Claims holding: {len(held)} of {len(reproduction.claims)}.", "",
             "## Configurations", ""] + configurations_table(entries) + [
             "", "Errors are q - qd per joint (joint 1, joint 2); a diverged run's numbers are "
                 "up to its divergence.", "", "## Claims", ""]
    for claim in reproduction.claims:
        lines += claim_lines(claim)
    lines += ["## Bounds against the simulated means", "",
              "Time averages over 5 s .. t_end; (3.4) bounds mean S'KdS, (4.9) and (4.8) bound "
              "mean S'(Kd+d0/phi)S.", ""] + bounds_table(entries) + ["", "## Figures", ""]
    for e in entries:
        if e["status"] == "skipped":
            lines += [f"{e['title']}: {e['message']}", ""]
        else:
            lines += [f"![{e['title']}]({figure_name(e)})", ""]
    write_atomic(path, lambda temporary: temporary.write_text("\n".join(lines)))
    return path
