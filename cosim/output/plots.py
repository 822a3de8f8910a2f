"""Plots of recorded signals, as a diagram's ``plots:`` section asks for them.

    plots:
      tracking: {signals: [reference.qbar], title: "Joint position errors",
                 ylabel: "error (rad)", labels: ["joint 1", "joint 2"]}

Each plot is ``<name>.png``. Element i of a signal is drawn with line style i (solid,
dotted, dashed, dash-dot), so joint 1 is solid and joint 2 dotted as in the paper. Without
a ``ylabel`` the axis is labelled with the signals' unit. Where the start-up transient
hides the rest (the last three quarters of the run span less than 1/8 of the whole
range: figure2's 3.6e-4 rad steady-state error under a 0.03 rad transient), a second
panel shows the steady state zoomed.

A plot with ``kind: xy`` draws paths in a plane instead: curve i is ``y[i]`` against
``x[i]``, each a one-element signal (quoted in YAML: brackets), on equal axis scales:

    path: {kind: xy, x: ["path.xd[0]", "hand.x[0]"], y: ["path.xd[1]", "hand.x[1]"],
           labels: [desired, actual], xlabel: "x (m)", ylabel: "y (m)"}
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cosim.core.errors import DiagramError
from cosim.output.folder import confined, plain_file_name, write_atomic

LINE_STYLES = ("-", ":", "--", "-.")
#: the steady state starts this fraction of the run after its start (5 s of 20)
STEADY_FROM = 0.25
#: a zoomed panel is added when the whole range is more than this times the steady range
ZOOM_RATIO = 8.0


def check_plots(entries: Any, diagram) -> dict[str, dict[str, Any]]:
    """Validate the ``plots`` section against the diagram's outputs."""
    from cosim.core.diagram import resolve_output

    if not isinstance(entries, dict):
        raise DiagramError("plots: expected a mapping of plot names to {signals: [...]}")
    checked = {}
    for name, spec in entries.items():
        if not isinstance(name, str) or not plain_file_name(name):
            raise DiagramError(f"plots: {name!r}: a plot's name is its file name "
                               f"(<name>.png in the output folder): letters, digits, '-', "
                               f"'_', no '/' and no leading '.'")
        if isinstance(spec, dict) and spec.get("kind", "time") != "time":
            checked[name] = check_xy_plot(name, spec, diagram)
            continue
        if not isinstance(spec, dict) or not isinstance(spec.get("signals"), list):
            raise DiagramError(f"plots: '{name}' needs a list 'signals'")
        unknown = set(spec) - {"kind", "signals", "title", "ylabel", "labels"}
        if unknown:
            raise DiagramError(f"plots: '{name}' has unknown key(s) {', '.join(sorted(unknown))}")
        for signal in spec["signals"]:
            try:
                resolve_output(diagram, signal)
            except DiagramError as error:
                raise DiagramError(f"plots: '{name}': {error.message}") from None
        checked[name] = dict(spec)
    return checked


def check_xy_plot(name: str, spec: dict[str, Any], diagram) -> dict[str, Any]:
    """Validate a ``kind: xy`` plot: lists ``x`` and ``y`` of one-element signals, paired."""
    from cosim.core.diagram import resolve_output

    if spec["kind"] != "xy":
        raise DiagramError(f"plots: '{name}': kind must be time or xy, got {spec['kind']!r}")
    unknown = set(spec) - {"kind", "x", "y", "title", "xlabel", "ylabel", "labels"}
    if unknown:
        raise DiagramError(f"plots: '{name}' has unknown key(s) {', '.join(sorted(unknown))}")
    axes = {}
    for key in ("x", "y"):
        value = spec.get(key)
        axes[key] = [value] if isinstance(value, str) else value
        if not isinstance(axes[key], list) or not axes[key]:
            raise DiagramError(f"plots: '{name}' (kind xy) needs '{key}': a signal or a list "
                               f"of signals like block.port[0]")
    if len(axes["x"]) != len(axes["y"]):
        raise DiagramError(f"plots: '{name}': 'x' has {len(axes['x'])} signal(s), 'y' has "
                           f"{len(axes['y'])}; they are drawn in pairs")
    for signal in axes["x"] + axes["y"]:
        try:
            block, port, elements = resolve_output(diagram, signal)
        except DiagramError as error:
            raise DiagramError(f"plots: '{name}': {error.message}") from None
        size = diagram.blocks[block].output_ports[
            diagram.blocks[block].output_index(port)].size
        if len(range(*elements.indices(size))) != 1:
            raise DiagramError(f"plots: '{name}': '{signal}' has more than one element; "
                               f"an xy plot takes one element per axis, like {block}.{port}[0]")
    return dict(spec, x=axes["x"], y=axes["y"])


def plot_paths(axes, results, xs: list[str], ys: list[str],
               labels: list[str] | None = None) -> None:
    """Draw each signal of ``ys`` against the paired signal of ``xs`` on ``axes``."""
    for i, (x, y) in enumerate(zip(xs, ys)):
        label = labels[i] if labels and i < len(labels) else f"{y} vs {x}"
        axes.plot(np.ravel(results[x]), np.ravel(results[y]), LINE_STYLES[i % len(LINE_STYLES)],
                  color=f"C{i}", label=label, linewidth=1.0)
    axes.set_aspect("equal", adjustable="datalim")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best", fontsize=8)


