"""Typed FMU variables (issue 14): every FMI 2 and FMI 3 numeric type and Boolean as ports,
FMI 3 arrays, String and Binary parameters, discrete inputs changed during a model-exchange
run, each compared with fmpy.simulate_fmu on the same grid with the same inputs.

The FMUs are tests/fmus/types2.c (FMI 2) and types3.c (FMI 3), both CS and ME in one binary:
x' = inputs - x, reset to 0 on a rising edge of the Boolean input, each integer output a
copy of its input. Both refuse a discrete input set in continuous-time mode, so a run that
sets one there fails.
"""
from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

import cosim
from cosim.cli.main import main
from cosim.fmi.importer.description import open_fmu
from cosim.fmi.importer.instance import FmuInstance
from tests.fmu_helpers import build_fmu, compiler, load_written, model_xml

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]

WIDE = [-100.0, 200.0, -30000.0, 60000.0, 4000000000.0, -2.0**53, 2.0**53]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("typed")
    build_fmu("types2", folder)
    build_fmu("types3", folder, platform=fmpy.platform_tuple)
    return folder


TYPES3 = """
simulation: {{t_end: 1.0, step: 0.01, coupling: {coupling}, substeps: {substeps}}}
blocks:
  wide: {{type: constant, value: {wide}}}
  n: {{type: disturbance, form: step, start: 0.3, amplitude: [2.0], size: 1}}
  b: {{type: disturbance, form: step, start: 0.6, amplitude: [1.0], size: 1}}
  ua: {{type: disturbance, form: {ua_form}, amplitude: [1.0, 2.0, 3.0], frequency: 5.0, size: 3}}
  f32: {{type: constant, value: [0.1]}}
  e: {{type: constant, value: [3]}}
  f:
    type: fmu
    path: types3.fmu
    interface: {interface}
    inputs: {{wide: [i8_in, u8_in, i16_in, u16_in, u32_in, i64_in, u64_in], n: [i32_in],
              b: [b_in], e: [e_in], ua: [ua], f32: [f32_in]}}
    outputs: {{wide_out: [i8_out, u8_out, i16_out, u16_out, u32_out, i64_out, u64_out],
               n_out: [i32_out], b_out: [b_out], e_out: [e_out], ya: [ya], f32_out: [f32_out],
               label: [label_length], blob: [blob_sum]}}
    parameters: {{label: "hello", blob: "0a0b0c"}}
connections:
  - [wide.y, f.wide]
  - [n.d, f.n]
  - [b.d, f.b]
  - [e.y, f.e]
  - [ua.d, f.ua]
  - [f32.y, f.f32]
"""

WIDE3 = ["i8_in", "u8_in", "i16_in", "u16_in", "u32_in", "i64_in", "u64_in"]
DTYPES3 = {"i8_in": np.int8, "u8_in": np.uint8, "i16_in": np.int16, "u16_in": np.uint16,
           "u32_in": np.uint32, "i64_in": np.int64, "u64_in": np.uint64}


def types3(fmus: Path, interface: str = "cs", coupling: str = "jacobi", substeps: int = 1,
           wide=WIDE):
    """The diagram; ua is a sine for CS on jacobi (held over each step by both cosim and
    fmpy), else a constant (fmpy's ME interpolates inputs linearly, cosim's ME holds them
    (jacobi) or evaluates them at each stage (continuous), cosim's CS on the continuous
    coupling gets their extrapolated mean: only a constant is the same input)."""
    return load_written(fmus, TYPES3.format(interface=interface, coupling=coupling,
                                            substeps=substeps, wide=list(wide),
                                            ua_form=sine_or_constant(interface, coupling)))


def sine_or_constant(interface: str, coupling: str) -> str:
    return "sine" if (interface, coupling) == ("cs", "jacobi") else "constant"


