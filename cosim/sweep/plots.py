"""Plots of a sweep's table: a metric against one swept parameter, or over two.

A metric is a table column (``rms_error[0]``) or a metric name (``rms_error``: the largest
of its elements). Over two parameters a grid gives a heat map of cells (D marks a diverged
case, F a failed one); random samples give a scatter coloured by the metric. Cases that
diverged or failed have no metric value and are drawn as their own markers.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from cosim.core.errors import SweepError
from cosim.sweep.table import numbers

MAX_GROUPS = 8         # lines in a metric-vs-parameter plot before it becomes a scatter


def check_metric_name(metric: str, names: list[str]) -> None:
    """Raise SweepError unless ``metric`` is one of ``names`` or ``name[i]`` of one."""
    base = metric.split("[", 1)[0]
    if base not in names:
        raise SweepError(f"--plot {metric}: no metric '{base}' in the diagram "
                         f"(metrics: {', '.join(names) or 'none'})")


def metric_values(rows: list[dict[str, str]], metric: str) -> np.ndarray:
    """The metric per row (NaN where a case has none); a bare name is the max over elements."""
    columns = list(rows[0]) if rows else []
    if metric in columns:
        return np.array(numbers(rows, metric))
    elements = [c for c in columns if c.startswith(metric + "[")]
    if not elements:
        available = sorted({c.split("[", 1)[0] for c in columns if "[" in c})
        raise SweepError(f"no metric '{metric}' in the table (metrics: "
                         f"{', '.join(available) or 'none'})")
    table = np.array([numbers(rows, c) for c in elements])
    return table.max(axis=0)                    # NaN where any element is missing


def _axis(rows: list[dict[str, str]], parameter: str, swept: list[str]) -> list[str]:
    if parameter not in swept:
        raise SweepError(f"'{parameter}' is not swept (swept: {', '.join(swept)})")
    return [row[parameter] for row in rows]


def _label(metric: str) -> str:
    return metric if "[" in metric else f"{metric} (max over elements)"


def _positions(texts: list[str]) -> tuple[list[str], dict[str, int]]:
    """Distinct values in numeric order where they are numbers, else in order seen."""
    distinct = list(dict.fromkeys(texts))
    try:
        distinct.sort(key=float)
    except ValueError:
        pass
    return distinct, {v: i for i, v in enumerate(distinct)}


def _as_numbers(texts: list[str]) -> np.ndarray | None:
    try:
        return np.array([float(t) for t in texts])
    except ValueError:
        return None


def plot_metric(rows: list[dict[str, str]], metric: str, parameter: str, path: Path,
                swept: list[str]) -> Path:
    """``metric`` against ``parameter``; one line per combination of the other grid values."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    values = metric_values(rows, metric)
    xs = _as_numbers(_axis(rows, parameter, swept))
    if xs is None:
        raise SweepError(f"'{parameter}' has values that are not numbers; use --y for a map")
    others = [p for p in swept if p != parameter]
    groups: dict[str, list[int]] = {}
    for i, row in enumerate(rows):
        groups.setdefault(", ".join(f"{p}={row[p]}" for p in others), []).append(i)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    if len(groups) <= MAX_GROUPS:
        for label, members in groups.items():
            order = sorted(members, key=lambda i: xs[i])
            if not np.isfinite(values[order]).any():
                continue                       # every case of this line diverged or failed
            ax.plot(xs[order], values[order], "o-", label=label or None, markersize=4)
    else:
        ax.plot(xs, values, ".", alpha=0.6)
    _mark_unfinished(ax, rows, xs)
    finite = values[np.isfinite(values)]
    if len(finite) and finite.min() > 0 and finite.max() / finite.min() >= 20:
        ax.set_yscale("log")
    if xs.min() > 0 and xs.max() / xs.min() >= 50:
        ax.set_xscale("log")
    ax.set_xlabel(parameter)
    ax.set_ylabel(_label(metric))
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    return _save(fig, path)


def _mark_unfinished(ax, rows: list[dict[str, str]], xs: np.ndarray) -> None:
    """Diverged (red x) and failed (black +) cases along the bottom of the axes."""
    transform = ax.get_xaxis_transform()
    for status, marker, colour in (("diverged", "x", "tab:red"), ("failed", "+", "black")):
        at = [xs[i] for i, row in enumerate(rows) if row["status"] == status]
        if at:
            ax.plot(at, [0.03] * len(at), marker, color=colour, transform=transform,
                    markersize=9, linestyle="none", label=f"{status} ({len(at)})")