#: at most this many event markers per panel (a Zeno run has hundreds at one spot)
MAX_EVENT_MARKERS = 500


def mark_events(axes, results, t_from: float | None = None,
                t_to: float | None = None) -> int:
    """A thin vertical line at each event of a hybrid run (``results.events``) between
    t_from and t_to (s); returns how many were drawn."""
    times = [e[0] for e in getattr(results, "events", [])
             if (t_from is None or e[0] >= t_from) and (t_to is None or e[0] <= t_to)]
    times = sorted(set(times))[:MAX_EVENT_MARKERS]
    for n, t in enumerate(times):
        axes.axvline(t, color="tab:red", linestyle=":", linewidth=0.7, alpha=0.7,
                     label=f"events ({len(times)})" if n == 0 else None)
    return len(times)


def plot_signals(axes, results, signals: list[str], labels: list[str] | None = None) -> None:
    """Draw each element of each signal on ``axes`` against time."""
    colors = ("C0", "C1", "C2", "C3", "C4", "C5")
    count = 0
    for s, signal in enumerate(signals):
        values = np.asarray(results[signal])
        if values.ndim == 1:
            values = values[:, None]
        for i in range(values.shape[1]):
            label = labels[count] if labels and count < len(labels) else f"{signal}[{i}]"
            axes.plot(results.time, values[:, i], LINE_STYLES[i % len(LINE_STYLES)],
                      color=colors[s % len(colors)] if len(signals) > 1 else "k", label=label,
                      linewidth=1.0)
            count += 1
    mark_events(axes, results)
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best", fontsize=8)


def unit_label(results, signals: list[str]) -> str:
    """``(rad)`` when every signal has the same unit, else "" (units from the ports)."""
    units = {results.unit(s) if hasattr(results, "unit") else "" for s in signals}
    return f"({units.pop()})" if len(units) == 1 and "" not in units else ""


def steady_state_start(time: np.ndarray, values: np.ndarray) -> float | None:
    """The time the steady state is taken from, if the start-up transient hides it (the
    whole range more than ``ZOOM_RATIO`` times the range after it), else None."""
    if len(time) < 8:
        return None
    start = time[0] + STEADY_FROM * (time[-1] - time[0])
    values = np.asarray(values, dtype=float).reshape(len(time), -1)
    if not np.all(np.isfinite(values)):
        return None
    tail = values[time >= start]
    whole = np.ptp(values, axis=0).max()
    steady = np.ptp(tail, axis=0).max()
    return float(start) if whole > ZOOM_RATIO * max(steady, 1e-300) and whole > 0 else None


def zoom_to_steady_state(axes, results, signals: list[str], labels: list[str] | None,
                         start: float, title: str = "steady state, t >= {start:g} s, zoomed"
                         ) -> None:
    """Draw ``signals`` on ``axes`` from ``start`` on, scaled to the steady state."""
    plot_signals(axes, results, signals, labels)
    axes.set_xlim(start, results.time[-1])
    window = results.time >= start
    values = np.hstack([np.asarray(results[s]).reshape(len(results.time), -1)[window]
                        for s in signals])
    low, high = values.min(), values.max()
    margin = 0.08 * (high - low) or abs(high) or 1.0
    axes.set_ylim(low - margin, high + margin)
    axes.set_title(title.format(start=start), fontsize=9, loc="left")
    axes.get_legend().remove()


def _time_figure(plt, results, spec: dict[str, Any]):
    """A time plot, with a zoomed steady-state panel below when the transient hides it."""
    signals = spec["signals"]
    values = np.hstack([np.asarray(results[s]).reshape(len(results.time), -1)
                        for s in signals])
    start = steady_state_start(results.time, values)
    ylabel = spec.get("ylabel") or unit_label(results, signals)
    if start is None:
        figure, axes = plt.subplots(figsize=(7, 3.6), dpi=110)
        panels = [axes]
    else:
        figure, panels = plt.subplots(2, 1, figsize=(7, 5.6), dpi=110,
                                      gridspec_kw={"height_ratios": [1.4, 1]})
        zoom_to_steady_state(panels[1], results, signals, spec.get("labels"), start)
        panels[1].set_ylabel(ylabel)
    axes = panels[0]
    plot_signals(axes, results, signals, spec.get("labels"))
    if start is not None:
        axes.axvspan(start, results.time[-1], color="0.5", alpha=0.08, linewidth=0)
    for panel in panels:
        panel.set_xlabel("time (s)")
    axes.set_ylabel(ylabel)
    return figure, axes


def write_plots(plots: dict[str, dict[str, Any]], results, folder: Path) -> list[Path]:
    """Write one PNG per plot into ``folder``; return their paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for name, spec in plots.items():
        if spec.get("kind") == "xy":
            figure, axes = plt.subplots(figsize=(5.6, 5.6), dpi=110)
            plot_paths(axes, results, spec["x"], spec["y"], spec.get("labels"))
            axes.set_xlabel(spec.get("xlabel") or unit_label(results, spec["x"]))
            axes.set_ylabel(spec.get("ylabel") or unit_label(results, spec["y"]))
        else:
            figure, axes = _time_figure(plt, results, spec)
        axes.set_title(spec.get("title", name))
        figure.tight_layout()
        path = confined(folder, f"{name}.png")
        write_atomic(path, lambda temporary: figure.savefig(temporary, format="png"))
        plt.close(figure)
        written.append(path)
    return written
