"""An FMU with no outputs (and nothing recorded) runs on the generated engine too.

OMSimulator's str_hello_world (OpenModelica, String parameters only) as ME made the
generated loop's source invalid (`= outputs_0(...)`, a SyntaxError with a traceback from
`cosim run`). Here the Robertson test FMU (ME, three states, no outputs) without `record`,
and a CS FMU whose output is not mapped to any port.
"""
from __future__ import annotations

import pytest

import cosim
from tests.fmu_helpers import build_fmu, compiler

pytestmark = [pytest.mark.needs_cc,
              pytest.mark.skipif(compiler() is None, reason="no C compiler")]


@pytest.mark.parametrize("engine", ["generated", "interpreted"])
def test_an_me_fmu_with_no_outputs_runs_on_every_engine(tmp_path, engine):
    build_fmu("robertson_me", tmp_path)
    path = tmp_path / "no_outputs.yaml"
    path.write_text(f"""\
simulation: {{t_end: 0.01, step: 0.001, error_estimate: none, engine: {engine}}}
blocks:
  f: {{type: fmu, path: robertson_me.fmu}}
""")
    run = cosim.run(cosim.load(path))
    assert run.summary["status"] == "ok", run.summary.get("message")
    assert run.summary["engine"] == engine
    assert len(run.time) == 11


def test_a_cs_fmu_with_no_output_port_runs_on_the_generated_engine(tmp_path):
    build_fmu("quirks_cs", tmp_path)
    path = tmp_path / "no_port.yaml"
    path.write_text("""\
simulation: {t_end: 0.5, step: 0.1, error_estimate: none, engine: generated}
blocks:
  src: {type: constant, value: [1.0]}
  q: {type: fmu, path: quirks_cs.fmu, outputs: {}}
connections:
  - [src.y, q.u]
""")
    run = cosim.run(cosim.load(path))
    assert run.summary["status"] == "ok", run.summary.get("message")
    assert run.summary["engine"] == "generated"
