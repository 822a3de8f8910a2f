"""An FMU's shared library is native code: loaded only when a run needs it (or `cosim
validate --load`), never by validate, draw, analyze or cosim.load; validate and run say
that it runs with the user's rights."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

import cosim
from tests.fmu_helpers import FMI_HEADERS, SOURCES, compiler, model_xml, zip_fmu
from tests.hostile import refused

pytestmark = [pytest.mark.needs_cc, pytest.mark.slow]

DIAGRAM = """\
simulation: {t_end: 0.05, step: 0.01, error_estimate: none}
blocks:
  source: {type: constant, value: [1.0]}
  f: {type: fmu, path: marker.fmu, inputs: {u: [u]}, outputs: {y: [y]}}
connections:
  - [source.y, f.u]
"""


@pytest.fixture(scope="module")
def marked(tmp_path_factory) -> tuple[Path, Path]:
    """filter_cs.fmu whose library, when loaded, writes a marker file (a constructor)."""
    folder = tmp_path_factory.mktemp("native")
    marker = folder / "loaded.txt"
    source = folder / "marker.c"
    source.write_text(f'#include "{SOURCES / "filter_cs.c"}"\n#include <stdio.h>\n'
                      f'__attribute__((constructor)) static void mark(void) {{\n'
                      f'    FILE *f = fopen("{marker}", "a"); if (f) {{ fputs("x", f); '
                      f'fclose(f); }}\n}}\n')
    library = folder / "filter_cs.so"
    subprocess.run([compiler(), "-shared", "-fPIC", "-O1", f"-I{FMI_HEADERS}", f"-I{SOURCES}",
                    str(source), "-o", str(library), "-lm"], check=True)
    zip_fmu(folder / "marker.fmu", model_xml("filter_cs"),
            {"binaries/linux64/filter_cs.so": library})
    (folder / "d.yaml").write_text(DIAGRAM)
    return folder / "d.yaml", marker


def test_validate_draw_and_load_do_not_load_the_library(marked, cli, tmp_path):
    diagram, marker = marked
    marker.unlink(missing_ok=True)
    code, out, err = cli("validate", diagram)
    assert code == 0, err
    assert "loads and runs native code, the shared libraries of marker.fmu (block 'f'" in out
    assert "with your rights" in out and "--load checks" in out
    assert cli("draw", diagram, "-o", tmp_path / "d.svg")[0] == 0
    cosim.load(diagram)
    assert not marker.exists()


def test_validate_load_and_run_load_it(marked, cli, tmp_path):
    diagram, marker = marked
    marker.unlink(missing_ok=True)
    code, out, err = cli("validate", diagram, "--load")
    assert code == 0 and "shared libraries load (1 checked)" in out, err
    assert marker.exists()
    marker.unlink()
    code, out, err = cli("run", diagram, "--out", tmp_path / "run")
    assert code == 0, err
    assert marker.exists()
    assert "note: running this diagram loads and runs native code" in out   # not cosim's


def test_a_broken_library_is_found_by_validate_load_with_the_blocks_line(marked, cli):
    diagram, _ = marked
    broken = diagram.parent / "broken.fmu"
    library = diagram.parent / "not-a-library.so"
    library.write_bytes(b"not a shared library")
    zip_fmu(broken, model_xml("filter_cs"), {"binaries/linux64/filter_cs.so": library})
    text = diagram.parent / "broken.yaml"
    text.write_text(DIAGRAM.replace("marker.fmu", "broken.fmu"))
    assert cli("validate", text, "--no-load")[0] == 0
    refused(cli("validate", text, "--load"), r"broken\.yaml:4: .*cannot load its binary")
