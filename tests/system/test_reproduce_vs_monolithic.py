"""cosim reproduce on the paper's diagrams against the monolithic solve: metrics of the
co-simulation within the first-order step error, divergence in both solvers, the step
error halving with h, and the discontinuous law before its first switch.

Horizons are shortened (5.5 s: the metrics' window from 5 s is not empty) and the
comparisons use a subset of the configurations, to keep the suite quick. (The rest of
``reproduce`` is tested in tests/unit/paper/test_reproduce.py.)
"""
import numpy as np
import pytest

import cosim
from cosim.paper.configurations import PAPER_DIAGRAMS
from cosim.paper.reproduce import ReproduceOptions, reproduce

QUIET = dict(say=lambda line: None)


def load(name: str, **overrides) -> cosim.Diagram:
    return cosim.load(PAPER_DIAGRAMS / f"{name}.yaml", overrides)


# -- co-simulation against the monolithic solve -------------------------------------------------
COMPARED = ["4", "9", "12"]


@pytest.fixture(scope="module")
def both_solvers(tmp_path_factory):
    """Figs 4, 9 and 12 over 5.5 s in both solvers (4-6 s: its tests are marked slow)."""
    runs = {}
    for solver in ("cosim", "monolithic"):
        options = ReproduceOptions(out=tmp_path_factory.mktemp(solver), t_end=5.5,
                                   solver=solver, only=COMPARED, write_runs=False)
        runs[solver] = {e["figure"]: e for e in reproduce(options, **QUIET).entries}
    return runs


# Tolerances: the co-simulation holds each block's inputs over the 1 ms communication step,
# a first-order error (test_step_error_is_first_order shows it halving with h). Measured
# at t_end 5.5 s for Figs 4 and 12: errors and rms within 7 %, means of S'KS within 5 %,
# estimates within 0.014 kg (Fig 4's m2-hat: its slow swing is shifted a little by the
# step error). The bounds leave about 1.5x room: 10 %, 10 %, 0.02 kg.
@pytest.mark.slow
@pytest.mark.parametrize("figure", [4, 12])
def test_metrics_agree_with_the_monolithic_solve(both_solvers, figure):
    cosim_entry, reference = both_solvers["cosim"][figure], both_solvers["monolithic"][figure]
    assert cosim_entry["status"] == reference["status"] == "ok"
    for name in ("max_abs_error_after_5s", "rms_error"):
        assert cosim_entry[name] == pytest.approx(reference[name], rel=0.10), name
    for name in ("final_p_hat", "max_abs_p_hat_after_5s"):
        assert cosim_entry[name] == pytest.approx(reference[name], abs=0.02), name
    for name in ("mean_s_kd_s", "mean_s_kphi_s"):
        if reference[name] is None:
            assert cosim_entry[name] is None
        else:
            assert cosim_entry[name] == pytest.approx(reference[name], rel=0.10), name
    assert cosim_entry["bound"] == reference["bound"]


@pytest.mark.slow
def test_fig9_diverges_in_both_solvers_and_the_rest_still_runs(both_solvers):
    # continuous VSC, phi = 10, with actuator: the estimates run away. The time depends on
    # the solver (3.5 s co-simulated at 1 ms, 4.8 s monolithic: the growth is explosive and
    # sensitive), so only that both diverge within the 5.5 s is compared.
    for solver in ("cosim", "monolithic"):
        entry = both_solvers[solver][9]
        assert entry["status"] == "diverged"
        assert 1.0 < entry["diverged_at"] < 5.5
        assert entry["bound_holds"] is None
    assert both_solvers["cosim"][12]["status"] == "ok"     # run after Fig 9


def test_step_error_is_first_order(tmp_path):
    # Fig 7 (phi = 10, no actuator) has the largest step error; halving h halves it.
    def metric(**overrides):
        results = cosim.run(load("fig07_continuous_vsc_phi10", **{"simulation.t_end": 5.5,
                                                                   **overrides}))
        return np.array(results.summary["metrics"]["max_abs_error_after_5s"])

    reference = metric(**{"simulation.solver": "monolithic"})
    coarse = np.abs(metric() - reference)
    fine = np.abs(metric(**{"simulation.step": 0.0005}) - reference)
    assert np.all(coarse > 1e-4)                     # a real error, not noise
    assert np.all((fine / coarse > 0.35) & (fine / coarse < 0.65))


@pytest.mark.parametrize("name", ["discontinuous", "discontinuous_actuator"])
def test_discontinuous_law_against_monolithic_before_the_first_switch(name):
    # LSODA cannot cross the chattering of sgn(S) (0.1 s does not finish in minutes), so the
    # monolithic reference covers only the reaching phase: S keeps its sign until 8 ms (joint
    # 2 switches first), the right-hand side is smooth there. Step 0.1 ms: measured
    # differences 0.3 % of q - qd's and 0.4 % of P-hat's range; bound 1 %.
    settings = {"simulation.t_end": 0.007, "simulation.step": 0.0001}
    cosimulated = cosim.run(load(name, **settings))
    reference = cosim.run(load(name, **settings, **{"simulation.solver": "monolithic"}))
    assert np.all(reference["reference.s"] < 0.0)    # no switch yet: sgn(S) = -1 throughout
    for signal, start in (("reference.qbar", 0.0), ("estimator.p_hat", None)):
        values = reference[signal]
        span = np.abs(values - (values[0] if start is None else start)).max(axis=0)
        difference = np.abs(cosimulated[signal] - values).max(axis=0)
        assert np.all(difference < 0.01 * span), signal
