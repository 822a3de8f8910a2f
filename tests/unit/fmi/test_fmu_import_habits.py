"""FMUs with the habits of other tools' FMUs run as fmpy runs them (issue 25): a terminate
request ends the run normally; modelDescription.xml validation problems warn (strict
refuses); no outputs is fine and any variable can be recorded; doStep's
noSetFMUStatePriorToCurrentPoint is true unless step control may roll back; start values
survive an FMU that applies its defaults in fmi2SetupExperiment; the DefaultExperiment's
tolerance is passed; an FMI 3 FMU refusing event mode is instantiated without it.

tests/fmus/quirks_cs.c (FMI 2 CS: y = k u + x, x' = u) keeps what it was given (tol_seen,
no_set_seen) as locals the tests record.
"""
from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

import cosim
from cosim.cli.main import main
from tests.fmu_helpers import build_fmu, compiler, model_xml

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]

#: quirks_cs.xml variants: (name, replacements)
VARIANTS = {
    # y declared as depending on x only (u is a constant in these tests): the compiled loop
    "quirks_nofeed": [('<Unknown index="2" dependencies="1 4"/>',
                       '<Unknown index="2" dependencies="4"/>')],
    # a unit no UnitDefinitions declare: fmpy's validation objects, fmpy's simulate_fmu
    # (validate=False) and the other tools run it
    "quirks_invalid": [('initial="calculated"><Real/></ScalarVariable>',
                        'initial="calculated"><Real unit="m"/></ScalarVariable>')],
    # no output at all: y is a local
    "quirks_no_outputs": [('name="y" valueReference="1" causality="output"',
                           'name="y" valueReference="1" causality="local"'),
                          ('    <Outputs>\n      <Unknown index="2" dependencies="1 4"/>\n'
                           '    </Outputs>\n', ''),
                          ('    <InitialUnknowns>\n      <Unknown index="2" dependencies="1 3"/>'
                           '\n    </InitialUnknowns>\n', '')],
    # u with no start value at all
    "quirks_u_no_start": [('causality="input" variability="continuous">\n      <Real start="0"/>',
                           'causality="input" variability="continuous">\n      <Real/>')],
    # the FMU state can be got and set: step control may roll a step back
    "quirks_states": [('canHandleVariableCommunicationStepSize="true"',
                       'canHandleVariableCommunicationStepSize="true" '
                       'canGetAndSetFMUstate="true"')],
}


def variant_xml(name: str) -> str:
    xml = model_xml("quirks_cs")
    for old, new in VARIANTS[name]:
        assert old in xml, (name, old)
        xml = xml.replace(old, new)
    return xml


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("quirks")
    build_fmu("quirks_cs", folder)
    for name in VARIANTS:
        build_fmu("quirks_cs", folder, xml=variant_xml(name), name=name)
    return folder


def diagram(folder: Path, fmu: str = "quirks_cs", extra: str = "", settings: str = "",
            name: str = "d.yaml") -> Path:
    path = folder / name
    path.write_text(f"""\
simulation: {{t_end: 1.0, step: 0.1{settings}}}
blocks:
  src: {{type: constant, value: [1.0]}}
  q:
    type: fmu
    path: {fmu}.fmu
{extra}
connections:
  - [src.y, q.u]
""")
    return path


def run_cli(args: list[str], capsys) -> tuple[int, str]:
    capsys.readouterr()
    status = main(args)
    return status, capsys.readouterr().err


# -- 1. a terminate request is the run's normal end -------------------------------------------
@pytest.mark.parametrize("engine,fmu", [("interpreted", "quirks_cs"), ("generated", "quirks_cs"),
                                        ("compiled", "quirks_nofeed")])
