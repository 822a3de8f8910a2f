"""Ensembles: many cases of one diagram, each a set of overrides as ``--set`` takes them.

    results = run_batch("diagrams/figure2.yaml", [{"plant.m2": 1.2}, {"plant.m2": 0.8}])

Cases that change only tunable block parameters (``<block>.<param>`` of a number or a
vector the equations read as a parameter) share one structure: they are advanced together
in the compiled batch loop (``cosim.solvers.batch``), ``batch_size`` at a time, the
diagram compiled once. Any other override (a ``simulation.`` setting, a structural or
folded-in parameter, a subsystem's inner parameter) makes a group of its own, loaded with
it. Where the compiled loop cannot run the diagram (FMUs, sampled or hybrid blocks, a
block that does not trace, no C compiler), or with ``engine="generated"`` or
``"interpreted"``, each case is run alone on that engine: the same API, the same Results.

Every case's values are checked (its blocks built with them) before any case runs; a bad
value is a DiagramError naming the case. No case gets an error estimate.
"""
from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from cosim.codegen.group_model import initial_state_parameters
from cosim.codegen.symbolic import TracedBlock, trace_block, tunable_parameters
from cosim.core.block import Block
from cosim.core.diagram import Diagram
from cosim.core.errors import CosimError, DiagramError, ExportError, TracingError
from cosim.loading.loader import load_diagram, parse_override, split_path
from cosim.output.results import Results

#: cases advanced together in one call of the compiled loop, by default
BATCH_SIZE = 64
ENGINES = ("compiled", "generated", "interpreted")


@dataclass
class _Group:
    """Cases sharing one structure: their indices, the overrides that are not tunable
    block parameters (the group's own diagram is loaded with them), that diagram, its
    wiring and engine choice, and per case its changed blocks (``_case_parameters``)."""

    others: dict[str, Any]
    cases: list[int] = field(default_factory=list)
    own: Diagram | None = None
    wiring: Any = None
    engine: str = ""
    per_case: list[dict] = field(default_factory=list)


def run_batch(diagram: str | Path | Diagram, cases: Sequence[Mapping[str, Any]],
              overrides: Mapping[str, Any] | None = None, *, metrics_only: bool = False,
              batch_size: int = BATCH_SIZE, engine: str | None = None) -> list[Results]:
    """One Results per case, in order: each case the diagram with ``overrides`` and then
    the case's own overrides, as ``cosim.run`` of it would give (without the error
    estimate). ``metrics_only``: each Results holds the summary (status, metrics) and no
    traces. ``engine``: compiled (the default where it can run), generated or
    interpreted (then the cases run one at a time)."""
    if engine not in (None,) + ENGINES:
        raise DiagramError(f"run_batch: engine must be one of {', '.join(ENGINES)}, "
                           f"got {engine!r}")
    if batch_size < 1:
        raise DiagramError(f"run_batch: batch_size must be >= 1, got {batch_size}")
    cases = [dict(case) for case in cases]
    overrides = dict(overrides or {})
    base = _base(diagram, overrides)
    folded: set[str] = set()
    pending = [_prepared(diagram, base, g, cases, overrides)    # every value checked first
               for g in _groups(base, cases, list(range(len(cases))), folded)]
    results: list[Results | None] = [None] * len(cases)
    while pending:
        group = pending.pop(0)
        outcome = _run_group(diagram, group, cases, overrides, metrics_only, batch_size,
                             engine)
        if isinstance(outcome, set):          # values folded into the equations: regroup
            folded |= outcome
            pending = [_prepared(diagram, base, g, cases, overrides)
                       for g in _groups(base, cases, group.cases, folded)] + pending
            continue
        for c, case_results in zip(group.cases, outcome):
            results[c] = case_results
    return results   # type: ignore[return-value]


def _base(diagram: str | Path | Diagram, overrides: Mapping[str, Any]) -> Diagram:
    if isinstance(diagram, Diagram):
        if overrides:
            raise DiagramError("run_batch: overrides for every case need the diagram's "
                               "file, not a Diagram")
        return diagram
    return _loaded(diagram, overrides)


#: diagrams loaded (and checked, and compiled for batches) by this process, for the next
#: batch of the same file and overrides: a sweep's worker runs many (a few kept)
_LOADED: dict[tuple, dict[str, Any]] = {}
_LOADED_KEPT = 4


def _loaded(path: str | Path, overrides: Mapping[str, Any]) -> Diagram:
    """The diagram file loaded with ``overrides``, or the one this process loaded from
    the same file (same size and modification time) with the same overrides."""
    stat = Path(path).stat()
    key = (str(Path(path).resolve()), stat.st_mtime_ns, stat.st_size,
           json.dumps(overrides, sort_keys=True, default=repr))
    entry = _LOADED.get(key)
    if entry is None:
        if len(_LOADED) >= _LOADED_KEPT:
            _LOADED.pop(next(iter(_LOADED)))
        entry = _LOADED[key] = {"diagram": load_diagram(path, overrides)}
    return entry["diagram"]


