"""Time events of model-exchange FMUs against fmpy: discrete outputs of an FMU *with*
states read after each event (tests/fmus/stair_state_me.c: a counter beside a state whose
slope it is), on both couplings and with events between and on communication points; and
an FMU that asks to terminate at an event (tests/fmus/stair_me.c with stop_count, as
Reference FMUs' Stair stops at 9 s): the point's row recorded as fmpy records it."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from tests.fmu_helpers import build_fmus, compiler

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    return build_fmus(tmp_path_factory.mktemp("time_events"), "stair_state_me", "stair_me")


@pytest.mark.parametrize("coupling", ["continuous", "jacobi"])
@pytest.mark.parametrize("period", [1.0, 0.7345])
def test_discrete_outputs_of_an_fmu_with_states_after_time_events(fmus, coupling, period):
    import fmpy
    path = fmus / f"stair_{coupling}_{period}.yaml"
    path.write_text(f"""\
simulation: {{t_end: 9.5, step: 0.01, error_estimate: none, coupling: {coupling}}}
blocks:
  s: {{type: fmu, path: stair_state_me.fmu, parameters: {{period: {period}}}}}
""")
    run = cosim.run(cosim.load(path))
    assert run.summary["status"] == "ok", run.summary.get("message")
    theirs = fmpy.simulate_fmu(str(fmus / "stair_state_me.fmu"), fmi_type="ModelExchange",
                               stop_time=9.5, output_interval=0.01,
                               start_values={"period": period}, output=["counter", "x"])
    after = {float(t): (float(c), float(x)) for t, c, x in theirs.tolist()}  # later row wins
    counter = [after[float(t)][0] for t in run.time]
    assert [float(v) for v in run["s.counter"][:, 0]] == counter
    assert run["s.counter"][-1, 0] == 1 + int(9.5 / period)
    x = np.array([after[float(t)][1] for t in run.time])
    assert np.max(np.abs(run["s.x"][:, 0] - x)) < 1e-9


def test_a_terminate_request_at_an_event_keeps_the_points_row(fmus):
    """stop_count 9: at t = 9 s the FMU asks to terminate instead of counting to 10; the
    run stops there (status stopped) with its last row at 9 s, counter 9, as fmpy's."""
    import fmpy
    path = fmus / "stair_stop.yaml"
    path.write_text("""\
simulation: {t_end: 10.0, step: 0.2, error_estimate: none}
blocks:
  s: {type: fmu, path: stair_me.fmu, parameters: {stop_count: 9}}
""")
    run = cosim.run(cosim.load(path))
    assert run.summary["status"] == "stopped", run.summary.get("message")
    assert "asked to terminate" in run.summary["message"]
    theirs = fmpy.simulate_fmu(str(fmus / "stair_me.fmu"), fmi_type="ModelExchange",
                               stop_time=10.0, output_interval=0.2,
                               start_values={"stop_count": 9}, output=["counter"])
    assert run.time[-1] == pytest.approx(theirs["time"][-1]) == pytest.approx(9.0)
    assert run["s.counter"][-1, 0] == theirs["counter"][-1] == 9.0
