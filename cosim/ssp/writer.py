"""``export_ssp``: a diagram as an SSP 1.0 file: each component (a block, or a group of
blocks) an FMU made by cosim's exporter, the connections between them, the parameter
values in one .ssv per component, the default experiment, the units.

Default components: every block with continuous state is one; a block without inputs (a
source) is its own; a stateless block with inputs joins the nearest stateful block it
feeds through stateless blocks, or else the nearest one feeding it, or else is its own
(ties: the diagram's order). Named groups (``--group NAME=A,B``) are taken as given, the
rest of the blocks grouped by that rule among themselves.
"""
from __future__ import annotations

import datetime
import re
import tempfile
import zipfile
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

from lxml import etree

from cosim.codegen.group_model import GroupModel, group_model
from cosim.core.diagram import Diagram, Wiring
from cosim.core.errors import ExportError
from cosim.fmi.exporter.model_description import NOT_XML
from cosim.fmi.exporter.package import check_master_options, export_fmu, model_identifier
from cosim.output.folder import check_writable_file, write_atomic
from cosim.ssp.archive import NS, SSD_MEMBER
from cosim.ssp.ssd import COSIM_ANNOTATION, COSIM_NS, FMU_TYPE, q
from cosim.ssp.units import BASE, si_exponents

#: the run settings written into cosim's annotation of the DefaultExperiment
ANNOTATED_SETTINGS = ("step", "substeps", "coupling", "error_estimate", "algebraic_loops")
GROUP_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


@dataclass
class ExportedSsp:
    """What was written: the file, each component's blocks, the connections, and the
    units that could not be described (left off their connectors)."""

    path: Path
    components: dict[str, list[str]]
    connections: int
    unknown_units: list[str] = field(default_factory=list)


def parse_groups(texts: Sequence[str] | None) -> dict[str, list[str]]:
    """``["ctrl=reference,vsc"]`` -> ``{"ctrl": ["reference", "vsc"]}``."""
    groups: dict[str, list[str]] = {}
    for text in texts or []:
        name, equals, blocks = text.partition("=")
        name = name.strip()
        members = [b.strip() for b in blocks.split(",") if b.strip()]
        if not equals or not GROUP_NAME.fullmatch(name) or not members:
            raise ExportError(f"--group {text}: expected NAME=BLOCK,BLOCK,... with NAME "
                              f"letters, digits and '_'")
        if name in groups:
            raise ExportError(f"--group {name} is given twice")
        groups[name] = members
    return groups


# -- components -------------------------------------------------------------------------

def _neighbours(wiring: Wiring) -> tuple[dict[int, list[int]], dict[int, list[int]]]:
    """Per block index, the blocks it feeds and the blocks feeding it (diagram order)."""
    feeds: dict[int, list[int]] = {i: [] for i in range(len(wiring.blocks))}
    fed_by: dict[int, list[int]] = {i: [] for i in range(len(wiring.blocks))}
    for target, sources in enumerate(wiring.sources):
        for source in sources:
            if target not in feeds[source.block]:
                feeds[source.block].append(target)
            if source.block not in fed_by[target]:
                fed_by[target].append(source.block)
    return ({i: sorted(v) for i, v in feeds.items()}, {i: sorted(v) for i, v in fed_by.items()})


def _nearest_stateful(start: int, edges: dict[int, list[int]], stateful: set[int],
                      free: set[int]) -> int | None:
    """Breadth-first from ``start`` along ``edges`` through stateless free blocks."""
    queue, seen = deque([start]), {start}
    while queue:
        block = queue.popleft()
        for nxt in edges[block]:
            if nxt in seen or nxt not in free:
                continue
            if nxt in stateful:
                return nxt
            seen.add(nxt)
            queue.append(nxt)
    return None


def default_components(diagram: Diagram, wiring: Wiring,
                       named: Mapping[str, Sequence[str]] | None = None) -> dict[str, list[str]]:
    """The components of the SSP: the named groups, the rest by the module's rule."""
    named = dict(named or {})
    taken = {b for members in named.values() for b in members}
    free = {i for i, n in enumerate(wiring.names) if n not in taken}
    stateful = {i for i in wiring.stateful if i in free}
    feeds, fed_by = _neighbours(wiring)
    owner: dict[int, int] = {}
    for i in sorted(free):
        if i in stateful or not wiring.blocks[i].input_ports:
            owner[i] = i
        else:
            found = _nearest_stateful(i, feeds, stateful, free)
            if found is None:
                found = _nearest_stateful(i, fed_by, stateful, free)
            owner[i] = i if found is None else found
    components = {name: list(members) for name, members in named.items()}
    for i in sorted(free):
        name = wiring.names[owner[i]]
        if name in named:
            raise ExportError(f"--group {name}: the name is that of a block left to the "
                              f"default grouping; name the group otherwise")
        components.setdefault(name, []).append(wiring.names[i])
    return components