def test_a_terminate_request_ends_the_run_normally(fmus, engine, fmu, capsys):
    """stop_time 0.45 s: doStep(0.4, 0.1) returns discard with fmi2Terminated and
    fmi2LastSuccessfulTime 0.45 s, inside the step: exit 0, status stopped with the reason
    in summary.json, the results up to 0.45 s, a row there (the others taken to 0.45 s by a
    last, shorter step; the generated and compiled loops hand the run to the interpreted
    engine, which runs that step)."""
    path = diagram(fmus, fmu, "    parameters: {stop_time: 0.45}", name=f"t_{engine}.yaml")
    out = fmus / f"out_t_{engine}"
    status, err = run_cli(["run", str(path), "--out", str(out), "--engine", engine,
                           "--force"], capsys)
    assert status == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "stopped"
    assert summary["engine"] == "interpreted"
    if engine != "interpreted":
        assert "terminated inside the step from 0.4 s, at 0.45 s" in summary["engine_reason"]
    assert "FMU " + fmu + ".fmu asked to terminate the simulation at t = 0.45 s" \
        in summary["stop_reason"]
    assert summary["t_end"] == pytest.approx(0.45) and summary["points"] == 6
    rows = gzip.open(out / "results.csv.gz", "rt").read().strip().splitlines()
    assert len(rows) == 1 + 6 and rows[-2].startswith("0.4,")
    last = dict(zip(rows[0].split(","), rows[-1].split(",")))
    assert last["time"] == "0.45" and last["q.y[0]"] == "1.45"   # y = k u + x = 1 + 0.45
    assert "Traceback" not in err


@pytest.mark.parametrize("engine,fmu,parameters", [
    (engine, fmu, parameters) for engine in ("interpreted", "generated")
    for fmu, parameters in (("quirks_cs", {}), ("filter3_cs", {"T": 1.0}))]
    + [("compiled", "quirks_nofeed", {})])          # the compiled loop: FMI 2 CS, no feed
