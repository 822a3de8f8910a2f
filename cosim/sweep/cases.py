"""The cases of a sweep: a cartesian grid of values and/or random samples with a seed.

    --grid vsc.phi=0.05,0.1,0.5      three values (each read as YAML, like --set)
    --sample 500 --uniform plant.m1=0.5,1.5 --normal plant.m2=1,0.1 --seed 1

Grid paths vary in the order given, the first slowest. With both a grid and samples, every
grid point is run with the same N samples (common random numbers). Samples are drawn with
``numpy.random.default_rng(seed)``: for each ``--uniform`` in the order given, N values,
then for each ``--normal``, N values; so the same arguments always give the same cases.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cosim.core.errors import SweepError
from cosim.loading.yamlsource import NumberLoader


@dataclass
class SweepPlan:
    """What to sweep; ``cases()`` turns it into a list of override dicts."""

    grid: list[tuple[str, list[Any]]] = field(default_factory=list)
    uniform: list[tuple[str, float, float]] = field(default_factory=list)
    normal: list[tuple[str, float, float]] = field(default_factory=list)
    samples: int | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        self.check()

    @property
    def swept(self) -> list[str]:
        """The swept paths, grid first, in the order given."""
        return [p for p, _ in self.grid] + [p for p, _, _ in self.uniform] + \
               [p for p, _, _ in self.normal]

    def check(self) -> None:
        """Raise SweepError for a plan that cannot make a sensible list of cases."""
        random = self.uniform or self.normal
        if self.samples is not None and self.samples < 1:
            raise SweepError(f"--sample must be >= 1, got {self.samples}")
        if random and self.samples is None:
            raise SweepError("--uniform/--normal need --sample N (how many cases to draw)")
        if self.samples is not None and not random:
            raise SweepError("--sample needs at least one --uniform or --normal PATH=a,b")
        if not self.grid and not random:
            raise SweepError("nothing to sweep: give --grid PATH=v1,v2,... or --sample N "
                             "with --uniform PATH=lo,hi")
        seen = set()
        for path in self.swept:
            if path in seen:
                raise SweepError(f"'{path}' is swept twice")
            seen.add(path)
        for path, lo, hi in self.uniform:
            if not lo < hi:
                raise SweepError(f"--uniform {path}: lo must be < hi, got {lo:g},{hi:g}")
        for path, _, sd in self.normal:
            if not sd > 0:
                raise SweepError(f"--normal {path}: sd must be > 0, got {sd:g}")

    def cases(self) -> list[dict[str, Any]]:
        """One ``{path: value}`` dict per case, in a fixed order."""
        points = [dict(zip([p for p, _ in self.grid], values))
                  for values in itertools.product(*[v for _, v in self.grid])]
        draws = self.draws()
        if not draws:
            return points
        return [{**point, **draw} for point in points for draw in draws]

    def draws(self) -> list[dict[str, float]]:
        """The random samples, one ``{path: value}`` dict each (none without --sample)."""
        if self.samples is None:
            return []
        rng = np.random.default_rng(self.seed)
        columns = {path: rng.uniform(lo, hi, self.samples) for path, lo, hi in self.uniform}
        columns.update({path: rng.normal(mean, sd, self.samples)
                        for path, mean, sd in self.normal})
        return [{path: float(values[i]) for path, values in columns.items()}
                for i in range(self.samples)]

    def describe(self) -> dict[str, Any]:
        """A JSON-able record of the plan (kept next to the table, checked by --resume)."""
        return {"grid": [[p, v] for p, v in self.grid],
                "uniform": [list(u) for u in self.uniform],
                "normal": [list(n) for n in self.normal],
                "samples": self.samples, "seed": self.seed}


def split_top_level(text: str) -> list[str]:
    """Split at commas outside brackets: ``0.1,[1, 2],3`` -> ``0.1``, ``[1, 2]``, ``3``."""
    parts, depth, current = [], 0, []
    for char in text:
        if char in "[{":
            depth += 1
        elif char in "]}":
            depth -= 1
        if char == "," and depth == 0:
            parts.append("".join(current))
            current = []
        else:
            current.append(char)
    parts.append("".join(current))
    return [p.strip() for p in parts]


def _path_and_rest(text: str, option: str) -> tuple[str, str]:
    if "=" not in text:
        raise SweepError(f"{option} expects PATH=..., got '{text}'")
    path, rest = text.split("=", 1)
    path = path.strip()
    parts = path.split(".")
    if len(parts) < 2 or not all(parts):
        raise SweepError(f"{option} {path}: expected <block>.<param> or simulation.<key>")
    return path, rest


def parse_grid(text: str) -> tuple[str, list[Any]]:
    """``PATH=v1,v2,...`` -> (path, values); each value read as YAML like ``--set``."""
    path, rest = _path_and_rest(text, "--grid")
    raw = split_top_level(rest)
    if not all(raw):
        raise SweepError(f"--grid {path}: empty value in '{rest}'")
    values = []
    for item in raw:
        try:
            values.append(yaml.load(item, Loader=NumberLoader))
        except yaml.YAMLError:
            raise SweepError(f"--grid {path}: cannot read value '{item}'") from None
    return path, values


def parse_pair(text: str, option: str) -> tuple[str, float, float]:
    """``PATH=a,b`` with two numbers (lo,hi for --uniform; mean,sd for --normal)."""
    path, rest = _path_and_rest(text, option)
    raw = split_top_level(rest)
    try:
        a, b = (float(v) for v in raw)
    except ValueError:
        raise SweepError(f"{option} {path}: expected two numbers a,b, got '{rest}'") from None
    if not (np.isfinite(a) and np.isfinite(b)):
        raise SweepError(f"{option} {path}: values must be finite, got '{rest}'")
    return path, a, b


def check_paths(diagram: str | Path, paths: list[str]) -> None:
    """Raise SweepError for a swept path that names no block, parameter or setting.

    FMU blocks take parameters their model description defines, so only their block name
    is checked here; a bad value still shows up as a failed case.
    """
    from cosim.core.settings import SimulationSettings
    from cosim.loading.library import library_classes
    from cosim.loading.yamlsource import load_yaml

    data, _ = load_yaml(diagram)
    library = library_classes()
    entries = data.get("blocks") if isinstance(data, dict) else None
    entries = entries if isinstance(entries, dict) else {}
    settings = list(SimulationSettings.__dataclass_fields__)
    for path in paths:
        head, key = path.split(".")[:2]
        if head == "simulation":
            if key not in settings:
                raise SweepError(f"{path}: no setting '{key}' (settings: {', '.join(settings)})")
            continue
        if head not in entries:
            raise SweepError(f"{path}: no block '{head}' in {diagram} "
                             f"(blocks: {', '.join(map(str, entries))})")
        cls = library.get(entries[head].get("type")) \
            if isinstance(entries[head], dict) else None
        if cls is not None and cls.param_spec(key) is None:
            names = ", ".join(p.name for p in cls.params)
            raise SweepError(f"{path}: block '{head}' ({cls.type_name}) has no parameter "
                             f"'{key}' (parameters: {names})")