def _kept(diagram: Diagram) -> dict[str, Any]:
    """What this process keeps beside a loaded diagram (its wiring, engine, batch
    model), {} for a diagram not loaded by ``_loaded``."""
    return next((entry for entry in _LOADED.values() if entry["diagram"] is diagram), {})


def _groups(base: Diagram, cases: list[dict[str, Any]], indices: list[int],
            folded: set[str]) -> list[_Group]:
    """The cases ``indices`` grouped by their overrides other than tunable block
    parameters (and those of the paths ``folded``)."""
    groups: dict[str, _Group] = {}
    tunable: dict[str, bool] = {}            # each path's answer, once (not once a case)
    for c in indices:
        for path in cases[c]:
            if path not in tunable:
                tunable[path] = _tunable(base, path)
        others = {path: value for path, value in cases[c].items()
                  if path in folded or not tunable[path]}
        key = json.dumps(others, sort_keys=True, default=str)
        groups.setdefault(key, _Group(others)).cases.append(c)
    return list(groups.values())


def _prepared(source, base: Diagram, group: _Group, cases: list[dict[str, Any]],
              overrides: Mapping[str, Any]) -> _Group:
    """The group with its own diagram loaded and checked, and every case's values
    checked (its changed blocks built with them)."""
    from cosim.solvers.run import check_before_run

    if group.others and isinstance(source, Diagram):
        group.own, group.engine = base, "alone"      # each case set on a copy, run alone
        for c in group.cases:
            _case_diagram(source, base, cases[c], {})
        return group
    group.own = base if not group.others else _loaded(source, {**overrides, **group.others})
    kept = _kept(group.own)
    if "engine" not in kept:
        kept["wiring"] = group.own.check()
        kept["engine"] = check_before_run(group.own, kept["wiring"])[0].engine
    group.wiring, group.engine = kept["wiring"], kept["engine"]
    group.per_case = [_case_parameters(group.own, c, _tunable_only(cases[c], group.others))
                      for c in group.cases]
    return group


def _tunable(base: Diagram, path: str) -> bool:
    """Whether ``path`` names a tunable parameter of one of the base diagram's blocks."""
    parts = split_path(path)
    if len(parts) != 2 or parts[0] not in base.blocks:
        return False
    return parts[1] in tunable_parameters(base.blocks[parts[0]])


def _tunable_only(case: Mapping[str, Any], others: Mapping[str, Any]) -> dict[str, Any]:
    return {path: value for path, value in case.items() if path not in others}


def _run_group(source, group: _Group, cases: list[dict[str, Any]],
               overrides: Mapping[str, Any], metrics_only: bool, batch_size: int,
               engine: str | None) -> list[Results] | set[str]:
    """The group's cases on the compiled batch loop, or one at a time; or the paths
    whose values the compiled model folds into its equations (the group is split by
    them)."""
    own, wiring = group.own, group.wiring
    if engine in (None, "compiled") and group.engine != "alone" \
            and _compiled_can_run(own, wiring, group.engine):
        compiled = _compiled(own, wiring, engine)
        if compiled is not None:
            refused = _folded_paths(own, compiled, group.per_case)
            if refused:
                return refused
            return _in_batches(source, own, wiring, compiled, group, cases, overrides,
                               group.per_case, metrics_only, batch_size)
    return [_alone(source, own, cases[c], overrides, group.others, metrics_only, engine)
            for c in group.cases]


def _compiled_can_run(diagram: Diagram, wiring, chosen: str) -> bool:
    """Whether the compiled batch loop runs this diagram: every block generated (no FMU,
    sampled or hybrid block), the fixed-step master on the continuous or Jacobi
    coupling."""
    settings = diagram.settings
    return (chosen in ("generated", "compiled") and settings.solver == "cosim"
            and settings.coupling in ("continuous", "jacobi")
            and settings.step_control is None
            and not any(b.self_stepping or b.joins_continuous_system or b.is_hybrid
                        for b in wiring.blocks)
            and not any(diagram.options_of(n).sampled for n in wiring.names))


def _compiled(diagram: Diagram, wiring, engine: str | None):
    """The batch model, or None where it cannot be built (no C compiler, a block that
    cannot be generated: the cases then run alone)."""
    from cosim.solvers.compiled_batch import batch_model
    kept = _kept(diagram)
    try:
        if "compiled" not in kept:
            kept["compiled"] = batch_model(diagram, wiring)
        return kept["compiled"]
    except (ExportError, OSError):
        if engine == "compiled":
            raise
        return None


