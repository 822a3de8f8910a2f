"""The swap-in diagrams: figure2.yaml with the actuator, the plant or the controller
replaced by the FMU our exporter makes of it, give the same q(t) as figure2.yaml when both
hold inputs over the step (coupling: jacobi), and, on the default continuous coupling
(the FMU coupled at communication points, its inputs and outputs extrapolated linearly),
agree with a tight monolithic solve within the coupling error measured for them.

The FMUs are built by the recipe fmus/build.py (`cosim export-fmu`) when missing; the
tests skip, saying why, if the recipe or the export-fmu subcommand is not there.
"""
from __future__ import annotations

import fcntl
import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest

import cosim

#: swap-in diagram -> the FMU it uses (the recipe's group name)
VARIANTS = {"actuator": "actuator", "plant": "arm", "controller": "controller"}

# Co-simulation FMUs whose doStep runs the same integrator as the master on the same
# inputs held over the step: under Jacobi q(t) must agree to 1e-9 rad (issue 5), i.e. to
# rounding (measured: identical).
Q_TOLERANCE = 1e-9
# On the default coupling, measured 2026-12-16 (linear extrapolation) against LSODA
# rtol 1e-11: max |q - q_ref| over 20 s 1.5e-4 (actuator), 1.2e-4 (plant), 7.8e-5
# (controller) rad, all in the start-up transient; after 5 s 1.3e-7, 8.8e-7, 3.1e-8 rad.
# Without extrapolation (order 0) the same runs are off by 2.9e-3, 3.1e-3, 1.4e-3 rad.
# Bounds with 2x room: the coupling error must stay that of linear extrapolation.
EXTRAPOLATED_TOLERANCE = 3e-4
EXTRAPOLATED_TOLERANCE_AFTER_5S = 2e-6


def ensure_fmu(fmus: Path, group: str) -> Path:
    """fmus/<group>.fmu (``fmus`` is the fmus/ folder), built by the recipe if missing
    (compiling C); pytest.skip if it cannot be."""
    target = fmus / f"{group}.fmu"
    if target.exists():
        return target
    folder = os.open(fmus, os.O_RDONLY)         # test workers in parallel: one builds it
    try:
        fcntl.flock(folder, fcntl.LOCK_EX)
        return target if target.exists() else _build_fmu(fmus, target)
    finally:
        os.close(folder)                        # (releases the lock)


def _build_fmu(fmus: Path, target: Path) -> Path:
    recipe = fmus / "build.py"
    if not recipe.exists():
        pytest.skip(f"{target} is missing and there is no recipe fmus/build.py to build it")
    from cosim.cli.main import COMMAND_MODULES, main
    if not any("export" in m for m in COMMAND_MODULES):
        pytest.skip(f"{target} is missing and cosim has no export-fmu subcommand yet")
    spec = importlib.util.spec_from_file_location("fmus_build", recipe)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    commands = [c for c in module.commands() if c[c.index("-o") + 1] == str(target)]
    if not commands:
        pytest.skip(f"the recipe fmus/build.py does not build {target}")
    status = main(commands[0])
    if status != 0 or not target.exists():
        pytest.skip(f"cosim {' '.join(commands[0])} failed (exit {status})")
    return target


JACOBI = {"simulation.coupling": "jacobi", "simulation.error_estimate": "none"}


@pytest.fixture(scope="module")
def reference(figure2_yaml):
    return cosim.run(cosim.load(figure2_yaml, JACOBI))


@pytest.fixture(scope="module")
def monolithic(figure2_yaml):
    return cosim.run(cosim.load(figure2_yaml, {"simulation.solver": "monolithic",
                                               "simulation.rtol": 1e-11,
                                               "simulation.atol": 1e-13}))


@pytest.mark.slow                # 20 s of Figure 2 with an FMU in the loop: 2-3 s each
@pytest.mark.needs_cc            # builds the FMU if fmus/ lacks it
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_swap_in_gives_the_same_q_as_figure2(diagrams_dir, fmus_dir, variant, reference):
    ensure_fmu(fmus_dir, VARIANTS[variant])
    diagram = cosim.load(diagrams_dir / f"figure2-fmu-{variant}.yaml", JACOBI)
    assert diagram.blocks[variant].type_name == "fmu"
    results = cosim.run(diagram)
    assert results.summary["status"] == "ok", results.summary.get("message")
    assert np.array_equal(results.time, reference.time)
    difference = np.max(np.abs(results["plant.q"] - reference["plant.q"]))
    assert difference < Q_TOLERANCE, f"max |q - q_figure2| = {difference:.3g} rad"
    assert np.max(np.abs(reference["plant.q"])) > 0.5       # the arm really moved


