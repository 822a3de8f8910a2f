"""Linear models between named signals, the loop at a signal and its margins, sampled-data
models, trim, and the analyze command's errors; checked against python-control on the
same systems built by hand."""
from __future__ import annotations

import json

import control
import numpy as np
import pytest

import cosim
from cosim.analysis.jacobians import traced_jacobian
from cosim.analysis.linearize import linearize
from cosim.analysis.loop import loop_report, margins
from cosim.analysis.model import linear_model
from cosim.analysis.trim import trim
from cosim.cli.main import main
from cosim.core.errors import CosimError, LinearizationError

PID = "diagrams/pid-loop.yaml"
KP, KI, KD, TAU = 2.0, 1.0, 0.5, 0.05


def hand_built():
    """C(s) and G(s) of diagrams/pid-loop.yaml, written down again."""
    C = control.tf([KD + KP * TAU, KP + KI * TAU, KI], [TAU, 1.0, 0.0])
    G = control.tf([1.0], [1.0, 3.0, 3.0, 1.0])
    return C, G


def test_pid_loop_margins_match_python_control_margin_on_the_hand_built_loop():
    report, loops = loop_report(cosim.load(PID), "pid.y")
    (element,) = report["elements"]
    C, G = hand_built()
    gm, pm, wpc, wgc = control.margin(C * G)
    assert element["gain_margin"] == pytest.approx(gm, rel=1e-9)
    assert element["phase_margin_deg"] == pytest.approx(pm, rel=1e-9)
    assert element["phase_crossover_rad_s"] == pytest.approx(wpc, rel=1e-9)
    assert element["gain_crossover_rad_s"] == pytest.approx(wgc, rel=1e-9)
    assert element["delay_margin_s"] == pytest.approx(np.radians(pm) / wgc, rel=1e-9)
    # Ms: the peak of |1/(1 + L)| on a dense grid (it cannot exceed the reported peak)
    w = np.linspace(0.01, 10.0, 200001)
    peak = np.max(np.abs(1.0 / (1.0 + (C * G)(1j * w))))
    assert element["sensitivity_peak_ms"] == pytest.approx(peak, rel=1e-6)
    assert element["sensitivity_peak_ms"] >= peak * (1 - 1e-12)
    # and L itself, at a few frequencies
    (_, L), = loops
    for x in (0.1, 1.0, 10.0):
        assert complex(L(1j * x)) == pytest.approx(complex((C * G)(1j * x)), rel=1e-12)
    assert report["closed_loop_stable"] is True


def test_closed_loop_between_named_signals_is_the_feedback_of_the_hand_built_loop():
    model = linear_model(cosim.load(PID), ["ref.y"], ["plant.y"])
    C, G = hand_built()
    closed = control.feedback(C * G, 1)
    assert np.sort_complex(control.poles(model.system)) == pytest.approx(
        np.sort_complex(control.poles(closed)), rel=1e-9)
    for x in (0.0, 0.3, 3.0):
        assert complex(model.system(1j * x)) == pytest.approx(complex(closed(1j * x)), rel=1e-9)
    assert model.how == {"ref": "traced", "error": "traced", "pid": "exact", "plant": "exact"}


def test_opened_loop_from_controller_to_plant_output_is_the_plant():
    model = linear_model(cosim.load(PID), ["pid.y"], ["plant.y"], ["pid.y"])
    _, G = hand_built()
    for x in (0.1, 1.0, 7.0):
        assert complex(model.system(1j * x)) == pytest.approx(complex(G(1j * x)), rel=1e-12)


def test_sum_and_gain_are_exact_by_their_traced_equations():
    diagram = cosim.load(PID)
    jacobian = traced_jacobian(diagram.blocks["error"], 0.0, [], [[0.3], [0.7]])
    assert jacobian.D.tolist() == [[1.0, -1.0]]
    assert jacobian.how == "traced"


