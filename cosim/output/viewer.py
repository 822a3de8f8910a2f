"""Signals of finished runs drawn from their folders, without running again (``cosim plot``).

One run: each signal against time (element i in line style i). Several runs: the same
signals overlaid, one colour per run. ``diff``: run A minus run B (B interpolated onto
A's times when the grids differ). Signals of different units go on separate panels, each
labelled with its unit; ``log`` draws the magnitude on a logarithmic axis (a tracking
error's steady state beside its start-up transient).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosim.core.errors import RunFolderError, UsageError
from cosim.output.plots import LINE_STYLES, mark_events
from cosim.output.results import Results


@dataclass(frozen=True)
class Run:
    """A finished run: the label it is drawn with and its results."""

    label: str
    results: Results
    folder: Path


def read_runs(folders: list[str | Path]) -> list[Run]:
    """Each folder's results, labelled with the folder's name (its path if names repeat)."""
    paths = [Path(f) for f in folders]
    names = [p.name or str(p) for p in paths]
    labels = names if len(set(names)) == len(names) else [str(p) for p in paths]
    return [Run(label, Results.read(path), path) for label, path in zip(labels, paths)]


def check_signals(runs: list[Run], signals: list[str]) -> None:
    """Every signal must be recorded in every run (RunFolderError naming what was)."""
    for run in runs:
        for signal in signals:
            try:
                known = signal in run.results
            except Exception:           # a malformed name: parse_signal's own error
                known = False
            if not known:
                raise RunFolderError(f"{run.folder}: signal '{signal}' was not recorded "
                                     f"(recorded: {', '.join(run.results.signals)})")


def _columns(results: Results, signal: str) -> np.ndarray:
    """The signal as a 2-D array (samples, elements)."""
    values = np.asarray(results[signal], dtype=float)
    return values[:, None] if values.ndim == 1 else values


def _element_names(results: Results, signal: str) -> list[str]:
    """``plant.q[0]``, ``plant.q[1]`` (or the one name of an element)."""
    width = _columns(results, signal).shape[1]
    if "[" in signal and width == 1:
        return [signal]
    return [f"{signal}[{i}]" for i in range(width)]


def difference(a: Results, b: Results, signal: str) -> np.ndarray:
    """Signal of run a minus the same signal of run b, on a's times."""
    va, vb = _columns(a, signal), _columns(b, signal)
    if va.shape[1] != vb.shape[1]:
        raise RunFolderError(f"signal '{signal}' has {va.shape[1]} element(s) in one run "
                             f"and {vb.shape[1]} in the other")
    if len(a.time) == len(b.time) and np.array_equal(a.time, b.time):
        return va - vb
    inside = (a.time >= b.time[0]) & (a.time <= b.time[-1])
    result = np.full_like(va, np.nan)
    for i in range(va.shape[1]):
        result[inside, i] = va[inside, i] - np.interp(a.time[inside], b.time, vb[:, i])
    return result


def _panels(runs: list[Run], signals: list[str]) -> dict[str, list[str]]:
    """The signals grouped by unit, in the order given (one panel per unit)."""
    groups: dict[str, list[str]] = {}
    for signal in signals:
        groups.setdefault(runs[0].results.unit(signal), []).append(signal)
    return groups


def plot_runs(runs: list[Run], signals: list[str], path: Path, *,
              t_from: float | None = None, t_to: float | None = None, log: bool = False,
              diff: bool = False) -> Path:
    """Draw ``signals`` of ``runs`` (overlaid, or the first minus the second if ``diff``)
    from ``t_from`` to ``t_to`` into ``path`` (PNG, SVG or PDF by its suffix)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    check_signals(runs, signals)
    if diff and len(runs) != 2:
        raise UsageError("cosim plot: --diff takes two run folders")
    groups = _panels(runs, signals)
    figure, panels = plt.subplots(len(groups), 1, figsize=(7, 1.2 + 2.6 * len(groups)),
                                  dpi=110, sharex=True, squeeze=False)
    drawn = runs[:1] if diff else runs
    for axes, (unit, members) in zip(panels[:, 0], groups.items()):
        count = 0
        for r, run in enumerate(drawn):
            results = run.results
            window = _window(results.time, t_from, t_to)
            for s, signal in enumerate(members):
                values = difference(results, runs[1].results, signal) if diff \
                    else _columns(results, signal)
                for i, name in enumerate(_element_names(results, signal)):
                    y = np.abs(values[window, i]) if log else values[window, i]
                    colour = f"C{r if len(drawn) > 1 else s}" if len(drawn) > 1 or \
                        len(members) > 1 else "k"
                    label = name if len(drawn) == 1 else f"{run.label}: {name}"
                    axes.plot(results.time[window], y, LINE_STYLES[i % len(LINE_STYLES)],
                              color=colour, linewidth=1.0, label=label)
                    count += 1
        if not diff:
            for run in drawn:
                count += mark_events(axes, run.results, t_from, t_to) > 0
        if log:
            axes.set_yscale("log")
        what = members[0] if len(members) == 1 else "value"
        what = f"{what}, A - B" if diff else what
        axes.set_ylabel(("|" + what + "|" if log else what) + (f" ({unit})" if unit else ""))
        axes.grid(True, alpha=0.3, which="both" if log else "major")
        axes.legend(loc="best", fontsize=8, ncol=2 if count > 6 else 1)
    panels[-1, 0].set_xlabel("time (s)")
    title = (f"{runs[0].label} minus {runs[1].label}" if diff
             else " vs ".join(r.label for r in runs))
    panels[0, 0].set_title(title, fontsize=10)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
    return path


def _window(time: np.ndarray, t_from: float | None, t_to: float | None) -> np.ndarray:
    """The samples with t_from <= t <= t_to (a UsageError if there are none)."""
    low = -np.inf if t_from is None else t_from
    high = np.inf if t_to is None else t_to
    window = (time >= low) & (time <= high)
    if not window.any():
        asked = " and ".join(f"{name} {value:g}" for name, value in
                             (("--from", t_from), ("--to", t_to)) if value is not None)
        raise UsageError(f"cosim plot: no samples with {asked} (the run spans "
                         f"{time[0]:g}..{time[-1]:g} s)")
    return window
