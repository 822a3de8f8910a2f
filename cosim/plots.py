"""Plots of recorded signals, as a diagram's ``plots:`` section asks for them.

    plots:
      tracking: {signals: [reference.qbar], title: "Joint position errors",
                 ylabel: "error (rad)", labels: ["joint 1", "joint 2"]}

Each plot is ``<name>.png``. Element i of a signal is drawn with line style i (solid,
dotted, dashed, dash-dot), so joint 1 is solid and joint 2 dotted as in the paper.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .errors import DiagramError

LINE_STYLES = ("-", ":", "--", "-.")


def check_plots(entries: Any, diagram) -> dict[str, dict[str, Any]]:
    """Validate the ``plots`` section against the diagram's outputs."""
    from .diagram import resolve_output

    if not isinstance(entries, dict):
        raise DiagramError("plots: expected a mapping of plot names to {signals: [...]}")
    checked = {}
    for name, spec in entries.items():
        if not isinstance(spec, dict) or not isinstance(spec.get("signals"), list):
            raise DiagramError(f"plots: '{name}' needs a list 'signals'")
        unknown = set(spec) - {"signals", "title", "ylabel", "labels"}
        if unknown:
            raise DiagramError(f"plots: '{name}' has unknown key(s) {', '.join(sorted(unknown))}")
        for signal in spec["signals"]:
            try:
                resolve_output(diagram, signal)
            except DiagramError as error:
                raise DiagramError(f"plots: '{name}': {error.message}") from None
        checked[name] = dict(spec)
    return checked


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
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best", fontsize=8)


def write_plots(plots: dict[str, dict[str, Any]], results, folder: Path) -> list[Path]:
    """Write one PNG per plot into ``folder``; return their paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for name, spec in plots.items():
        figure, axes = plt.subplots(figsize=(7, 3.6), dpi=110)
        plot_signals(axes, results, spec["signals"], spec.get("labels"))
        axes.set_xlabel("time (s)")
        axes.set_ylabel(spec.get("ylabel", ""))
        axes.set_title(spec.get("title", name))
        figure.tight_layout()
        path = folder / f"{name}.png"
        figure.savefig(path)
        plt.close(figure)
        written.append(path)
    return written