def plot_heatmap(rows: list[dict[str, str]], metric: str, x: str, y: str, path: Path,
                 swept: list[str], grid: list[str]) -> Path:
    """``metric`` over ``x`` and ``y``: cells when both are ``--grid`` paths, else (random
    samples) a scatter coloured by the metric."""
    if x == y:
        raise SweepError(f"--x and --y are both '{x}'")
    values = metric_values(rows, metric)
    xt, yt = _axis(rows, x, swept), _axis(rows, y, swept)
    if x in grid and y in grid:
        return _cells(rows, values, metric, (x, xt), (y, yt), path)
    return _scatter(rows, values, metric, (x, xt), (y, yt), path)


def _norm(values: np.ndarray):
    from matplotlib.colors import LogNorm, Normalize

    finite = values[np.isfinite(values)]
    if len(finite) and finite.min() > 0 and finite.max() / finite.min() >= 20:
        return LogNorm(finite.min(), finite.max())
    return Normalize(*(finite.min(), finite.max()) if len(finite) else (0, 1))


def heat_grid(rows: list[dict[str, str]], values: np.ndarray, xt: list[str], yt: list[str]):
    """Cells of a heat map: x and y values, the grid of values (rows y, columns x; a cell
    with several cases holds their worst, i.e. largest, value) and the marks of cells with
    diverged (D) or failed (F) cases."""
    xs, xi = _positions(xt)
    ys, yi = _positions(yt)
    grid = np.full((len(ys), len(xs)), np.nan)
    marks: dict[tuple[int, int], set[str]] = {}
    for row, value, a, b in zip(rows, values, xt, yt):
        cell = (yi[b], xi[a])
        if row["status"] != "ok":
            marks.setdefault(cell, set()).add("D" if row["status"] == "diverged" else "F")
        elif math.isfinite(value):
            grid[cell] = value if math.isnan(grid[cell]) else max(grid[cell], value)
    return xs, ys, grid, marks


def _cells(rows, values, metric, x, y, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (xname, xt), (yname, yt) = x, y
    xs, ys, grid, marks = heat_grid(rows, values, xt, yt)
    fig, ax = plt.subplots(figsize=(1.1 * len(xs) + 2.5, 0.6 * len(ys) + 2))
    image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto",
                      cmap="viridis", norm=_norm(grid))
    for (r, c), kinds in marks.items():
        ax.add_patch(plt.Rectangle((c - 0.5, r - 0.5), 1, 1, facecolor="lightgrey",
                                   edgecolor="tab:red", hatch="//", linewidth=1.5))
        ax.text(c, r, "".join(sorted(kinds)), ha="center", va="center", color="tab:red",
                fontsize=11, fontweight="bold")
    if grid.size <= 150:
        for (r, c), value in np.ndenumerate(grid):
            if math.isfinite(value) and (r, c) not in marks:
                shade = image.norm(value)
                ax.text(c, r, f"{value:.2g}", ha="center", va="center", fontsize=8,
                        color="black" if shade > 0.6 else "white")
    ax.set_xticks(range(len(xs)), xs)
    ax.set_yticks(range(len(ys)), ys)
    ax.set_xlabel(xname)
    ax.set_ylabel(yname)
    ax.set_title(f"{_label(metric)}  (D: diverged, F: failed)", fontsize=10)
    fig.colorbar(image, ax=ax)
    return _save(fig, path)


def _scatter(rows, values, metric, x, y, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (xname, xt), (yname, yt) = x, y
    xs, ys = _as_numbers(xt), _as_numbers(yt)
    if xs is None or ys is None:
        raise SweepError(f"'{xname}' or '{yname}' has values that are not numbers")
    ok = np.isfinite(values)
    fig, ax = plt.subplots(figsize=(7, 5.5))
    shown = ax.scatter(xs[ok], ys[ok], c=values[ok], cmap="viridis", s=18,
                       norm=_norm(values))
    fig.colorbar(shown, ax=ax, label=_label(metric))
    for status, marker, colour in (("diverged", "x", "tab:red"), ("failed", "+", "black")):
        at = [i for i, row in enumerate(rows) if row["status"] == status]
        if at:
            ax.plot(xs[at], ys[at], marker, color=colour, linestyle="none",
                    label=f"{status} ({len(at)})")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax.set_xlabel(xname)
    ax.set_ylabel(yname)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