def fmpy_inputs3(results) -> np.ndarray:
    """The inputs cosim gave the FMU, as fmpy's structured input array."""
    t = results.time
    fields = [("time", float)] + [(n, DTYPES3[n]) for n in WIDE3] + [
        ("i32_in", np.int32), ("b_in", np.bool_), ("e_in", np.int64), ("ua", float, (3,)),
        ("f32_in", np.float32)]
    signals = np.zeros(len(t), dtype=fields)
    signals["time"] = t
    for k, name in enumerate(WIDE3):
        signals[name] = np.array([int(v) for v in results["wide.y"][:, k]], dtype=object)
    signals["i32_in"] = results["n.d"][:, 0]
    signals["b_in"] = results["b.d"][:, 0] == 1.0
    signals["e_in"] = results["e.y"][:, 0]
    signals["ua"] = results["ua.d"]
    signals["f32_in"] = results["f32.y"][:, 0]
    return signals


OUTPUTS3 = ["i8_out", "u8_out", "i16_out", "u16_out", "u32_out", "i64_out", "u64_out",
            "i32_out", "b_out", "e_out", "ya", "f32_out", "label_length", "blob_sum"]


def reference3(fmus: Path, results, fmi_type: str, keep: str = "last", **options):
    """fmpy.simulate_fmu on cosim's grid and inputs; at an event time fmpy records two rows
    (before and after): keep the ``keep`` one."""
    r = fmpy.simulate_fmu(str(fmus / "types3.fmu"), fmi_type=fmi_type, stop_time=1.0,
                          output_interval=0.01, input=fmpy_inputs3(results),
                          start_values={"label": "hello", "blob": "0a0b0c"},
                          output=OUTPUTS3, **options)
    return _one_row_per_time(r, keep)


def _one_row_per_time(r: np.ndarray, keep: str) -> np.ndarray:
    times = r["time"]
    if keep == "last":
        rows = [i for i in range(len(times)) if i + 1 == len(times) or times[i + 1] != times[i]]
    else:
        rows = [i for i in range(len(times)) if i == 0 or times[i - 1] != times[i]]
    return r[rows]


FED3 = OUTPUTS3[:10] + ["f32_out"]


def assert_fed_through(ours: dict, ref: np.ndarray, names) -> None:
    """cosim's fed-through outputs at t_k are fmpy's at t_(k+1), exactly (see above)."""
    for name in names:
        assert np.array_equal(ours[name][:-1], np.asarray(ref[name][1:], dtype=float)), name


def cosim_outputs3(results) -> dict[str, np.ndarray]:
    wide = results["f.wide_out"]
    out = {name: wide[:, k] for k, name in enumerate(OUTPUTS3[:7])}
    out.update(i32_out=results["f.n_out"][:, 0], b_out=results["f.b_out"][:, 0],
               e_out=results["f.e_out"][:, 0], ya=results["f.ya"],
               f32_out=results["f.f32_out"][:, 0],
               label_length=results["f.label"][:, 0], blob_sum=results["f.blob"][:, 0])
    return out


# -- the FMUs ------------------------------------------------------------------------------
def test_the_fmus_pass_fmpy_validation(fmus):
    assert validate_fmu(str(fmus / "types2.fmu")) == []
    assert validate_fmu(str(fmus / "types3.fmu")) == []


# -- FMI 3 co-simulation: every type in and out --------------------------------------------
@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_fmi3_cs_every_type_equals_fmpy(fmus, coupling):
    """On the continuous coupling the discrete inputs are given at their value at the
    communication point (not the extrapolated mean), as fmpy holds them."""
    results = cosim.run(types3(fmus, coupling=coupling))
    assert results.summary["status"] == "ok"
    ours = cosim_outputs3(results)
    ref = reference3(fmus, results, "CoSimulation")
    assert np.allclose(ref["time"], results.time, rtol=0, atol=1e-12)
    # the same binary, the same held inputs, the same steps. The state: equal to rounding
    # (fmpy interpolates the continuous inputs at its own, ~1e-16 different, times)
    assert np.max(np.abs(ours["ya"] - ref["ya"])) < 1e-13
    for name in ("label_length", "blob_sum"):
        assert np.array_equal(ours[name], np.asarray(ref[name], dtype=float)), name
    # an output fed through from an input: cosim's at t_k has the inputs of t_k set (the
    # feedthrough); fmpy records it after the step to t_k, before setting them: its next
    assert_fed_through(ours, ref, FED3)
    assert ours["u64_out"][0] == 2.0**53 and ours["i64_out"][0] == -2.0**53
    assert ours["label_length"][0] == 5 and ours["blob_sum"][0] == 10 + 11 + 12
    assert ours["b_out"][0] == 1.0 and ours["b_out"][-1] == 0.0      # b_in rose at 0.6
    assert ours["i32_out"][-1] == 2.0 and ours["e_out"][-1] == 3.0


