"""cosim.run_batch: a batch of cases against the same cases run one by one (bit for bit),
each case's own divergence, metrics only, overrides that make groups of their own, the
one-at-a-time fallback, and bad values refused before any case runs."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.core.errors import DiagramError

pytestmark = pytest.mark.needs_cc

# 0.5 s of Figure 2 keeps the tests quick; no error estimate (a batch does not make one)
FIXED = {"simulation.t_end": 0.5, "simulation.error_estimate": "none",
         "metrics.max_abs_error_after_5s.from": 0.2}
CASES = [{"vsc.phi": [0.1, 0.1], "plant.m2": 1.0},
         {"vsc.phi": [0.05, 0.05], "plant.m2": 1.5},
         {"vsc.phi": [0.2, 0.2], "plant.m2": 1e300},          # diverges at the first step
         {"plant.m1": 0.7, "estimator.gamma_inv": "[3.0, 1.5]"}]


def _single(figure2_yaml, case):
    return cosim.run(figure2_yaml, {**FIXED, **case})


def _assert_same(batch, single):
    """The same numbers exactly (==), the same status, end and metrics."""
    assert batch.summary["status"] == single.summary["status"]
    assert batch.summary["t_end"] == single.summary["t_end"]
    assert batch.summary.get("failed_at") == single.summary.get("failed_at")
    assert batch.summary.get("block") == single.summary.get("block")
    assert batch.summary["metrics"] == single.summary["metrics"]
    assert np.array_equal(batch.time, single.time)
    assert set(batch.signals) == set(single.signals)
    for name in single.signals:
        assert np.array_equal(np.asarray(batch[name]), np.asarray(single[name])), name


def test_batch_is_bit_for_bit_the_single_runs(figure2_yaml):
    results = cosim.run_batch(figure2_yaml, CASES, FIXED)
    assert len(results) == len(CASES)
    for case, batch in zip(CASES, results):
        assert batch.summary["engine"] == "compiled"
        assert "batch of 4 cases" in batch.summary["engine_reason"]
        assert batch.summary["error_estimate"]["max_abs_error"] is None
        _assert_same(batch, _single(figure2_yaml, case))


def test_lanes_shared_with_a_diverging_case_and_a_spare_lane(figure2_yaml):
    # the continuous batch loop goes two cases at a time: the first pair holds the case
    # diverging at the first step beside one that runs on; the third case's lane pair is
    # padded with a copy of it (not kept)
    cases = [CASES[2], CASES[0], CASES[1]]
    results = cosim.run_batch(figure2_yaml, cases, FIXED)
    assert [r.summary["status"] for r in results] == ["diverged", "ok", "ok"]
    for case, batch in zip(cases, results):
        _assert_same(batch, _single(figure2_yaml, case))


def test_a_diverging_case_stops_alone(figure2_yaml):
    results = cosim.run_batch(figure2_yaml, CASES, FIXED, batch_size=4)
    statuses = [r.summary["status"] for r in results]
    assert statuses == ["ok", "ok", "diverged", "ok"]
    assert len(results[2].time) == 1 and results[2].summary["block"] == "estimator"
    assert all(len(r.time) == 501 for i, r in enumerate(results) if i != 2)


def test_batches_smaller_than_the_cases_give_the_same_results(figure2_yaml):
    whole = cosim.run_batch(figure2_yaml, CASES, FIXED, metrics_only=True)
    in_twos = cosim.run_batch(figure2_yaml, CASES, FIXED, metrics_only=True, batch_size=2)
    assert [r.summary["metrics"] for r in whole] == [r.summary["metrics"] for r in in_twos]
    assert "batch of 2 cases" in in_twos[0].summary["engine_reason"]


def test_metrics_only_keeps_no_traces_and_the_same_metrics(figure2_yaml):
    results = cosim.run_batch(figure2_yaml, CASES[:2], FIXED, metrics_only=True)
    for case, batch in zip(CASES[:2], results):
        single = _single(figure2_yaml, case)
        assert len(batch.time) == 0 and batch.signals == {}
        assert batch.summary["metrics"] == single.summary["metrics"]
        assert batch.summary["points"] == single.summary["points"] == 501


def test_overrides_that_are_not_tunable_make_groups_of_their_own(figure2_yaml):
    # a setting, and a linear block's parameter (folded into its exact ZOH: not a slot)
    cases = [{"plant.m2": 1.1, "simulation.t_end": 0.25},
             {"plant.m2": 0.9, "actuator.cutoff": 50.0},
             {"plant.m1": 1.3, "actuator.cutoff": 50.0},
             {"plant.m2": 1.2}]
    results = cosim.run_batch(figure2_yaml, cases, FIXED)
    assert len(results[0].time) == 251
    assert "batch of 2 cases" in results[1].summary["engine_reason"]   # the two cutoff=50
    for case, batch in zip(cases, results):
        _assert_same(batch, _single(figure2_yaml, case))


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_other_engines_run_the_cases_one_at_a_time(figure2_yaml, engine):
    results = cosim.run_batch(figure2_yaml, CASES[1:3], FIXED, engine=engine)
    for case, batch in zip(CASES[1:3], results):
        assert batch.summary["engine"] == engine
        _assert_same(batch, _single(figure2_yaml, case))


def test_a_diagram_object_with_tunable_cases(figure2_yaml):
    diagram = cosim.load(figure2_yaml, FIXED)
    results = cosim.run_batch(diagram, CASES[:2])
    for case, batch in zip(CASES[:2], results):
        _assert_same(batch, _single(figure2_yaml, case))
    assert diagram.blocks["plant"].p.m2 == 1.0          # the diagram itself is unchanged


def test_a_bad_value_is_refused_before_any_case_runs(figure2_yaml):
    with pytest.raises(DiagramError, match=r"case 1: .*m2"):
        cosim.run_batch(figure2_yaml, [{"plant.m2": 1.0}, {"plant.m2": -1.0}], FIXED)


def test_bad_arguments(figure2_yaml):
    with pytest.raises(DiagramError, match="batch_size must be >= 1"):
        cosim.run_batch(figure2_yaml, CASES, FIXED, batch_size=0)
    with pytest.raises(DiagramError, match="engine must be one of"):
        cosim.run_batch(figure2_yaml, CASES, FIXED, engine="gpu")


def test_metrics_accumulated_in_the_loop_are_numpys(figure2_yaml):
    # every operation, windows, every 3rd row recorded, a 1-element signal, and a case
    # that diverges (its metrics over the rows before it)
    metrics = {"simulation.record_every": 3}
    for op in ("max_abs", "rms", "mean", "mean_abs", "max", "min", "final"):
        metrics[f"metrics.{op}_q.signal"] = "plant.q"
        metrics[f"metrics.{op}_q.op"] = op
        metrics[f"metrics.{op}_s.signal"] = "reference.s[1]"
        metrics[f"metrics.{op}_s.op"] = op
        metrics[f"metrics.{op}_s.from"] = 0.1003
        metrics[f"metrics.{op}_s.to"] = 0.3
    metrics["metrics.empty.signal"] = "plant.q"
    metrics["metrics.empty.op"] = "mean"
    metrics["metrics.empty.from"] = 7.0
    fixed = {**FIXED, **metrics}
    cases = CASES[:2] + [{"plant.m2": 1e200}]
    results = cosim.run_batch(figure2_yaml, cases, fixed, metrics_only=True)
    for case, batch in zip(cases, results):
        single = cosim.run(figure2_yaml, {**fixed, **case})
        assert batch.summary["status"] == single.summary["status"]
        assert batch.summary["metrics"] == single.summary["metrics"]
        assert batch.summary["metrics"]["empty"] is None
    assert results[2].summary["status"] == "diverged"


def test_the_jacobi_coupling_batch_is_its_single_runs(figure2_yaml):
    fixed = {**FIXED, "simulation.coupling": "jacobi"}
    results = cosim.run_batch(figure2_yaml, CASES[:3], fixed)
    for case, batch in zip(CASES[:3], results):
        assert batch.summary["engine"] == "compiled"
        single = cosim.run(figure2_yaml, {**fixed, **case})
        assert single.summary["coupling"] == batch.summary["coupling"] == "jacobi"
        _assert_same(batch, single)


FAILING = """
title: "a block failing midway"
simulation: {t_end: 2.0, step: 0.01, error_estimate: none}
blocks:
  src: {type: ramp, slope: [-1.0], initial: [1.0]}
  root: {type: function, function: sqrt, size: 1}
  lag: {type: transfer_function, cutoff: 5.0, gain: 1.0, size: 1}
