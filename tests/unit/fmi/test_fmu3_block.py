"""FMU blocks on an FMI 3.0 Co-Simulation FMU not made by our exporter.

The FMU is built from tests/fmus/filter3_cs.c + .xml (see tests/fmu_helpers.py): the FMI 3
counterpart of filter_cs, a first-order filter k/(T s + 1) advanced exactly over each
fmi3DoStep, with an output yd = y + d u fed through. Mirrors tests/unit/fmi/test_fmu_block.py.
"""
from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

import cosim
from cosim.cli.main import main
from tests.fmu_helpers import build_fmu, compiler, load_written

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]

FMI3_PLATFORM = fmpy.platform_tuple          # FMI 3 binary folder: binaries/x86_64-linux/


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("fmus3")
    build_fmu("filter3_cs", folder, platform=FMI3_PLATFORM)
    return folder


FILTER = """
simulation: {{t_end: {t_end}, step: {step}, coupling: jacobi}}   # inputs held, as fmpy does
blocks:
  src: {{type: disturbance, form: sine, amplitude: [1.5], frequency: 7.0, size: 1}}
  f:
    type: fmu
    path: filter3_cs.fmu
    interface: cs
    inputs: {{u: [u]}}
    outputs: {{y: [y], yd: [yd]}}
    parameters: {{k: 2.0, T: {T}, d: 0.5}}
  native: {{type: transfer_function, numerator: [2.0], denominator: [0.02, 1.0]}}
connections:
  - [src.d, f.u]
  - [src.d, native.u]
"""


def filter_diagram(fmus: Path, t_end: float, step: float, T: float = 0.02):
    return load_written(fmus, FILTER.format(t_end=t_end, step=step, T=T))


def fmpy_input(time: np.ndarray, name: str, values: np.ndarray) -> np.ndarray:
    signals = np.zeros(len(time), dtype=[("time", float), (name, float)])
    signals["time"], signals[name] = time, values
    return signals


def test_the_fmu_passes_fmpy_validation(fmus):
    assert validate_fmu(str(fmus / "filter3_cs.fmu")) == []


def test_it_is_read_as_an_fmi3_cs_fmu(fmus):
    block = filter_diagram(fmus, 0.01, 0.001).blocks["f"]
    assert block.fmu.version == 3
    assert block.fmu.interfaces() == ["cs"]
    assert block.interface == "cs"


def test_cs_filter_matches_fmpy_simulate_fmu(fmus):
    results = cosim.run(filter_diagram(fmus, 0.5, 0.001))
    assert results.summary["status"] == "ok"
    t, u = results.time, results["src.d"][:, 0]
    reference = fmpy.simulate_fmu(str(fmus / "filter3_cs.fmu"), stop_time=0.5,
                                  output_interval=0.001, input=fmpy_input(t, "u", u),
                                  start_values={"k": 2.0, "T": 0.02, "d": 0.5},
                                  output=["y"])
    assert np.allclose(reference["time"], t, rtol=0, atol=1e-12)
    # the same binary doing the same steps on the same inputs: equal to rounding
    assert np.max(np.abs(results["f.y"][:, 0] - reference["y"])) < 1e-12
    assert np.max(np.abs(results["f.y"])) > 0.5          # the test is not trivially zero


def test_cs_filter_matches_the_native_transfer_function(fmus):
    # both advance k/(T s + 1) exactly under a zero-order hold
    results = cosim.run(filter_diagram(fmus, 1.0, 0.002))
    assert np.max(np.abs(results["f.y"] - results["native.y"])) < 1e-12
    assert np.max(np.abs(results["native.y"])) > 0.5


def test_cs_feedthrough_comes_from_the_model_structure(fmus):
    d = filter_diagram(fmus, 0.1, 0.001)
    block = d.blocks["f"]
    assert block.feedthrough == {"y": (), "yd": ("u",)}
    assert [p.unit for p in block.input_ports] == ["N.m"]
    results = cosim.run(d)
    # yd = y + d u with the input of the same communication point (fed through)
    expected = results["f.y"][:, 0] + 0.5 * results["src.d"][:, 0]
    assert np.max(np.abs(results["f.yd"][:, 0] - expected)) < 1e-14
    assert np.max(np.abs(0.5 * results["src.d"][:, 0])) > 0.4    # d u is not negligible


def test_default_mapping_skips_the_independent_time_variable(fmus):
    text = """
simulation: {t_end: 0.01, step: 0.001}
blocks:
  src: {type: constant, value: [1.0]}
  f: {type: fmu, path: filter3_cs.fmu}
connections: [[src.y, f.u]]
"""
    block = load_written(fmus, text).blocks["f"]
    assert [p.name for p in block.input_ports] == ["u"]
    assert [p.name for p in block.output_ports] == ["y", "yd"]


def test_a_block_can_be_run_twice(fmus):
    d = filter_diagram(fmus, 0.05, 0.001)
    first, second = cosim.run(d), cosim.run(d)
    assert np.array_equal(first["f.y"], second["f.y"])


def test_the_fmus_logged_message_reaches_the_cli(fmus, capsys):
    # T = 0 is refused by fmi3ExitInitializationMode with a message through logMessage
    path = fmus / "bad_T.yaml"
    path.write_text(FILTER.format(t_end=0.01, step=0.001, T=0.0))
    capsys.readouterr()
    assert main(["run", str(path), "--out", str(fmus / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "filter3_cs.fmu" in err and "time constant T must be positive" in err


def test_unsupported_functions_return_error_with_a_message(fmus, tmp_path):
    messages = []
    fmpy.extract(str(fmus / "filter3_cs.fmu"), str(tmp_path))
    slave = FMU3Slave(guid="{5d1c7e2a-93b4-4f0e-a8c1-3e7f0b9d4a61}",
                      modelIdentifier="filter3_cs", unzipDirectory=str(tmp_path),
                      instanceName="probe")
    slave.instantiate(logMessage=lambda env, status, category, message:
                      messages.append((status, message.decode())))
    try:
        with pytest.raises(FMICallException) as raised:
            slave.getFMUState()
        assert raised.value.status == 3                      # fmi3Error
        assert messages[-1] == (3, "fmi3GetFMUState is not supported by this FMU")
        slave.setFloat64([5], [0.1])                         # T (fixed) before initialising
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        with pytest.raises(FMICallException):
            slave.setFloat64([5], [0.2])                     # ... but not in step mode
        assert "cannot be set in this state" in messages[-1][1]
    finally:
        slave.freeInstance()