@pytest.mark.slow
@pytest.mark.needs_cc
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_swap_in_on_the_default_coupling_is_within_the_extrapolation_error(
        diagrams_dir, fmus_dir, variant, monolithic):
    ensure_fmu(fmus_dir, VARIANTS[variant])
    results = cosim.run(cosim.load(diagrams_dir / f"figure2-fmu-{variant}.yaml",
                                   {"simulation.error_estimate": "none"}))
    assert results.summary["coupling"] == "continuous"
    error = np.abs(results["plant.q"] - monolithic["plant.q"])
    assert np.max(error) < EXTRAPOLATED_TOLERANCE, f"{np.max(error):.3g} rad"
    late = np.max(error[results.time >= 5.0])
    assert late < EXTRAPOLATED_TOLERANCE_AFTER_5S, f"{late:.3g} rad after 5 s"


def test_swap_ins_change_only_the_swapped_block(diagrams_dir, figure2_yaml):
    import yaml

    base = yaml.safe_load(figure2_yaml.read_text())
    for variant in ("actuator", "plant"):
        swapped = yaml.safe_load((diagrams_dir / f"figure2-fmu-{variant}.yaml").read_text())
        assert swapped["connections"] == base["connections"]
        assert swapped["simulation"] == base["simulation"]
        others = {k: v for k, v in swapped["blocks"].items() if k != variant}
        assert others == {k: v for k, v in base["blocks"].items() if k != variant}


# Model exchange, held inputs (Jacobi): our ME block integrates the FMU's states by the
# master's RK4 formula
# (substeps 1). For the plant and the controller the native blocks are integrated by the
# same formula, so only rounding differs (measured 1.3e-13 rad over 20 s); the native
# actuator is advanced by its exact zero-order-hold discretisation, RK4 is not exact for
# it (one-step error ~(100 rad/s * 1 ms)^5/120 ~ 1e-7 of the filter state; measured
# 1.9e-8 rad in q over 20 s). Runs are 5 s here to keep the suite light.
ME_TOLERANCE = {"actuator": 1e-7, "plant": 1e-11, "controller": 1e-11}


@pytest.fixture(scope="module")
def reference_5s(figure2_yaml):
    return cosim.run(cosim.load(figure2_yaml, {"simulation.t_end": 5.0, **JACOBI}))


@pytest.mark.needs_cc            # builds the FMU if fmus/ lacks it
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_swap_in_model_exchange_gives_the_same_q_within_its_tolerance(diagrams_dir, fmus_dir,
                                                                      variant, reference_5s):
    ensure_fmu(fmus_dir, VARIANTS[variant])
    diagram = cosim.load(diagrams_dir / f"figure2-fmu-{variant}.yaml",
                         {"simulation.t_end": 5.0, f"{variant}.interface": "me", **JACOBI})
    results = cosim.run(diagram)
    assert results.summary["status"] == "ok", results.summary.get("message")
    difference = np.max(np.abs(results["plant.q"] - reference_5s["plant.q"]))
    assert difference < ME_TOLERANCE[variant], f"max |q - q_figure2| = {difference:.3g} rad"


@pytest.fixture(scope="module")
def continuous_5s(figure2_yaml):
    return cosim.run(cosim.load(figure2_yaml, {"simulation.t_end": 5.0,
                                               "simulation.error_estimate": "none"}))


@pytest.mark.needs_cc
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_model_exchange_joins_the_continuous_system(diagrams_dir, fmus_dir, variant,
                                                    continuous_5s):
    """On the default coupling a model-exchange FMU's states are integrated with the
    native blocks' by the same RK4 stages, its inputs set at each: the same q as the
    native diagram to rounding (measured 1.1e-14 rad), where the held-input ME run above
    is 1.9e-8 off its own reference and a CS FMU 1.5e-4."""
    ensure_fmu(fmus_dir, VARIANTS[variant])
    results = cosim.run(cosim.load(diagrams_dir / f"figure2-fmu-{variant}.yaml",
                                   {"simulation.t_end": 5.0, f"{variant}.interface": "me",
                                    "simulation.error_estimate": "none"}))
    assert results.summary["status"] == "ok", results.summary.get("message")
    assert np.max(np.abs(results["plant.q"] - continuous_5s["plant.q"])) < 1e-12


