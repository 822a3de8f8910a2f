"""SSP 1.0 parameter mappings (``ssd:ParameterMapping``, ``ssm:ParameterMapping``): the
names of a parameter source (an ``ssv:ParameterSet``) mapped onto the names of the
component's or system's parameters, each value transformed on the way if its entry says so.

A mapping is inline (an ``ssm:ParameterMapping`` inside the ``ssd:ParameterMapping``) or an
``.ssm`` member of the archive (its ``source``). Each ``ssm:MappingEntry source= target=``
gives the value of the source parameter ``source`` to the parameter ``target`` (one source
may feed several targets), after its transformation: ``ssc:LinearTransformation`` (target =
factor * source + offset, Real and Integer values), ``ssc:BooleanMappingTransformation`` or
``ssc:IntegerMappingTransformation`` (a table of ``ssc:MapEntry source= target=``; a value
the table lacks is refused). ``EnumerationMappingTransformation`` is refused: Enumeration
parameter values are not read. Source parameters no entry names keep their own name (as
without a mapping; the binding's ``prefix`` is prepended to them, not to targets). An entry
with an empty ``source`` (OMSimulator's exported templates) maps nothing and is skipped; an
entry whose source is not in the parameter set is ignored with a warning, as unmatched names
are. A mapped value remembers its entry, so that a target naming no parameter is an error
at the entry (cosim.ssp.flatten, cosim.ssp.description), not a warning.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from typing import Any, Callable

from lxml import etree

from cosim.core.errors import SspError
from cosim.ssp.archive import NS, SspArchive, describe, local_name

LOG = logging.getLogger("cosim.ssp")
MAPPING_TYPE = "application/x-ssp-parameter-mapping"
TABLES = {"BooleanMappingTransformation": bool, "IntegerMappingTransformation": int}


@dataclass(frozen=True)
class MappingEntry:
    """One ssm:MappingEntry: ``target`` gets ``transform(value of source)``."""

    source: str
    target: str
    suppress_unit_conversion: bool
    transform: Callable[[Any], Any] | None
    member: str
    line: int | None
    element: str                 # as messages name it: <MappingEntry source=".." target="..">


def _q(prefix: str, name: str) -> str:
    return f"{{{NS[prefix]}}}{name}"


class MappingReader:
    """Reads the ssd:ParameterMapping of one ssd:ParameterBinding."""

    def __init__(self, archive: SspArchive, member: str,
                 check_scheme: Callable[[str, etree._Element, str], None]):
        self.archive = archive
        self.member = member
        self.check_scheme = check_scheme       # SsdReader's: only members of the archive

    def read(self, binding: etree._Element) -> list[MappingEntry] | None:
        """The entries of the binding's mapping; None when it has no mapping."""
        holder = binding.find(_q("ssd", "ParameterMapping"))
        if holder is None:
            return None
        kind = holder.get("type", MAPPING_TYPE)
        if kind != MAPPING_TYPE:
            raise self.archive.error(f"parameter mapping type '{kind}': only {MAPPING_TYPE} "
                                     f"is read", self.member, holder, "type")
        inline = holder.find(_q("ssm", "ParameterMapping"))
        source = holder.get("source")
        if source and inline is not None:
            raise self.archive.error("a parameter mapping is either inline or a source, not "
                                     "both", self.member, holder, "source")
        if source:
            self.check_scheme(source, holder, "a parameter mapping's source")
            member = self.archive.resolve(self.member, source)
            if not self.archive.has(member):
                raise self.archive.error(f"the parameter mapping {source} is not in the "
                                         f"archive", self.member, holder, "source")
            return self.entries(member, self.archive.read_xml(member))
        if inline is None:
            raise self.archive.error("an ssd:ParameterMapping needs a source (an .ssm file) "
                                     "or an inline ssm:ParameterMapping", self.member, holder)
        return self.entries(self.member, inline)

    def entries(self, member: str, root: etree._Element) -> list[MappingEntry]:
        if root.tag != _q("ssm", "ParameterMapping"):
            raise self.archive.error(f"a parameter mapping must be ssm:ParameterMapping "
                                     f"(namespace {NS['ssm']})", member, root)
        version = root.get("version", "")
        if version.startswith("2."):
            LOG.warning("%s: %s: SSM version '%s' in SSP 1.0's namespace (as OMSimulator "
                        "writes it): read as SSP 1.0", self.archive.name, member, version)
        elif not version.startswith("1."):
            raise self.archive.error(f"SSM version '{version}': only SSP 1.x is read", member,
                                     root, "version")
        found, empty = [], 0
        for entry in root.findall(_q("ssm", "MappingEntry")):
            for attribute in ("source", "target"):
                if entry.get(attribute) is None:
                    raise self.archive.error(f"ssm:MappingEntry needs a {attribute} "
                                             f"attribute", member, entry, "source", "target")
            if not entry.get("source"):
                empty += 1
                continue
            if not entry.get("target"):
                raise self.archive.error("ssm:MappingEntry has an empty target", member,
                                         entry, "source", "target")
            found.append(MappingEntry(
                entry.get("source"), entry.get("target"),
                entry.get("suppressUnitConversion") in ("true", "1"),
                self.transformation(member, entry), member, entry.sourceline,
                describe(entry, "source", "target")))
        if empty:
            LOG.warning("%s: %s: %d mapping entries with an empty source map nothing; "
                        "ignored", self.archive.name, member, empty)
        return found

    def transformation(self, member: str, entry: etree._Element):
        for child in entry:
            if not isinstance(child.tag, str) or etree.QName(child).namespace != NS["ssc"]:
                continue
            name = local_name(child)
            if name == "LinearTransformation":
                return self.linear(member, child, entry)
            if name in TABLES:
                return self.table(member, child, entry, TABLES[name])
            if name == "EnumerationMappingTransformation":
                raise self.archive.error("ssc:EnumerationMappingTransformation is not "
                                         "supported (Enumeration parameter values are not "
                                         "read)", member, entry, "source", "target")
        return None

    def linear(self, member: str, child: etree._Element, entry: etree._Element):
        factor, offset = (self.number(member, child, a, d)
                          for a, d in (("factor", 1.0), ("offset", 0.0)))
        where = describe(entry, "source", "target")

        def transform(value: Any) -> float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise SspError(self.archive.name, f"ssc:LinearTransformation applies to Real "
                               f"and Integer values, not {value!r}", member=member,
                               line=entry.sourceline, element=where)
            return factor * float(value) + offset
        return transform

    def table(self, member: str, child: etree._Element, entry: etree._Element, kind: type):
        table = {}
        for item in child.findall(_q("ssc", "MapEntry")):
            table[self.parse(member, item, "source", kind)] = \
                self.parse(member, item, "target", kind)
        where = describe(entry, "source", "target")
        name = local_name(child)

        def transform(value: Any) -> Any:
            if isinstance(value, bool) != (kind is bool) or not isinstance(value, kind):
                raise SspError(self.archive.name, f"ssc:{name} applies to "
                               f"{kind.__name__} values, not {value!r}", member=member,
                               line=entry.sourceline, element=where)
            if value not in table:
                raise SspError(self.archive.name, f"ssc:{name} has no ssc:MapEntry for the "
                               f"value {value!r}", member=member, line=entry.sourceline,
                               element=where)
            return table[value]
        return transform

    def parse(self, member: str, item: etree._Element, attribute: str, kind: type):
        text = item.get(attribute)
        try:
            if kind is bool:
                if text not in ("true", "false", "1", "0"):
                    raise ValueError(text)
                return text in ("true", "1")
            return int(text)
        except (TypeError, ValueError):
            raise self.archive.error(f"{attribute}='{text}' is not a valid {kind.__name__}",
                                     member, item, "source", "target") from None

    def number(self, member: str, element: etree._Element, attribute: str,
               default: float) -> float:
        text = element.get(attribute)
        if text is None:
            return default
        try:
            return float(text)
        except ValueError:
            raise self.archive.error(f"{attribute}='{text}' is not a number", member,
                                     element) from None


def apply_mapping(entries: list[MappingEntry] | None, values: list, prefix: str,
                  archive: SspArchive) -> list:
    """The ParameterValues of a parameter set (names as the set writes them) as the bound
    element sees them: mapped names replaced by their targets (values transformed), the
    others prefixed with ``prefix``."""
    if entries is None:
        return [replace(v, name=prefix + v.name) for v in values]
    by_name = {v.name: v for v in values}
    mapped = {e.source for e in entries}
    result = [replace(v, name=prefix + v.name) for v in values if v.name not in mapped]
    for entry in entries:
        value = by_name.get(entry.source)
        if value is None:
            LOG.warning("%s", SspError(archive.name, f"mapping source '{entry.source}' is "
                                       f"not in the parameter set; ignored",
                                       member=entry.member, line=entry.line,
                                       element=entry.element))
            continue
        new = value.value if entry.transform is None else entry.transform(value.value)
        result.append(replace(value, name=entry.target, value=new,
                              unit=None if entry.suppress_unit_conversion else value.unit,
                              member=entry.member, line=entry.line, entry=entry.element))
    return result
