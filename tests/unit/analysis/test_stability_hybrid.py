"""The stability predictor on hybrid diagrams: switching blocks linearised in their mode at
the operating point, discrete states in the map's state, sample offsets, against real runs."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import cosim
from cosim.analysis.linearize import OperatingPoint
from cosim.analysis.stability import largest_stable_step, stability_report, step_map
from cosim.cli.main import main

# a PID with output limits (zero crossings: a hybrid block) on a first-order plant, Jacobi
# coupling: the PID's output at t_k from y_k, the plant with its input held over the step
PID_LOOP = """
simulation: {{t_end: 200.0, step: 0.05, coupling: jacobi, error_estimate: none}}
blocks:
  r: {{type: constant, value: [{r}]}}
  e: {{type: sum, signs: "+-", size: 1}}
  pid: {{type: pid, kp: 8.0, ki: 4.0, n: 1.0, output_limits: [{low}, {high}],
        anti_windup: back_calculation, kb: 1.0}}
  plant: {{type: first_order, k: 1.0, tau: 1.0}}
connections:
  - [r.y, e.u1]
  - [plant.y, e.u2]
  - [e.y, pid.u]
  - [pid.y, plant.u]
"""


def pid_loop(r=1.0, low=-50.0, high=50.0):
    return cosim.diagram_from_text(PID_LOOP.format(r=r, low=low, high=high))


def _settles(diagram, h: float, target: float, signal="plant.y", horizon=200.0) -> bool:
    """Whether a real run at step h settles: |y - target| over the last quarter of the run
    below its largest over the quarter before (growth or a sustained cycle: not)."""
    settings = dataclasses.replace(diagram.settings, step=h, t_end=h * round(horizon / h))
    results = cosim.run(dataclasses.replace(diagram, settings=settings))
    if results.status != "ok":
        return False
    y = np.abs(np.asarray(results[signal]).reshape(-1) - target)
    n = len(y) // 4
    return bool(y[-n:].max() < y[-2 * n:-n].max() or y[-n:].max() < 1e-12)


def test_limited_pid_is_linearised_within_its_limits():
    found = step_map(pid_loop())
    assert found.verdict == "stable"
    assert found.labels == ["pid.x[0]", "pid.x[1]", "plant.x[0]"]
    assert found.modes == ["pid: [0] within the limits (high -42, low +58)"]
    # by hand: the plant's exact ZOH and the PID's integral by RK4 with e held (exact for
    # a held input): x+ = a x + (1 - a) u, I+ = I + h ki e, u = kp e + I, e = 1 - x
    h, a = 0.05, np.exp(-0.05)
    hand = np.array([[1.0, 0.0, -h * 4.0],               # I (the filter state f apart)
                     [(1 - a), 0.0, a - (1 - a) * 8.0]])
    phi = found.phi[np.ix_([0, 2], [0, 1, 2])]
    assert phi[:, [0, 2]] == pytest.approx(hand[:, [0, 2]], abs=1e-7)


def test_saturated_pid_is_stable_where_the_linear_loop_is_not():
    # the set point 5 is out of reach (limits +-1): the PID stays at its upper limit and
    # the loop is open; at 0.5 s the unsaturated loop's map is unstable, the real run of
    # the saturated one settles
    assert step_map(pid_loop(), step=0.5).verdict == "unstable"
    saturated = pid_loop(r=5.0, low=-1.0, high=1.0)
    found = step_map(saturated, step=0.5)
    assert found.verdict == "stable" and found.spectral_radius < 1.0
    assert found.modes[0].startswith("pid: [0] at the upper limit")
    assert _settles(saturated, 0.5, 1.0)
    report = stability_report(saturated, search=False)
    assert report["local"].startswith("local: the map is linearised in the modes at the "
                                      "operating point (pid: [0] at the upper limit")


@pytest.mark.slow
def test_predicts_where_the_jacobi_pid_loop_diverges():
    # limits far away: an unstable step really diverges (the divergence bound, 1e6, stops
    # the run) instead of settling into a cycle at the limits
    diagram = pid_loop(low=-1e12, high=1e12)
    predicted = largest_stable_step(diagram)
    low, high = 0.2, 0.4                        # the real runs' boundary, by bisection
    assert _settles(diagram, low, 1.0) and not _settles(diagram, high, 1.0)
    while high - low > 1e-3 * low:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if _settles(diagram, middle, 1.0) else (low, middle)
    assert abs(predicted - low) <= 0.05 * low
    # measured: predicted 0.26953 s, the runs settle at 0.269702 s, not at 0.269727 s
    assert abs(predicted - low) <= 0.005 * low


RATE_LIMITED = """
simulation: {t_end: 20.0, step: 0.01, coupling: jacobi, error_estimate: none}
blocks:
  r: {type: constant, value: [1.0]}
  e: {type: sum, signs: "+-", size: 1}
  ctrl: {type: gain, k: [1.5]}
  delay: {type: unit_delay, initial: [0.0], sample_time: 0.05}
  plant: {type: first_order, k: 1.0, tau: 0.2}
connections:
  - [r.y, e.u1]
  - [plant.y, e.u2]
  - [e.y, ctrl.u]
  - [ctrl.y, delay.u]
  - [delay.y, plant.u]
