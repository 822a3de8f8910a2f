"""The six claims and the bounds (3.4), (4.9), (4.8) as functions of made-up numbers.

The entries below are invented (not simulated): a baseline where every claim holds, then
one number changed at a time to see that claim's verdict flip. So the verdicts are
computed from the numbers, not written in.
"""
import copy
import json
import math

import pytest

from cosim.paper import claims
from cosim.paper.claims import (
    bound_continuous_vsc,
    bound_slotine,
    bound_switching_sigma,
    bounds_for,
    evaluate_claims,
    tracking_error,
)

LAWS = {4: "switching_sigma", 5: "switching_sigma", 6: "continuous_vsc", 7: "continuous_vsc",
        8: "continuous_vsc", 9: "continuous_vsc", 10: "combination", 11: "combination",
        12: "combination", 13: "combination"}
# made-up worst-joint errors after 5 s (rad), ordered as the paper says they should be
ERRORS = {4: 0.004, 5: 0.006, 6: 0.003, 7: 0.012, 8: 0.004, 9: 0.020,
          10: 0.0003, 11: 0.002, 12: 0.0005, 13: 0.004}


def entry(figure: int, error: float, status: str = "ok", final=(1.05, 0.97),
          peak=(1.1, 1.0)) -> dict:
    return {"name": f"fig{figure:02d}", "figure": figure, "law": LAWS[figure], "status": status,
            "diverged_at": None if status == "ok" else 3.5,
            "max_abs_error_after_5s": [error / 2, error], "final_p_hat": list(final),
            "max_abs_p_hat_after_5s": list(peak)}


def baseline() -> dict[int, dict]:
    """Every claim holds: Fig 9 drifts (diverges), the combination's estimates stay near 1."""
    entries = {f: entry(f, e) for f, e in ERRORS.items()}
    entries[9] = entry(9, math.nan, status="diverged", final=(7e3, 4e4), peak=(7e3, 4e4))
    entries[9]["max_abs_error_after_5s"] = None
    return entries


def verdicts(entries: dict[int, dict]) -> list:
    return [c["holds"] for c in evaluate_claims(list(entries.values()))]


def test_baseline_holds_every_claim():
    assert verdicts(baseline()) == [True] * 6


def test_claims_are_numbered_and_carry_the_paper_text_and_evidence():
    result = evaluate_claims(list(baseline().values()))
    assert [c["id"] for c in result] == [1, 2, 3, 4, 5, 6]
    assert result[0]["text"].startswith("The combination law tracks better")
    assert all(c["evidence"] and c["measure"] for c in result)
    json.dumps(result, allow_nan=False)      # an unfinished run's inf is shown as null


T, F = True, False


def errors(worst: float) -> dict:
    return {"max_abs_error_after_5s": [worst / 2, worst]}


@pytest.mark.parametrize("change, expected", [
    # Fig 11 (0.002) no longer 10 % better than Fig 4
    (lambda e: e[4].update(errors(0.0021)), [F, T, T, T, T, T]),
    # Fig 7 nearly as good as Fig 11: claim 1 and (7 vs 6) claim 2
    (lambda e: e[7].update(errors(0.0021)), [F, F, T, T, T, T]),
    # phi = 10 (Fig 13, 0.004) hardly worse than phi = 0.1 (Fig 12)
    (lambda e: e[12].update(errors(0.0039)), [T, F, T, T, T, T]),
    # Figs 8 and 9 both diverge: a tie for claim 2; Fig 8 does not track for claim 5
    (lambda e: e[8].update(status="diverged"), [T, F, T, T, F, T]),
    # the actuator adds only 5 %: a tie
    (lambda e: e[5].update(errors(0.0042)), [T, T, F, T, T, T]),
    # the actuator helps the combination at phi = 0.1
    (lambda e: e[12].update(errors(0.0002)), [T, T, F, T, T, T]),
    # switching-sigma's estimate ends 0.15 kg off
    (lambda e: e[5].update(final_p_hat=[1.15, 0.97]), [T, T, T, F, T, T]),
    # Fig 4 diverges: claim 4 fails, and Fig 5 cannot be worse than a diverged Fig 4
    (lambda e: e[4].update(status="diverged"), [T, T, F, F, T, T]),
    # Fig 8 above 0.01 rad
    (lambda e: e[8].update(errors(0.011)), [T, T, T, T, F, T]),
    # no continuous-VSC run drifts
    (lambda e: e.update({9: entry(9, 0.02)}), [T, T, T, T, T, F]),
    # a combination run's estimate goes beyond 2 m0
    (lambda e: e[12].update(max_abs_p_hat_after_5s=[1.1, 2.5]), [T, T, T, T, T, F]),
    (lambda e: e[13].update(status="diverged"), [T, T, T, T, T, F]),
])
def test_changed_numbers_flip_the_verdicts(change, expected):
    entries = copy.deepcopy(baseline())
    change(entries)
    assert verdicts(entries) == expected


