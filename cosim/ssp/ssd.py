"""Reading a SystemStructure.ssd (and the .ssv parameter sets it binds) into a model:
``read_ssd(archive)`` -> ``Ssd`` with its ``System`` tree, units and default experiment.

What cosim cannot honour is refused here, at the element, rather than ignored: signal
dictionaries, mapping transformations on connections (boolean, integer, enumeration), components that are not FMUs, inout connectors, String and Binary
connectors. Real, Integer, Boolean and Enumeration connectors are ports (the FMU block
converts at its boundary).
"""
from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field
from typing import Any

from lxml import etree

from cosim.ssp.archive import NS, SSD_MEMBER, SspArchive, local_name
from cosim.ssp.mapping import MappingReader, apply_mapping

LOG = logging.getLogger("cosim.ssp")
FMU_TYPE = "application/x-fmu-sharedlibrary"
#: the annotation cosim writes in DefaultExperiment: the run settings the SSD has no place for
COSIM_ANNOTATION = "org.cosim.simulation"
COSIM_NS = "urn:cosim:ssp:simulation"
#: libcosim's (Open Simulation Platform's) annotation of the DefaultExperiment: its
#: osp:FixedStepAlgorithm baseStepSize is the step when the SSP gives no other
OSP_ANNOTATION = "com.opensimulationplatform"
#: a URI scheme at the start of a source: only file: (and none) names an archive member
SCHEME = re.compile(r"([A-Za-z][A-Za-z0-9+.-]*):")
UNSUPPORTED_TRANSFORMATIONS = ("BooleanMappingTransformation", "IntegerMappingTransformation",
                               "EnumerationMappingTransformation")
CONNECTOR_KINDS = ("input", "output", "parameter", "calculatedParameter", "inout")
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class Unit:
    """An ssc:Unit: SI exponents, and value_SI = factor * value + offset."""

    name: str
    exponents: tuple[int, ...]
    factor: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class Linear:
    """target = factor * source + offset."""

    factor: float = 1.0
    offset: float = 0.0

    def then(self, later: "Linear") -> "Linear":
        """This map followed by ``later``."""
        return Linear(later.factor * self.factor, later.factor * self.offset + later.offset)

    @property
    def is_identity(self) -> bool:
        return self.factor == 1.0 and self.offset == 0.0


@dataclass
class Connector:
    """An ssd:Connector: name, kind (input, output, parameter, ...), its ssc:Real unit."""

    name: str
    kind: str
    unit: str | None
    line: int | None


@dataclass
class ParameterValue:
    """One ssv:Parameter, its name relative to the element it is bound to."""

    name: str
    value: Any
    unit: str | None
    member: str
    line: int | None
    #: the ssm:MappingEntry that gave it its name, as messages name it (None: not mapped);
    #: a mapped name matching nothing is an error there, not a warning
    entry: str | None = None


@dataclass
class Connection:
    """An ssd:Connection, with its linear transformation if it has one."""

    start_element: str | None        # None: the system's own connector
    start_connector: str
    end_element: str | None
    end_connector: str
    transformation: Linear | None
    suppress_unit_conversion: bool
    line: int | None

    def __str__(self) -> str:
        start = f"{self.start_element}.{self.start_connector}" if self.start_element \
            else self.start_connector
        end = f"{self.end_element}.{self.end_connector}" if self.end_element \
            else self.end_connector
        return f"{start} -> {end}"

    def element(self) -> str:
        """The element as messages name it: ``<Connection startElement="a" ...>``."""
        shown = [(k, v) for k, v in (("startElement", self.start_element),
                                     ("startConnector", self.start_connector),
                                     ("endElement", self.end_element),
                                     ("endConnector", self.end_connector)) if v is not None]
        return "<Connection " + " ".join(f'{k}="{v}"' for k, v in shown) + ">"


@dataclass
class Component:
    """An ssd:Component (an FMU): its source member, connectors and bound parameters."""

    name: str
    source: str                      # the member of the archive (resolved)
    implementation: str              # any | ModelExchange | CoSimulation
    connectors: dict[str, Connector]
    parameters: list[ParameterValue]
    line: int | None


