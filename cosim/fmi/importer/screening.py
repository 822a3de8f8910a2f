"""An FMU screened before fmpy reads it: its archive members (names, kinds, sizes:
``cosim.core.archives``), the size of its modelDescription.xml and the number of variables
it declares (``cosim.core.limits``), counted by scanning the XML, so a hostile FMU is
refused in milliseconds instead of being built into a million Python objects."""
from __future__ import annotations

import re
import zipfile
from pathlib import Path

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


#: the elements of one variable in FMI 3 (FMI 2's are all ScalarVariable)
FMI3_VARIABLE = re.compile(rb"<(?:Float32|Float64|U?Int(?:8|16|32|64)|Boolean|String|Binary|"
                           rb"Enumeration|Clock)[\s/>]")


def count_variables(xml: bytes) -> int:
    """The variables in <ModelVariables>, counted by scanning its bytes (20 MB in tens of
    milliseconds; building the tree of a million variables takes a minute): FMI 2's
    ScalarVariable elements, or else FMI 3's typed ones. A count is only a bound checked
    before fmpy parses the XML; a malformed file is then reported by that parse."""
    start = xml.find(b"<ModelVariables")
    end = xml.find(b"</ModelVariables>", start)
    section = xml[start:end if end >= 0 else len(xml)] if start >= 0 else b""
    fmi2 = section.count(b"<ScalarVariable")
    return fmi2 if fmi2 else sum(1 for _ in FMI3_VARIABLE.finditer(section))
