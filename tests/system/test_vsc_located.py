"""The paper's VSC with its kinks as events (issue 22, optional): figure2's switching
term -d0 sat(S/phi) with zero crossings at S = +-phi and no on_event, so the hybrid master
ends the step at each kink instead of RK4 stepping over it (docs/master.md, "The VSC's
kinks as events"). Not the default: diagrams/figure2.yaml and its digests are unchanged.

Against figure2 at 32 RK4 substeps (the reference), first second (the start-up, where
S leaves and enters the boundary layer): at 1 substep the located kinks bring joint 2's
error from 5.3e-6 to 8.6e-7 rad, joint 1's from 1.03e-6 to 9.3e-7 rad; 8 substeps
(the paper's diagrams' setting for reproduce) stay better (6.2e-8, 2.6e-7): the remaining
error is the actuator's fast pole and the estimator's sigma switching, not the VSC."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from blocks.paper.control import SwitchingTerm
from cosim.loading.loader import load_diagram


class LocatedSwitchingTerm(SwitchingTerm):
    """The switching term with its kinks as zero crossings: |S_i| = phi_i (sat) or S_i = 0
    (sgn); no on_event, so an event only ends the step there."""

    type_name = "test_vsc_located"

    def configure(self):
        super().configure()
        for i in range(self.p.size):
            if self.p.mode == "sat":
                self.add_zero_crossing(f"upper_{i}", "either")
                self.add_zero_crossing(f"lower_{i}", "either")
            elif self.p.mode == "sgn":
                self.add_zero_crossing(f"zero_{i}", "either")

    def zero_crossings(self, m, t, x, u):
        s, p = u[0], self.p
        if p.mode == "sat":
            return [v for i in range(p.size) for v in (s[i] - p.phi[i], s[i] + p.phi[i])]
        return list(s)


def figure2(located: bool, substeps: int) -> cosim.Diagram:
    d = load_diagram("diagrams/figure2.yaml")
    d.settings.substeps, d.settings.t_end, d.settings.error_estimate = substeps, 1.0, "none"
    if located:
        old = d.blocks["vsc"]
        new = LocatedSwitchingTerm("vsc", mode="sat", d0=list(old.p.d0), phi=list(old.p.phi))
        new.source_line = old.source_line
        d.blocks["vsc"] = new
    return d


def errors(run, reference) -> list[float]:
    grid = np.append(np.diff(run.time) > 0, True) & np.isin(run.time, reference.time)
    assert np.array_equal(run.time[grid], reference.time)
    return [float(np.max(np.abs(run[c][grid] - reference[c])))
            for c in ("plant.q[0]", "plant.q[1]")]


@pytest.mark.slow                       # the 32-substep reference: ~10 s under load
def test_locating_the_vsc_kinks_reduces_figure2s_start_up_error():
    reference = cosim.run(figure2(False, 32))
    plain, located = cosim.run(figure2(False, 1)), cosim.run(figure2(True, 1))
    assert located.summary["status"] == "ok"
    assert located.summary["engine"] == "generated"          # the crossings trace
    assert len(located.events) == 14
    before, after = errors(plain, reference), errors(located, reference)
    assert after[1] < before[1] / 5                           # measured 5.3e-6 -> 8.6e-7
    assert after[0] < before[0]                               # 1.03e-6 -> 9.3e-7
