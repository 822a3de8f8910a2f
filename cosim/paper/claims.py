"""The paper's six claims about Section 6, and its bounds (3.4), (4.9), (4.8), as functions
of the numbers a reproduction measured.

Nothing here runs a simulation: each claim takes the configuration entries of
``claims.json`` (dicts with ``figure``, ``status``, ``max_abs_error_after_5s``,
``final_p_hat``, ...) and returns its verdict with the numbers it compared, so a verdict
follows the numbers, whatever they are. A claim whose configurations were not run (``--only``)
has ``holds: None``.

How each claim is read (the paper states them in words; these are the measurable forms):

- *tracking error* of a run: the larger joint's max |q - qd| over t >= 5 s (rad), after the
  start-up transient; a run that did not finish (diverged, failed) has an infinite error.
- "bigger" between two errors means bigger by more than ``MARGIN`` (10 %); a smaller
  difference is a tie, so the comparison does not hold. The co-simulation's metrics at
  h = 1 ms differ from the monolithic solve's by 1-15 % (33 % for Fig 7), so a difference
  of a few per cent says nothing about the law.
- 1: the combination's error is smaller than switching-sigma's (Fig 10, 11 vs 4) and than
  continuous VSC's with the same boundary layer (10 vs 6, 11 vs 7).
- 2: phi = 10 has a bigger error than phi = 0.1, for both laws, with and without actuator.
- 3: each law's error with the actuator is bigger than without (the paper's figures; the
  discontinuous law, not in the paper, is shown beside but does not count).
- 4: switching-sigma's final estimates (Figs 4, 5) are within ``CLOSE_TO_TRUE`` kg of the
  true masses.
- 5: Fig 8 (phi = 0.1, actuator) finishes with a tracking error below ``TRACKS_WELL`` rad.
- 6: *drift* is a run that diverges or whose estimates leave |p_i| <= 2 m0 after 5 s (2 m0:
  where switching sigma is at full strength). Holds if some continuous-VSC run drifts (Figs
  6-9) and no combination run does (Figs 10-13).
"""
from __future__ import annotations

import math
from typing import Any, Callable, Iterable, Sequence

Entry = dict[str, Any]
Claim = dict[str, Any]

#: claim 4's "close to 1": within this distance of the true mass (kg), half the initial
#: estimate error |0.8 - 1| = |1.2 - 1| = 0.2 kg
CLOSE_TO_TRUE = 0.1
#: claim 5's "tracks well": tracking error below this (rad), 1 % of joint 1's amplitude
TRACKS_WELL = 0.01
#: the true parameters P = (m1, m2) of the simulated arm (kg)
TRUE_PARAMETERS = (1.0, 1.0)
#: m0 of the switching sigma (kg); drift is |p_i| beyond 2 m0
M0 = 1.1
#: an error is "bigger" than another only by more than this fraction of it
MARGIN = 0.10


# -- the bounds of Sections 3 and 4 ------------------------------------------------------
def bound_switching_sigma(kd: Sequence[float], d0: Sequence[float]) -> float:
    """(3.4): bound on the time average of S^T Kd S, sum_i d_i0^2 / kd_i."""
    return sum(d * d / k for k, d in zip(kd, d0))


def bound_continuous_vsc(kd: Sequence[float], d0: Sequence[float],
                         phi: Sequence[float]) -> float:
    """(4.9): bound on the average of S^T (Kd + d0/phi) S, sum phi d0^2 / (kd phi + d0)."""
    return sum(f * d * d / (k * f + d) for k, d, f in zip(kd, d0, phi))


def bound_slotine(kd: Sequence[float], d0: Sequence[float], phi: Sequence[float]) -> float:
    """(4.8), Slotine's bound on the same average as (4.9)."""
    return sum((9 * f * f * k * k + 18 * f * f * k * d + 9 * f * d * d) / (k * f + d)
               for k, d, f in zip(kd, d0, phi))


def bounds_for(law: str, kd: Sequence[float], d0: Sequence[float],
               phi: Sequence[float] | None) -> dict[str, Any]:
    """The paper's bound for ``law``: equation, the averaged quantity it bounds, values.

    switching-sigma: (3.4) on mean S^T Kd S; continuous VSC and the combination: (4.9) and
    Slotine's (4.8) on mean S^T (Kd + d0/phi) S; the discontinuous law: none.
    """
    if law == "switching_sigma":
        return {"bound_equation": "(3.4)", "bounded": "mean_s_kd_s",
                "bound": bound_switching_sigma(kd, d0), "slotine_bound": None}
    if law in ("continuous_vsc", "combination") and phi is not None:
        return {"bound_equation": "(4.9)", "bounded": "mean_s_kphi_s",
                "bound": bound_continuous_vsc(kd, d0, phi),
                "slotine_bound": bound_slotine(kd, d0, phi)}
    return {"bound_equation": None, "bounded": None, "bound": None, "slotine_bound": None}


