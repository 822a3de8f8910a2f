"""The linear block report against analytic values, and the analyze command's edges."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import cosim
from cosim.analysis.linearize import OperatingPoint
from cosim.analysis.lti import analyze_block, step_times
from cosim.cli.main import main
from cosim.core.errors import NotLinearError

FIGURE2 = "diagrams/figure2.yaml"
H = 0.001          # figure2's communication step


@pytest.fixture(scope="module")
def actuator_report():
    report, _ = analyze_block(cosim.load(FIGURE2), "actuator")
    return report



def test_paper_actuator_against_analytic_values(actuator_report):
    report = actuator_report
    assert report["model"] == "exact" and report["identical_channels"] == 2
    (channel,) = report["channels"]
    assert channel["dc_gain"] == pytest.approx(1.0, abs=1e-12)
    assert channel["poles"] == [[pytest.approx(-100.0, abs=1e-9), 0.0]]
    assert channel["zeros"] == []
    # half-power bandwidth of 100/(s+100) is exactly 100 rad/s
    assert channel["bandwidth_rad_s"] == pytest.approx(100.0, rel=1e-9)
    rows = {row["w_rad_s"]: row for row in channel["at_frequencies"]}
    assert sorted(rows) == [1.0, 2.0, 3.0, 4.0]        # the trajectory's frequencies
    for w, row in rows.items():
        assert row["phase_rad"] == pytest.approx(-math.atan(w / 100.0), abs=1e-9)
        assert row["gain"] == pytest.approx(100.0 / math.hypot(100.0, w), abs=1e-12)
    assert channel["discrete"]["poles"] == [[pytest.approx(math.exp(-100.0 * H), abs=1e-12),
                                            0.0]]


def test_zoh_phase_at_trajectory_frequencies(actuator_report):
    """ZOH equivalent (1 - a)/(z - a), a = exp(-100 h), at z = exp(j w h)."""
    a = math.exp(-100.0 * H)
    for row in actuator_report["channels"][0]["at_frequencies"]:
        w = row["w_rad_s"]
        exact = -math.atan2(math.sin(w * H), math.cos(w * H) - a)
        assert row["discrete_phase_rad"] == pytest.approx(exact, abs=1e-12)
        # the hold costs about half a step of delay: -w h / 2, to within 2 %
        assert row["zoh_phase_change_deg"] == pytest.approx(-math.degrees(w * H / 2), rel=0.02)


def test_step_response_times_of_first_order_lag(actuator_report):
    step = actuator_report["channels"][0]["step"]
    # y = 1 - exp(-100 t): rise 10-90 % = ln 9 / 100, settling 2 % = ln 50 / 100;
    # samples every 3e-6 s, linear interpolation error ~1e-10 s
    assert step["rise_time_s"] == pytest.approx(math.log(9.0) / 100.0, abs=1e-8)
    assert step["settling_time_s"] == pytest.approx(math.log(50.0) / 100.0, abs=1e-8)


def test_step_times_interpolates_and_refuses_unsettled_responses():
    t = np.linspace(0.0, 1.0, 11)
    result = step_times(t, t * 2.0, 2.0)          # a ramp to 2: reaches 10 % at 0.1
    assert result["rise_time_s"] == pytest.approx(0.8)
    assert result["settling_time_s"] == pytest.approx(0.98)
    assert step_times(t, np.sin(10 * t), 1.0)["settling_time_s"] is None


SECOND_ORDER = """
simulation: {t_end: 1.0, step: 0.01}
blocks:
  source: {type: constant, value: [1.0]}
  filter:
    type: state_space
    A: [[0.0, 1.0], [-100.0, -10.0]]
    B: [[0.0], [100.0]]
    C: [[1.0, 0.0]]
connections:
  - [source.y, filter.u]