def test_a_terminate_request_at_the_steps_end_keeps_that_row(fmus, engine, fmu, parameters):
    """stop_time 0.5 s: the FMU asks to terminate in doStep(0.4, 0.1), its last successful
    time 0.5 s (FMI 2: fmi2Discard + fmi2Terminated, fmi2LastSuccessfulTime; FMI 3:
    terminateSimulation, lastSuccessfulTime), as Reference FMUs' Stair at 9 s: the run ends
    at 0.5 s with that row (the FMU's outputs after the step), as fmpy's last row."""
    import fmpy
    if fmu == "filter3_cs":
        build_fmu("filter3_cs", fmus, platform=fmpy.platform_tuple)
    path = fmus / f"stop_{fmu}_{engine}.yaml"
    extra = "".join(f", {k}: {v}" for k, v in parameters.items())
    path.write_text(f"""\
simulation: {{t_end: 1.0, step: 0.1, engine: {engine}}}
blocks:
  src: {{type: constant, value: [1.0]}}
  q: {{type: fmu, path: {fmu}.fmu, parameters: {{stop_time: 0.5{extra}}}}}
connections:
  - [src.y, q.u]
""")
    run = cosim.run(path)
    assert run.summary["status"] == "stopped" and run.summary["engine"] == engine
    assert f"asked to terminate the simulation at t = 0.5 s" in run.summary["stop_reason"]
    assert run.summary["points"] == 6 and run.time[-1] == pytest.approx(0.5, abs=1e-12)
    # fmpy's rows of these FMUs (checked by hand: fmpy.simulate_fmu ends at 0.5 s with them)
    # in closed form: quirks y = k u + u t, filter3 y = k u (1 - exp(-t / T)) with u = 1;
    # fmpy is not called here: after the compiled test above it crashed in this process
    t = run.time
    exact = 1.0 + t if fmu.startswith("quirks") else 1.0 - np.exp(-t / parameters["T"])
    ours = np.ravel(run["q.y"])
    assert ours[-1] != pytest.approx(ours[-2])             # the row after the last step
    if fmu == "quirks_nofeed":      # y said not to depend on u: read at 0 before u is set
        ours, exact = ours[1:], exact[1:]
    np.testing.assert_allclose(ours, exact, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_the_discard_line_of_a_terminate_is_printed_once(fmus, engine, capsys):
    """The FMU logs "stop_time reached: terminate" (fmi2Discard) in the run and again in the
    error estimate's run at 2h (and in the run made again by the interpreted engine when the
    generated loop cannot end inside a step): the CLI (-v) prints it once; run.log keeps the
    others at DEBUG, marked with the run they come from."""
    path = diagram(fmus, "quirks_cs", "    parameters: {stop_time: 0.45}",
                   name=f"once_{engine}.yaml")
    out = fmus / f"out_once_{engine}"
    status, err = run_cli(["run", str(path), "--out", str(out), "--engine", engine,
                           "--force", "-v"], capsys)
    assert status == 0, err
    assert err.count("stop_time reached: terminate") == 1, err
    log = (out / "run.log").read_text().splitlines()
    lines = [line for line in log if "stop_time reached: terminate" in line]
    assert "WARNING" in lines[0] and all("DEBUG" in line for line in lines[1:])
    assert "(the error estimate's run)" in lines[-1]
    if engine == "generated":       # terminated inside a step: made again, interpreted
        assert len(lines) == 3 and "(the run made again)" in lines[1]
    else:
        assert len(lines) == 2


@pytest.mark.parametrize("coupling", ["continuous", "jacobi", "gauss-seidel"])
def test_a_terminate_inside_a_step_takes_the_others_to_the_fmus_time(fmus, coupling):
    """quirks stops at 0.45 s inside doStep(0.4, 0.1) and feeds a lag 1/(s + 1): every
    engine ends at 0.45 s with a row there, the lag taken from 0.4 s to 0.45 s by a last,
    shorter step (Jacobi: its input held at q.y(0.4) = 1.4, so the closed form), the
    engines' rows equal (the generated and compiled loops hand the run to the interpreted
    engine)."""
    runs = {}
    engines = {"continuous": ["interpreted", "generated", "compiled"],
               "jacobi": ["interpreted", "generated"], "gauss-seidel": ["interpreted"]}[coupling]
    for engine in engines:
        fmu = "quirks_nofeed" if engine == "compiled" else "quirks_cs"
        path = fmus / f"inside_{engine}_{coupling}.yaml"
        path.write_text(f"""\
simulation: {{t_end: 1.0, step: 0.1, engine: {engine}, coupling: {coupling},
             error_estimate: none}}
blocks:
  src: {{type: constant, value: [1.0]}}
  q: {{type: fmu, path: {fmu}.fmu, parameters: {{stop_time: 0.45}}}}
  lag: {{type: transfer_function, numerator: [1.0], denominator: [1.0, 1.0]}}
connections:
  - [src.y, q.u]
  - [q.y, lag.u]
""")
        run = runs[engine] = cosim.run(path)
        assert run.summary["status"] == "stopped" and run.summary["engine"] == "interpreted"
        assert list(np.round(run.time, 12)) == [0.0, 0.1, 0.2, 0.3, 0.4, 0.45]
        assert run["q.y"][-1, 0] == pytest.approx(1.45, abs=1e-12)
    lag = runs["interpreted"]["lag.y"][:, 0]
    assert lag[-2] < lag[-1]
    if coupling == "jacobi":
        assert lag[-1] == pytest.approx(lag[-2] + (1.4 - lag[-2]) * (1 - np.exp(-0.05)),
                                        abs=1e-9)
    for engine in engines[1:]:
        if engine == "compiled":            # quirks_nofeed's row 0 (y read before u is set)
            continue
        np.testing.assert_array_equal(runs[engine]["lag.y"], runs["interpreted"]["lag.y"])


def test_an_fmu_that_does_not_terminate_still_ends_ok(fmus):
    assert cosim.run(cosim.load(diagram(fmus))).summary["status"] == "ok"


# -- unconnected inputs: their start values ---------------------------------------------------
@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_an_unconnected_fmu_input_keeps_its_start_value(fmus, engine, caplog):
    """u connected to nothing, its start value 0.5 (given in parameters; the XML's is 0):
    a warning naming it, the FMU never given another (as fmpy runs it):
    y = k u + u t = 0.5 + 0.5 t."""
    path = fmus / f"open_{engine}.yaml"
    path.write_text(f"""\
simulation: {{t_end: 1.0, step: 0.1, engine: {engine}}}
blocks:
  q: {{type: fmu, path: quirks_cs.fmu, parameters: {{u: 0.5}}}}
""")
    with caplog.at_level("WARNING", logger="cosim.fmu"):
        run = cosim.run(path)
    assert run.summary["status"] == "ok" and run.summary["engine"] == engine
    assert any("block 'q': input u not connected: the FMU keeps its start value (u = 0.5)"
               in r.getMessage() for r in caplog.records)
    np.testing.assert_allclose(np.ravel(run["q.y"]), 0.5 + 0.5 * run.time, rtol=1e-12)


def test_an_unconnected_fmu_input_with_no_start_is_refused(fmus, capsys):
    path = fmus / "open_no_start.yaml"
    path.write_text("""\
simulation: {t_end: 1.0, step: 0.1}
blocks:
  q: {type: fmu, path: quirks_u_no_start.fmu}
""")
    status, err = run_cli(["run", str(path), "--out", str(fmus / "out_open"), "--force"],
                          capsys)
    assert status == 2
    assert "input q.u is not connected (expected 1 element(s); FMU variable u has no start " \
           "value to run with)" in err and "Traceback" not in err


# -- 2. validation problems warn; strict refuses ----------------------------------------------
def test_an_invalid_model_description_warns_and_runs(fmus, capsys):
    path = diagram(fmus, "quirks_invalid", name="invalid.yaml")
    status, err = run_cli(["run", str(path), "--out", str(fmus / "out_inv"), "--force"],
                          capsys)
    assert status == 0, err
    assert "WARNING" in err and "quirks_invalid.fmu: modelDescription.xml does not validate" \
        in err and 'The unit "m" of variable "y"' in err
    status, err = run_cli(["validate", str(path)], capsys)
    assert status == 0, err


def test_strict_refuses_an_invalid_model_description(fmus, capsys):
    path = diagram(fmus, "quirks_invalid", "    strict: true", name="strict.yaml")
    status, err = run_cli(["run", str(path), "--out", str(fmus / "out_strict")], capsys)
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"cosim: error: {path}:4:"), err
    assert "invalid modelDescription.xml (strict)" in lines[0] and '"m"' in lines[0]