def test_float32_rounding_is_the_conversion(fmus):
    results = cosim.run(types3(fmus))
    expected = float(np.float32(3.0) * np.float32(0.1))
    assert results["f.f32_out"][-1, 0] == expected and expected != 0.3


def test_an_array_state_and_array_ports(fmus):
    d = types3(fmus)
    block = d.blocks["f"]
    assert [p.size for p in block.input_ports if p.name == "ua"] == [3]
    assert [p.size for p in block.output_ports if p.name == "ya"] == [3]
    results = cosim.run(d)
    ya = results["f.ya"]
    assert ya.shape == (len(results.time), 3)
    assert ya[0].tolist() == [1.0, 2.0, 3.0]                       # x's start values
    t = results.time
    after = ya[t > 0.605]                  # reset at 0.6, then each element on its own
    assert np.all(after < 5.0) and np.max(np.abs(after - after[:, :1])) > 0.1


# -- FMI 3 model exchange, both ways -------------------------------------------------------
def test_fmi3_me_self_stepping_with_discrete_inputs_changing_matches_fmpy(fmus):
    d = types3(fmus, interface="me", coupling="jacobi", substeps=10)
    assert d.blocks["f"].discrete_inputs == WIDE3 + ["i32_in", "b_in", "e_in"]
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    block = d.blocks["f"]
    assert block.nx == 3                                    # an array state of 3 elements
    ref = reference3(fmus, results, "ModelExchange", keep="last", relative_tolerance=1e-10)
    ours = cosim_outputs3(results)
    # RK4 (h/10 = 1 ms, error ~1e-13) against CVODE at rtol 1e-10: agree to ~1e-9
    assert np.max(np.abs(ours["ya"] - ref["ya"])) < 1e-7
    # fmpy ME sets the inputs at t_k before recording (after the event there): the same
    for name in FED3:
        assert np.array_equal(ours[name], np.asarray(ref[name], dtype=float)), name
    assert 0.3 in np.round(block.event_times, 12) and 0.6 in np.round(block.event_times, 12)
    t = results.time
    assert np.all(np.abs(ours["ya"][np.isclose(t, 0.6)]) < 1e-15)   # reset at the event


def test_fmi3_me_joined_with_discrete_inputs_changing_matches_fmpy(fmus):
    d = types3(fmus, interface="me", coupling="continuous", substeps=10)
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    # joined: the event is handled when the block's outputs are evaluated at the
    # communication point (the states' jump reaches the master at the start of its step):
    # the outputs recorded there are the ones after it, as fmpy's last rows
    ref = reference3(fmus, results, "ModelExchange", keep="last", relative_tolerance=1e-10)
    ours = cosim_outputs3(results)
    assert np.max(np.abs(ours["ya"] - ref["ya"])) < 1e-7
    for name in FED3:
        assert np.array_equal(ours[name], np.asarray(ref[name], dtype=float)), name
    t = results.time
    after = np.isclose(t, 0.61)
    assert np.all(ours["ya"][after] < 0.1)                  # the reset happened at 0.6


