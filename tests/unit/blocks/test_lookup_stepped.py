"""lookup_table and lookup_table_2d with `previous` and `nearest` interpolation: the values
against scipy's interp1d / RegularGridInterpolator, the jumps located as zero crossings,
and the run's integral against the analytic one within the documented O(h) residue."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator, interp1d

import blocks
import cosim
from cosim.core.errors import ParameterError
from cosim.core.mathops import FLOAT_MATH as M

BREAKPOINTS, VALUES = [-1.0, 0.0, 0.5, 2.0], [1.0, 0.0, 2.0, -1.0]
#: scipy's names for ours: nearest-up rounds half-way up, as the table and lookup_table do
SCIPY_KIND = {"previous": "previous", "nearest": "nearest-up"}


def value(block, *u):
    return block.outputs(M, 0.0, [], [list(v) for v in u])[0]


@pytest.mark.parametrize("interpolation", ["previous", "nearest"])
def test_lookup_table_is_scipys_interp1d(interpolation):
    block = blocks.LookupTable("l", breakpoints=BREAKPOINTS, values=VALUES,
                               interpolation=interpolation, size=3)
    reference = interp1d(BREAKPOINTS, VALUES, kind=SCIPY_KIND[interpolation],
                         bounds_error=False, fill_value=(VALUES[0], VALUES[-1]))
    probes = np.concatenate([np.linspace(-3.0, 4.0, 701), BREAKPOINTS, [-0.5, 0.25, 1.25]])
    for chunk in probes.reshape(-1, 3):                           # 708 probes
        assert value(block, chunk) == list(reference(chunk))       # exact: table values
    assert len(block.zero_crossings(M, 0.0, [], [[0.1, 0.2, 0.3]])) == 3 * 3


@pytest.mark.parametrize("interpolation", ["previous", "nearest"])
def test_lookup_table_2d_picks_scipys_cell(interpolation):
    rows, columns = [0.0, 1.0, 3.0], [-1.0, 0.0, 2.0, 2.5]
    table = np.array([[0.0, 1.0, 2.0, 0.5], [1.0, 2.0, 4.0, 3.0], [-2.0, 0.0, 1.0, 1.0]])
    block = blocks.LookupTable2D("t", row_breakpoints=rows, column_breakpoints=columns,
                                 table=table.tolist(), interpolation=interpolation, size=2)

    def index(breakpoints, v):
        pick = interp1d(breakpoints, range(len(breakpoints)), kind=SCIPY_KIND[interpolation],
                        bounds_error=False, fill_value=(0, len(breakpoints) - 1))
        return int(pick(v))

    nearest = RegularGridInterpolator((rows, columns), table, method="nearest")
    rng = np.random.default_rng(3)
    for _ in range(200):
        a, b = rng.uniform(-0.5, 3.5, 2), rng.uniform(-1.5, 3.0, 2)
        expected = [table[index(rows, x), index(columns, y)] for x, y in zip(a, b)]
        assert value(block, a, b) == expected
        if interpolation == "nearest":         # scipy's own nearest cell, inside the grid
            inside = np.column_stack([np.clip(a, 0, 3), np.clip(b, -1, 2.5)])
            assert value(block, a, b) == list(nearest(inside))


def test_linear_extrapolation_needs_linear_interpolation():
    with pytest.raises(ParameterError, match="linear goes with interpolation: linear"):
        blocks.LookupTable("l", breakpoints=[0.0, 1.0], values=[0.0, 1.0],
                           interpolation="previous", extrapolation="linear")


@pytest.mark.parametrize("interpolation", ["previous", "nearest"])
def test_a_ramp_through_a_stepped_table_lands_on_each_jump(interpolation):
    """u = t - 1.2 (a clock minus 1.2) through the table, integrated: each jump is an event
    at the time u reaches its switch value, and the integral is the analytic one within
    the documented residue J (t_s - t_k) / 6 of the step ending after each jump."""
    h = 0.01
    text = f"""
simulation: {{t_end: 4.0, step: {h}, error_estimate: none}}
blocks:
  c: {{type: ramp, slope: 1.0, initial: -1.2}}
  l: {{type: lookup_table, breakpoints: {BREAKPOINTS}, values: {VALUES},
       interpolation: {interpolation}}}
  i: {{type: integrator}}
connections: [[c.y, l.u], [l.y, i.u]]
"""
    results = {engine: cosim.run(cosim.diagram_from_text(
        text, overrides={"simulation.engine": engine})) for engine in ("interpreted",
                                                                       "generated")}
    run = results["generated"]
    switches = blocks.lookup.switch_values(BREAKPOINTS, interpolation)
    expected_times = [s + 1.2 for s in switches]
    event_times = sorted({round(e[0], 9) for e in run.events if e[1] == "l"})
    assert event_times == pytest.approx(expected_times, abs=1e-9)
    # the analytic integral of the piecewise-constant output over [0, 4]
    edges = [0.0] + expected_times + [4.0]
    exact = sum(v * (b - a) for v, a, b in zip(VALUES, edges, edges[1:]))
    jumps = sum(abs(b - a) for a, b in zip(VALUES, VALUES[1:]))
    assert abs(run["i.y[0]"][-1] - exact) <= jumps * h / 6 + 1e-12
    # and both engines give the same numbers
    np.testing.assert_array_equal(results["interpreted"]["i.y[0]"], run["i.y[0]"])