def test_validate_strict_refuses_an_invalid_model_description(fmus, capsys):
    path = diagram(fmus, "quirks_invalid", name="vstrict.yaml")
    status, err = run_cli(["validate", "--strict", str(path)], capsys)
    assert status == 2
    lines = [line for line in err.strip().splitlines() if "error" in line]
    assert len(lines) == 1 and f"{path}:4:" in lines[0], err
    assert "block 'q'" in lines[0] and "(--strict)" in lines[0]
    good = diagram(fmus, name="vgood.yaml")
    assert run_cli(["validate", "--strict", str(good)], capsys)[0] == 0


# -- 3. no outputs; record any variable -------------------------------------------------------
def test_an_fmu_with_no_outputs_records_its_locals(fmus):
    run = cosim.run(cosim.load(diagram(fmus, "quirks_no_outputs",
                                       "    record: [x, der(x), y]", name="no_out.yaml")))
    assert run.summary["status"] == "ok", run.summary.get("message")
    t = run.time
    assert np.allclose(run["q.x"][:, 0], t, atol=1e-12)           # x' = u = 1
    # a recorded variable is not fed through: read before the point's inputs are set (at
    # t0 the start value u = 0), after the step's (u = 1) at the later points
    assert run["q.der_x_"][0, 0] == 0.0 and np.allclose(run["q.der_x_"][1:, 0], 1.0)
    assert np.allclose(run["q.y"][1:, 0], 1.0 + t[1:], atol=1e-12)  # y = k u + x, a local


def test_an_fmu_with_no_outputs_runs_unrecorded(fmus):
    run = cosim.run(cosim.load(diagram(fmus, "quirks_no_outputs", name="no_out2.yaml")))
    assert run.summary["status"] == "ok"


def test_record_names_a_missing_variable(fmus, capsys):
    path = diagram(fmus, extra="    record: [nothing]", name="rec_bad.yaml")
    status, err = run_cli(["run", str(path), "--out", str(fmus / "out_rb")], capsys)
    assert status == 2 and "record: no variable 'nothing'" in err and f"{path}:4:" in err