@dataclass
class System:
    """An ssd:System: its connectors, elements (components and systems), connections."""

    name: str
    connectors: dict[str, Connector]
    elements: dict[str, "Component | System"]
    connections: list[Connection]
    parameters: list[ParameterValue]
    line: int | None


@dataclass
class Ssd:
    """A whole SSD: the root system, units, default experiment and cosim's settings."""

    name: str
    system: System
    units: dict[str, Unit]
    start_time: float | None
    stop_time: float | None
    settings: dict[str, Any] = field(default_factory=dict)   # cosim's annotation
    member: str = SSD_MEMBER
    osp_step: float | None = None     # libcosim's osp:FixedStepAlgorithm baseStepSize (s)


def q(prefix: str, name: str) -> str:
    """``{namespace}name`` for a prefix of ``NS``."""
    return f"{{{NS[prefix]}}}{name}"


class SsdReader:
    """Reads one SSD of an archive; every error names the member, element and line."""

    def __init__(self, archive: SspArchive, member: str = SSD_MEMBER):
        self.archive = archive
        self.member = member

    def error(self, problem: str, element: etree._Element, *attributes: str):
        return self.archive.error(problem, self.member, element, *attributes)

    def required(self, element: etree._Element, attribute: str, *shown: str) -> str:
        """The value of a required attribute; an SspError at the element if it is missing."""
        value = element.get(attribute)
        if not value:
            article = "an" if attribute[0] in "aeiou" else "a"
            raise self.error(f"{qualified_name(element)} needs {article} {attribute} "
                             f"attribute", element, *shown)
        return value

    # -- the document -----------------------------------------------------------------
    def read(self) -> Ssd:
        root = self.archive.read_xml(self.member, " (every SSP has its system there)")
        if root.tag != q("ssd", "SystemStructureDescription"):
            raise self.error(f"the root element must be ssd:SystemStructureDescription "
                             f"(namespace {NS['ssd']})", root)
        version = root.get("version", "")
        if version.startswith("2."):
            # OMSimulator 3 writes version="2.0" with SSP 1.0's namespaces and elements (its
            # test suite's SSPs): the root's namespace was checked above, so read it as 1.0
            LOG.warning("%s: %s: SSD version '%s' in SSP 1.0's namespaces (as OMSimulator "
                        "writes it): read as SSP 1.0", self.archive.name, self.member, version)
        elif not version.startswith("1."):
            raise self.error(f"SSD version '{version}': only SSP 1.x (and 2.x in SSP 1.0's "
                             f"namespaces) is read", root, "version")
        system = root.find(q("ssd", "System"))
        if system is None:
            raise self.error("has no ssd:System", root, "name")
        units = self.units(root.find(q("ssd", "Units")))
        experiment = root.find(q("ssd", "DefaultExperiment"))
        start, stop, settings = self.experiment(experiment)
        return Ssd(root.get("name", ""), self.system(system), units, start, stop, settings,
                   self.member, self.osp_step(experiment))

    def units(self, element: etree._Element | None) -> dict[str, Unit]:
        units = {}
        for unit in ([] if element is None else element.findall(q("ssc", "Unit"))):
            base = unit.find(q("ssc", "BaseUnit"))
            if base is None:
                raise self.error("a unit needs an ssc:BaseUnit", unit, "name")
            name = self.required(unit, "name")
            units[name] = Unit(
                name, tuple(int(base.get(b, "0")) for b in BASE_UNITS),
                self.number(base, "factor", 1.0), self.number(base, "offset", 0.0))
        return units

    def experiment(self, element: etree._Element | None):
        if element is None:
            return None, None, {}
        settings: dict[str, Any] = {}
        for annotation in element.iter(q("ssc", "Annotation")):
            if annotation.get("type") == COSIM_ANNOTATION:
                simulation = annotation.find(f"{{{COSIM_NS}}}Simulation")
                if simulation is not None:
                    settings = {k: _setting_value(v) for k, v in simulation.attrib.items()}
        return (self.number(element, "startTime", None), self.number(element, "stopTime", None),
                settings)

    def osp_step(self, element: etree._Element | None) -> float | None:
        """libcosim's step: DefaultExperiment/Annotations/Annotation
        type="com.opensimulationplatform"/.../osp:FixedStepAlgorithm baseStepSize."""
        if element is None:
            return None
        for annotation in element.iter(q("ssc", "Annotation")):
            if annotation.get("type") != OSP_ANNOTATION:
                continue
            for algorithm in annotation.iter():
                if isinstance(algorithm.tag, str) and local_name(algorithm) \
                        == "FixedStepAlgorithm" and algorithm.get("baseStepSize"):
                    step = self.number(algorithm, "baseStepSize", None)
                    if not step > 0:
                        raise self.error(f"baseStepSize='{algorithm.get('baseStepSize')}' "
                                         f"must be > 0", algorithm)
                    return step
        return None

    def number(self, element: etree._Element, attribute: str, default):
        text = element.get(attribute)
        if text is None:
            return default
        try:
            return float(text)
        except ValueError:
            raise self.error(f"{attribute}='{text}' is not a number", element) from None

    # -- elements ---------------------------------------------------------------------
    def system(self, element: etree._Element) -> System:
        elements: dict[str, Component | System] = {}
        holder = element.find(q("ssd", "Elements"))
        for child in ([] if holder is None else holder):
            if not isinstance(child.tag, str):
                continue                                  # comments
            kind = local_name(child)
            if kind == "Component":
                made = self.component(child)
            elif kind == "System":
                made = self.system(child)
            else:
                raise self.error(f"{kind} elements are not supported (signal dictionaries "
                                 f"are not read)", child, "name")
            if made.name in elements:
                raise self.error(f"two elements are named '{made.name}'", child, "name")
            elements[made.name] = made
        name = element.get("name") or ""
        return System(name, self.connectors(element), elements, self.connections(element),
                      self.bindings(element), element.sourceline)

    def component(self, element: etree._Element) -> Component:
        kind = element.get("type", FMU_TYPE)
        if kind != FMU_TYPE:
            raise self.error(f"component type '{kind}': only FMUs ({FMU_TYPE}) are run",
                             element, "name")
        name = self.required(element, "name", "source")
        source = element.get("source")
        if not source:
            raise self.error("a component needs a source (its .fmu)", element, "name")
        self.check_scheme(source, element, "a component's source")
        member = self.archive.resolve(self.member, source)
        if not self.archive.has(member):
            raise self.error(f"the FMU {source} is not in the archive (no {member})",
                             element, "name", "source")
        return Component(name, member,
                         element.get("implementation", "any"), self.connectors(element),
                         self.bindings(element), element.sourceline)

    def check_scheme(self, source: str, element: etree._Element, what: str) -> None:
        """Only members of the archive are read: a relative path or a file: URI. Another
        scheme (libcosim's proxyfmu://, http:, ...) is refused, not read as a path."""
        match = SCHEME.match(source)
        if match and match.group(1).lower() != "file":
            raise self.error(f"{what} '{source}' has the URI scheme '{match.group(1)}', "
                             f"which cosim does not read (only files in the archive: a "
                             f"relative path or file:)", element, "name", "source")

    def connectors(self, element: etree._Element) -> dict[str, Connector]:
        result = {}
        for c in element.findall(f"{q('ssd', 'Connectors')}/{q('ssd', 'Connector')}"):
            name = self.required(c, "name", "kind")
            kind = self.required(c, "kind", "name")
            if kind not in CONNECTOR_KINDS:
                raise self.error(f"kind '{kind}' is not an SSP 1.0 connector kind (one of "
                                 f"{', '.join(CONNECTOR_KINDS)})", c, "name", "kind")
            if kind == "inout":
                raise self.error("inout connectors are not supported", c, "name", "kind")
            real = c.find(q("ssc", "Real"))
            for other in ("String", "Binary"):
                if c.find(q("ssc", other)) is not None:
                    raise self.error(f"{other} connectors are not supported (numeric and "
                                     f"Boolean signals flow between cosim blocks)", c, "name")
            result[name] = Connector(name, kind,
                                              real.get("unit") if real is not None else None,
                                              c.sourceline)
        return result

    def connections(self, element: etree._Element) -> list[Connection]:
        result = []
        for c in element.findall(f"{q('ssd', 'Connections')}/{q('ssd', 'Connection')}"):
            shown = ("startElement", "startConnector", "endElement", "endConnector")
            start = self.required(c, "startConnector", *shown)
            end = self.required(c, "endConnector", *shown)
            transformation = None
            for child in c:
                if not isinstance(child.tag, str):
                    continue
                name = local_name(child)
                if name == "LinearTransformation":
                    transformation = Linear(self.number(child, "factor", 1.0),
                                            self.number(child, "offset", 0.0))
                elif name in UNSUPPORTED_TRANSFORMATIONS:
                    raise self.error(f"ssc:{name} is not supported (only "
                                     f"ssc:LinearTransformation and unit conversions)",
                                     c, "startElement", "startConnector", "endElement",
                                     "endConnector")
            result.append(Connection(c.get("startElement"), start,
                                     c.get("endElement"), end, transformation,
                                     c.get("suppressUnitConversion") in ("true", "1"),
                                     c.sourceline))
        return result

    # -- parameters -------------------------------------------------------------------
    def bindings(self, element: etree._Element) -> list[ParameterValue]:
        values: list[ParameterValue] = []
        path = f"{q('ssd', 'ParameterBindings')}/{q('ssd', 'ParameterBinding')}"
        for binding in element.findall(path):
            if binding.get("sourceBase", "SSD") != "SSD":
                raise self.error("sourceBase='component' is not supported", binding,
                                 "source")
            prefix = binding.get("prefix", "")
            source = binding.get("source")
            if source:
                self.check_scheme(source, binding, "a parameter binding's source")
                member = self.archive.resolve(self.member, source)
                if not self.archive.has(member):
                    raise self.error(f"the parameter set {source} is not in the archive",
                                     binding, "source")
                sets = [(member, self.archive.read_xml(member))]
            else:
                inline = binding.find(q("ssd", "ParameterValues"))
                found = [] if inline is None else inline.findall(q("ssv", "ParameterSet"))
                sets = [(self.member, s) for s in found]
            mapping = MappingReader(self.archive, self.member, self.check_scheme).read(binding)
            for member, parameter_set in sets:
                values += apply_mapping(mapping, self.parameter_set(member, parameter_set),
                                        prefix, self.archive)
        return values

    def parameter_set(self, member: str, root: etree._Element) -> list[ParameterValue]:
        if root.tag != q("ssv", "ParameterSet"):
            raise self.archive.error(f"a parameter set must be ssv:ParameterSet (namespace "
                                     f"{NS['ssv']})", member, root)
        values = []
        for p in root.findall(f"{q('ssv', 'Parameters')}/{q('ssv', 'Parameter')}"):
            name = p.get("name") or ""       # the binding's prefix: in apply_mapping
            value, unit = self.parameter_value(member, p)
            values.append(ParameterValue(name, value, unit, member, p.sourceline))
        return values

    def parameter_value(self, member: str, p: etree._Element):
        for child in p:
            if not isinstance(child.tag, str) or etree.QName(child).namespace != NS["ssv"]:
                continue
            kind, text = local_name(child), child.get("value")
            try:
                if kind == "Real":
                    return float(text), child.get("unit")
                if kind == "Integer":
                    return int(text), None
                if kind == "Boolean":
                    if text not in ("true", "false", "1", "0"):
                        raise ValueError(text)
                    return text in ("true", "1"), None
                if kind == "String":
                    return text or "", None
            except (TypeError, ValueError):
                raise self.archive.error(f"value {text!r} is not a valid {kind}", member,
                                         p, "name") from None
            raise self.archive.error(f"{kind} parameter values are not supported", member,
                                     p, "name")
        raise self.archive.error("has no value (ssv:Real, Integer, Boolean or String)",
                                 member, p, "name")


def qualified_name(element: etree._Element) -> str:
    """``ssd:Connector``: the tag with the prefix SSP 1.0 uses for its namespace."""
    prefixes = {uri: prefix for prefix, uri in NS.items()}
    prefix = prefixes.get(etree.QName(element).namespace)
    return f"{prefix}:{local_name(element)}" if prefix else local_name(element)


def _setting_value(text: str) -> Any:
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def read_ssd(archive: SspArchive, member: str = SSD_MEMBER) -> Ssd:
    """The SSD ``member`` of ``archive`` with its parameter sets."""
    return SsdReader(archive, member).read()