# -- measures of one run -----------------------------------------------------------------
def finished(entry: Entry) -> bool:
    """The run reached t_end (status ok)."""
    return entry.get("status") == "ok"


def tracking_error(entry: Entry) -> float:
    """The larger joint's max |q - qd| after 5 s (rad); infinite if the run did not finish."""
    errors = entry.get("max_abs_error_after_5s")
    if not finished(entry) or not errors:
        return math.inf
    return max(errors)


def estimate_error(entry: Entry, true: Sequence[float] = TRUE_PARAMETERS) -> float:
    """max_i |p_i(t_end) - true_i| (kg); infinite if the run did not finish."""
    final = entry.get("final_p_hat")
    if not finished(entry) or not final:
        return math.inf
    return max(abs(p - p_true) for p, p_true in zip(final, true))


def drifts(entry: Entry, m0: float = M0) -> bool:
    """The estimates drift: the run diverged, or some |p_i| > 2 m0 after 5 s."""
    peak = entry.get("max_abs_p_hat_after_5s")
    if not finished(entry) or not peak:
        return True
    return max(peak) > 2.0 * m0


# -- the claims ----------------------------------------------------------------------------
CLAIM_TEXTS = {
    1: "The combination law tracks better than switching-sigma and than continuous VSC "
       "(Figs 10, 11 vs 4, 6, 7).",
    2: "A bigger boundary layer gives a bigger position error.",
    3: "Actuator dynamics make every law's error bigger than without.",
    4: "Under switching-sigma the estimates converge close to 1.",
    5: "A small boundary layer still tracks well with actuator dynamics (Fig 8).",
    6: "Continuous VSC alone lets the estimates drift; sigma-modification prevents it.",
}


def _run(entry: Entry) -> dict[str, Any]:
    """How a run appears in evidence: figure (or name), status, tracking error."""
    shown = {"figure": entry.get("figure"), "name": entry.get("name"),
             "status": entry.get("status"), "tracking_error": _number(tracking_error(entry))}
    if entry.get("status") != "ok":
        shown["diverged_at"] = entry.get("diverged_at")
    return shown


def _number(value: float) -> float | None:
    """JSON has no infinity: an unfinished run's infinite error is shown as null."""
    return None if math.isinf(value) else value


def _missing(figures: Iterable[int], by_figure: dict[int, Entry]) -> list[int]:
    return [f for f in figures if f not in by_figure]


def _verdict(claim_id: int, holds: bool | None, measure: str, evidence: list) -> Claim:
    return {"id": claim_id, "text": CLAIM_TEXTS[claim_id], "holds": holds, "measure": measure,
            "evidence": evidence}


def _not_run(claim_id: int, measure: str, missing: list[int]) -> Claim:
    return _verdict(claim_id, None, measure, [
        {"not_evaluated": f"figure(s) {', '.join(map(str, missing))} were not run"}])


def _pairwise(claim_id: int, pairs: list[tuple[int, int]], by_figure: dict[int, Entry],
              measure: str, relation: str, test: Callable[[float, float], bool]) -> Claim:
    """A claim that ``test(error(a), error(b))`` holds for every figure pair (a, b)."""
    missing = _missing({f for pair in pairs for f in pair}, by_figure)
    if missing:
        return _not_run(claim_id, measure, sorted(missing))
    evidence = []
    for a, b in pairs:
        ea, eb = tracking_error(by_figure[a]), tracking_error(by_figure[b])
        evidence.append({"compared": f"Fig {a} {relation} Fig {b}", "holds": test(ea, eb),
                         "ratio": _ratio(ea, eb),
                         "runs": [_run(by_figure[a]), _run(by_figure[b])]})
    return _verdict(claim_id, all(e["holds"] for e in evidence), measure, evidence)


def _ratio(a: float, b: float) -> float | None:
    """a / b, None when it is not a finite number (a run did not finish)."""
    if math.isinf(a) or math.isinf(b) or b == 0.0:
        return None
    return a / b


def bigger(a: float, b: float, margin: float = MARGIN) -> bool:
    """a exceeds b by more than ``margin`` of b (an unfinished run's inf beats any finite)."""
    return a > (1.0 + margin) * b


def smaller(a: float, b: float, margin: float = MARGIN) -> bool:
    """a is below b by more than ``margin`` of a (b exceeds a by the margin)."""
    return bigger(b, a, margin)


ERROR_DEFINITION = "tracking error: the larger joint's max |q - qd| over t >= 5 s (rad)"
ERROR_MEASURE = ERROR_DEFINITION + f", compared with a {MARGIN:.0%} margin (a closer pair is a tie)"


def claim_1(by_figure: dict[int, Entry]) -> Claim:
    """Claim 1: the combination (Figs 10, 11) tracks better than Figs 4, 6, 7."""
    return _pairwise(1, [(10, 4), (11, 4), (10, 6), (11, 7)], by_figure,
                     ERROR_MEASURE + "; holds if smaller for the combination in every pair",
                     "error <", smaller)