def _folded_paths(diagram: Diagram, compiled, per_case: list[dict]) -> set[str]:
    """The changed parameters (``block.param``) the compiled model does not take as
    parameter slots (folded in: a linear block's, one only setting an initial state
    other than one for one), or whose blocks, built with the first or the last case's
    values, trace to other equations than the base diagram's (a value a block turns into
    a constant when built)."""
    changed = {(b, name) for case in per_case for b, values in case.items()
               for name in values if name != "__block__"}
    refused = set()
    for block, name in changed:
        value = tunable_parameters(diagram.blocks[block])[name]
        size = len(value) if isinstance(value, list) else 1
        if len(compiled.slots.get((block, name), ())) != size:
            refused.add(f"{block}.{name}")
    for case in (per_case[:1] + per_case[-1:]):
        for block in case:
            rebuilt, mine = case[block]["__block__"], diagram.blocks[block]
            try:
                same = _keys(trace_block(rebuilt)) == _keys(trace_block(mine))
            except TracingError:
                same = False
            if not same or initial_state_parameters(rebuilt) != initial_state_parameters(mine):
                refused |= {f"{block}.{name}" for name in case[block] if name != "__block__"}
    return refused


def _keys(traced: TracedBlock) -> tuple:
    return (tuple(tuple(e.key for e in port) for port in traced.outputs),
            tuple(e.key for e in traced.derivatives))


def _case_parameters(base: Diagram, case_index: int,
                     tunable: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The case's changed blocks built with its values (checked as the YAML's are):
    ``{block: {param: value, ..., "__block__": the block}}``, a DiagramError naming the
    case for a bad value."""
    by_block: dict[str, dict[str, Any]] = {}
    for path, value in tunable.items():
        block, name = split_path(path)
        if isinstance(value, str):
            _, value = parse_override(f"{path}={value}")
        by_block.setdefault(block, {})[name] = value
    result = {}
    for block, values in by_block.items():
        try:
            rebuilt = _rebuilt(base.blocks[block], block, values)
        except CosimError as error:
            raise DiagramError(f"run_batch: case {case_index}: {error}",
                               file=base.file) from None
        changed = {name: v for name, v in tunable_parameters(rebuilt).items()
                   if name in values}
        result[block] = {**changed, "__block__": rebuilt}
    return result


def _rebuilt(block: Block, name: str, values: Mapping[str, Any]) -> Block:
    """``block`` built again with ``values`` changed, as ``Diagram.set`` does (a
    parameter left unset, None, is left out: given as None it would be refused)."""
    merged = {k: v for k, v in block.parameter_values().items() if v is not None}
    merged.update(values)
    rebuilt = copy.copy(block)
    Block.__init__(rebuilt, name, **merged)
    return rebuilt


def _in_batches(source, own: Diagram, wiring, compiled, group: _Group,
                cases: list[dict[str, Any]], overrides: Mapping[str, Any],
                per_case: list[dict], metrics_only: bool, batch_size: int) -> list[Results]:
    """The group's cases through the compiled loop, ``batch_size`` at a time."""
    from cosim.solvers.batch import run_compiled_batch

    results: list[Results] = []
    for start in range(0, len(per_case), batch_size):
        chunk = per_case[start:start + batch_size]
        indices = group.cases[start:start + batch_size]
        parameters = [{b: {k: v for k, v in values.items() if k != "__block__"}
                       for b, values in case.items()} for case in chunk]

        def case_diagram(c: int, indices=indices) -> Diagram:
            return _case_diagram(source, own, cases[indices[c]], overrides)
        results += run_compiled_batch(own, wiring, parameters, metrics_only, case_diagram,
                                      compiled)
    return results


def _case_diagram(source, own: Diagram, case: Mapping[str, Any],
                  overrides: Mapping[str, Any]) -> Diagram:
    """A case's own diagram: loaded with its overrides, or (a Diagram given) a copy with
    its blocks set."""
    if not isinstance(source, Diagram):
        return load_diagram(source, {**overrides, **case})
    mine = copy.copy(own)
    mine.blocks = dict(own.blocks)
    for path, value in case.items():
        if isinstance(value, str):
            _, value = parse_override(f"{path}={value}")
        mine.set(path, value)
    return mine


def _alone(source, own: Diagram, case: Mapping[str, Any], overrides: Mapping[str, Any],
           others: Mapping[str, Any], metrics_only: bool, engine: str | None) -> Results:
    """One case run by itself (``cosim.run`` without the error estimate)."""
    import numpy as np

    from cosim.solvers.batch import NOT_ESTIMATED
    from cosim.solvers.run import run

    mine = _case_diagram(source, own, _tunable_only(case, others), {}) \
        if isinstance(source, Diagram) else load_diagram(source, {**overrides, **case})
    mine.settings = copy.copy(mine.settings)
    mine.settings.error_estimate = "none"
    if engine is not None:
        mine.settings.engine = engine
    results = run(mine)
    results.summary["error_estimate"] = dict(NOT_ESTIMATED)
    if metrics_only:
        results.time, results.signals = np.empty(0), {}
    return results
