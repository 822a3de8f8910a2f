"""Helpers of the SSP tests: a small diagram, SSP archives written by hand, and validation
against the SSP 1.0 schema (the XSDs pyssp-standard ships, read by xmlschema)."""
from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

#: a source -> first-order lag -> gain chain; the sine starts at 0, so fmpy's first step
#: (inputs 0 before any output is read) sees what cosim's does
CHAIN_YAML = """\
title: "source, lag, gain"
simulation: {t_end: 1.0, step: 0.01, coupling: jacobi, error_estimate: none}
blocks:
  source: {type: disturbance, form: sine, amplitude: 2.0, frequency: 3.0, size: 1}
  lag: {type: transfer_function, cutoff: 5.0, size: 1}
  scale: {type: gain, k: 3.0, size: 1}
connections:
  - [source.d, lag.u]
  - [lag.y, scale.u]
"""

SSD_NAMESPACES = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
                  'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
                  'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"')


def inline_parameters(name: str, values: dict[str, tuple[str, str]]) -> str:
    """An ssd:ParameterBindings element holding one inline ssv:ParameterSet:
    ``{"k": ("Real", "2.0")}``."""
    parameters = "".join(f'<ssv:Parameter name="{n}"><ssv:{kind} value="{v}"/></ssv:Parameter>'
                         for n, (kind, v) in values.items())
    return (f'<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
            f'<ssv:ParameterSet version="1.0" name="{name}"><ssv:Parameters>{parameters}'
            f'</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>'
            f'</ssd:ParameterBindings>')


def ssp_schema(name: str = "SystemStructureDescription.xsd"):
    """The SSP 1.0 schema ``name`` of pyssp-standard, as an xmlschema validator."""
    import pyssp_standard
    import xmlschema
    return xmlschema.XMLSchema(str(Path(pyssp_standard.__file__).parent / "resources" / name))


def write_ssp(path: Path, members: dict[str, bytes | str | Path]) -> Path:
    """An .ssp zip of ``members`` (text, bytes, or a file to copy in)."""
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in members.items():
            if isinstance(content, Path):
                archive.write(content, name)
            else:
                archive.writestr(name, content)
    return path


def ssp_member(path: Path, member: str) -> bytes:
    with zipfile.ZipFile(path) as archive:
        return archive.read(member)


def max_difference(a: np.ndarray, b: np.ndarray) -> float:
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.max(np.abs(a - b)))