@pytest.mark.needs_cc
def test_the_monolithic_solver_takes_a_model_exchange_fmu(diagrams_dir, fmus_dir,
                                                          figure2_yaml):
    ensure_fmu(fmus_dir, "actuator")
    settings = {"simulation.t_end": 5.0, "simulation.solver": "monolithic",
                "simulation.rtol": 1e-10, "simulation.atol": 1e-12}
    native = cosim.run(cosim.load(figure2_yaml, settings))
    swapped = cosim.run(cosim.load(diagrams_dir / "figure2-fmu-actuator.yaml",
                                   {**settings, "actuator.interface": "me"}))
    assert swapped.summary["status"] == "ok", swapped.summary.get("message")
    # the same ODE, solved by scipy twice (odeint on the generated right-hand side for the
    # native one, solve_ivp through the FMU): the solvers' tolerance apart
    assert np.max(np.abs(swapped["plant.q"] - native["plant.q"])) < 1e-8


@pytest.fixture(scope="module")
def fmi3_fmus(figure2_yaml, tmp_path_factory) -> Path:
    """FMI 3.0 exports of the actuator and the plant (CS + ME), in a temporary folder."""
    from cosim.cli.main import COMMAND_MODULES, main
    if not any("export" in m for m in COMMAND_MODULES):
        pytest.skip("cosim has no export-fmu subcommand yet")
    folder = tmp_path_factory.mktemp("fmi3")
    for name, block in (("actuator", "actuator"), ("arm", "plant")):
        args = ["export-fmu", str(figure2_yaml), "--block", block,
                "-o", str(folder / f"{name}.fmu"), "--fmi", "3", "--interface", "both"]
        if main(args) != 0:
            pytest.skip(f"cosim {' '.join(args)} failed")
    return folder


@pytest.mark.needs_cc            # exports FMI 3 FMUs (fmi3_fmus)
@pytest.mark.parametrize("interface", ["cs", "me"])
@pytest.mark.parametrize("variant", ["actuator", "plant"])
def test_swap_in_with_fmi3_fmus(diagrams_dir, variant, interface, fmi3_fmus, reference_5s):
    path = fmi3_fmus / f"{VARIANTS[variant]}.fmu"
    diagram = cosim.load(diagrams_dir / f"figure2-fmu-{variant}.yaml",
                         {"simulation.t_end": 5.0, f"{variant}.interface": interface,
                          f"{variant}.path": str(path), **JACOBI})
    assert diagram.blocks[variant].fmu.version == 3
    results = cosim.run(diagram)
    assert results.summary["status"] == "ok", results.summary.get("message")
    difference = np.max(np.abs(results["plant.q"] - reference_5s["plant.q"]))
    tolerance = Q_TOLERANCE if interface == "cs" else ME_TOLERANCE[variant]
    assert difference < tolerance, f"max |q - q_figure2| = {difference:.3g} rad"


@pytest.mark.slow                # six runs of 1 s of Figure 2 with an ME FMU: ~4 s
@pytest.mark.needs_cc            # builds the FMU if fmus/ lacks it; compiles the loop
def test_the_model_exchange_swap_in_is_the_same_on_every_engine(diagrams_dir, fmus_dir,
                                                                monkeypatch):
    """figure2's actuator as an ME FMU on the default coupling: the generated engine with
    the C stage calls (cosim.fmi.importer.me_stages_c) and with the ctypes ones, the
    compiled engine (the FMU's functions called from its C loop) and the interpreted
    engine give the same numbers bit for bit (the same FMI calls with the same values)."""
    ensure_fmu(fmus_dir, "actuator")

    def run(engine: str, stages: str = "c"):
        if stages == "python":
            monkeypatch.setenv("COSIM_ME_STAGES", "python")
        else:
            monkeypatch.delenv("COSIM_ME_STAGES", raising=False)
        results = cosim.run(cosim.load(diagrams_dir / "figure2-fmu-actuator.yaml", {
            "simulation.t_end": 1.0, "actuator.interface": "me",
            "simulation.engine": engine, "simulation.error_estimate": "none"}))
        assert results.summary["status"] == "ok", results.summary.get("message")
        assert results.summary["engine"] == engine
        return results

    generated = run("generated")
    assert np.max(np.abs(generated["actuator.y"])) > 0.1                  # it moved
    for other in (run("generated", "python"), run("compiled"), run("interpreted")):
        assert np.array_equal(other.time, generated.time)
        for name, values in generated.signals.items():
            assert np.array_equal(values, other.signals[name]), name
