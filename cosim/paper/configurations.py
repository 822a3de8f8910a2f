"""The paper's configurations (Figures 4-13 and the discontinuous law) and the records of a
reproduction: what to run (``ReproduceOptions``), one configuration's run (``Outcome``),
and the whole reproduction (``Reproduction``). Data only: light to import (the CLI builds
its options from it), shared by ``reproduce`` (which runs) and ``report`` (which writes).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

from cosim.paper import INITS  # noqa: F401  (the paper's own name for it, kept here too)

if TYPE_CHECKING:
    from cosim.core.diagram import Diagram
    from cosim.output.results import Results

#: where the paper's diagrams live (the repository's diagrams/paper)
PAPER_DIAGRAMS = Path(__file__).resolve().parents[2] / "diagrams" / "paper"
#: the start-up transient is over by then (s): errors and averages are taken from here on
SETTLED_AFTER = 5.0




@dataclass(frozen=True)
class Configuration:
    """One run of the reproduction: its diagram file's stem and the paper's figure number."""

    name: str
    figure: int | None

    @property
    def aliases(self) -> set[str]:
        """What --only accepts for it: the name, and for a figure 10: 10, fig10."""
        if self.figure is None:
            return {self.name}
        return {self.name, str(self.figure), f"fig{self.figure}", f"fig{self.figure:02d}"}

    @property
    def label(self) -> str:
        return f"Fig {self.figure}" if self.figure is not None else self.name


CONFIGURATIONS: tuple[Configuration, ...] = (
    Configuration("fig04_switching_sigma", 4),
    Configuration("fig05_switching_sigma_actuator", 5),
    Configuration("fig06_continuous_vsc_phi0.1", 6),
    Configuration("fig07_continuous_vsc_phi10", 7),
    Configuration("fig08_continuous_vsc_phi0.1_actuator", 8),
    Configuration("fig09_continuous_vsc_phi10_actuator", 9),
    Configuration("fig10_combination_phi0.1", 10),
    Configuration("fig11_combination_phi10", 11),
    Configuration("fig12_combination_phi0.1_actuator", 12),
    Configuration("fig13_combination_phi10_actuator", 13),
    Configuration("discontinuous", None),
    Configuration("discontinuous_actuator", None),
)


@dataclass
class ReproduceOptions:
    """What to run and how; None keeps each diagram's own setting. Times in s."""

    out: Path | str = Path("runs/paper")
    init: str = "rest"                 # rest (q = q' = 0) or trajectory (on qd, qd' at t0)
    t_end: float | None = None
    step: float | None = None
    solver: str | None = None          # cosim or monolithic
    only: Sequence[str] = ()           # figure numbers or configuration names; () runs all
    diagrams: Path | str = PAPER_DIAGRAMS
    write_runs: bool = True            # each configuration's results.csv and summary.json
    force: bool = False                # write into an ``out`` that holds files (--force)
    progress: bool = True              # a progress bar for a configuration that runs long


@dataclass
class Outcome:
    """One configuration's run: its claims.json entry, results and diagram."""

    config: Configuration
    entry: dict[str, Any]
    results: Results | None
    diagram: Diagram


@dataclass
class Reproduction:
    options: ReproduceOptions
    outcomes: list[Outcome]
    claims: list[dict[str, Any]]
    run_time_s: float = 0.0            # running the configurations (s)
    wall_time_s: float = 0.0           # everything, writing included (s)
    written: list[Path] = field(default_factory=list)
    interrupted: str | None = None     # SIGINT or SIGTERM if a signal stopped it early

    @property
    def entries(self) -> list[dict[str, Any]]:
        return [o.entry for o in self.outcomes]