def test_sampled_controller_gives_the_sampled_data_loop():
    T = 0.1
    diagram = cosim.load(PID)
    diagram.options["pid"] = cosim_options(sample_time=T)
    report, loops = loop_report(diagram, "pid.y")
    C, G = hand_built()
    Ld = control.c2d(C, T, "zoh") * control.c2d(G, T, "zoh")
    (_, L), = loops
    assert L.dt == pytest.approx(T)
    for x in (0.05, 0.5, 5.0):
        z = np.exp(1j * x * T)
        assert complex(L(z)) == pytest.approx(complex(Ld(z)), rel=1e-9)
    gm, pm, wpc, wgc = control.margin(Ld)
    (element,) = report["elements"]
    assert element["phase_margin_deg"] == pytest.approx(pm, rel=1e-9)
    assert element["gain_margin"] == pytest.approx(gm, rel=1e-9)
    assert "sampled-data model at T = 0.1 s" in report["notes"][0]


def cosim_options(**values):
    from cosim.core.block_options import BlockOptions
    return BlockOptions(**values)


def test_whole_diagram_agrees_with_the_finite_difference_linearisation_of_figure2():
    diagram = cosim.load("diagrams/figure2.yaml")
    model = linear_model(diagram, [], ["plant.q"])
    reference = linearize(diagram)
    ours, theirs = np.asarray(model.system.A), np.asarray(reference.A)
    assert ours.shape == theirs.shape
    assert np.max(np.abs(ours - theirs)) <= 1e-6 * max(1.0, np.max(np.abs(theirs)))
    assert set(model.how.values()) <= {"exact", "traced"}


def test_trim_finds_the_steady_state_of_the_pid_loop():
    point = trim(cosim.load(PID))
    model = linear_model(cosim.load(PID), ["ref.y"], ["plant.y"], point=point)
    # at the steady state the plant's output is the reference (integral action)
    diagram = cosim.load(PID)
    C = np.asarray(diagram.blocks["plant"].linear_model()[2])
    assert float((C @ np.array(point.states["plant"]))[0]) == pytest.approx(1.0, abs=1e-9)
    assert model.system.nstates == 5


def test_margins_of_a_loop_without_crossovers_are_none():
    found = margins(control.tf([0.1], [1.0, 1.0]))
    assert found["gain_crossover_rad_s"] is None and found["phase_margin_deg"] is None