def test_the_fmu_refuses_a_discrete_input_in_continuous_time_mode(fmus):
    """What the importer no longer does: without event mode the FMU says no."""
    instance = FmuInstance(open_fmu(fmus / "types2.fmu"), "me", "probe")
    instance.instantiate()
    model = instance.slave
    try:
        instance.setup_experiment(0.0, None, None)
        instance.enter_initialization(0.0, None, None)
        instance.exit_initialization()
        model.setInteger([0], [3])                         # event mode: allowed
        model.newDiscreteStates()
        instance.enter_continuous_time_mode()
        with pytest.raises(FMICallException):
            model.setInteger([0], [4])
        assert "n_in: a discrete input cannot be set in continuous-time mode" \
            in instance.last_message()
    finally:
        instance.free(terminate=False)


def test_the_monolithic_solver_refuses_an_me_fmu_with_discrete_inputs(fmus, capsys):
    path = fmus / "mono.yaml"
    path.write_text(TYPES2.format(interface="me", coupling="continuous", substeps=1,
                                  u_form="constant").replace("substeps: 1", "substeps: 1, "
                                                             "solver: monolithic"))
    capsys.readouterr()
    assert main(["run", str(path), "--out", str(fmus / "mono")]) == 2
    err = capsys.readouterr().err
    assert "model-exchange FMU with discrete inputs (n_in, mode_in, b_in)" in err


# -- FMI 2: Integer, Enumeration, Boolean, String ------------------------------------------
TYPES2 = """
simulation: {{t_end: 1.0, step: 0.01, coupling: {coupling}, substeps: {substeps}}}
blocks:
  u: {{type: disturbance, form: {u_form}, amplitude: [0.5], frequency: 3.0, size: 1}}
  n: {{type: disturbance, form: step, start: 0.3, amplitude: [-2.0], size: 1}}
  b: {{type: disturbance, form: step, start: 0.6, amplitude: [1.0], size: 1}}
  mode: {{type: constant, value: [2]}}
  f:
    type: fmu
    path: types2.fmu
    interface: {interface}
    inputs: {{u: [u], n: [n_in], mode: [mode_in], b: [b_in]}}
    outputs: {{y: [y], discrete_out: [n_out, mode_out, b_out], label: [label_length]}}
    parameters: {{label: "four", k: 2.0}}
connections:
  - [u.d, f.u]
  - [n.d, f.n]
  - [mode.y, f.mode]
  - [b.d, f.b]
"""


def types2(fmus: Path, interface: str, coupling: str = "jacobi", substeps: int = 1):
    """u: a sine for CS on jacobi, else a constant (see types3)."""
    return load_written(fmus, TYPES2.format(interface=interface, coupling=coupling,
                                            substeps=substeps,
                                            u_form=sine_or_constant(interface, coupling)))


def reference2(fmus: Path, results, fmi_type: str, keep: str = "last", **options):
    t = results.time
    signals = np.zeros(len(t), dtype=[("time", float), ("u", float), ("n_in", np.int32),
                                      ("mode_in", np.int32), ("b_in", np.bool_)])
    signals["time"], signals["u"] = t, results["u.d"][:, 0]
    signals["n_in"], signals["mode_in"] = results["n.d"][:, 0], results["mode.y"][:, 0]
    signals["b_in"] = results["b.d"][:, 0] == 1.0
    r = fmpy.simulate_fmu(str(fmus / "types2.fmu"), fmi_type=fmi_type, stop_time=1.0,
                          output_interval=0.01, input=signals,
                          start_values={"label": "four", "k": 2.0},
                          output=["y", "n_out", "mode_out", "b_out", "label_length"], **options)
    return _one_row_per_time(r, keep)


@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_fmi2_cs_every_type_equals_fmpy(fmus, coupling):
    results = cosim.run(types2(fmus, "cs", coupling=coupling))
    assert results.summary["status"] == "ok"
    ref = reference2(fmus, results, "CoSimulation")
    # the state to rounding (fmpy interpolates u at its own times), the fed-through outputs
    # one point apart exactly (see test_fmi3_cs_every_type_equals_fmpy)
    assert np.max(np.abs(results["f.y"][:, 0] - ref["y"])) < 1e-13
    discrete = results["f.discrete_out"]
    ours = {"n_out": discrete[:, 0], "mode_out": discrete[:, 1], "b_out": discrete[:, 2]}
    assert_fed_through(ours, ref, ours)
    assert results["f.label"][0, 0] == 4.0                            # len("four")
    assert discrete[-1].tolist() == [-2.0, 2.0, 0.0]