def test_record_of_an_output_already_a_port_is_refused(fmus, capsys):
    path = diagram(fmus, extra="    record: [y]", name="rec_dup.yaml")
    status, err = run_cli(["run", str(path), "--out", str(fmus / "out_rd")], capsys)
    assert status == 2 and "which the block already has" in err


# -- 4. noSetFMUStatePriorToCurrentPoint ------------------------------------------------------
def test_no_set_state_prior_is_true_at_fixed_step(fmus):
    for engine in ("interpreted", "generated"):
        run = cosim.run(cosim.load(diagram(fmus, extra="    record: [no_set_seen]",
                                           settings=f", engine: {engine}",
                                           name=f"ns_{engine}.yaml")))
        assert run.summary["engine"] == engine
        assert np.all(run["q.no_set_seen"][:, 0][1:] == 1.0), engine


def test_no_set_state_prior_is_false_where_step_control_may_roll_back(fmus):
    controlled = ", step_control: {tolerance: 1e-6}"
    can = cosim.run(cosim.load(diagram(fmus, "quirks_states", "    record: [no_set_seen]",
                                       settings=controlled, name="sc_states.yaml")))
    assert can.summary["step_control"]["rollback"] == "native and FMU states"
    assert np.all(can["q.no_set_seen"][1:, 0] == 0.0)
    cannot = cosim.run(cosim.load(diagram(fmus, extra="    record: [no_set_seen]",
                                          settings=controlled, name="sc_plain.yaml")))
    assert cannot.summary["step_control"]["rollback"].startswith("forward only")
    assert np.all(cannot["q.no_set_seen"][1:, 0] == 1.0)


# -- 5. start values after fmi2SetupExperiment ------------------------------------------------
@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_a_parameter_survives_the_fmus_setup_experiment(fmus, engine):
    """quirks_cs applies its default k = 1 in fmi2SetupExperiment: k = 3 set before it
    would be lost (y = 1 + t), set after it gives y = 3 + t, as fmpy."""
    run = cosim.run(cosim.load(diagram(fmus, extra="    parameters: {k: 3.0}",
                                       settings=f", engine: {engine}",
                                       name=f"k_{engine}.yaml")))
    assert np.allclose(run["q.y"][:, 0], 3.0 + run.time, atol=1e-12)


# -- 7. the DefaultExperiment's tolerance -----------------------------------------------------
def test_the_default_experiment_tolerance_is_passed(fmus):
    run = cosim.run(cosim.load(diagram(fmus, extra="    record: [tol_seen]", name="tol.yaml")))
    assert np.all(run["q.tol_seen"][:, 0] == 1e-5)                 # quirks_cs.xml's tolerance
    given = cosim.run(cosim.load(diagram(fmus, extra="    record: [tol_seen]\n"
                                         "    tolerance: 1e-7", name="tol2.yaml")))
    assert np.all(given["q.tol_seen"][:, 0] == 1e-7)