def test_cli_loop_at_writes_the_reports(tmp_path, capsys):
    assert main(["analyze", PID, "--loop-at", "pid.y", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "loop at pid.y[0] (L = -T): PM 39.9" in out
    saved = json.loads((tmp_path / "report.json").read_text())
    assert saved["loop"]["elements"][0]["signal"] == "pid.y[0]"
    for name in ("report.md", "bode.png", "nyquist.png", "step.png"):
        assert (tmp_path / name).stat().st_size > 0


UNREACHABLE = """
simulation: {t_end: 1.0, step: 0.01}
blocks:
  one: {type: constant, value: [1.0]}
  ramp: {type: state_space, A: [[0.0]], B: [[1.0]], C: [[1.0]]}
connections:
  - [one.y, ramp.u]
"""


@pytest.mark.parametrize("argv, message", [
    (["--output", "nope.y"], "unknown block 'nope' in signal 'nope.y'"),
    (["--output", "plant.q"], "has no output port 'q'"),
    (["--output", "error.u1"], "error.u1 is an input; name the output that feeds it"),
    (["--input", "plant.u", "--output", "plant.y"], "plant.u is an input"),
    (["--loop-at", "pid.y[3]"], "out of range"),
    (["--input", "ref.y"], "name the output signal(s)"),
    (["--output", "plant.y", "--block", "plant"], "give one kind"),
    (["--output", "plant.y", "--input", "pid.u=1"], "applies to --block"),
    (["--output", "plant.y", "--trim", "--at", "1"], "either --trim or --at"),
])
def test_cli_bad_signal_requests_exit_2_with_one_line(argv, message, capsys, tmp_path):
    code = main(["analyze", PID, *argv, "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_cli_trim_that_does_not_converge_exits_2(tmp_path, capsys):
    path = tmp_path / "ramp.yaml"
    path.write_text(UNREACHABLE)
    code = main(["analyze", str(path), "--output", "ramp.y", "--trim", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2
    assert "--trim did not converge: largest |dx/dt| 1" in err and "ramp/x[0]" in err
    assert err.count("\n") == 1
    with pytest.raises(LinearizationError):
        trim(cosim.load(str(path)))


def test_errors_are_cosim_errors():
    with pytest.raises(CosimError):
        linear_model(cosim.load(PID), [], [])


SAMPLED_BLOCK = """
simulation: {t_end: 1.0, step: 0.01}
blocks:
  src: {type: constant, value: [1.0]}
  lag: {type: transfer_function, cutoff: 10.0, sample_time: 0.05}
connections:
  - [src.y, lag.u]
"""


def test_block_report_of_a_sampled_block_is_its_discrete_time_model(tmp_path):
    from cosim.analysis.lti import analyze_block

    path = tmp_path / "sampled.yaml"
    path.write_text(SAMPLED_BLOCK)
    report, channels = analyze_block(cosim.load(str(path)), "lag", frequencies=[1.0])
    assert report["sample_time_s"] == 0.05
    (channel,) = report["channels"]
    assert channel["poles"] == [[pytest.approx(np.exp(-10 * 0.05), rel=1e-12), 0.0]]
    assert channel["dc_gain"] == pytest.approx(1.0, rel=1e-12) and channel["stable"]
    hand = control.c2d(control.tf([10.0], [1.0, 10.0]), 0.05, "zoh")
    row = channel["at_frequencies"][0]
    assert row["gain"] == pytest.approx(abs(complex(hand(np.exp(0.05j)))), rel=1e-12)
    assert "discrete" not in channel                     # no second hold on top


def test_cli_trim_and_a_sampled_controller(tmp_path, capsys):
    assert main(["analyze", PID, "--input", "ref.y", "--output", "plant.y", "--trim",
                 "--out", str(tmp_path / "trim")]) == 0
    saved = json.loads((tmp_path / "trim" / "report.json").read_text())["model"]
    assert saved["operating_point"]["how"] == "trimmed (dx/dt = 0)"
    assert saved["channels"][0]["dc_gain"] == pytest.approx(1.0, rel=1e-9)
    capsys.readouterr()
    assert main(["analyze", PID, "--loop-at", "pid.y", "--set", "pid.sample_time=0.05",
                 "--out", str(tmp_path / "sampled")]) == 0
    out = capsys.readouterr().out
    assert "linear model (discrete-time, T = 0.05 s)" in out
    assert "note: sampled-data model at T = 0.05 s" in out
    saved = json.loads((tmp_path / "sampled" / "report.json").read_text())
    assert saved["model"]["time_domain"] == "discrete"
    assert saved["loop"]["sample_time_s"] == 0.05


def test_paper_loop_plant_side_equals_the_finite_difference_group_model():
    """R(s) of the paper's loop, now a signal model (frozen estimator, inputs set at the
    operating point), against GroupModel's finite differences on the same group."""
    from cosim.analysis.linearize import GroupModel
    from cosim.paper.loop_model import LoopModel

    loop = LoopModel(cosim.load("diagrams/figure2.yaml"))
    t, phi = 0.3, 0.1
    R = loop.plant_side(t, phi)
    diagram = loop.with_phi(phi)
    point = loop.operating_point(t, diagram)
    group = [n for n in diagram.blocks if n not in ("actuator", "disturbance")]
    old = GroupModel(diagram, point, group, frozen=["estimator"],
                     outputs=["torque.y"]).state_space()
    keep = [k for k, label in enumerate(old.input_labels) if label.startswith("plant/tau[")]
    assert R.state_labels == [f"plant/x[{k}]" for k in range(4)]
    for w in (0.5, 5.0, 50.0, 500.0):
        ours = np.asarray(R(1j * w))
        theirs = np.asarray(old(1j * w))[:, keep]
        assert np.max(np.abs(ours - theirs)) <= 1e-8 * np.max(np.abs(theirs))


def test_frozen_and_given_inputs_are_checked():
    diagram = cosim.load(PID)
    with pytest.raises(CosimError, match="unknown frozen block 'nope'"):
        linear_model(diagram, [], ["plant.y"], frozen=["nope"])
    from cosim.analysis.linearize import OperatingPoint
    with pytest.raises(CosimError, match="'plant.q' is not an input port"):
        linear_model(diagram, [], ["plant.y"], point=OperatingPoint(inputs={"plant.q": [0.0]}))
    frozen = linear_model(diagram, ["pid.y"], ["plant.y"], ["pid.y"], frozen=["pid"])
    assert frozen.system.nstates == 3                  # the plant's only