@pytest.mark.parametrize("boolean_step", [0.6, 5.0])
def test_continuous_coupling_holds_a_cs_fmus_discrete_inputs_over_the_step(fmus, boolean_step):
    """Not the extrapolated mean: the Boolean steps 0 -> 1 at 0.6 s (a mean of 1.5 is no
    Boolean: the run failed), the integer 0 -> 2 at 0.3 s (the FMU had a mean of 3 over the
    step from 0.3 s: the state differed by 1e-2 from fmpy's; tested without the Boolean's
    step too)."""
    text = TYPES3.format(interface="cs", coupling="continuous", substeps=1, wide=WIDE,
                         ua_form="constant").replace("start: 0.6", f"start: {boolean_step}")
    d = load_written(fmus, text)
    assert d.blocks["f"].held_inputs() == list(range(10))     # the integers, b_in, e_in
    results = cosim.run(d)
    assert results.summary["status"] == "ok", results.summary["message"]
    ref = reference3(fmus, results, "CoSimulation")
    t = results.time
    after = (t > 0.3 - 1e-9) & (t < 0.6 - 1e-9)      # x' = 1 + i32_in - x: i32_in = 2 there
    assert np.max(np.abs(results["f.ya"][after] - ref["ya"][after])) < 1e-13


@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_fmi2_me_discrete_inputs_changing_match_fmpy(fmus, coupling):
    d = types2(fmus, "me", coupling=coupling, substeps=10)
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    ref = reference2(fmus, results, "ModelExchange", relative_tolerance=1e-10)
    assert np.max(np.abs(results["f.y"][:, 0] - ref["y"])) < 1e-7
    assert np.max(np.abs(results["f.y"][:, 0])) > 0.5
    t = results.time
    assert np.all(np.abs(results["f.y"][np.isclose(t, 0.61), 0]) < 0.05)   # reset at 0.6
    # the event at t_k is in the outputs recorded at t_k, on both couplings
    for k, name in enumerate(["n_out", "mode_out", "b_out"]):
        assert np.array_equal(results["f.discrete_out"][:, k], ref[name].astype(float)), name


PULSE = """
simulation: {{t_end: 0.4, step: 0.01, coupling: {coupling}, substeps: 1}}
blocks:
  up: {{type: disturbance, form: step, start: 0.304, amplitude: [1.0], size: 1}}
  down: {{type: disturbance, form: step, start: 0.306, amplitude: [1.0], size: 1}}
  p: {{type: sum, signs: "+-", size: 1}}
  u: {{type: constant, value: [0.5]}}
  n: {{type: constant, value: [0]}}
  m: {{type: constant, value: [1]}}
  f: {{type: fmu, path: types2.fmu, interface: me, inputs: {{u: [u], n: [n_in], mode: [mode_in],
      b: [b_in]}}, outputs: {{y: [y], bo: [b_out]}}}}
connections:
  - [up.d, p.u1]
  - [down.d, p.u2]
  - [p.y, f.b]
  - [u.y, f.u]
  - [n.y, f.n]
  - [m.y, f.mode]
"""


def test_a_discrete_pulse_between_communication_points_is_not_seen_on_either_coupling(fmus):
    """b_in is 1 only in [0.304, 0.306): at an RK4 stage (0.305) of the step from 0.3, at
    no communication point. Joined, the change seen at the stage was set at 0.31 (a reset
    of x there); discrete inputs are sampled at communication points only, as on jacobi."""
    runs = {c: cosim.run(load_written(fmus, PULSE.format(coupling=c), name=f"pulse_{c}.yaml"))
            for c in ("jacobi", "continuous")}
    for results in runs.values():
        assert results.summary["status"] == "ok"
        assert np.all(results["f.bo"][:, 0] == 1.0)               # b_out = not b_in
        y = results["f.y"][:, 0]
        assert np.all(np.diff(y) < 0) and y[-1] > 0.5     # from 1 towards 0.5: no reset to 0
    assert np.max(np.abs(runs["jacobi"]["f.y"] - runs["continuous"]["f.y"])) < 1e-12


