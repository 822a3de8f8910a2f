"""Block types of one's own: a diagram's ``library:`` (files and modules), the
``cosim.blocks`` entry points, clashes, and ``cosim blocks`` saying where each type is from."""
from __future__ import annotations

import sys
import textwrap

import numpy as np
import pytest

import cosim
from cosim.loading import user_library

DOUBLER = '''
from cosim.core.block import Block, Param


class Scaler(Block):
    type_name = "{name}"
    doc = "y = factor u"
    params = (Param("factor", "float", default=2.0, doc="the factor"),)

    def configure(self):
        self.add_input("u", 1)
        self.add_output("y", 1, depends_on=["u"])

    def outputs(self, m, t, x, u):
        return [[self.p.factor * u[0][0]]]
'''

DIAGRAM = """
library: [{library}]
simulation: {{t_end: 0.01, step: 0.001}}
blocks:
  c: {{type: constant, value: [1.5]}}
  s: {{type: {name}, factor: 3.0}}
connections: [[c.y, s.u]]
"""


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return path


def test_a_python_file_next_to_the_yaml_joins_the_library(tmp_path, cli):
    write(tmp_path, "lib/my_blocks.py", DOUBLER.format(name="scaler"))
    yaml = write(tmp_path, "d.yaml", DIAGRAM.format(library="lib/my_blocks.py", name="scaler"))
    results = cosim.run(cosim.load(yaml))
    assert np.all(results["s.y[0]"] == 4.5)
    assert cli("validate", yaml)[0] == 0
    code, out, _ = cli("blocks", yaml)
    assert code == 0 and f"scaler (library {tmp_path / 'lib/my_blocks.py'}): y = factor u" in out
    assert "gain (blocks.math_blocks)" in out and "subsystem (cosim)" in out


def test_an_importable_module_joins_the_library(tmp_path, monkeypatch):
    write(tmp_path, "pkg_of_mine/__init__.py", "")
    write(tmp_path, "pkg_of_mine/blocks.py", DOUBLER.format(name="module_scaler"))
    monkeypatch.syspath_prepend(str(tmp_path))
    yaml = write(tmp_path, "d.yaml", DIAGRAM.format(library="pkg_of_mine.blocks",
                                                    name="module_scaler"))
    assert np.all(cosim.run(cosim.load(yaml))["s.y[0]"] == 4.5)


def test_a_type_of_a_library_is_known_only_to_its_diagram(tmp_path, cli):
    write(tmp_path, "my_blocks.py", DOUBLER.format(name="only_here"))
    write(tmp_path, "d.yaml", DIAGRAM.format(library="my_blocks.py", name="only_here"))
    other = write(tmp_path, "other.yaml", DIAGRAM.format(library="", name="only_here"))
    code, _, err = cli("validate", other)
    assert code == 2 and "only_here" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("library, source, message", [
    ("nope.py", None, "d.yaml:1: library 'nope.py': no such file"),
    ("clash.py", DOUBLER.format(name="gain"),
     r"d.yaml:1: block type 'gain' of library .*clash.py \(class Scaler, .*clash.py line 4\) "
     r"clashes with the type of that name from blocks.math_blocks \(class Gain\)"),
    ("reserved.py", DOUBLER.format(name="subsystem"), "takes the name of cosim's own type"),
    ("broken.py", "import no_such_module_here\n",
     r"library 'broken.py' cannot be imported: ModuleNotFoundError: .*\(broken.py line 1\)"),
    ("empty.py", "x = 1\n", "defines no Block subclass"),
    ("no.such.module", None, "library 'no.such.module' cannot be imported"),
])
def test_bad_libraries_are_one_line_errors_with_file_and_line(tmp_path, cli, library, source,
                                                              message):
    if source is not None:
        write(tmp_path, library, source)
    yaml = write(tmp_path, "d.yaml", DIAGRAM.format(library=library, name="scaler"))
    for command in ("validate", "run"):
        code, out, err = cli(command, yaml)
        assert code == 2, (command, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
        import re
        assert re.search(message, err), err


def test_two_libraries_of_one_diagram_clash_too(tmp_path, cli):
    write(tmp_path, "a.py", DOUBLER.format(name="twin"))
    write(tmp_path, "b.py", DOUBLER.format(name="twin"))
    yaml = write(tmp_path, "d.yaml", DIAGRAM.format(library="a.py, b.py", name="twin"))
    code, _, err = cli("run", yaml)
    assert code == 2 and "d.yaml:1: block type 'twin' of library" in err and "b.py" in err


class FakeEntryPoint:
    def __init__(self, name, value, loaded):
        self.name, self.value, self._loaded, self.dist = name, value, loaded, None

    def load(self):
        if isinstance(self._loaded, Exception):
            raise self._loaded
        return self._loaded


def test_entry_points_offer_blocks_to_every_diagram(tmp_path, monkeypatch, cli):
    module = user_library._import_file(write(tmp_path, "ep_blocks.py",
                                             DOUBLER.format(name="from_entry_point")))
    import importlib.metadata
    points = [FakeEntryPoint("mine", "ep_blocks", module)]
    monkeypatch.setattr(importlib.metadata, "entry_points",
                        lambda group: points if group == "cosim.blocks" else [])
    yaml = write(tmp_path, "d.yaml", DIAGRAM.format(library="", name="from_entry_point"))
    assert np.all(cosim.run(cosim.load(yaml))["s.y[0]"] == 4.5)
    code, out, _ = cli("blocks")
    assert "from_entry_point (entry point mine = ep_blocks)" in out
    points[:] = [FakeEntryPoint("bad", "x:y", RuntimeError("boom"))]
    code, _, err = cli("run", yaml)
    assert code == 2 and "entry point bad = x:y (group cosim.blocks) cannot be loaded" in err
    points[:] = [FakeEntryPoint("clash", "x:Gain", sys.modules["blocks"].LIBRARY["sum"])]
    points.append(FakeEntryPoint("clash2", "m", module))
    assert cosim.run(cosim.load(yaml)).summary["status"] == "ok"   # the same class: no clash
