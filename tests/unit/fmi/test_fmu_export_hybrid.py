"""A group with hybrid blocks is refused by the FMU exporter (its events and updates are
not exported yet), before anything is written: not an FMU silently without its events."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

from cosim.core.diagram import Diagram
from cosim.core.errors import ExportError
from cosim.fmi.exporter.package import export_fmu

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from hybrid_blocks import DiscretePI, FirstOrder  # noqa: E402
from hybrid_traceable_blocks import CountingBall  # noqa: E402


@pytest.mark.parametrize("names", [["pi"], ["ball"], ["pi", "plant"]])
def test_hybrid_blocks_are_refused_before_export(tmp_path, names):
    d = Diagram()
    d.add(FirstOrder("plant"), DiscretePI("pi"), CountingBall("ball"))
    d.connect("pi.u", "plant.u")
    d.connect("plant.y", "pi.y")
    out = tmp_path / "group.fmu"
    with pytest.raises(ExportError, match="hybrid blocks"):
        export_fmu(d, names, out)
    assert not out.exists()