@pytest.mark.parametrize("coupling", ["jacobi", "continuous"])
def test_discrete_inputs_not_fed_through_are_set_with_the_points_values(fmus, coupling):
    """Only y mapped: no output depends on an input, so the block is evaluated with its last
    inputs (at t0 the buffers' zeros: mode_in = 0 was set, and refused by the FMU); the
    discrete inputs are set at the step with the inputs of the point instead, after the
    outputs there are recorded (the ones before the event: fmpy's first row)."""
    text = TYPES2.format(interface="me", coupling=coupling, substeps=10, u_form="constant")
    d = load_written(fmus, text.replace("outputs: {y: [y], discrete_out: [n_out, mode_out, "
                                        "b_out], label: [label_length]}", "outputs: {y: [y]}"))
    results = cosim.run(d)
    assert results.summary["status"] == "ok", results.summary["message"]
    ref = reference2(fmus, results, "ModelExchange", keep="first", relative_tolerance=1e-10)
    assert np.max(np.abs(results["f.y"][:, 0] - ref["y"])) < 1e-7
    t = results.time
    assert np.all(np.abs(results["f.y"][np.isclose(t, 0.61), 0]) < 0.05)   # reset at 0.6


def test_an_input_event_sees_the_continuous_inputs_of_its_time(fmus, monkeypatch):
    """Self-stepping, discrete inputs set at the step (outputs reads none: only y mapped):
    when the FMU enters event mode at t_k for them, u(t_k) is already set."""
    text = TYPES2.format(interface="me", coupling="jacobi", substeps=1, u_form="sine")
    d = load_written(fmus, text.replace("outputs: {y: [y], discrete_out: [n_out, mode_out, "
                                        "b_out], label: [label_length]}", "outputs: {y: [y]}"))
    block, seen = d.blocks["f"], []
    enter = FmuInstance.enter_event_mode

    def spy(instance):
        seen.append((block._last_inputs or [None])[0])
        return enter(instance)
    monkeypatch.setattr(FmuInstance, "enter_event_mode", spy)
    d.settings.error_estimate = "none"               # one run: the spy sees its events only
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    u = {round(t, 9): v for t, v in zip(results.time, results["u.d"][:, 0])}
    assert seen == [u[0.0], u[0.3], u[0.6]] and u[0.3] != u[0.29]


# -- defaults and parameters ---------------------------------------------------------------
def test_default_mapping_has_every_numeric_and_boolean_port(fmus):
    fmu = open_fmu(fmus / "types3.fmu")
    ins = {p.name: p.size for p in fmu.ports(fmu.default_mapping("input"), "input", "inputs")}
    outs = {p.name: p.size
            for p in fmu.ports(fmu.default_mapping("output"), "output", "outputs")}
    assert ins == {"ua": 3, "f32_in": 1, **{n: 1 for n in WIDE3}, "i32_in": 1, "b_in": 1,
                   "e_in": 1}
    assert outs["ya"] == 3 and outs["blob_sum"] == 1 and outs["b_out"] == 1
    assert "label" not in outs and len(outs) == 14


@pytest.mark.parametrize("interface", ["cs", "me"])
def test_a_structural_parameter_sizes_the_arrays(fmus, interface):
    text = TYPES3.format(interface=interface, coupling="jacobi", substeps=1, wide=WIDE,
                         ua_form="sine").replace(
        'blob: "0a0b0c"}', 'blob: "0a0b0c", n: 2}').replace(
        "amplitude: [1.0, 2.0, 3.0], frequency: 5.0, size: 3", "amplitude: [1.0, 2.0], "
        "frequency: 5.0, size: 2")
    d = load_written(fmus, text)
    assert [p.size for p in d.blocks["f"].output_ports if p.name == "ya"] == [2]
    results = cosim.run(d)
    assert results.summary["status"] == "ok"
    assert results["f.ya"].shape[1] == 2 and results["f.ya"][0].tolist() == [1.0, 2.0]
    if interface == "me":
        assert d.blocks["f"].nx == 2                 # the state array: n elements


