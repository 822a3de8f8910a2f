"""FMU export of hybrid blocks (issue 22 "FMU export", issue 25 "Export"): a bouncing ball,
a thermostat (relay with hysteresis and a room), a discrete PI on a first-order plant and a
step at 0.2503 s, exported as FMI 2 and FMI 3 FMUs (CS and ME), run by fmpy and compared
with the master's numbers (the interpreted engine).

Tolerances, and why:

- Co-Simulation, fmpy stepping at the diagram's step (1 ms): doStep runs the hybrid master
  in C (runtime/cosim_hybrid.c: the same segments, RK4 formula, Illinois search and event
  order, compiled with -ffp-contract=off), so the outputs must equal the master's at every
  communication point: 1e-10 asserted, measured bit for bit (0.0). An event time off by
  dt would move the ball's height after the impact by |v| dt (~14 m/s): values equal to
  1e-10 put the impacts within 1e-11 s of the master's.
- Model Exchange, fmpy's CVode at relative_tolerance 1e-12: its own integrator and root
  finder, not the master's RK4, so the numbers are CVode's: event times within 1e-9 s of
  the master's (measured 1.2e-11 s ball, 1.7e-10 s thermostat), values within 1e-8
  (measured 1.2e-10 PI).
- Model Exchange through cosim's own FMU block (RK4 at the step and the Illinois search,
  cosim.solvers.events): the master's integrator, so 1e-9 (measured 1.1e-11 m).
"""
from __future__ import annotations

import ctypes

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2Boolean, fmi2Real
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

import cosim
from cosim.core.block import Reset
from cosim.fmi.exporter.package import export_fmu
from cosim.loading.loader import load_diagram
from tests.hybrid_blocks import (
    BouncingBall,
    DiscretePI,
    FirstOrder,
    Integrator,
    Relay,
    Room,
    Step,
    diagram,
)

# compiles 8 FMUs and runs fmpy at tight tolerances: ~100 s on the loaded 2-core machine
pytestmark = [pytest.mark.needs_cc, pytest.mark.slow]
STEP = 1e-3
CS_TOLERANCE = 1e-10
ME_EVENT_TOLERANCE = 1e-9
ME_VALUE_TOLERANCE = 1e-8


class Ball(BouncingBall):
    """The issue's ball, its reset an expression (the test ball counts its impacts in
    Python, which generated code cannot do); ``stop`` ends the run at the first impact."""

    type_name = "export_ball"

    def on_event(self, m, t, x, u, event):
        return Reset(x=[0.0, -self.p.e * x[1]], stop=self.p.stop_at == 1)


class ModeRelay(Relay):
    """The test relay with the same switching, its resets without a Python branch on d
    (below low: on; above high: off; the value it already has otherwise)."""

    type_name = "export_relay"

    def on_event(self, m, t, x, u, d, event):
        return Reset(d=[1.0 if event == "below_low" else 0.0])


def ball() -> cosim.Diagram:
    return diagram(Ball("ball"), t_end=8.0)


def thermostat() -> cosim.Diagram:
    return diagram(Room("room"), ModeRelay("relay"), t_end=5.0,
                   connections=[("room.temperature", "relay.u"), ("relay.y", "room.q")])


def discrete_pi() -> cosim.Diagram:
    return diagram(DiscretePI("pi"), FirstOrder("plant"), t_end=2.0,
                   connections=[("pi.u", "plant.u"), ("plant.y", "pi.y")])


def step_integral() -> cosim.Diagram:
    return diagram(Step("step"), Integrator("integral"), t_end=1.0,
                   connections=[("step.y", "integral.u")])


CASES = {  # name: (diagram, blocks, master signal, FMU variable)
    "ball": (ball, ["ball"], "ball.h", "ball.h[0]"),
    "thermostat": (thermostat, ["room", "relay"], "room.temperature", "room.temperature[0]"),
    "discrete_pi": (discrete_pi, ["pi", "plant"], "plant.y", "plant.y[0]"),
    "step": (step_integral, ["step", "integral"], "integral.y", "integral.y[0]"),
}