def test_a_claim_whose_figures_were_not_run_is_not_evaluated():
    entries = baseline()
    del entries[8]
    result = evaluate_claims(list(entries.values()))
    assert [c["holds"] for c in result] == [True, None, None, True, None, None]
    assert "8" in result[1]["evidence"][0]["not_evaluated"]


def test_the_discontinuous_pair_is_shown_but_not_counted_in_claim_3():
    entries = list(baseline().values())
    entries += [{"name": "discontinuous", "figure": None, "law": "discontinuous",
                 "status": "ok", "max_abs_error_after_5s": [0.001, 0.002]},
                {"name": "discontinuous_actuator", "figure": None, "law": "discontinuous",
                 "status": "ok", "max_abs_error_after_5s": [0.001, 0.001]}]
    claim = evaluate_claims(entries)[2]
    extra = [e for e in claim["evidence"] if e.get("counted") is False]
    assert len(extra) == 1 and extra[0]["holds"] is False
    assert claim["holds"] is True


def test_a_run_that_did_not_finish_has_infinite_error_and_bigger_needs_the_margin():
    assert tracking_error({"status": "diverged", "max_abs_error_after_5s": [0.1, 0.1]}) \
        == math.inf
    assert tracking_error({"status": "ok", "max_abs_error_after_5s": [0.1, 0.3]}) == 0.3
    assert claims.bigger(math.inf, 1.0) and not claims.bigger(math.inf, math.inf)
    assert claims.bigger(1.11, 1.0) and not claims.bigger(1.09, 1.0)
    assert claims.smaller(1.0, 1.11) and not claims.smaller(1.0, 1.09)


# -- bounds ----------------------------------------------------------------------------------
KD, D0 = [2.0, 2.0], [2.0, 2.0]


def test_bound_3_4_is_sum_of_d0_squared_over_kd():
    assert bound_switching_sigma(KD, D0) == pytest.approx(2 * 4 / 2)
    assert bound_switching_sigma([1.0, 4.0], [3.0, 2.0]) == pytest.approx(9 + 1)


def test_bound_4_9_by_hand():
    # per joint phi d0^2 / (kd phi + d0): 0.1 * 4 / 2.2 and 10 * 4 / 22
    assert bound_continuous_vsc(KD, D0, [0.1, 0.1]) == pytest.approx(2 * 0.4 / 2.2)
    assert bound_continuous_vsc(KD, D0, [10.0, 10.0]) == pytest.approx(2 * 40 / 22)


def test_slotine_bound_4_8_by_hand_and_looser_than_4_9():
    # per joint (9 phi^2 kd^2 + 18 phi^2 kd d0 + 9 phi d0^2) / (kd phi + d0), phi = 0.1:
    # (0.36 + 0.72 + 3.6) / 2.2
    assert bound_slotine(KD, D0, [0.1, 0.1]) == pytest.approx(2 * 4.68 / 2.2)
    for phi in (0.01, 0.1, 1.0, 10.0, 100.0):
        assert bound_slotine(KD, D0, [phi] * 2) > bound_continuous_vsc(KD, D0, [phi] * 2)


def test_bounds_for_each_law():
    assert bounds_for("switching_sigma", KD, D0, None)["bound_equation"] == "(3.4)"
    vsc = bounds_for("continuous_vsc", KD, D0, [0.1, 0.1])
    assert vsc["bounded"] == "mean_s_kphi_s" and vsc["slotine_bound"] > vsc["bound"]
    assert bounds_for("combination", KD, D0, [10.0, 10.0])["bound_equation"] == "(4.9)"
    assert bounds_for("discontinuous", KD, D0, None)["bound"] is None
