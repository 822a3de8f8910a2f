"""An FMU screened before fmpy reads it: its archive members (names, kinds, sizes:
``cosim.core.archives``), the size of its modelDescription.xml and the number of variables
it declares (``cosim.core.limits``), counted by streaming the XML, so a hostile FMU is
refused in milliseconds instead of being built into a million Python objects."""
from __future__ import annotations

import io
import zipfile
from pathlib import Path

from lxml import etree

from cosim.core.archives import check_members, read_member
from cosim.core.errors import FmuError
from cosim.core.limits import how_to_raise, limit


def screened_model_description(path: Path, archive: zipfile.ZipFile) -> bytes:
    """The bytes of the FMU's modelDescription.xml, once the archive's members and the
    description's size and variable count are within their limits (FmuError otherwise)."""
    def refusal(problem: str) -> FmuError:
        return FmuError(f"FMU {path}: {problem}")

    check_members(archive, refusal)
    xml = read_member(archive, "modelDescription.xml", refusal)
    count = count_variables(xml)
    if count > limit("fmu_variables"):
        raise refusal(f"modelDescription.xml declares more than {limit('fmu_variables')} "
                      f"variables {how_to_raise('fmu_variables')}")
    return xml


def count_variables(xml: bytes) -> int:
    """The children of <ModelVariables> (streamed; stops one past the limit; 0 if the XML
    is malformed, which the full parse then reports with its line)."""
    most = limit("fmu_variables")
    count, depth, inside = 0, 0, False
    try:
        for event, element in etree.iterparse(io.BytesIO(xml), events=("start", "end"),
                                              resolve_entities=False, no_network=True,
                                              huge_tree=False):
            if event == "start":
                depth += 1
                if depth == 2:
                    inside = element.tag == "ModelVariables"
                elif depth == 3 and inside:
                    count += 1
                    if count > most:
                        return count
            else:
                depth -= 1
                if depth >= 2:
                    element.clear()
    except etree.XMLSyntaxError:
        return count
    return count