# -- conversions at the boundary -----------------------------------------------------------
def failure(diagram) -> str:
    """The message of a run that failed midway (``cosim.run`` ends it, does not raise)."""
    results = cosim.run(diagram)
    assert results.summary["status"] == "failed"
    return results.summary["message"]


@pytest.mark.parametrize("index, value, says", [
    (1, 300.0, "'u8_in' (UInt8): 300.0 is outside the range of UInt8 [0, 255]"),
    (0, 1.5, "'i8_in' (Int8): 1.5 is not an integer"),
    (5, 1e20, "'i64_in' (Int64): 1e+20 is outside the range of Int64"),
    (4, -1.0, "'u32_in' (UInt32): -1.0 is outside the range"),
])
def test_an_input_the_type_cannot_hold_is_a_simulation_error(fmus, index, value, says):
    wide = list(WIDE)
    wide[index] = value
    message = failure(types3(fmus, wide=wide))
    assert "block 'f'" in message and "t = 0 s" in message and says in message


def test_a_boolean_input_takes_only_0_and_1(fmus):
    text = TYPES3.format(interface="cs", coupling="jacobi", substeps=1, wide=WIDE,
                         ua_form="sine").replace(
        "amplitude: [1.0], size: 1}", "amplitude: [0.5], size: 1}")
    message = failure(load_written(fmus, text))
    assert "input variable 'b_in' (Boolean): 0.5 is not a Boolean (0 or 1)" in message
    assert "t = 0.6 s" in message


def test_the_fmus_refusal_names_the_phase(fmus):
    # mode_in = 5 is not an item of the enumeration: the FMU refuses it, in event mode (ME)
    text = TYPES2.format(interface="me", coupling="jacobi", substeps=1, u_form="constant").replace(
        "value: [2]", "value: [5]")
    message = failure(load_written(fmus, text))
    assert "fmi2SetInteger returned error while setting discrete inputs (FMU in event mode)" \
        in message and "not an item of the enumeration Mode" in message


# -- what does not fit the YAML: exit 2, one line with the file and line -------------------
BAD = """\
simulation: {{t_end: 0.02, step: 0.01}}
blocks:
  f:
    type: fmu
    path: types3.fmu
    outputs: {{ya: [ya]}}
{extra}
"""


