"""Reproducing the paper's Section 6: every configuration of Figures 4-13, plus the
discontinuous law, run and measured, and the six claims checked (``cosim reproduce``).

Each configuration is a standalone diagram in ``diagrams/paper/``; what law, boundary layer
and actuator it has is read from the diagram itself (``describe``), not from a table. A
run that diverges is a result (status ``diverged``, ``diverged_at``), and the others still
run. The figures, ``claims.json`` and ``report.md`` are written by ``cosim.paper.report``.

    from cosim.paper.reproduce import ReproduceOptions, reproduce
    reproduction = reproduce(ReproduceOptions(out="runs/paper"))
    reproduction.claims[0]["holds"]
"""
from __future__ import annotations

import time as clock
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from cosim.core.diagram import Diagram
from cosim.core.errors import CosimError, ReproduceError
from cosim.core.mathops import FLOAT_MATH
from cosim.loading.loader import load_diagram
from cosim.output.folder import OutputFolder, check_writable_folder
from cosim.output.progress import ProgressBar
from cosim.output.results import Results
from cosim.paper.claims import bounds_for, evaluate_claims
from cosim.paper.configurations import (
    CONFIGURATIONS,
    INITS,
    SETTLED_AFTER,
    Configuration,
    Outcome,
    ReproduceOptions,
    Reproduction,
)
from cosim.solvers.run import run


# -- choosing what to run ------------------------------------------------------------------
def select(only: Sequence[str]) -> list[Configuration]:
    """The configurations ``only`` names (figure numbers, names, comma lists); all if empty."""
    if not only:
        return list(CONFIGURATIONS)
    wanted: list[Configuration] = []
    for word in (w.strip() for item in only for w in str(item).split(",")):
        found = [c for c in CONFIGURATIONS if word in c.aliases]
        if not word or not found:
            names = ", ".join(c.name for c in CONFIGURATIONS if c.figure is None)
            raise ReproduceError(f"--only {word!r}: no such configuration (figures 4-13, or "
                                 f"{names})")
        wanted += [c for c in found if c not in wanted]
    return [c for c in CONFIGURATIONS if c in wanted]


def check_options(options: ReproduceOptions) -> None:
    """Raise ReproduceError for an unknown --init or no diagrams, OutputError for an --out
    that cannot be written (a file, under a file, read-only)."""
    if options.init not in INITS:
        raise ReproduceError(f"--init must be one of {', '.join(INITS)}, got {options.init!r}")
    check_writable_folder(Path(options.out))
    if not Path(options.diagrams).is_dir():
        raise ReproduceError(f"no paper diagrams folder at {options.diagrams}")


# -- reading a configuration off its diagram -----------------------------------------------
LAWS = {("sgn", "off"): "discontinuous", ("none", "switching"): "switching_sigma",
        ("sat", "off"): "continuous_vsc", ("sat", "switching"): "combination"}


def describe(diagram: Diagram) -> dict[str, Any]:
    """law, phi (rad/s, None unless sat) and actuator (bool) of a paper diagram."""
    vsc, estimator = _block(diagram, "vsc"), _block(diagram, "estimator")
    key = (vsc.p.mode, estimator.p.sigma)
    if key not in LAWS:
        raise ReproduceError(f"{diagram.file}: vsc mode {key[0]!r} with estimator sigma "
                             f"{key[1]!r} is none of the paper's four laws")
    phi = None
    if vsc.p.mode == "sat":
        phi = vsc.p.phi[0] if len(set(vsc.p.phi)) == 1 else list(vsc.p.phi)
    return {"law": LAWS[key], "phi": phi, "actuator": "actuator" in diagram.blocks}


def gains(diagram: Diagram) -> tuple[list[float], list[float], list[float] | None]:
    """Kd (the damping gain's negation), d0, and phi (None unless the law has sat)."""
    kd = [-k for k in _block(diagram, "damping").p.k]
    vsc = _block(diagram, "vsc")
    return kd, list(vsc.p.d0), list(vsc.p.phi) if vsc.p.mode == "sat" else None


def _block(diagram: Diagram, name: str):
    if name not in diagram.blocks:
        raise ReproduceError(f"{diagram.file}: a paper diagram needs a block '{name}'")
    return diagram.blocks[name]


def trajectory_start(diagram: Diagram) -> tuple[list[float], list[float]]:
    """qd and qd' at t_start, from the blocks wired to reference.qd and reference.qd_dot."""
    values = []
    for port in ("qd", "qd_dot"):
        source = next((c.source for c in diagram.connections
                       if (c.target.block, c.target.port) == ("reference", port)), None)
        if source is None:
            raise ReproduceError(f"{diagram.file}: nothing feeds reference.{port}")
        block = diagram.blocks[source.block]
        if block.input_ports or block.state_size:
            raise ReproduceError(f"{diagram.file}: reference.{port} comes from "
                                 f"'{source.block}', which is not a source block")
        outputs = block.outputs(FLOAT_MATH, diagram.settings.t_start, [], [])
        value = outputs[block.output_index(source.port)]
        values.append([float(v) for v in value[source.start:source.stop]]
                      if source.is_slice else [float(v) for v in value])
    return values[0], values[1]


def overrides_for(options: ReproduceOptions, path: Path) -> dict[str, Any]:
    """The --set style overrides the options mean for the diagram at ``path``."""
    overrides: dict[str, Any] = {}
    for key, value in (("t_end", options.t_end), ("step", options.step),
                       ("solver", options.solver)):
        if value is not None:
            overrides[f"simulation.{key}"] = value
    if options.solver in (None, "cosim") and _has_c_compiler():
        overrides["simulation.engine"] = "compiled"     # 8 substeps: C is 15x faster
    if options.init == "trajectory":
        q0, qdot0 = trajectory_start(load_diagram(path, overrides))
        overrides["plant.q0"], overrides["plant.qdot0"] = q0, qdot0
    return overrides