# -- 6, 7. FMI 3: event mode refused at instantiation; fixedInternalStepSize ------------------
@pytest.fixture(scope="module")
def fmus3(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("quirks3")
    build_fmu("filter3_cs", folder, platform="x86_64-linux")
    xml = model_xml("filter3_cs")
    # claims event mode, which its fmi3InstantiateCoSimulation refuses (as Reference
    # FMUs' Roberts does)
    build_fmu("filter3_cs", folder, platform="x86_64-linux", name="claims_event_mode",
              xml=xml.replace('hasEventMode="false"', 'hasEventMode="true"'))
    for name, fixed in (("fixed_step", "0.003"), ("fixed_odd", "0.0025")):
        build_fmu("filter3_cs", folder, platform="x86_64-linux", name=name,
                  xml=xml.replace('hasEventMode="false"',
                                  f'hasEventMode="false" fixedInternalStepSize="{fixed}"'))
    return folder


def filter3_run(folder: Path, fmu: str, name: str, step: float = 0.001):
    path = folder / name
    path.write_text(f"""\
simulation: {{t_end: 0.051, step: {step}}}
blocks:
  src: {{type: constant, value: [1.0]}}
  f: {{type: fmu, path: {fmu}.fmu}}
connections:
  - [src.y, f.u]
""")
    return cosim.run(cosim.load(path))


def test_an_fmi3_fmu_refusing_event_mode_is_instantiated_without_it(fmus3, caplog):
    reference = filter3_run(fmus3, "filter3_cs", "plain.yaml")
    with caplog.at_level("WARNING", logger="cosim.fmu"):
        retried = filter3_run(fmus3, "claims_event_mode", "claims.yaml")
    assert retried.summary["status"] == "ok", retried.summary.get("message")
    assert np.array_equal(retried["f.y"], reference["f.y"])
    assert np.max(reference["f.y"]) > 0.9
    assert any("instantiated again without event mode" in r.getMessage()
               and "event mode is not supported" in r.getMessage() for r in caplog.records)


@pytest.mark.parametrize("fmu,fixed", [("fixed_step", "0.003"), ("fixed_odd", "0.0025")])
def test_a_fixed_internal_step_is_not_a_communication_step(fmus3, caplog, fmu, fixed):
    """fixedInternalStepSize 3 ms (or 2.5 ms) at a 1 ms step: the FMU's internal step, not a
    required communication step (FMI 3; fmpy ignores it, Reference StateSpace CS then
    steps at the output interval): doStep every 1 ms, the numbers of the FMU without the
    attribute, a warning that the step is not a multiple naming one that would be."""
    plain = filter3_run(fmus3, "filter3_cs", "plain_ref.yaml")
    with caplog.at_level("WARNING", logger="cosim.fmu"):
        run = filter3_run(fmus3, fmu, f"{fmu}.yaml")
    assert run.summary["status"] == "ok", run.summary.get("message")
    assert np.array_equal(run["f.y"], plain["f.y"])
    assert len(np.unique(run["f.y"][:10, 0])) == 10         # a new value at every 1 ms point
    messages = [r.getMessage() for r in caplog.records]
    assert any(f"not a multiple of its fixedInternalStepSize {fixed} s (its internal step): "
               "doStep is called at 0.001 s as asked" in m
               and f"simulation.step: {fixed} would be compatible" in m for m in messages), \
        messages


def test_a_step_that_is_a_multiple_of_the_fixed_internal_step_is_quiet(fmus3, caplog):
    with caplog.at_level("WARNING", logger="cosim.fmu"):
        run = filter3_run(fmus3, "fixed_step", "fixed_3ms.yaml", step=0.003)
    assert run.summary["status"] == "ok", run.summary.get("message")
    # (the error estimate's own run at 1.5 ms may warn: not the run's step)
    assert not [r for r in caplog.records if "communication step 0.003 s" in r.getMessage()]


# -- an FMU's NaN inside a solved algebraic loop ----------------------------------------------
def test_an_fmus_nan_in_a_solved_loop_names_the_fmu_variable_and_time(fmus):
    """y = k u + x fed back through a sum (u = 1 - y): solved by Newton iteration; with k
    NaN the FMU's y is NaN: named, with the variable and the time, not 'singular'."""
    path = fmus / "nan_loop.yaml"
    path.write_text(f"""\
simulation: {{t_end: 1.0, step: 0.1, algebraic_loops: solve, error_estimate: none,
             engine: interpreted}}
blocks:
  src: {{type: constant, value: [1.0]}}
  s: {{type: sum, signs: "+-", size: 1}}
  q: {{type: fmu, path: quirks_cs.fmu, parameters: {{k: .nan}}}}
connections:
  - [src.y, s.u1]
  - [q.y, s.u2]
  - [s.y, q.u]
""")
    run = cosim.run(cosim.load(path))
    assert run.summary["status"] == "failed"
    message = run.summary["message"]
    assert "block 'q'" in message and "t = 0 s" in message, message
    assert "output y (FMU variable 'y') is NaN while solving the algebraic loop" in message
    assert "singular" not in message


# -- output_dependencies: none (libcosim's ordering) ------------------------------------------
def test_output_dependencies_none_reads_outputs_before_the_points_inputs(fmus):
    """y = k u + x fed through from u: by default y(t) sees u(t) (1 + t with u = 1); with
    none it is read before the point's input is set: the value after the step with the
    step's input, as libcosim reads it; at t0 after the initial values were passed along
    the connections (libcosim's initialization: u = 1, y = 1, not the start u = 0).
    A chain that tells the orderings apart: tests/unit/fmi/test_fmu_libcosim_ordering.py."""
    declared = cosim.run(cosim.load(diagram(fmus, name="dep_declared.yaml")))
    none = cosim.run(cosim.load(diagram(fmus, extra="    output_dependencies: none",
                                        name="dep_none.yaml")))
    t = declared.time
    assert np.allclose(declared["q.y"][:, 0], 1.0 + t, atol=1e-12)
    assert none["q.y"][0, 0] == 1.0
    assert np.allclose(none["q.y"][1:, 0], 1.0 + t[1:], atol=1e-12)


# -- sample_time on a CS FMU block ------------------------------------------------------------
@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_a_sampled_cs_fmu_steps_at_its_instants(fmus, engine):
    """sample_time 0.3 s at a 0.1 s step: doStep(t_j, 0.3) at t_j = 0, 0.3, 0.6, 0.9 with
    u(t_j) = 1, the outputs read there and held: y = 1 + t_j (x = t_j)."""
    run = cosim.run(cosim.load(diagram(fmus, extra="    sample_time: 0.3\n"
                                       "    record: [x]", settings=f", engine: {engine}",
                                       name=f"sampled_{engine}.yaml")))
    assert run.summary["status"] == "ok", run.summary.get("message")
    assert run.summary["engine"] == engine
    held = np.floor(run.time / 0.3 + 1e-9) * 0.3
    assert np.allclose(run["q.y"][:, 0], 1.0 + held, atol=1e-12)
    assert np.allclose(run["q.x"][:, 0], held, atol=1e-12)


def test_sample_time_on_an_me_fmu_is_refused(tmp_path, capsys):
    folder = build_fmu("lag_me", tmp_path).parent
    path = folder / "me_sampled.yaml"
    path.write_text("""\
simulation: {t_end: 0.1, step: 0.01}
blocks:
  src: {type: constant, value: [1.0]}
  lag: {type: fmu, path: lag_me.fmu, sample_time: 0.02}
connections:
  - [src.y, lag.u]
""")
    status, err = run_cli(["run", str(path), "--out", str(folder / "o")], capsys)
    assert status == 2 and "cannot be given to a model-exchange FMU block" in err
    assert f"{path}:4:" in err


# -- a CS FMU fed by a piecewise-constant source ----------------------------------------------
@pytest.mark.parametrize("engine", ["interpreted", "generated"])
def test_an_input_from_a_sampled_source_is_held_not_extrapolated(fmus, engine):
    """A sine sampled every 0.3 s into quirks_cs (x' = u over each step, u held): on the
    continuous coupling x grows by exactly u(t_k) h each step, the staircase's value, not
    the mean of an extrapolation through its jumps."""
    path = fmus / f"held_{engine}.yaml"
    path.write_text(f"""\
simulation: {{t_end: 2.0, step: 0.1, engine: {engine}, error_estimate: none}}
blocks:
  s: {{type: disturbance, form: sine, amplitude: 1.0, frequency: 1.0, size: 1}}
  g: {{type: gain, k: 1.0, size: 1, sample_time: 0.3}}
  q: {{type: fmu, path: quirks_cs.fmu, record: [x]}}
connections:
  - [s.d, g.u]
  - [g.y, q.u]
""")
    diagram = cosim.load(path)
    run = cosim.run(diagram)
    assert run.summary["status"] == "ok", run.summary.get("message")
    staircase = run["g.y"][:, 0]
    assert len(set(np.round(staircase, 12))) > 3
    increments = np.diff(run["q.x"][:, 0])
    assert np.max(np.abs(increments - 0.1 * staircase[:-1])) < 1e-12
    assert diagram.blocks["q"].held_inputs() == [0]