"""


def test_second_order_state_space_block():
    """wn = 10, zeta = 0.5: poles -5 +- 8.66j, half-power bandwidth
    wn sqrt(1 - 2 z^2 + sqrt(4 z^4 - 4 z^2 + 2))."""
    report, _ = analyze_block(cosim.diagram_from_text(SECOND_ORDER), "filter",
                              frequencies=[10.0])
    (channel,) = report["channels"]
    poles = sorted((complex(re, im) for re, im in channel["poles"]), key=lambda p: p.imag)
    assert poles[0] == pytest.approx(complex(-5.0, -math.sqrt(75.0)), abs=1e-9)
    zeta = 0.5
    bandwidth = 10.0 * math.sqrt(1 - 2 * zeta**2 + math.sqrt(4 * zeta**4 - 4 * zeta**2 + 2))
    assert channel["bandwidth_rad_s"] == pytest.approx(bandwidth, rel=1e-9)
    assert channel["dc_gain"] == pytest.approx(1.0, abs=1e-12)
    assert channel["at_frequencies"][0]["phase_deg"] == pytest.approx(-90.0, abs=1e-9)
    assert channel["at_frequencies"][0]["gain"] == pytest.approx(1.0, abs=1e-12)  # 1/(2 zeta)


def test_nonlinear_block_needs_an_operating_point():
    diagram = cosim.load(FIGURE2)
    with pytest.raises(NotLinearError, match="block 'plant' \\(two_link_arm\\) is not linear"):
        analyze_block(diagram, "plant")
    hanging = [-math.pi / 2, 0.0, 0.0, 0.0]        # gravity enters through cos q1
    point = OperatingPoint(t=0.0, states={"plant": hanging},
                           inputs={"plant.tau": [0.0, 0.0], "plant.d": [0.0, 0.0]})
    report, channels = analyze_block(diagram, "plant", point, frequencies=[1.0])
    assert report["model"] == "linearised" and report["states"] == 4
    assert len(channels) == 16
    # hanging down, the undamped arm is a stable equilibrium: poles on the imaginary axis
    assert max(abs(re) for re, _ in report["poles"]) < 1e-6
    assert min(abs(im) for _, im in report["poles"]) > 1.0


def test_cli_writes_the_block_report(tmp_path, capsys):
    out = tmp_path / "analysis"
    assert main(["analyze", FIGURE2, "--block", "actuator", "--out", str(out)]) == 0
    for name in ("report.json", "report.md", "bode.png", "step.png"):
        assert (out / name).stat().st_size > 0
    report = json.loads((out / "report.json").read_text())
    assert report["channels"][0]["bandwidth_rad_s"] == pytest.approx(100.0, rel=1e-9)
    assert "| 4 |" in (out / "report.md").read_text()
    assert "bandwidth 100 rad/s" in capsys.readouterr().out


def test_cli_linearises_at_a_time_of_a_run(tmp_path):
    out = tmp_path / "plant"
    assert main(["analyze", FIGURE2, "--block", "plant", "--at", "0.05", "--freq", "2",
                 "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["operating_point"]["t"] == pytest.approx(0.05)
    assert report["channels"][0]["at_frequencies"][0]["w_rad_s"] == 2.0


@pytest.mark.parametrize("argv, message", [
    (["--block", "plant"], "block 'plant' (two_link_arm) is not linear"),
    (["--block", "nope"], "unknown block 'nope'"),
    ([], "say what to analyse"),
    (["--block", "plant", "--at", "1", "--state", "plant=0,0,0,0"], "either --at T"),
    (["--block", "plant", "--state", "plant=0,x"], "expected comma-separated numbers"),
    (["--block", "plant", "--state", "plant"], "--state expects NAME=v1,v2"),
    (["--block", "plant", "--state", "plant=1,2"], "block 'plant' has 4 state(s), got 2"),
    (["--block", "actuator", "--freq", "-1"], "frequencies must be > 0"),
    (["--loop", "--at", "1"], "apply to --block"),
])
def test_cli_bad_requests_exit_2_with_one_line(argv, message, capsys, tmp_path):
    code = main(["analyze", FIGURE2, *argv, "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err
