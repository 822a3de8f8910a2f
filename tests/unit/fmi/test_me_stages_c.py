"""The C stage calls of a joined model-exchange FMU (cosim/fmi/importer/me_stages_c.py,
me_stage.c) against the ctypes ones of me_stages.py (``COSIM_ME_STAGES=python``): the same
FMI calls with the same values, so the same numbers bit for bit, and the same failure
(block, time, message) - on the generated engine (van_der_pol_me; lag_me, whose output
feeds through from its input; lag3_me, FMI 3) and on the interpreted engine with time
events between the stages (stair_state_me: the event iteration moves the FMU, the C calls
must set time and states again).

figure2's actuator swap-in (C stage calls against ctypes, generated against compiled):
tests/system/test_fmu_swap_in.py."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.fmi.importer import me_stages_c
from tests.fmu_helpers import build_fmus, compiler, load_written
from tests.unit.solvers.test_generated_fmus import ME_FED, ME_LOOP, assert_same_numbers

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    folder = build_fmus(tmp_path_factory.mktemp("me_stages_c"), "van_der_pol_me", "lag_me",
                        "stair_state_me")
    return build_fmus(folder, "lag3_me", platform="x86_64-linux")


@pytest.fixture
def counted(monkeypatch):
    """How many times the C stage calls were made for a block (``c_stage_calls``
    returning them, not None)."""
    made = {"count": 0}
    original = me_stages_c.c_stage_calls

    def counting(block, names):
        calls = original(block, names)
        made["count"] += calls is not None
        return calls
    monkeypatch.setattr("cosim.fmi.importer.me_stages.c_stage_calls", counting)
    return made


def both_stage_calls(monkeypatch, counted, make_run):
    """The run with the ctypes stage calls, then with the C ones (which must be used)."""
    monkeypatch.setenv("COSIM_ME_STAGES", "python")
    python = make_run()
    assert counted["count"] == 0
    monkeypatch.delenv("COSIM_ME_STAGES")
    c = make_run()
    assert counted["count"] >= 1
    return python, c


def written(fmus, template: str, engine: str = "generated", fail: str = "", name="d.yaml"):
    text = template.format(substeps=1, order=1, fail=fail, engine=f", engine: {engine}")
    return load_written(fmus, text, name)


def test_the_extension_builds_where_there_is_a_compiler():
    module = me_stages_c.extension()
    assert module is not None and hasattr(module, "make")


@pytest.mark.parametrize("template, path", [(ME_LOOP, None), (ME_FED, None),
                                            (ME_FED, "lag3_me.fmu")])
def test_c_stage_calls_give_the_ctypes_numbers_bit_for_bit(fmus, monkeypatch, counted,
                                                           template, path):
    if path is not None:
        template = template.replace("path: lag_me.fmu", f"path: {path}")
    python, c = both_stage_calls(monkeypatch, counted,
                                 lambda: cosim.run(written(fmus, template)))
    assert c.summary["status"] == "ok"
    assert np.max(np.abs(c.signals[next(iter(c.signals))])) > 0.1         # it moved
    assert_same_numbers(python, c)


def test_a_failure_in_the_c_stage_calls_names_the_block_and_time(fmus, monkeypatch, counted):
    python, c = both_stage_calls(
        monkeypatch, counted, lambda: cosim.run(written(fmus, ME_LOOP, fail=", fail_time: 0.25")))
    s = c.summary
    assert s["status"] == "failed" and s["block"] == "vdp" and 0.25 <= s["failed_at"] <= 0.251
    assert "fmi2GetDerivatives" in s["message"] and "failed on purpose" in s["message"]
    for key in ("status", "block", "failed_at", "message", "points"):
        assert s[key] == python.summary[key], key
    assert_same_numbers(python, c)


@pytest.mark.parametrize("period", [0.25, 0.0731])
def test_c_stage_calls_with_time_events_between_stages(fmus, monkeypatch, counted, period):
    """stair_state_me joined to the continuous system on the interpreted engine: its time
    events (on and between communication points) run the event iteration between the
    stage calls; the C calls give the ctypes calls' numbers bit for bit."""
    path = fmus / f"stair_{period}.yaml"
    path.write_text(f"""\
simulation: {{t_end: 2.0, step: 0.01, error_estimate: none}}
blocks:
  s: {{type: fmu, path: stair_state_me.fmu, parameters: {{period: {period}}}}}
""")
    python, c = both_stage_calls(monkeypatch, counted, lambda: cosim.run(cosim.load(path)))
    assert c.summary["status"] == "ok" and c.summary["engine"] == "interpreted"
    assert c["s.counter"][-1, 0] == 1 + int(2.0 / period)
    assert_same_numbers(python, c, "interpreted")


def test_without_a_compiler_there_is_no_extension(monkeypatch, tmp_path):
    """No C compiler (and nothing cached): ``extension`` is None, so ``stage_calls`` keeps
    the ctypes calls."""
    monkeypatch.setenv("CC", "no-such-c-compiler-anywhere")
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path))
    me_stages_c.extension.cache_clear()
    try:
        assert me_stages_c.extension() is None
    finally:
        me_stages_c.extension.cache_clear()


@pytest.mark.parametrize("stages", ["python", "c"])
def test_a_python_path_that_moves_the_fmu_makes_the_stage_calls_set_it_again(
        fmus, monkeypatch, stages):
    """The stage calls set time and states only when they changed since they last set
    them; a Python path that moves the FMU (``state_derivatives`` at another time and state)
    clears what they remember, so the same stage call gives the same derivatives again."""
    if stages == "python":
        monkeypatch.setenv("COSIM_ME_STAGES", "python")
    else:
        monkeypatch.delenv("COSIM_ME_STAGES", raising=False)
    block = written(fmus, ME_LOOP).blocks["vdp"]
    block.start(0.0, 0.001)
    try:
        block.join_continuous_system()
        made_in_c = type(block.derivatives).__name__ == "builtin_function_or_method"
        assert made_in_c == (stages == "c")
        first = block.derivatives(None, 0.1, [1.0, 0.5], [[0.2]])
        assert block.state_derivatives(0.3, [-2.0, 3.0]) != first     # moved elsewhere
        assert block.derivatives(None, 0.1, [1.0, 0.5], [[0.2]]) == first
        assert block.outputs(None, 0.1, [1.0, 0.5], [[0.2]]) == [[1.0], [0.5]]
    finally:
        block.stop()