def check_components(diagram: Diagram, wiring: Wiring,
                     components: Mapping[str, Sequence[str]]) -> dict[str, GroupModel]:
    """Every block in one component, every component exportable (its model traced): the
    checks made before any FMU is compiled."""
    seen: dict[str, str] = {}
    for name, members in components.items():
        for block in members:
            if block not in diagram.blocks:
                raise ExportError(f"--group {name}: unknown block '{block}' (blocks: "
                                  f"{', '.join(diagram.blocks)})")
            if block in seen:
                raise ExportError(f"block '{block}' is in two components ({seen[block]}, "
                                  f"{name})")
            seen[block] = name
    identifiers = {}
    for name in components:
        identifier = model_identifier(f"{name}.fmu")
        if identifier in identifiers:
            raise ExportError(f"components '{identifiers[identifier]}' and '{name}' would "
                              f"have the same model identifier '{identifier}'")
        identifiers[identifier] = name
    check_master_options(diagram, [b for members in components.values()
                                   for b in members])
    models = {}
    for name, members in components.items():
        indices = [wiring.names.index(b) for b in members]
        models[name] = group_model(wiring, indices, diagram.settings.step,
                                   diagram.settings.substeps)
        if not models[name].outputs:
            raise ExportError(f"component '{name}' ({', '.join(members)}) has no outputs")
    return models


# -- the SSD ----------------------------------------------------------------------------

def _number(value: float) -> str:
    return repr(float(value))


class SsdWriter:
    """Writes the SystemStructure.ssd of the components' models."""

    def __init__(self, diagram: Diagram, wiring: Wiring, models: Mapping[str, GroupModel],
                 components: Mapping[str, Sequence[str]]):
        self.diagram, self.wiring, self.models = diagram, wiring, models
        self.group_of = {b: name for name, members in components.items() for b in members}
        self.units: set[str] = set()
        self.unknown_units: set[str] = set()

    def connector(self, parent: etree._Element, name: str, kind: str, unit: str) -> None:
        connector = etree.SubElement(parent, q("ssd", "Connector"), name=name, kind=kind)
        real = etree.SubElement(connector, q("ssc", "Real"))
        if unit and si_exponents(unit) is not None:
            real.set("unit", unit)
            self.units.add(unit)
        elif unit:
            self.unknown_units.add(unit)

    def component(self, parent: etree._Element, name: str, model: GroupModel) -> None:
        element = etree.SubElement(parent, q("ssd", "Component"), name=name,
                                   type=FMU_TYPE, source=f"resources/{name}.fmu")
        connectors = etree.SubElement(element, q("ssd", "Connectors"))
        for slot in model.inputs:
            self.connector(connectors, slot.name, "input", slot.unit)
        for slot in model.outputs:
            self.connector(connectors, slot.name, "output", slot.unit)
        if model.params:
            bindings = etree.SubElement(element, q("ssd", "ParameterBindings"))
            etree.SubElement(bindings, q("ssd", "ParameterBinding"),
                             source=f"resources/{name}.ssv")

    def source_element(self, slot) -> tuple[str, str]:
        """The component and connector feeding the input ``slot`` of a component."""
        i = self.wiring.names.index(slot.block)
        port = self.wiring.blocks[i].input_index(slot.port)
        source = self.wiring.sources[i][port]
        block = self.wiring.names[source.block]
        out = self.wiring.blocks[source.block].output_ports[source.port]
        element = list(range(out.size))[source.elements][slot.index]
        return self.group_of[block], f"{block}.{out.name}[{element}]"

    def connections(self, parent: etree._Element) -> int:
        holder = etree.SubElement(parent, q("ssd", "Connections"))
        count = 0
        for name, model in self.models.items():
            for slot in model.inputs:
                start, connector = self.source_element(slot)
                etree.SubElement(holder, q("ssd", "Connection"), startElement=start,
                                 startConnector=connector, endElement=name,
                                 endConnector=slot.name)
                count += 1
        if not count:
            parent.remove(holder)
        return count

    def unit_definitions(self, root: etree._Element) -> None:
        if not self.units:
            return
        units = etree.SubElement(root, q("ssd", "Units"))
        for name in sorted(self.units):
            exponents, factor = si_exponents(name)
            unit = etree.SubElement(units, q("ssc", "Unit"), name=name)
            base = etree.SubElement(unit, q("ssc", "BaseUnit"),
                                    {b: str(exponents[b]) for b in BASE if b in exponents})
            if factor != 1.0:
                base.set("factor", _number(factor))

    def experiment(self, root: etree._Element) -> None:
        settings = self.diagram.settings
        experiment = etree.SubElement(root, q("ssd", "DefaultExperiment"),
                                      startTime=_number(settings.t_start),
                                      stopTime=_number(settings.t_end))
        annotations = etree.SubElement(experiment, q("ssd", "Annotations"))
        annotation = etree.SubElement(annotations, q("ssc", "Annotation"),
                                      type=COSIM_ANNOTATION)
        etree.SubElement(annotation, f"{{{COSIM_NS}}}Simulation",
                         {k: _setting(getattr(settings, k)) for k in ANNOTATED_SETTINGS},
                         nsmap={"cosim": COSIM_NS})

    def document(self) -> tuple[bytes, int]:
        title = self.diagram.title or Path(self.diagram.file or "diagram").stem
        title = NOT_XML.sub(chr(0xFFFD), title)   # a title from Python may hold anything
        stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
        root = etree.Element(q("ssd", "SystemStructureDescription"),
                             nsmap={"ssd": NS["ssd"], "ssc": NS["ssc"]}, version="1.0",
                             name=title, generationTool="cosim",
                             generationDateAndTime=stamp)
        system = etree.SubElement(root, q("ssd", "System"),
                                  name=Path(self.diagram.file or "system").stem)
        elements = etree.SubElement(system, q("ssd", "Elements"))
        for name, model in self.models.items():
            self.component(elements, name, model)
        count = self.connections(system)
        self.unit_definitions(root)
        self.experiment(root)
        return etree.tostring(root, xml_declaration=True, encoding="UTF-8",
                              pretty_print=True), count


