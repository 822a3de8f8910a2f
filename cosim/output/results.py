"""Results of a run: time, recorded signals as arrays by name, and the summary."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cosim.core.errors import CosimError
from cosim.core.signals import parse_signal


@dataclass
class Results:
    """Recorded signals on the communication grid.

    ``results["plant.q"]`` is an array (samples, 2); ``results["plant.q[1]"]`` one column;
    ``results.time`` the sample times in s. ``summary`` holds status, timing and metrics.
    """

    time: np.ndarray
    signals: dict[str, np.ndarray]
    summary: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.signals:
            return self.signals[name]
        ref = parse_signal(name)
        whole = f"{ref.block}.{ref.port}"
        if whole not in self.signals:
            raise KeyError(f"signal '{name}' was not recorded (recorded: "
                           f"{', '.join(self.signals)})")
        values = self.signals[whole]
        if not ref.is_slice:
            return values
        if ref.stop == ref.start + 1:
            return values[:, ref.start]
        return values[:, ref.start:ref.stop]

    def __contains__(self, name: str) -> bool:
        try:
            self[name]
        except (KeyError, CosimError):
            return False
        return True

    @property
    def status(self) -> str:
        return self.summary.get("status", "ok")

    def columns(self) -> tuple[list[str], np.ndarray]:
        """Column names (``time``, then ``<block>.<port>[i]``) and the table."""
        names = ["time"]
        parts = [self.time[:, None]]
        for signal, values in self.signals.items():
            names += [f"{signal}[{i}]" for i in range(values.shape[1])]
            parts.append(values)
        return names, np.hstack(parts)

    def write_csv(self, path: Path) -> None:
        names, table = self.columns()
        np.savetxt(path, table, delimiter=",", header=",".join(names), comments="", fmt="%.12g")

    def write_summary(self, path: Path) -> None:
        path.write_text(json.dumps(self.summary, indent=2, default=jsonable) + "\n")


def jsonable(value: Any) -> Any:
    """A numpy scalar or array as the Python number or list JSON can hold (``json.dumps``'s
    ``default``)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


def assemble(names: list[str], time: list[float] | np.ndarray, wiring,
             records: list[list[list[list[float]]]], recorded: list[tuple[int, int, slice]]
             ) -> Results:
    """Build Results from per-step records (per block, per port, the output list)."""
    signals = {}
    for name, (block, port, elements) in zip(names, recorded):
        size = len(range(*elements.indices(wiring.blocks[block].output_ports[port].size)))
        if records:
            values = np.array([row[block][port][elements] for row in records], dtype=float)
        else:
            values = np.zeros((0, size))
        signals[name] = values.reshape(len(records), size)
    return Results(time=np.asarray(time, dtype=float), signals=signals)
