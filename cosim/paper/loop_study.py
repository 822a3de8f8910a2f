"""The loop study behind ``cosim analyze --loop``: margin table, smallest actuator
bandwidth per phi, and simulation checks, as one JSON-ready report.

Two analyses run side by side: the continuous loop (``delay_s = 0``), and the loop with
a delay of one communication step h (``delay_s = h``), which is what the master closes
when it holds the commanded torque over each step (``coupling: jacobi`` or
``gauss-seidel``). The simulation checks are predicted with the analysis of the loop the
diagram's coupling closes: the continuous one for the default continuous coupling (the
actuator and the arm are solved together, there is no hold), else the delayed one.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

from cosim.core.diagram import Diagram
from cosim.core.errors import CosimError
from cosim.paper.loop_check import check_points, simulate_point
from cosim.paper.loop_margins import MarginStudy
from cosim.paper.loop_model import LoopModel, trajectory_times

DEFAULT_PHIS = (0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0)
DEFAULT_CUTOFFS = (10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0)


@dataclass
class LoopStudySettings:
    """What to compute; frequencies in rad/s, times in s, margins in deg."""

    actuator: str = "actuator"
    phis: Sequence[float] = DEFAULT_PHIS
    cutoffs: Sequence[float] = DEFAULT_CUTOFFS
    target_pm_deg: float = 45.0
    search_range: tuple[float, float] = (1.0, 1e4)
    frozen_times: int = 8
    check: bool = True
    check_phis: Sequence[float] | None = None     # default: 4 of the phis
    check_t_end: float = 10.0


def _check_phis(settings: LoopStudySettings) -> list[float]:
    if settings.check_phis is not None:
        return list(settings.check_phis)
    phis = sorted(settings.phis)
    if len(phis) <= 4:
        return phis
    picks = [phis[round(k * (len(phis) - 1) / 3)] for k in range(4)]
    return list(dict.fromkeys(picks))


def study_loop(diagram: Diagram, settings: LoopStudySettings,
               progress: Callable[[str], None] | None = None) -> dict:
    """Margins, smallest bandwidths and simulation checks of ``diagram``'s loop."""
    for name, values in (("phi", settings.phis), ("cutoff", settings.cutoffs)):
        if not values or any(not v > 0 for v in values):
            raise CosimError(f"loop analysis: every {name} must be > 0, got {list(values)}")
    if not settings.frozen_times >= 1:
        raise CosimError("loop analysis: --times must be >= 1")
    say = progress or (lambda text: None)
    loop = LoopModel(diagram, settings.actuator)
    times = trajectory_times(diagram, settings.frozen_times)
    h = diagram.settings.step
    studies = {"continuous": MarginStudy(loop, times, 0.0), "with_step_delay": MarginStudy(
        loop, times, h)}
    low, high = settings.search_range
    report: dict = {
        "actuator": settings.actuator, "command": loop.command_name,
        "plant": loop.plant, "frozen_estimators": loop.estimators,
        "true_parameters": loop.true_parameters, "held_at_zero": loop.sources_held_zero,
        "frozen_times_s": times, "step_s": h, "target_pm_deg": settings.target_pm_deg,
        "search_range_rad_s": [low, high], "table": {}, "smallest_cutoff": {},
    }
    for kind, study in studies.items():
        say(f"margin table ({kind})")
        report["table"][kind] = study.table(settings.phis, settings.cutoffs)
        rows = []
        for phi in settings.phis:
            say(f"smallest cut-off ({kind}), phi = {phi:g}")
            rows.append({"phi": phi,
                         "stable_rad_s": study.smallest_cutoff(phi, None, low, high),
                         "target_pm_rad_s": study.smallest_cutoff(
                             phi, settings.target_pm_deg, low, high)})
        report["smallest_cutoff"][kind] = rows
    predicting = "continuous" if diagram.settings.coupling == "continuous" else "with_step_delay"
    report["checks_predicted_by"] = predicting
    report["checks"] = _checks(loop, studies[predicting], predicting, report, settings, say) \
        if settings.check else []
    return report


def _checks(loop: LoopModel, study: MarginStudy, kind: str, report: dict,
            settings: LoopStudySettings, say: Callable[[str], None]) -> list[dict]:
    phis = _check_phis(settings)
    limits = {row["phi"]: row["stable_rad_s"]
              for row in report["smallest_cutoff"][kind] if row["phi"] in phis}
    for phi in phis:
        if phi not in limits:
            limits[phi] = study.smallest_cutoff(phi, None, *settings.search_range)
    default = float(loop.diagram.blocks[loop.actuator].p.cutoff) \
        if getattr(loop.diagram.blocks[loop.actuator].p, "cutoff", None) else 100.0
    rows = []
    for phi, cutoff in check_points(limits, default):
        predicted = all(study.stable_at(t, phi, cutoff) for t in study.times)
        say(f"simulating phi = {phi:g}, cut-off = {cutoff:.4g} rad/s")
        result = simulate_point(loop, phi, cutoff, predicted, settings.check_t_end)
        rows.append(result.as_dict())
    return rows