def grid_values(time, values, step: float = STEP) -> tuple[np.ndarray, np.ndarray]:
    """The rows at the communication points k step (the last row where a time repeats: the
    value after an event there), without the rows of events between them."""
    time, values = np.asarray(time, dtype=float), np.asarray(values, dtype=float).ravel()
    last = np.append(np.diff(time) > 0, True)
    time, values = time[last], values[last]
    on_grid = np.abs(time / step - np.round(time / step)) < 1e-6
    return time[on_grid], values[on_grid]


@pytest.fixture(scope="module")
def masters():
    """The master's run of each case: (grid times, grid values, event times)."""
    runs = {}
    for name, (make, _, signal, _) in CASES.items():
        run = cosim.run(make())
        runs[name] = (*grid_values(run.time, run[signal]), [e[0] for e in run.events])
    return runs


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """Each case exported as FMI 2 and FMI 3 (CS + ME): {(name, version): path}."""
    folder = tmp_path_factory.mktemp("hybrid_fmus")
    return {(name, v): export_fmu(make(), blocks, folder / f"{name}{v}.fmu", v, "both").path
            for name, (make, blocks, _, _) in CASES.items() for v in ("2", "3")}


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", list(CASES))
def test_fmpy_validates_the_export(fmus, name, version):
    assert validate_fmu(str(fmus[(name, version)])) == []


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", list(CASES))
def test_co_simulation_gives_the_masters_numbers(fmus, masters, name, version):
    make, _, _, variable = CASES[name]
    t_end = make().settings.t_end
    result = simulate_fmu(str(fmus[(name, version)]), stop_time=t_end,
                          fmi_type="CoSimulation", output_interval=STEP)
    t_master, y_master, events = masters[name]
    time, values = grid_values(result["time"], result[variable])
    assert len(time) == len(t_master) == round(t_end / STEP) + 1
    assert np.max(np.abs(time - t_master)) < 1e-12
    assert np.max(np.abs(values - y_master)) <= CS_TOLERANCE
    if name != "discrete_pi":
        assert events, "the case has events"         # not a trivially continuous run


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", list(CASES))
def test_model_exchange_in_fmpy_finds_the_masters_events(fmus, masters, name, version):
    make, _, _, variable = CASES[name]
    result = simulate_fmu(str(fmus[(name, version)]), stop_time=make().settings.t_end,
                          fmi_type="ModelExchange", output_interval=STEP,
                          relative_tolerance=1e-12)
    t_master, y_master, events = masters[name]
    times = result["time"]
    fmpy_events = times[np.nonzero(np.diff(times) == 0)[0]]      # two rows at an event
    for t in events:
        assert np.min(np.abs(fmpy_events - t)) <= ME_EVENT_TOLERANCE, t
    time, values = grid_values(times, result[variable])
    assert np.array_equal(time, t_master) or np.max(np.abs(time - t_master)) < 1e-12
    assert np.max(np.abs(values - y_master)) <= ME_VALUE_TOLERANCE


def test_the_discrete_pi_updates_at_its_instants_in_model_exchange(fmus):
    """The PI's sample instants are the ME FMU's time events (nextEventTime): fmpy lands on
    each 10 ms instant and the controller's output only changes there."""
    result = simulate_fmu(str(fmus[("discrete_pi", "2")]), stop_time=0.1,
                          fmi_type="ModelExchange", output_interval=STEP)
    times = result["time"]
    instants = times[np.nonzero(np.diff(times) == 0)[0]]
    assert np.allclose(instants, np.arange(1, 11) * 0.01, rtol=0, atol=1e-12)
    u = result["pi.u[0]"]
    changes = times[1:][np.diff(u) != 0]
    assert set(np.round(changes, 9)) <= set(np.round(np.arange(0, 11) * 0.01, 9))


