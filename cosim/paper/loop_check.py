"""Checking the linear loop's predictions by running the nonlinear diagram.

At a chosen (phi, actuator cut-off) the diagram runs on the co-simulation master
(``cosim.run``) for ``t_end`` seconds, the plant started on the desired trajectory (so the
run begins near the operating point the loop was linearised about). Over the second half
of the run the outcome is

* ``tracks``: |S_i| stays inside the boundary layer phi_i, where the loop is the linear one
  that was analysed;
* ``chatters``: the run stays bounded but S leaves the boundary layer (the linear loop is
  unstable, its oscillation grows until sat saturates: a limit cycle);
* ``diverges``: the run stopped because a state ran away (or failed).

The linear prediction for the point is ``stable`` (expect ``tracks``) or ``unstable``
(expect ``chatters`` or ``diverges``).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from cosim.paper.loop_model import LoopModel, with_block_params
from cosim.solvers.run import run


@dataclass(frozen=True)
class CheckResult:
    """One simulated point and how it compares with the prediction."""

    phi: float
    cutoff_rad_s: float
    predicted_stable: bool
    outcome: str                 # tracks | chatters | diverges
    status: str
    max_s_over_phi: float | None
    max_abs_error_rad: float | None
    t_reached_s: float

    @property
    def agrees(self) -> bool:
        return self.predicted_stable == (self.outcome == "tracks")

    def as_dict(self) -> dict:
        return {**dataclasses.asdict(self), "agrees": self.agrees}


def check_diagram(loop: LoopModel, phi: float, cutoff: float, t_end: float):
    """The diagram to run at (phi, cut-off): plant on the trajectory, short horizon."""
    diagram = with_block_params(loop.with_phi(phi), loop.actuator, cutoff=float(cutoff))
    point = loop.operating_point(diagram.settings.t_start, diagram)
    start = point.states[loop.plant]
    plant = diagram.blocks[loop.plant]
    if plant.param_spec("q0") is not None and plant.param_spec("qdot0") is not None:
        half = len(start) // 2
        diagram = with_block_params(diagram, loop.plant, q0=start[:half], qdot0=start[half:])
    reference = loop.reference
    settings = dataclasses.replace(diagram.settings, t_end=float(t_end), error_estimate="none")
    return dataclasses.replace(diagram, settings=settings, metrics={}, plots={},
                               record=[f"{reference}.s", f"{reference}.qbar"])


def simulate_point(loop: LoopModel, phi: float, cutoff: float, predicted_stable: bool,
                   t_end: float = 10.0) -> CheckResult:
    """Run the nonlinear diagram at (phi, cut-off) and classify the outcome."""
    diagram = check_diagram(loop, phi, cutoff, t_end)
    results = run(diagram)
    t = results.time
    reached = float(t[-1]) if len(t) else 0.0
    late = t >= 0.5 * t_end
    if results.status != "ok" or not late.any():
        return CheckResult(phi, cutoff, predicted_stable, "diverges", results.status,
                           None, None, reached)
    s = np.abs(results[f"{loop.reference}.s"][late])
    error = np.abs(results[f"{loop.reference}.qbar"][late])
    layer = np.asarray(diagram.blocks[loop.vsc[0]].p.phi, dtype=float)
    ratio = float(np.max(s / layer))
    outcome = "tracks" if ratio <= 1.0 else "chatters"
    return CheckResult(phi, cutoff, predicted_stable, outcome, results.status, ratio,
                       float(np.max(error)), reached)


def check_points(stable_limit: dict[float, float | None], default_cutoff: float
                 ) -> list[tuple[float, float]]:
    """(phi, cut-off) to simulate: half and twice the smallest stable cut-off of each
    phi, or the diagram's own cut-off where no cut-off in the range is stable."""
    points = []
    for phi, limit in stable_limit.items():
        if limit is None:
            points.append((phi, default_cutoff))
        else:
            points += [(phi, 0.5 * limit), (phi, 2.0 * limit)]
    return points