def _setting(value) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def parameter_set(name: str, model: GroupModel) -> bytes:
    """The .ssv of a component: every exposed parameter with the diagram's value."""
    root = etree.Element(q("ssv", "ParameterSet"), nsmap={"ssv": NS["ssv"]},
                         version="1.0", name=name)
    parameters = etree.SubElement(root, q("ssv", "Parameters"))
    for p in model.params:
        parameter = etree.SubElement(parameters, q("ssv", "Parameter"), name=p.name)
        etree.SubElement(parameter, q("ssv", "Real"), value=_number(p.value))
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


# -- the whole --------------------------------------------------------------------------

def export_ssp(diagram: Diagram, out: str | Path,
               groups: Mapping[str, Sequence[str]] | None = None, fmi_version: str = "2",
               interface: str = "both") -> ExportedSsp:
    """Write ``diagram`` as the SSP ``out``: one FMU per component (``groups`` named, the
    rest by the default rule), everything checked before the first FMU is compiled."""
    out = Path(out)
    check_writable_file(out)
    if fmi_version not in ("2", "3"):
        raise ExportError(f"--fmi must be 2 or 3, got {fmi_version!r}")
    if interface not in ("cs", "me", "both"):
        raise ExportError(f"--interface must be cs, me or both, got {interface!r}")
    wiring = diagram.check()
    for name, block in diagram.blocks.items():
        if block.self_stepping:
            raise ExportError(f"block '{name}' is itself an FMU (or steps itself); cosim "
                              f"exports only blocks with equations")
    components = default_components(diagram, wiring, groups)
    models = check_components(diagram, wiring, components)
    writer = SsdWriter(diagram, wiring, models, components)
    ssd, count = writer.document()
    with tempfile.TemporaryDirectory(prefix="cosim-ssp-") as folder:
        fmus = {name: export_fmu(diagram, members, Path(folder) / f"{name}.fmu", fmi_version,
                                 interface).path for name, members in components.items()}

        def write_archive(path: Path) -> None:
            with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
                archive.writestr(SSD_MEMBER, ssd)
                for name, fmu in fmus.items():
                    archive.write(fmu, f"resources/{name}.fmu")
                    if models[name].params:
                        archive.writestr(f"resources/{name}.ssv",
                                         parameter_set(name, models[name]))
        write_atomic(out, write_archive)
    return ExportedSsp(out, {k: list(v) for k, v in components.items()}, count,
                       sorted(writer.unknown_units))