def claim_2(by_figure: dict[int, Entry]) -> Claim:
    """Claim 2: phi = 10 errs more than phi = 0.1, both laws, with and without actuator."""
    return _pairwise(2, [(7, 6), (9, 8), (11, 10), (13, 12)], by_figure,
                     ERROR_MEASURE + "; holds if phi = 10 is bigger than phi = 0.1 in every pair",
                     "error >", bigger)


def claim_3(by_figure: dict[int, Entry], extra: Sequence[tuple[Entry, Entry]] = ()) -> Claim:
    """``extra``: (with actuator, without) pairs not in the paper, shown but not counted."""
    claim = _pairwise(3, [(5, 4), (8, 6), (9, 7), (12, 10), (13, 11)], by_figure,
                      ERROR_MEASURE + "; holds if bigger with the actuator in every pair of "
                                      "the paper's figures", "error >", bigger)
    for with_actuator, without in extra:
        ea, eb = tracking_error(with_actuator), tracking_error(without)
        claim["evidence"].append({
            "compared": f"{with_actuator.get('name')} error > {without.get('name')}",
            "holds": bigger(ea, eb), "counted": False, "ratio": _ratio(ea, eb),
            "runs": [_run(with_actuator), _run(without)]})
    return claim


def claim_4(by_figure: dict[int, Entry], close: float = CLOSE_TO_TRUE) -> Claim:
    """Claim 4: switching-sigma's final estimates (Figs 4, 5) lie within ``close`` kg of 1."""
    measure = (f"max_i |p_i(t_end) - 1| (kg); holds if <= {close:g} for Figs 4 and 5 "
               f"(true masses 1 kg, start 0.8 and 1.2)")
    missing = _missing((4, 5), by_figure)
    if missing:
        return _not_run(4, measure, missing)
    evidence = []
    for figure in (4, 5):
        entry = by_figure[figure]
        error = estimate_error(entry)
        evidence.append({"figure": figure, "status": entry.get("status"),
                         "final_p_hat": entry.get("final_p_hat"),
                         "estimate_error": _number(error), "holds": error <= close})
    return _verdict(4, all(e["holds"] for e in evidence), measure, evidence)


def claim_5(by_figure: dict[int, Entry], well: float = TRACKS_WELL) -> Claim:
    """Claim 5: Fig 8 finishes with a tracking error below ``well`` rad."""
    measure = ERROR_DEFINITION + f"; holds if Fig 8 finishes with error < {well:g} rad"
    if 8 not in by_figure:
        return _not_run(5, measure, [8])
    error = tracking_error(by_figure[8])
    evidence = [{"figure": 8, "run": _run(by_figure[8]), "threshold": well,
                 "holds": error < well}]
    if 6 in by_figure:
        without = tracking_error(by_figure[6])
        evidence.append({"figure": 6, "note": "the same law without actuator, for scale",
                         "run": _run(by_figure[6]),
                         "ratio_fig8_to_fig6": _number(error / without) if without else None})
    return _verdict(5, evidence[0]["holds"], measure, evidence)


def claim_6(by_figure: dict[int, Entry], m0: float = M0) -> Claim:
    """Claim 6: some continuous-VSC run drifts, no combination run does."""
    measure = (f"drift: the run diverges or some |p_i| > 2 m0 = {2 * m0:g} kg after 5 s; holds "
               f"if some continuous-VSC run (Figs 6-9) drifts and no combination run "
               f"(Figs 10-13) does")
    vsc, combination = (6, 7, 8, 9), (10, 11, 12, 13)
    missing = _missing(vsc + combination, by_figure)
    if missing:
        return _not_run(6, measure, missing)
    evidence = []
    for figure in vsc + combination:
        entry = by_figure[figure]
        evidence.append({"figure": figure, "law": entry.get("law"), "status": entry.get("status"),
                         "diverged_at": entry.get("diverged_at"),
                         "max_abs_p_hat_after_5s": entry.get("max_abs_p_hat_after_5s"),
                         "final_p_hat": entry.get("final_p_hat"), "drifts": drifts(entry, m0)})
    some_vsc_drifts = any(e["drifts"] for e in evidence if e["figure"] in vsc)
    no_combination_drifts = not any(e["drifts"] for e in evidence if e["figure"] in combination)
    return _verdict(6, some_vsc_drifts and no_combination_drifts, measure, evidence)


def evaluate_claims(entries: Sequence[Entry]) -> list[Claim]:
    """The six claims, in order, from the configuration entries of a reproduction."""
    by_figure = {e["figure"]: e for e in entries if e.get("figure") is not None}
    by_name = {e.get("name"): e for e in entries}
    extra = []
    pair = (by_name.get("discontinuous_actuator"), by_name.get("discontinuous"))
    if all(e is not None and e.get("status") != "skipped" for e in pair):
        extra.append(pair)
    return [claim_1(by_figure), claim_2(by_figure), claim_3(by_figure, extra),
            claim_4(by_figure), claim_5(by_figure), claim_6(by_figure)]
