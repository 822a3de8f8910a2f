"""cosim reproduce on the paper's diagrams against a tight monolithic solve (LSODA rtol
1e-10): at the diagrams' defaults (continuous coupling, RK4 with 8 substeps of the 1 ms
step) every metric of the ten paper configurations within 1e-5 relative, and Figure 9's
divergence time within 5 ms; the held-input coupling's first-order error; the
discontinuous law before its first switch. (The rest of ``reproduce`` is tested in
tests/unit/paper/test_reproduce.py.)
"""
import numpy as np
import pytest

import cosim
from cosim.paper.configurations import CONFIGURATIONS, PAPER_DIAGRAMS
from cosim.paper.reproduce import measure

QUIET = dict(say=lambda line: None)
TIGHT = {"simulation.solver": "monolithic", "simulation.rtol": 1e-10,
         "simulation.atol": 1e-12}
METRICS = ("max_abs_error_after_5s", "rms_error", "final_p_hat", "max_abs_p_hat_after_5s",
           "mean_s_kd_s", "mean_s_kphi_s")


def load(name: str, **overrides) -> cosim.Diagram:
    return cosim.load(PAPER_DIAGRAMS / f"{name}.yaml", overrides)


def entry(config, **overrides) -> dict:
    diagram = load(config.name, **overrides)
    return measure(config, diagram, cosim.run(diagram))


# Measured 2026-12-16 (20 s, defaults): largest relative difference 8.9e-6 (Fig 12's
# rms_error; the others 1e-8 to 9e-7); with 1 substep it was 2.1e-4 (the kinks of sat and
# clip in the start-up transient cost RK4 its order there). Fig 9 diverges at 4.822 s,
# LSODA at 4.8207 s. Each configuration is about 2 s here (the monolithic solve most).
@pytest.mark.slow
@pytest.mark.parametrize("config", [c for c in CONFIGURATIONS if c.figure is not None],
                         ids=lambda c: c.label.replace(" ", ""))
def test_metrics_within_1e5_of_the_tight_monolithic_solve(config):
    cosimulated = entry(config, **{"simulation.error_estimate": "none"})
    reference = entry(config, **TIGHT)
    assert cosimulated["status"] == reference["status"]
    if reference["status"] == "diverged":           # Fig 9: the estimates run away
        assert abs(cosimulated["diverged_at"] - reference["diverged_at"]) < 0.005
        return
    for name in METRICS:
        if reference[name] is None:
            assert cosimulated[name] is None, name
            continue
        ours, theirs = np.atleast_1d(cosimulated[name]), np.atleast_1d(reference[name])
        assert np.all(np.abs(ours - theirs) <= 1e-5 * np.abs(theirs)), (name, ours, theirs)


def test_held_inputs_are_first_order(tmp_path):
    # Fig 7 (phi = 10, no actuator) with coupling: jacobi (inputs held over the step) has
    # the largest step error; halving h halves it.
    def metric(**overrides):
        results = cosim.run(load("fig07_continuous_vsc_phi10", **{"simulation.t_end": 5.5,
                                                                   "simulation.substeps": 1,
                                                                   **overrides}))
        return np.array(results.summary["metrics"]["max_abs_error_after_5s"])

    reference = metric(**{"simulation.solver": "monolithic"})
    held = {"simulation.coupling": "jacobi", "simulation.error_estimate": "none"}
    coarse = np.abs(metric(**held) - reference)
    fine = np.abs(metric(**held, **{"simulation.step": 0.0005}) - reference)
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