connections:
  - [src.y, root.u]
  - [root.y, lag.u]
record: [lag.y, root.y]
metrics:
  final: {signal: lag.y, op: final}
"""


def test_a_failing_case_names_its_block_and_time_as_a_single_run(tmp_path):
    # sqrt of a negative: NaN in C, a ValueError in Python; the case redone to name it
    path = tmp_path / "failing.yaml"
    path.write_text(FAILING)
    cases = [{"src.initial": [1.0]}, {"src.initial": [10.0]}]
    results = cosim.run_batch(path, cases)
    assert [r.summary["status"] for r in results] == ["failed", "ok"]
    assert results[0].summary["block"] == "root"
    assert results[0].summary["failed_at"] == pytest.approx(1.005)
    for case, batch in zip(cases, results):
        assert batch.summary["engine"] == "compiled"
        single = cosim.run(path, {**case, "simulation.engine": "compiled"})
        assert batch.summary.get("message") == single.summary.get("message")
        _assert_same(batch, single)


def test_batches_in_threads_of_one_process_do_not_mix(figure2_yaml):
    # a Dask worker with several threads runs batches side by side in one library
    from concurrent.futures import ThreadPoolExecutor
    halves = [[{"plant.m2": 0.6 + 0.1 * k} for k in range(3)],
              [{"plant.m1": 0.7 + 0.1 * k} for k in range(3)]]
    alone = [[r.summary["metrics"] for r in
              cosim.run_batch(figure2_yaml, half, FIXED, metrics_only=True)] for half in halves]
    with ThreadPoolExecutor(2) as pool:
        together = list(pool.map(lambda half: [r.summary["metrics"] for r in cosim.run_batch(
            figure2_yaml, half, FIXED, metrics_only=True)], halves))
    assert together == alone


def test_a_hybrid_diagram_runs_its_cases_one_at_a_time(repo_root):
    # a relay (zero crossings, discrete state): not the compiled engine's; the generated
    # engine runs each case alone, as cosim.run does
    path = repo_root / "examples" / "thermostat.yaml"
    fixed = {"simulation.t_end": 1.0, "simulation.error_estimate": "none"}
    cases = [{"heater.k": 15.0}, {"heater.k": 30.0}]
    results = cosim.run_batch(path, cases, fixed)
    for case, batch in zip(cases, results):
        assert batch.summary["engine"] == "generated"
        single = cosim.run(path, {**fixed, **case})
        _assert_same(batch, single)
        assert batch.summary["events"] == single.summary["events"]
    assert results[0].summary["events"] != results[1].summary["events"] or \
        not np.array_equal(results[0]["room.y"], results[1]["room.y"])
