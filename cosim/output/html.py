"""HTML views of results for notebooks: status, time span, signals with units, metrics."""
from __future__ import annotations

from html import escape
from typing import Any


def _table(rows: list[tuple[str, ...]], header: tuple[str, ...]) -> str:
    """A small HTML table."""
    head = "".join(f"<th style='text-align:left'>{escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td style='text-align:left'>{escape(c)}</td>"
                                    for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _numbers(values: Any) -> str:
    """A metric's values as short numbers."""
    if values is None:
        return "n/a"
    return ", ".join(f"{v:.4g}" for v in values)


def results_html(results) -> str:
    """The HTML repr of a ``Results``."""
    summary = results.summary
    status = escape(results.status)
    if summary.get("message"):
        status += f": {escape(summary['message'])}"
    how = ", ".join(escape(str(summary[k])) for k in ("solver", "engine", "coupling")
                    if summary.get(k))
    signals = _table([(name, str(values.shape[1]), results.units.get(name, ""))
                      for name, values in results.signals.items()],
                     ("signal", "elements", "unit"))
    estimate = summary.get("error_estimate") or {}
    errors = estimate.get("signals") or {}
    if estimate.get("max_abs_error") is not None and errors:
        worst = max(errors, key=errors.get)
        unit = results.units.get(worst, "")
        how += (f"; estimated error {errors[worst]:.2g}{' ' + unit if unit else ''} "
                f"(largest, in {worst}) by step halving")
    metrics = summary.get("metrics") or {}
    metric_table = _table([(name, _numbers(values)) for name, values in metrics.items()],
                          ("metric", "per element")) if metrics else ""
    return (f"<div><b>Results</b>: {status}; t = {escape(results.time_span())}, "
            f"{len(results.time)} samples" + (f" ({how})" if how else "") +
            f"{signals}{metric_table}</div>")