def bad_yaml(fmus: Path, extra: str, capsys, fmu: str = "types3.fmu") -> str:
    path = fmus / "bad.yaml"
    path.write_text(BAD.format(extra=extra).replace("types3.fmu", fmu))
    capsys.readouterr()
    assert main(["run", str(path), "--out", str(fmus / "out")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"cosim: error: {path}:3:"), lines
    assert f"block 'f': FMU {fmus / fmu}: " in lines[0]
    return lines[0]


def test_a_string_variable_cannot_be_a_port(fmus, capsys):
    string_input = ('<String name="s_in" valueReference="99" causality="input" '
                    'variability="discrete"><Start value=""/></String>\n  </ModelVariables>')
    build_fmu("types3", fmus, platform=fmpy.platform_tuple, name="string_input",
              xml=model_xml("types3").replace("</ModelVariables>", string_input))
    message = bad_yaml(fmus, "    inputs: {s: [s_in]}", capsys, "string_input.fmu")
    assert "block 'f': FMU" in message and "string_input.fmu: port 's': variable 's_in' is " \
        "of type String; only numeric and Boolean variables can be mapped to ports" in message


@pytest.mark.parametrize("extra, says", [
    ("    parameters: {blob: 12}", "parameters: 'blob' is of type Binary (a string of hex "
                                   "digits), got 12"),
    ("    parameters: {blob: 'xyz'}", "'blob' is of type Binary: give it as a string of hex "
                                      "digits"),
    ("    parameters: {label: 3}", "parameters: 'label' is of type String (a string), got 3"),
    ("    parameters: {n: 0}", "structural parameter 'n' gives an array's size: it must be a "
                               "positive integer, got 0"),
    ("    parameters: {n: 2.5}", "parameters: 'n' is of type UInt64, got 2.5"),
    ("    parameters: {i8_in: 200}", "'i8_in' is of type Int8: 200 is outside [-128, 127]"),
])
def test_variables_that_do_not_fit_the_yaml(fmus, capsys, extra, says):
    message = bad_yaml(fmus, extra, capsys)
    assert says in message and "types3.fmu" in message


def test_a_parameter_the_fmu_refuses_at_initialization_has_the_blocks_line(fmus, capsys):
    path = fmus / "refused.yaml"
    path.write_text(BAD.format(extra="    inputs: {}\n    parameters: {n: 7}"))
    capsys.readouterr()
    assert main(["run", str(path), "--out", str(fmus / "out")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[-1].startswith(f"cosim: error: {path}:3: block 'f', t = 0 s: FMU "), lines
    assert "fmi3SetUInt64 returned error while initialising (FMU in configuration mode): " \
        "[error] n must be 1..4" in lines[-1]


# -- cosim inspect --------------------------------------------------------------------------
def test_inspect_shows_types_and_dimensions_and_the_pasted_block_runs(fmus, capsys, tmp_path):
    assert main(["inspect", str(fmus / "types3.fmu")]) == 0
    out = capsys.readouterr().out
    assert "continuous states: 3" in out
    assert "ua  Float64[n = 3] = 0 0 0  (continuous)" in out
    assert "u64_in  UInt64 = 0  (discrete)" in out and "e_in  Enumeration = 1" in out
    assert "label  String = abc  (fixed)" in out and "blob  Binary" in out
    pasted = "\n".join(line for line in out.splitlines()[out.splitlines().index(
        "  a block for it (group the variables into ports as you need):") + 1:])
    assert '"b_in"' in pasted and '"ua"' in pasted and '"label"' not in pasted
    # ua (3), f32_in, eight integers, b_in, e_in (an item of Mode: 1..3)
    diagram = ("simulation: {t_end: 0.05, step: 0.01}\nblocks:\n"
               "  src: {type: constant, value: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 2]}\n"
               + "\n".join(line[2:] for line in pasted.splitlines())
               + "\nconnections: [[src.y, my_fmu.u]]\n")
    path = tmp_path / "pasted.yaml"
    path.write_text(diagram)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0, diagram


HELD_OUTPUT = """
simulation: {{t_end: 1.0, step: 0.01{engine}}}
blocks:
  steps: {{type: disturbance, form: step, amplitude: [2.0], start: 0.305, size: 1}}
  f:
    type: fmu
    path: types2.fmu
    interface: cs
    inputs: {{n: [n_in]}}
    outputs: {{count: [n_out]}}
  sum: {{type: transfer_function, numerator: [1.0], denominator: [1.0, 0.0]}}
connections:
  - [steps.d, f.n]
  - [f.count, sum.u]
"""


@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_continuous_coupling_holds_a_cs_fmus_discrete_outputs_within_the_step(fmus, engine):
    """The integer n_out (= n_in, 0 then 2 from 0.31 s) feeds an integrator: held between
    communication points it is 2 over each step from 0.31 s, and the integral at 1 s is
    0.01 * 2 * 69 = 1.38 (RK4 is exact for a constant input); linearly extrapolated it
    would be 2 + 2c within the step from 0.31 s, 0.01 more."""
    d = load_written(fmus, HELD_OUTPUT.format(engine=f", engine: {engine}"),
                     name=f"held-{engine}.yaml")
    assert d.blocks["f"].held_outputs() == [0]
    results = cosim.run(d)
    assert results.summary["status"] == "ok", results.summary["message"]
    assert results["f.count"][-1, 0] == 2.0
    assert abs(results["sum.y"][-1, 0] - 1.38) < 1e-12, results["sum.y"][-1, 0]