"""


def test_unit_delay_state_and_held_output_are_in_the_map():
    diagram = cosim.diagram_from_text(RATE_LIMITED)
    found = step_map(diagram)
    assert found.steps == 5
    assert "delay.d[0]" in found.labels and "delay.held[0]" in found.labels
    # by hand over one period T = 50 ms from an instant: y_del = d_k, d_k+1 = K (1 - x_k),
    # x over T with u = y_del held (exact ZOH of the first-order plant, step by step)
    a = np.exp(-0.05 / 0.2)
    hand = np.array([[a, (1 - a)], [-1.5, 0.0]])        # (x, d)
    rho = max(abs(np.linalg.eigvals(hand)))
    assert found.spectral_radius == pytest.approx(rho ** (1 / 5), rel=1e-7)
    assert found.verdict == "stable"


DELAY_LOOP = """
simulation: {t_end: 20.0, step: 0.01, error_estimate: none}
blocks:
  setpoint: {type: constant, value: [1.0]}
  error: {type: sum, signs: "+-", size: 1}
  pi: {type: pid, kp: 0.6, ki: 0.5}
  plant: {type: first_order, k: 1.0, tau: 1.0, y0: 0.0}
  sensor: {type: transport_delay, delay: 0.5}
connections:
  - [setpoint.y, error.u1]
  - [sensor.y, error.u2]
  - [error.y, pi.u]
  - [pi.y, plant.u]
  - [plant.y, sensor.u]
"""


def test_delay_loop_is_open_at_t_start_and_closed_later():
    # examples/delay_pi_loop.yaml at a 10 ms step: the delay's history (54 slots) is in
    # the map's state
    diagram = cosim.diagram_from_text(DELAY_LOOP)
    at_start = stability_report(diagram, search=False)
    assert "emits its initial value until t = 0.5 s" in at_start["local"]
    assert at_start["verdict"] == "marginal"          # the PI's integrator, open loop
    assert {"entry": "sensor.d[1]", "value": 1.0} in at_start["held"]   # the count
    later = step_map(diagram, OperatingPoint(t=2.0))
    assert later.verdict == "stable" and later.spectral_radius < 1.0
    assert len(later.labels) == 3 + 2 + 54
    assert later.model_radius == pytest.approx(later.spectral_radius, abs=1e-6)


def test_validate_stability_states_the_mode(tmp_path, capsys):
    path = tmp_path / "pid.yaml"
    path.write_text(PID_LOOP.format(r=5.0, low=-1.0, high=1.0))
    assert main(["validate", str(path), "--stability"]) == 0
    out = capsys.readouterr().out
    assert "stability: local: the map is linearised in the modes at the operating point " \
           "(pid: [0] at the upper limit (high +39, low +41))" in out


# two sampled controllers with offsets (200 ms from 50 ms, 300 ms from 100 ms) on 1/(s+1)
OFFSETS = """
simulation: {t_end: 30.0, step: 0.01, error_estimate: none, divergence_bound: .inf}
blocks:
  r: {type: constant, value: [1.0]}
  e: {type: sum, signs: "+-", size: 1}
  c1: {type: gain, k: [8.0], sample_time: 0.2, sample_offset: 0.05}
  c2: {type: gain, k: [8.0], sample_time: 0.3, sample_offset: 0.1}
  u: {type: sum, signs: "++", size: 1}
  plant: {type: state_space, A: [[-1.0]], B: [[1.0]], C: [[1.0]]}
connections:
  - [r.y, e.u1]
  - [plant.y, e.u2]
  - [e.y, c1.u]
  - [e.y, c2.u]
  - [c1.y, u.u1]
  - [c2.y, u.u2]
  - [u.y, plant.u]
"""


@pytest.mark.parametrize("gain", [8.0, 30.0])
def test_sample_offsets_map_against_the_real_run(gain):
    diagram = cosim.diagram_from_text(OFFSETS.replace("k: [8.0]", f"k: [{gain}]"))
    found = step_map(diagram)
    assert found.steps == 60
    # the state: the plant, and the held outputs of c1 and c2 (at t_start neither is at
    # an instant: what they hold is what the plant sees until they sample)
    assert found.labels == ["plant.x[0]", "c1.held[0]", "c2.held[0]"]
    # the real run: an affine map over each hyperperiod; its state (the plant's output,
    # the two held outputs) recorded at the hyperperiods' starts, where neither samples:
    # the differences between them go by exactly phi
    results = cosim.run(diagram)
    z = np.column_stack([np.asarray(results[s]).reshape(-1)[::60]
                         for s in ("plant.y", "c1.y", "c2.y")])
    differences = np.diff(z, axis=0)
    for j in range(1, 7):
        assert found.phi @ differences[j] == pytest.approx(differences[j + 1], rel=1e-6,
                                                            abs=1e-9)
    rho = max(abs(np.linalg.eigvals(found.phi)))
    if gain == 8.0:
        assert rho < 1 and found.verdict == "stable"
    else:   # gain 30 at these rates: the exact sampled-data system grows as well, as
        assert rho > 1 and found.model_radius > 1     # fast: the master adds nothing
        assert abs(found.spectral_radius - found.model_radius) < 1e-6
        assert found.verdict == "marginal"


def test_a_large_hybrid_map_with_a_clock_is_not_searched():
    diagram = cosim.diagram_from_text(DELAY_LOOP.replace("step: 0.01", "step: 0.005"))
    report = stability_report(diagram)     # 3 + 2 + 104 entries, the count held at t = 0
    assert report["largest_stable_step_s"] is None
    assert report["search"].startswith("not searched: the map has 108 entries and every "
                                       "step is cut at the clocks' period 0.005 s")