def test_model_exchange_through_cosims_fmu_block_gives_the_masters_numbers(fmus, masters,
                                                                           tmp_path):
    yaml = tmp_path / "ball_me.yaml"
    yaml.write_text("simulation: {t_end: 8.0, step: 0.001, error_estimate: none}\n"
                    f"blocks:\n  ball: {{type: fmu, path: {fmus[('ball', '2')]}, "
                    f"interface: me}}\n")
    run = cosim.run(load_diagram(yaml))
    time, values = grid_values(run.time, run["ball.ball_h_0_"])
    t_master, y_master, _ = masters["ball"]
    assert np.max(np.abs(time - t_master)) < 1e-12
    assert np.max(np.abs(values - y_master)) <= 1e-9


@pytest.mark.parametrize("version", ["2", "3"])
def test_a_stop_ends_the_fmus_run_at_the_event(tmp_path, version):
    """Reset(stop=True) at the first impact: the master stops there; the CS FMU ends its
    doStep at the impact (FMI 2: fmi2Discard, fmi2Terminated, fmi2LastSuccessfulTime;
    FMI 3: terminateSimulation, lastSuccessfulTime) and the ME FMU's event mode says
    terminateSimulation."""
    d = diagram(Ball("ball", stop_at=1), t_end=5.0)
    run = cosim.run(d)
    assert run.status == "stopped"
    impact = run.events[0][0]
    path = export_fmu(d, ["ball"], tmp_path / f"stop{version}.fmu", version).path
    description = read_model_description(str(path))
    folder = extract(str(path))
    identifier = description.coSimulation.modelIdentifier
    slave = (FMU2Slave if version == "2" else FMU3Slave)(
        guid=description.guid, unzipDirectory=folder, modelIdentifier=identifier,
        instanceName="ball")
    slave.instantiate()
    if version == "2":
        slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    t, ended = 0.0, None
    while t < 5.0 - 1e-12 and ended is None:
        if version == "2":
            try:
                slave.doStep(t, STEP)
            except FMICallException as error:
                assert error.status == 2                  # fmi2Discard
                terminated, last = fmi2Boolean(), fmi2Real()
                slave.fmi2GetBooleanStatus(slave.component, 3, ctypes.byref(terminated))
                slave.fmi2GetRealStatus(slave.component, 2, ctypes.byref(last))
                assert terminated.value                   # fmi2Terminated
                ended = last.value                        # fmi2LastSuccessfulTime
        else:
            result = slave.doStep(t, STEP)
            if result[1]:                                 # terminateSimulation
                ended = result[3]
        t += STEP
    slave.terminate()
    slave.freeInstance()
    assert ended is not None and abs(ended - impact) <= 1e-12
    me = simulate_fmu(str(path), stop_time=5.0, fmi_type="ModelExchange",
                      output_interval=STEP, relative_tolerance=1e-12)
    assert abs(me["time"][-1] - impact) <= ME_EVENT_TOLERANCE


def test_a_chattering_ball_is_an_error_naming_the_block(tmp_path):
    """The Zeno end of the ball (impacts closer than min_event_interval): the CS FMU's
    doStep fails with a message naming the block, as the master's run does."""
    d = diagram(Ball("ball"), t_end=20.0)
    path = export_fmu(d, ["ball"], tmp_path / "zeno.fmu", "2", "cs").path
    messages = []

    def logger(*args):
        messages.append(args[-1].decode() if isinstance(args[-1], bytes) else str(args[-1]))

    with pytest.raises(Exception):
        simulate_fmu(str(path), stop_time=20.0, fmi_type="CoSimulation",
                     output_interval=STEP, logger=logger)
    assert any("block 'ball'" in m and ("chattering" in m or "Zeno" in m)
               for m in messages), messages


