"""The bouncing ball (g 9.81, e 0.8, from 10 m at rest, step 1 ms) on the hybrid master:
impact times against the analytic ones, the Zeno end, a stop at an impact."""
from __future__ import annotations

import math

import numpy as np
import pytest

import cosim
from tests.hybrid_blocks import BouncingBall, diagram, impact_times, zeno_time


@pytest.fixture(scope="module")
def bounced():
    return cosim.run(diagram(BouncingBall("ball"), t_end=12.0))


def test_the_first_ten_impacts_are_within_1e9_s_of_the_analytic_times(bounced):
    times = [t for t, block, kind, function in bounced.events]
    assert bounced.summary["status"] == "ok" and bounced.summary["engine"] == "interpreted"
    assert len(times) >= 10
    error = np.max(np.abs(np.array(times[:10]) - impact_times(n=10)))
    assert error < 1e-9, error
    assert {(b, k, f) for _, b, k, f in bounced.events} == {("ball", "zero_crossing", "impact")}


def test_each_impact_has_two_rows_before_and_after_the_reset(bounced):
    t1 = impact_times(n=1)[0]
    rows = np.where(np.abs(bounced.time - t1) < 1e-9)[0]
    assert len(rows) == 2 and bounced.time[rows[0]] == bounced.time[rows[1]]
    v_before, v_after = bounced["ball.v[0]"][rows]
    assert v_before == pytest.approx(-math.sqrt(2 * 9.81 * 10.0), abs=1e-9)
    assert v_after == pytest.approx(-0.8 * v_before, rel=1e-15)
    assert bounced["ball.h[0]"][rows[1]] == 0.0
    assert len(bounced.time) == 12001 + 2 * len(bounced.events)


def test_the_ball_never_goes_below_the_floor_by_more_than_the_tolerance(bounced):
    assert np.min(bounced["ball.h[0]"]) > -1e-9


def test_the_zeno_end_is_a_failure_naming_the_ball_near_the_accumulation_time():
    results = cosim.run(diagram(BouncingBall("ball"), t_end=15.0))
    summary = results.summary
    assert summary["status"] == "failed" and summary["block"] == "ball"
    assert "Zeno" in summary["message"] and "min_event_interval" in summary["message"]
    assert abs(summary["failed_at"] - zeno_time()) < 1e-6
    assert results.time[-1] == pytest.approx(summary["failed_at"], abs=1e-6)  # rows kept
    assert len(results.events) > 100


def test_a_reset_with_stop_ends_the_run_cleanly_at_the_impact():
    results = cosim.run(diagram(BouncingBall("ball", stop_at=2), t_end=10.0))
    summary = results.summary
    assert summary["status"] == "stopped" and summary["stop_reason"] == "the ball's impact 2"
    assert summary["t_end"] == pytest.approx(impact_times(n=2)[1], abs=1e-9)
    assert results.time[-1] == results.time[-2]          # the row after the last event
    assert len(results.events) == 2


def test_a_rising_ball_crossing_fires_at_no_impact():
    results = cosim.run(diagram(BouncingBall("ball", direction="rising"), t_end=2.0))
    assert results.events == [] and np.min(results["ball.h[0]"]) < -1.0   # falls through