def _has_c_compiler() -> bool:
    """Whether the compiled engine can run here (else the generated one runs: same numbers)."""
    from cosim.codegen.toolchain import find_c_compiler
    try:
        find_c_compiler()
    except CosimError:
        return False
    return True


# -- measuring ---------------------------------------------------------------------------
def s_averages(results: Results, kd: Sequence[float], d0: Sequence[float],
               phi: Sequence[float] | None, after: float = SETTLED_AFTER
               ) -> tuple[float | None, float | None]:
    """Time averages over after..t_end of S^T Kd S and S^T (Kd + d0/phi) S ((rad/s)^2 N.m).

    The samples lie on the uniform communication grid, so their mean is the time average
    (rectangle rule). None where no sample lies after ``after`` or the law has no phi.
    """
    window = results.time >= after - 1e-12
    s = np.asarray(results["reference.s"])[window]
    if len(s) == 0:
        return None, None
    squares = s * s
    mean_kd = float(np.mean(squares @ np.asarray(kd, dtype=float)))
    if phi is None:
        return mean_kd, None
    weights = np.asarray(kd, dtype=float) + np.asarray(d0, dtype=float) / np.asarray(phi)
    return mean_kd, float(np.mean(squares @ weights))


def measure(config: Configuration, diagram: Diagram, results: Results | None,
            skipped: str | None = None) -> dict[str, Any]:
    """The claims.json entry of one configuration's run."""
    entry: dict[str, Any] = {"name": config.name, "figure": config.figure,
                             "title": diagram.title, **describe(diagram)}
    kd, d0, phi = gains(diagram)
    bounds = bounds_for(entry["law"], kd, d0, phi)
    if results is None:
        entry.update(status="skipped", diverged_at=None, message=skipped)
        return {**entry, **{k: v for k, v in bounds.items() if k != "bounded"}}
    summary = results.summary
    status = summary["status"]
    entry["status"] = status
    entry["diverged_at"] = summary.get("failed_at") if status != "ok" else None
    if status != "ok":
        entry["message"] = summary.get("message")
    metrics = summary.get("metrics", {})
    for name in ("max_abs_error_after_5s", "rms_error", "final_p_hat", "max_abs_p_hat_after_5s"):
        entry[name] = metrics.get(name)
    mean_kd, mean_kphi = s_averages(results, kd, d0, phi)
    entry["mean_s_kd_s"], entry["mean_s_kphi_s"] = mean_kd, mean_kphi
    bounded = bounds.pop("bounded")
    entry.update(bounds)
    value = entry.get(bounded) if bounded else None
    entry["bound_holds"] = (value <= entry["bound"]) if value is not None and status == "ok" \
        else None
    entry.update(solver=summary["solver"], engine=summary.get("engine"), t_end=summary["t_end"],
                 step=summary["step"], wall_time_s=summary["wall_time_s"])
    return entry


# -- running -----------------------------------------------------------------------------
def run_configuration(config: Configuration, options: ReproduceOptions) -> Outcome:
    """Load, run and measure one configuration; a divergence is a status, not a raise."""
    path = Path(options.diagrams) / f"{config.name}.yaml"
    if not path.is_file():
        raise ReproduceError(f"missing paper diagram {path}")
    diagram = load_diagram(path, overrides_for(options, path))
    law = describe(diagram)["law"]
    if diagram.settings.solver == "monolithic" and law == "discontinuous":
        reason = ("not run: the discontinuous law's sgn(S) makes the monolithic ODE too stiff "
                  "for LSODA (the paper's reason for not simulating it); use --solver cosim")
        return Outcome(config, measure(config, diagram, None, reason), None, diagram)
    progress = ProgressBar(f"  {config.label}") if options.progress else None
    results = run(diagram, progress=progress)
    return Outcome(config, measure(config, diagram, results), results, diagram)


def reproduce(options: ReproduceOptions, say: Callable[[str], None] = print) -> Reproduction:
    """Run the selected configurations, check the claims, write everything under ``out``."""
    from cosim.paper.report import write_reproduction

    check_options(options)
    configs = select(options.only)
    with OutputFolder(options.out, force=options.force) as folder:   # before any run
        started = clock.perf_counter()
        outcomes = []
        for number, config in enumerate(configs, 1):
            outcome = run_configuration(config, options)
            outcomes.append(outcome)
            say(f"[{number:2d}/{len(configs)}] {_progress_line(outcome)}")
            if outcome.entry["status"] == "interrupted":     # Ctrl-C, SIGTERM: stop here
                break
        claims = evaluate_claims([o.entry for o in outcomes])
        reproduction = Reproduction(options, outcomes, claims)
        reproduction.interrupted = next(
            (o.results.summary.get("signal") for o in outcomes if o.results is not None
             and o.results.summary["status"] == "interrupted"), None)
        reproduction.run_time_s = clock.perf_counter() - started
        reproduction.written = write_reproduction(reproduction, Path(options.out))
        folder.record(reproduction.written)
        reproduction.wall_time_s = clock.perf_counter() - started
    return reproduction


def _progress_line(outcome: Outcome) -> str:
    entry = outcome.entry
    status = entry["status"]
    if status == "skipped":
        return f"{entry['title']}: skipped ({entry['message']})"
    at = entry.get("diverged_at")
    what = status if status == "ok" or at is None else f"{status} at t = {at:.4g} s"
    errors = entry.get("max_abs_error_after_5s")
    shown = "" if not errors else ", error after 5 s " + ", ".join(f"{e:.3g}" for e in errors)
    return f"{entry['title']}: {what} ({entry['wall_time_s']:.2f} s{shown})"
