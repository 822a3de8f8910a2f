"""white_noise's counter-based generator (the math namespace's ``normal``): SplitMix64
against its published test vector and an independent numpy implementation, the samples'
statistics, and the same numbers bit for bit on the interpreted and generated engines, in
C and in exported FMUs run by fmpy."""
from __future__ import annotations

import ctypes
import math
import subprocess

import numpy as np
import pytest
from scipy import stats

import cosim
from cosim.codegen.c_runtime import generated_header
from cosim.codegen.toolchain import CFLAGS, find_c_compiler
from cosim.core.errors import ExportError, ParameterError
from cosim.core.mathops import FLOAT_MATH, _GOLDEN, _MASK64, _mix64

import blocks


def numpy_normal(seed: int, ks: np.ndarray) -> np.ndarray:
    """The documented algorithm written again on numpy's wrapping uint64 arithmetic."""
    golden = np.uint64(0x9E3779B97F4A7C15)

    def mix(z):
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))

    with np.errstate(over="ignore"):
        key = mix(np.uint64(seed % 2 ** 64) + golden)
        n = np.uint64(2) * ks.astype(np.uint64)
        a = mix(key + (n + np.uint64(1)) * golden)
        b = mix(key + (n + np.uint64(2)) * golden)
    u1 = ((a >> np.uint64(11)) + np.uint64(1)).astype(np.float64) * 2.0 ** -53
    u2 = (b >> np.uint64(11)).astype(np.float64) * 2.0 ** -53
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


def test_splitmix64_is_the_published_sequence():
    # SplitMix64 seeded with 1234567: the reference outputs of Vigna's splitmix64.c
    outputs = [_mix64((1234567 + (i + 1) * _GOLDEN) & _MASK64) for i in range(5)]
    assert outputs == [6457827717110365317, 3203168211198807973, 9817491932198370423,
                       4593380528125082431, 16408922859458223821]


@pytest.mark.parametrize("seed", [0, 1, 7, 2 ** 40 + 3])
def test_normal_is_the_documented_algorithm(seed):
    ks = np.arange(0, 2000)
    ours = np.array([FLOAT_MATH.normal(float(seed), float(k)) for k in ks])
    np.testing.assert_allclose(ours, numpy_normal(seed, ks), rtol=1e-15, atol=1e-15)


def test_the_samples_are_standard_normal_and_independent():
    n = 200_000
    x = np.array([FLOAT_MATH.normal(3.0, float(k)) for k in range(n)])
    other = np.array([FLOAT_MATH.normal(4.0, float(k)) for k in range(n)])
    bound = 5.0 / math.sqrt(n)                      # 5 standard errors
    assert abs(x.mean()) < bound
    assert abs(x.var() - 1.0) < 5.0 * math.sqrt(2.0 / n)
    assert abs(stats.skew(x)) < 5.0 * math.sqrt(6.0 / n)
    assert abs(stats.kurtosis(x)) < 5.0 * math.sqrt(24.0 / n)
    assert stats.kstest(x, "norm").pvalue > 1e-3
    assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < bound      # successive samples
    assert abs(np.corrcoef(x, other)[0, 1]) < bound           # neighbouring seeds


def test_a_seed_beyond_the_doubles_is_refused():
    with pytest.raises(ParameterError, match="seed"):
        blocks.WhiteNoise("w", seed=2 ** 53, sample_time=0.1)


@pytest.fixture(scope="module")
def c_normal(tmp_path_factory):
    try:
        compiler = find_c_compiler()
    except ExportError:
        pytest.skip("no C compiler")
    folder = tmp_path_factory.mktemp("normal")
    (folder / "cosim_generated.h").write_text(generated_header())
    (folder / "n.c").write_text(
        '#include "cosim_generated.h"\n__attribute__((visibility("default"))) '
        "double call(double s, double k) { return cosim_normal(s, k); }\n")
    result = subprocess.run(compiler + list(CFLAGS) + ["-Wall", "-Werror", f"-I{folder}",
                                                        str(folder / "n.c"), "-o",
                                                        str(folder / "n.so"), "-lm"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    call = ctypes.CDLL(str(folder / "n.so")).call
    call.restype, call.argtypes = ctypes.c_double, [ctypes.c_double, ctypes.c_double]
    return call


@pytest.mark.needs_cc
def test_c_draws_the_same_numbers_bit_for_bit(c_normal):
    rng = np.random.default_rng(5)
    seeds = [0.0, 1.0, -3.0, 12345.0, float(2 ** 52)]
    ks = [0.0, 1.0, 2.0, float(2 ** 53 - 1)] + [float(k) for k in rng.integers(0, 2 ** 40, 500)]
    for seed in seeds:
        for k in ks:
            assert c_normal(seed, k) == FLOAT_MATH.normal(seed, k), (seed, k)


NOISE = """
simulation: {t_end: 2.0, step: 0.01, error_estimate: none}
blocks:
  w: {type: white_noise, variance: [4.0, 0.25], mean: [1.0, -2.0], seed: 11,
      sample_time: 0.03, sample_offset: 0.005}
  i: {type: integrator, x0: [0.0, 0.0]}
connections: [[w.y, i.u]]
"""


def run(engine: str, key: str = "simulation.engine"):
    return cosim.run(cosim.diagram_from_text(NOISE, overrides={key: engine}))


def test_the_engines_draw_the_same_numbers():
    """interpreted, generated and the monolithic solver (the compiled engine refuses
    hybrid diagrams; the C path is the FMU test below)."""
    interpreted, generated = run("interpreted"), run("generated")
    monolithic = run("monolithic", "simulation.solver")
    assert generated.summary["engine"] == "generated"
    np.testing.assert_array_equal(interpreted.time, generated.time)
    np.testing.assert_array_equal(interpreted.time, monolithic.time)
    for name in ("w.y[0]", "w.y[1]", "i.y[0]", "i.y[1]"):
        np.testing.assert_array_equal(interpreted[name], generated[name], err_msg=name)
    for name in ("w.y[0]", "w.y[1]"):
        np.testing.assert_array_equal(interpreted[name], monolithic[name], err_msg=name)
    # sample k is held from 0.005 + 0.03 k on (sample 0 from t = 0)
    t, y = generated.time, generated["w.y[1]"]
    for k in (0, 1, 2, 40):
        rows = np.nonzero((t >= 0.005 + 0.03 * k + 1e-9) & (t < 0.005 + 0.03 * (k + 1) - 1e-9))[0]
        expected = -2.0 + 0.5 * FLOAT_MATH.normal(12.0, float(k))
        assert rows.size and np.all(y[rows] == expected), k


@pytest.mark.needs_cc
@pytest.mark.slow
@pytest.mark.parametrize("version", ["2", "3"])
def test_an_exported_fmu_draws_the_same_numbers(tmp_path, version):
    from fmpy import simulate_fmu

    from cosim.fmi.exporter.package import export_fmu
    from tests.unit.fmi.test_fmu_export_hybrid import grid_values
    diagram = cosim.diagram_from_text(NOISE)
    master = cosim.run(diagram)
    path = export_fmu(diagram, list(diagram.blocks), tmp_path / f"noise{version}.fmu",
                      version, "cs").path
    result = simulate_fmu(str(path), stop_time=2.0, fmi_type="CoSimulation",
                          output_interval=0.01)
    for name in ("w.y[0]", "w.y[1]"):
        t_fmu, y_fmu = grid_values(result["time"], result[name], 0.01)
        t_master, y_master = grid_values(master.time, master[name], 0.01)
        assert len(t_fmu) == len(t_master) == 201
        np.testing.assert_array_equal(y_fmu, y_master, err_msg=name)