@pytest.mark.parametrize("version", ["2", "3"])
def test_a_discrete_block_exported_alone_reads_its_input_at_the_instant(tmp_path, version):
    """The PI exported alone (input y fed through to u), driven the way a master drives a
    fed-through FMU: at each point set y(t_k) from the master's run, read u, doStep. Its
    instants at the end of a doStep wait for that input (held outputs and update then), so
    u equals the master's at every point (1e-10; measured bit for bit)."""
    d = discrete_pi()
    run = cosim.run(d)
    _, y = grid_values(run.time, run["plant.y"])
    _, u_master = grid_values(run.time, run["pi.u"])
    path = export_fmu(d, ["pi"], tmp_path / f"pi{version}.fmu", version, "cs").path
    description = read_model_description(str(path))
    refs = {v.name: v.valueReference for v in description.modelVariables}
    y_ref, u_ref = refs["pi.y[0]"], refs["pi.u[0]"]
    slave = (FMU2Slave if version == "2" else FMU3Slave)(
        guid=description.guid, unzipDirectory=extract(str(path)), instanceName="pi",
        modelIdentifier=description.coSimulation.modelIdentifier)
    slave.instantiate()
    if version == "2":
        slave.setupExperiment(startTime=0.0)
    set_y = slave.setReal if version == "2" else slave.setFloat64
    get_u = slave.getReal if version == "2" else slave.getFloat64
    slave.enterInitializationMode()
    set_y([y_ref], [y[0]])
    slave.exitInitializationMode()
    u = []
    for k in range(len(y) - 1):
        set_y([y_ref], [y[k]])
        u.append(get_u([u_ref])[0])
        slave.doStep(k * STEP, STEP)
    slave.terminate()
    slave.freeInstance()
    assert np.max(np.abs(np.array(u) - u_master[:-1])) <= CS_TOLERANCE
    assert len(set(np.round(u[:50], 12))) == 5           # it changes at its 10 ms instants


def test_export_ssp_carries_a_discrete_block_and_its_sampling(tmp_path, cli):
    """export-ssp of the PI loop (one component): the SSP runs in cosim with the master's
    numbers (1e-12; measured 2e-15)."""
    from cosim.ssp.writer import export_ssp
    d = discrete_pi()
    run = cosim.run(d)
    _, y_master = grid_values(run.time, run["plant.y"])
    out = tmp_path / "loop.ssp"
    export_ssp(d, out, {"loop": ["pi", "plant"]})
    ours = cosim.run(load_diagram(out))
    assert np.max(np.abs(np.asarray(ours["loop.plant_y"]).ravel() - y_master)) <= 1e-12


def test_a_two_component_ssp_of_the_pi_loop_gives_the_masters_numbers(tmp_path):
    """The PI and its plant as two ME FMUs of one SSP (was 0.57 off in y): the PI's FMU
    has no state, no indicator and a time event known only after initialization, so it
    steps itself and handles the time event at each of its instants with the input there;
    its held output is exported ``discrete`` (held, not extrapolated) and depending on y
    (read at the instant, so the plant is evaluated first). Measured 2e-15."""
    from cosim.ssp.writer import export_ssp
    d = discrete_pi()
    run = cosim.run(d)
    _, y_master = grid_values(run.time, run["plant.y"])
    out = tmp_path / "two.ssp"
    export_ssp(d, out, {"pi": ["pi"], "plant": ["plant"]})
    diagram = load_diagram(out)
    ours = cosim.run(diagram)
    assert ours.summary["status"] == "ok", ours.summary.get("message")
    assert np.max(np.abs(np.asarray(ours["plant.plant_y"]).ravel() - y_master)) <= 1e-12
    assert diagram.blocks["pi"].event_times[:3] == pytest.approx([0.01, 0.02, 0.03])
    import zipfile
    with zipfile.ZipFile(out) as archive:
        (tmp_path / "pi.fmu").write_bytes(archive.read("resources/pi.fmu"))
    description = read_model_description(str(tmp_path / "pi.fmu"))
    u = next(v for v in description.modelVariables if v.name == "pi.u[0]")
    y = next(v for v in description.modelVariables if v.name == "pi.y[0]")
    assert u.variability == "discrete"
    assert description.outputs[0].dependencies == [y]
