"""figure2 with the actuator as an FMU our exporter makes (FMI 2 and 3, co-simulation and
model exchange) gives the same numbers on the generated engine as on the interpreted one,
and runs on the generated engine by default (2 s of the 20); FMI 2 CS and ME, FMI 3 ME
give them compiled too."""
from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.core.errors import DiagramError
from tests.system.test_fmu_swap_in import ensure_fmu

SHORT = {"simulation.t_end": 2.0, "simulation.error_estimate": "none"}


@pytest.mark.slow
@pytest.mark.needs_cc                # builds the FMU if fmus/ lacks it
@pytest.mark.parametrize("fmu", ["actuator", "actuator_fmi3"])
@pytest.mark.parametrize("interface", ["cs", "me"])
def test_the_actuator_fmu_gives_the_same_numbers_on_both_engines(diagrams_dir, fmus_dir, fmu,
                                                                  interface):
    ensure_fmu(fmus_dir, fmu)
    path = diagrams_dir / "figure2-fmu-actuator.yaml"
    swap = {**SHORT, "actuator.path": f"../fmus/{fmu}.fmu", "actuator.interface": interface}
    runs = {engine: cosim.run(cosim.load(path, {**swap, "simulation.engine": engine}))
            for engine in ("interpreted", None)}
    default = runs[None]
    assert default.summary["engine"] == "generated", default.summary["engine_reason"]
    assert "'actuator'" in default.summary["engine_reason"]
    for name, values in runs["interpreted"].signals.items():
        assert np.array_equal(values, default.signals[name]), name


@pytest.mark.slow
@pytest.mark.needs_cc                # builds the FMU, compiles the loop
@pytest.mark.parametrize("fmu, interface", [("actuator", "cs"), ("actuator", "me"),
                                            ("actuator_fmi3", "me")])
def test_the_actuator_fmu_runs_compiled_with_the_same_numbers(diagrams_dir, fmus_dir, fmu,
                                                              interface):
    ensure_fmu(fmus_dir, fmu)
    path = diagrams_dir / "figure2-fmu-actuator.yaml"
    swap = {**SHORT, "actuator.interface": interface, "actuator.path": f"../fmus/{fmu}.fmu"}
    runs = {engine: cosim.run(cosim.load(path, {**swap, "simulation.engine": engine}))
            for engine in ("interpreted", "compiled")}
    assert runs["compiled"].summary["status"] == "ok"
    assert runs["compiled"].summary["engine"] == "compiled"
    for name, values in runs["interpreted"].signals.items():
        assert np.array_equal(values, runs["compiled"].signals[name]), name


@pytest.mark.needs_cc
def test_an_fmi3_cs_fmu_is_refused_by_the_compiled_loop(diagrams_dir, fmus_dir):
    ensure_fmu(fmus_dir, "actuator_fmi3")
    path = diagrams_dir / "figure2-fmu-actuator.yaml"
    with pytest.raises(DiagramError, match="block 'actuator' is not an FMI 2 co-simulation "
                                           "FMU"):
        cosim.run(cosim.load(path, {**SHORT, "simulation.engine": "compiled",
                                    "actuator.path": "../fmus/actuator_fmi3.fmu"}))
