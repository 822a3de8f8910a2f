"""FMU export of transport_delay: a loop closed through the delay (its history the FMU's
discrete state, its samples the FMU's time events), FMI 2 and 3 Co-Simulation run by fmpy
at the diagram's step, gives the master's numbers; the Model Exchange FMU in fmpy's CVode
the delay ODE's solution. Tolerances as tests/unit/fmi/test_fmu_export_hybrid.py's."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import cosim
from cosim.fmi.exporter.package import export_fmu
from tests.unit.blocks.test_transport_delay import LOOP
from tests.unit.fmi.test_fmu_export_hybrid import CS_TOLERANCE, grid_values

pytestmark = [pytest.mark.needs_cc, pytest.mark.slow]
T_END, STEP = 3.0, 1e-3


def diagram(engine: str = "interpreted") -> cosim.Diagram:
    text = LOOP.replace("t_end: 6.0", f"t_end: {T_END}")
    return cosim.diagram_from_text(text, overrides={"simulation.engine": engine})


@pytest.fixture(scope="module")
def master():
    run = cosim.run(diagram())
    return grid_values(run.time, run["plant.y"])


@pytest.mark.parametrize("version", ["2", "3"])
def test_the_exported_delay_loop_gives_the_masters_numbers(tmp_path, master, version):
    d = diagram()
    path = export_fmu(d, list(d.blocks), tmp_path / f"delay{version}.fmu", version, "both").path
    assert validate_fmu(str(path)) == []
    result = simulate_fmu(str(path), stop_time=T_END, fmi_type="CoSimulation",
                          output_interval=STEP)
    t_master, y_master = master
    time, values = grid_values(result["time"], result["plant.y[0]"])
    assert len(time) == len(t_master) == round(T_END / STEP) + 1
    assert np.max(np.abs(time - t_master)) < 1e-12
    assert np.max(np.abs(values - y_master)) <= CS_TOLERANCE
    assert np.max(np.abs(y_master)) > 0.5                  # the loop did move
    me = simulate_fmu(str(path), stop_time=T_END, fmi_type="ModelExchange",
                      output_interval=STEP, relative_tolerance=1e-12)
    time, values = grid_values(me["time"], me["plant.y[0]"])
    # CVode between the samples (time events every ms), the same cubic of the history:
    # measured 2.2e-9 (CS: 0.0)
    assert np.max(np.abs(values - y_master)) < 1e-8


def test_an_exported_variable_delay_gives_the_masters_numbers(tmp_path):
    """A variable vector delay (its interval chosen among 101 with m.where in the C): FMI 2
    CS in fmpy against the interpreted master (measured difference 0.0). Its `initial` is
    not u(0) = 0: the FMU stores u(t_start) as its first sample as the master does."""
    from tests.unit.blocks.test_transport_delay import VARIABLE
    text = VARIABLE.replace("initial: [0.0, 0.0]", "initial: [0.3, -0.2]")
    d = cosim.diagram_from_text(text, overrides={"simulation.engine": "interpreted"})
    run = cosim.run(d)
    path = export_fmu(d, list(d.blocks), tmp_path / "variable.fmu", "2", "cs").path
    result = simulate_fmu(str(path), stop_time=3.0, fmi_type="CoSimulation",
                          output_interval=0.005)
    for element in ("delay.y[0]", "delay.y[1]"):
        t_master, y_master = grid_values(run.time, run[element])
        time, values = grid_values(result["time"], result[element])
        assert len(time) == len(t_master) == 601
        assert np.max(np.abs(values - y_master)) <= CS_TOLERANCE


@pytest.mark.parametrize("version", ["2", "3"])
def test_an_exported_delay_delivers_a_jump_of_its_input_sharp(tmp_path, version):
    """A step at 0.2503 s through the delay (0.1 s) into an integrator, exported whole: the
    FMU's delay sees its input before and after the step's event and delivers the jump at
    0.3503 s by its crossing (cosim_jumps.c). CS in fmpy gives the master's numbers; ME in
    fmpy's CVode (the crossing an event indicator) gives the exact integral too."""
    from tests.unit.blocks.test_transport_delay_jumps import STEP, T_STEP, TAU
    d = cosim.diagram_from_text(STEP, overrides={"simulation.engine": "interpreted"})
    run = cosim.run(d)
    path = export_fmu(d, list(d.blocks), tmp_path / f"jump{version}.fmu", version,
                      "both").path
    assert validate_fmu(str(path)) == []
    cs = simulate_fmu(str(path), stop_time=1.0, fmi_type="CoSimulation",
                      output_interval=0.01)
    for name in ("area.y[0]", "delay.y[0]"):
        t_master, y_master = grid_values(run.time, run[name])
        time, values = grid_values(cs["time"], cs[name])
        assert len(time) == len(t_master) == 101
        assert np.max(np.abs(values - y_master)) <= CS_TOLERANCE
    exact = 1.0 - (T_STEP + TAU)
    assert abs(cs["area.y[0]"][-1] - exact) < 1e-12
    me = simulate_fmu(str(path), stop_time=1.0, fmi_type="ModelExchange",
                      output_interval=0.01, relative_tolerance=1e-12)
    assert abs(me["area.y[0]"][-1] - exact) < 1e-9
