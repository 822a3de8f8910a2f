"""A block with both a discrete state (``update`` at its instants) and a continuous state
(issue 22): Simulink's semantics, the derivatives (and outputs) read d as held between
the instants, d updated after the outputs at each instant. Against the exact solution
of the piecewise-constant-input ODE, on the interpreted and generated engines."""
from __future__ import annotations

import math

import numpy as np
import pytest

import cosim
from cosim.core.block import Block, Param
from tests.hybrid_blocks import diagram


class Ramp(Block):
    """y = t."""

    type_name = "test_ramp"

    def configure(self):
        self.add_output("y", 1, depends_on=[])

    def outputs(self, m, t, x, u):
        return [[t]]


class SampledLag(Block):
    """d_k+1 = u(t_k) sampled every ``period`` s (from ``offset``); between the instants
    x' = (d - x) / tau, y = x + c d: a sample-and-hold followed by a first-order lag in
    one block (its output reads x, so it is evaluated at every stage; d held)."""

    type_name = "test_sampled_lag"
    params = (Param("tau", "float", default=0.05), Param("period", "float", default=0.0037),
              Param("offset", "float", default=0.0), Param("c", "float", default=0.5))

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=[])
        self.initial_state = [0.0]
        self.initial_discrete_state = [0.0]
        self.sample_time, self.sample_offset = self.p.period, self.p.offset

    def outputs(self, m, t, x, u, d):
        return [[x[0] + self.p.c * d[0]]]

    def derivatives(self, m, t, x, u, d):
        return [(d[0] - x[0]) / self.p.tau]

    def update(self, m, t, x, u, d):
        return [u[0][0]]


def exact(times, tau=0.05, period=0.0037, offset=0.0, c=0.5):
    """y(t) with d = u(t_k) = t_k held from each instant t_k = offset + k period (d = 0
    before the first instant, and at an instant the output before the update)."""
    x, d, t_last, k, out = 0.0, 0.0, 0.0, 0, []
    for t in times:
        while offset + k * period <= t + 1e-12:
            tk = offset + k * period
            x = d + (x - d) * math.exp(-(tk - t_last) / tau)
            t_last = tk
            if abs(tk - t) <= 1e-12:           # the row at the instant: before the update
                break
            d = tk
            k += 1
        x_t = d + (x - d) * math.exp(-(t - t_last) / tau)
        out.append(x_t + c * d)
    return np.array(out)


def run(engine, **params):
    return cosim.run(diagram(Ramp("r"), SampledLag("lag", **params),
                             connections=[("r.y", "lag.u")], t_end=0.5, engine=engine))


@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_the_derivatives_read_d_held_between_the_instants(engine):
    results = run(engine)
    assert results.summary["status"] == "ok", results.summary.get("message")
    assert results.summary["engine"] == engine
    assert len(results.time) == 501     # instants every 3.7 ms: landed on, not recorded
    y = results["lag.y[0]"]
    # RK4 at <= 1 ms on tau = 50 ms: measured 5.6e-11 from the exact solution
    assert np.max(np.abs(y - exact(results.time))) < 1e-9


def test_the_engines_agree_bit_for_bit():
    a, b = run("interpreted"), run("generated")
    assert np.array_equal(a.time, b.time)
    assert np.max(np.abs(a["lag.y[0]"] - b["lag.y[0]"])) == 0.0


def test_the_update_reads_x_and_u_at_the_instant_after_the_outputs():
    """At an instant the row shows the output before the update (d_k, not d_k+1): the
    jump of c (d_k+1 - d_k) appears just after the instant."""
    results = run("interpreted", period=0.01)
    t, y = results.time, results["lag.y[0]"]
    at = int(np.nonzero(np.isclose(t, 0.25, atol=1e-12))[0][0])
    expected = exact(t[at:at + 2], period=0.01)
    assert abs(y[at] - expected[0]) < 1e-9 and abs(y[at + 1] - expected[1]) < 1e-9


def test_exporting_it_is_refused_naming_the_block(tmp_path):
    from cosim.core.errors import ExportError
    from cosim.fmi.exporter.package import export_fmu
    d = diagram(Ramp("r"), SampledLag("lag"), connections=[("r.y", "lag.u")])
    with pytest.raises(ExportError, match="block 'lag' .* has update and a continuous state"):
        export_fmu(d, ["lag"], tmp_path / "lag.fmu", "2", "cs")
    assert not (tmp_path / "lag.fmu").exists()


def test_the_monolithic_solver_integrates_between_the_instants():
    """solve_ivp (DOP853, rtol 1e-12) between the instants: exact to rounding (2.2e-16)."""
    d = diagram(Ramp("r"), SampledLag("lag"), connections=[("r.y", "lag.u")], t_end=0.5,
                solver="monolithic", rtol=1e-12, atol=1e-14, method="DOP853")
    results = cosim.run(d)
    assert results.summary["status"] == "ok" and results.summary["engine"] == "monolithic"
    assert np.max(np.abs(results["lag.y[0]"] - exact(results.time))) < 1e-12
