"""Int64 and UInt64 values beyond 2**53 through a diagram's signals, exactly, between two
FMI 3 FMUs (tests/fmus/int64_source_cs.c sends 2**63 - 1, -2**63, 2**53 + 1 on an Int64
output and 2**64 - 1, 2**53 + 1, 2**63 + 1 on a UInt64 one, in turn; int64_sink_cs.c
compares what it receives with the same tables and counts the values that differ). Through
doubles, 2**53 + 1 and 2**63 + 1 would arrive rounded (8 of the 20 values received)."""
from __future__ import annotations

import gzip

import numpy as np
import pytest

import cosim
from cosim.cli.main import main
from tests.fmu_helpers import build_fmu, compiler

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler to build test FMUs")]

PAIR = """\
simulation: {{t_end: 1.0, step: 0.1, engine: {engine}, coupling: {coupling},
             error_estimate: none}}
blocks:
  src: {{type: fmu, path: int64_source_cs.fmu}}
  sink: {{type: fmu, path: int64_sink_cs.fmu}}
{extra}connections:
  - [src.y, sink.u]
  - [src.yu, sink.uu]
{more}"""


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    import fmpy
    folder = tmp_path_factory.mktemp("int64")
    for model in ("int64_source_cs", "int64_sink_cs"):
        build_fmu(model, folder, platform=fmpy.platform_tuple)
    return folder


def write(folder, name: str, **fields) -> str:
    values = dict(engine="interpreted", coupling="continuous", extra="", more="") | fields
    path = folder / name
    path.write_text(PAIR.format(**values))
    return str(path)


@pytest.mark.parametrize("engine", ["interpreted", "generated"])
@pytest.mark.parametrize("coupling", ["continuous", "jacobi"])
def test_int64_extremes_pass_exactly_between_integer_ports(fmus, engine, coupling):
    run = cosim.run(write(fmus, f"pair_{engine}_{coupling}.yaml", engine=engine,
                          coupling=coupling))
    assert run.summary["status"] == "ok"
    assert run["sink.checked"][-1, 0] == 20.0          # 10 steps, 2 values each
    assert run["sink.mismatches"][-1, 0] == 0.0
    # the results are doubles: the values there are the nearest ones
    assert run["src.y"][0, 0] == float(2**63 - 1) and run["src.y"][1, 0] == -2.0**63


def test_the_values_seen_by_the_master_are_the_integers(fmus):
    """The source block's outputs as the master holds them: Python ints beyond 2**53."""
    from cosim.core.mathops import FLOAT_MATH

    diagram = cosim.load(write(fmus, "seen.yaml"))
    diagram.check()
    block = diagram.blocks["src"]
    block.start(0.0, 0.1)
    try:
        values = [v for port in block.outputs(FLOAT_MATH, 0.0, [], []) for v in port]
    finally:
        block.stop()
    assert values == [2**63 - 1, 2**64 - 1] and all(type(v) is int for v in values)


def test_an_int64_output_into_a_double_port_is_rounded_and_said(fmus, capsys):
    """src.y into a gain (a double port): the nearest double, as before, and the check
    says so before the run (a warning naming the connection)."""
    path = write(fmus, "to_double.yaml", extra="  g: {type: gain, k: 1.0}\n",
                 more="  - [src.y, g.u]\n")
    status = main(["run", path, "--out", str(fmus / "out_double"), "--force"])
    err = capsys.readouterr().err
    assert status == 0, err
    assert "src.y" in err and "g.u" in err and "2**53" in err, err
    rows = gzip.open(fmus / "out_double" / "results.csv.gz", "rt").read().splitlines()
    header = rows[0].split(",")
    g = [float(r.split(",")[header.index("g.y[0]")]) for r in rows[1:3]]
    assert np.allclose(g, [2.0**63, -2.0**63], rtol=1e-5)
