"""An SSP as a diagram description: the YAML format's mapping (``blocks``,
``connections``, ``simulation``), which ``cosim.loading`` builds into a Diagram (``cosim run
X.ssp``) and ``cosim import-ssp`` writes out as YAML.

- each component is a ``type: fmu`` block. SSP connectors are scalar: the connectors
  ``<base>[0]`` ... ``<base>[n-1]`` (as cosim's exporter names a port's elements) make one
  port of size n named after the base (``tf.y[0]``, ``tf.y[1]`` -> ``tf_y``), any other
  connector a port of size 1 named after it; an input group is kept whole only where
  contiguous elements of one output port feed it, in order and unchanged (else each
  element is a port of its own). The inputs are the connected input connectors, the
  outputs every output connector (every numeric or Boolean output of the FMU if the SSD
  lists none);
- parameter values bound to it become the block's ``parameters`` (start values);
- a connection whose composed unit conversion and linear transformation is not the
  identity gets a ``polynomial`` block ``[offset, factor]`` (y = factor u + offset) in it;
- the interface: ``implementation="CoSimulation"`` or ``"ModelExchange"`` as the SSD says;
  ``"any"`` (the default): model exchange where the FMU has it and the coupling is the
  continuous one (so the FMU joins the continuous system, as a native block would), else
  co-simulation;
- the run settings: DefaultExperiment's startTime and stopTime, the step and the other
  settings from cosim's annotation where there is one; else libcosim's
  osp:FixedStepAlgorithm baseStepSize (with a warning saying so); else the smallest default
  step of the FMUs.
"""
from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from cosim.core.errors import CosimError, FmuError, SspError
from cosim.fmi.importer.description import FmuFile, open_fmu
from cosim.fmi.importer.values import PORT_TYPES
from cosim.ssp.archive import SspArchive
from cosim.ssp.flatten import (
    FlatComponent,
    FlatConnection,
    FlatSystem,
    Key,
    flatten,
    ignored,
)
from cosim.ssp.ssd import Component, ParameterValue, Ssd, System, read_ssd

LOG = logging.getLogger("cosim.ssp")
INTERFACE_OF_IMPLEMENTATION = {"CoSimulation": "cs", "ModelExchange": "me"}
ELEMENT = re.compile(r"(.+)\[(\d+)\]")


@dataclass(frozen=True)
class PortRef:
    """Where a connector is in the diagram: block, port, element, the port's size."""

    block: str
    port: str
    index: int
    size: int


def vector_groups(names: Sequence[str]) -> list[tuple[str, list[str]]]:
    """Connector names as ports: ``<base>[0]`` ... ``<base>[n-1]``, all there (as cosim's
    exporter names a port's elements), make the port ``base`` of size n, in element order;
    any other name is a port of its own."""
    bases: dict[str, dict[int, str]] = {}
    for name in names:
        match = ELEMENT.fullmatch(name)
        if match:
            bases.setdefault(match.group(1), {})[int(match.group(2))] = name
    groups, placed = [], set()
    for name in names:
        if name in placed:
            continue
        match = ELEMENT.fullmatch(name)
        members = bases.get(match.group(1)) if match else None
        if members is not None and sorted(members) == list(range(len(members))) \
                and match.group(1) not in names:
            ordered = [members[i] for i in range(len(members))]
            groups.append((match.group(1), ordered))
            placed.update(ordered)
        else:
            groups.append((name, [name]))
            placed.add(name)
    return groups


def port_name(connector: str, taken: set[str]) -> str:
    """A port name from a connector name: ``tf.y[0]`` -> ``tf_y_0`` (unique in ``taken``)."""
    name = re.sub(r"\W+", "_", connector).strip("_") or "port"
    if not re.match(r"[A-Za-z_]", name):
        name = "_" + name
    candidate, n = name, 2
    while candidate in taken:
        candidate, n = f"{name}_{n}", n + 1
    taken.add(candidate)
    return candidate


class DescriptionBuilder:
    """Builds the diagram description of one flattened SSP (see the module docstring)."""

    def __init__(self, archive: SspArchive, flat: FlatSystem, fmu_root: Path,
                 relative_to: Path | None, coupling: str | None, boundary: str | None = None,
                 path_root: Path | None = None):
        self.archive, self.flat = archive, flat
        self.boundary = boundary                   # the type: ssp block's name, if one
        self.prefix = f"{boundary}__" if boundary else ""
        self.system_ports: dict[str, str] = {}    # top-level connector -> boundary port
        self.fmu_root, self.relative_to = fmu_root, relative_to   # the FMUs read from there
        self.path_root = path_root or fmu_root     # the blocks' paths point there
        #: libcosim's fixed-step algorithm (its osp:FixedStepAlgorithm annotation, and no
        #: coupling of cosim's own) couples at communication points: jacobi
        self.osp_jacobi = coupling is None and "coupling" not in flat.ssd.settings \
            and flat.ssd.osp_step is not None
        self.coupling = coupling or str(flat.ssd.settings.get(
            "coupling", "jacobi" if self.osp_jacobi else "continuous"))
        self.fmus: dict[tuple[str, ...], FmuFile] = {}
        self.ports: dict[Key, PortRef] = {}        # connector -> its block's port, element
        self.taken: dict[tuple[str, ...], set[str]] = {}   # port names used, per component

    def component_error(self, flat: FlatComponent, problem: str) -> SspError:
        problem = in_archive_terms(problem, self.fmu_root, flat.component.source)
        return SspError(self.archive.name, problem, member=self.flat.ssd.member,
                        line=flat.component.line, element=f'<Component name="'
                        f'{flat.component.name}" source="{flat.component.source}">')

    # -- the FMUs ---------------------------------------------------------------------
    def open(self, flat: FlatComponent) -> FmuFile:
        try:
            return open_fmu(self.fmu_root / flat.component.source)
        except FmuError as error:
            raise self.component_error(flat, error.message) from None

    def check_connectors(self, flat: FlatComponent, fmu: FmuFile) -> None:
        for connector in flat.component.connectors.values():
            variable = fmu.variables.get(connector.name)
            where = dict(member=self.flat.ssd.member, line=connector.line,
                         element=f'<Connector name="{connector.name}" kind="{connector.kind}">')
            if variable is None:
                raise SspError(self.archive.name, f"component '{flat.component.name}': its FMU "
                               f"has no variable '{connector.name}'", **where)
            if variable.causality != connector.kind:
                raise SspError(self.archive.name, f"component '{flat.component.name}': "
                               f"variable '{connector.name}' has causality "
                               f"'{variable.causality}', not '{connector.kind}'", **where)

    def check_parameters(self, flat: FlatComponent, fmu: FmuFile) -> dict[str, Any]:
        values = {}
        for name, value in flat.parameters.items():
            variable = fmu.variables.get(name)
            where = dict(member=value.member, line=value.line,
                         element=value.entry or f'<Parameter name="{name}">')
            if variable is None and value.entry is not None:    # a mapping's target
                raise SspError(self.archive.name, f"mapping target: component "
                               f"'{flat.component.name}': its FMU has no variable '{name}'",
                               member=value.member, line=value.line, element=value.entry)
            if variable is None:            # SSP 1.0: a name matching no variable is ignored
                ignored(SspError(self.archive.name, f"component '{flat.component.name}': its "
                                 f"FMU has no variable '{name}'; ignored", **where))
                continue
            unit = variable.unit or (variable.declaredType.unit if variable.declaredType
                                     else None)
            if value.unit and unit and bracketed(value.unit) == unit:
                LOG.warning("%s", SspError(self.archive.name, f"unit '{value.unit}' read as "
                                           f"'{unit}' (the brackets dropped)", **where))
            elif value.unit and unit and value.unit != unit:
                raise SspError(self.archive.name, f"unit '{value.unit}' differs from the "
                               f"variable's '{unit}' (parameter values are not converted)",
                               **where)
            self.check_start_value(flat, fmu, name, value.value, where)
            values[name] = value.value
        return values

    def check_start_value(self, flat: FlatComponent, fmu: FmuFile, name: str, value: Any,
                          where: dict) -> None:
        """The FMU block's own check (settable variable, right type), here so that its
        error names the parameter's place in the SSP rather than the FMU's cache path."""
        try:
            fmu.start_values({name: value})
        except FmuError as error:
            problem = error.message.removeprefix(f"FMU {fmu.path}: ").removeprefix(
                "parameters: ")
            raise SspError(self.archive.name, f"component '{flat.component.name}': "
                           f"{problem}", **where) from None

    def interface(self, flat: FlatComponent, fmu: FmuFile) -> str:
        asked = INTERFACE_OF_IMPLEMENTATION.get(flat.component.implementation)
        offered = fmu.interfaces()
        if asked is None:
            asked = "me" if self.coupling == "continuous" and "me" in offered else (
                "cs" if "cs" in offered else "me")
        try:
            fmu.choose_interface(asked)
            fmu.check_binary(asked)
        except FmuError as error:
            raise self.component_error(flat, error.message) from None
        return asked

    # -- blocks -----------------------------------------------------------------------
    def fmu_path(self, flat: FlatComponent) -> str:
        path = (self.path_root / flat.component.source).resolve()
        if self.relative_to is None:
            return str(path)
        return Path(os.path.relpath(path, self.relative_to.resolve())).as_posix()

    def block(self, flat: FlatComponent) -> dict[str, Any]:
        """The component's fmu block; its output ports registered (inputs come later)."""
        fmu = self.fmus[flat.path] = self.open(flat)
        self.check_connectors(flat, fmu)
        parameters = self.check_parameters(flat, fmu)
        connectors = flat.component.connectors
        names = [c.name for c in connectors.values() if c.kind == "output"] or [
            v.name for v in fmu.description.modelVariables
            if v.causality == "output" and v.type in PORT_TYPES]
        self.taken[flat.path] = set()
        outputs = {}
        for base, members in vector_groups(names):
            outputs[self.register(flat, base, members)] = members
        entry: dict[str, Any] = {"type": "fmu", "path": self.fmu_path(flat),
                                 "interface": self.interface(flat, fmu),
                                 "inputs": {}, "outputs": outputs}
        if parameters:
            entry["parameters"] = parameters
        undeclared = fmu.undeclared_outputs()
        if entry["interface"] == "cs" and self.coupling in ("jacobi", "gauss-seidel") \
                and undeclared:
            entry["output_dependencies"] = "declared_only"
            LOG.warning("%s: component '%s': outputs %s declare no dependencies (FMI 2.0: "
                        "on every input); coupled at communication points (coupling %s) "
                        "they are read there with the inputs of the step before, as libcosim "
                        "reads them, so they make no algebraic loop", self.archive.name,
                        flat.component.name, ", ".join(undeclared[:3]) +
                        (" ..." if len(undeclared) > 3 else ""), self.coupling)
        return entry

    def register(self, flat: FlatComponent, base: str, members: list[str]) -> str:
        """A port of ``flat``'s block made of the connectors ``members`` (in element order)."""
        name = port_name(base, self.taken[flat.path])
        block = self.prefix + flat.block
        for index, member in enumerate(members):
            self.ports[(flat.path, member)] = PortRef(block, name, index, len(members))
        return name

    def inputs(self, flat: FlatComponent, entry: dict[str, Any],
               incoming: dict[Key, FlatConnection]) -> list[tuple[list[str], list[FlatConnection]]]:
        """The component's input ports (connected connectors only, grouped where one output
        port's contiguous elements feed them unchanged), and what feeds each."""
        names = [c.name for c in flat.component.connectors.values()
                 if c.kind == "input" and (flat.path, c.name) in incoming]
        wired = []
        for base, members in vector_groups(names):
            feeding = [incoming[(flat.path, m)] for m in members]
            whole = len(members) == 1 or self.vector_source(feeding) is not None
            groups = [(base, members)] if whole else [(m, [m]) for m in members]
            for port_base, group in groups:
                port = self.register(flat, port_base, group)
                entry["inputs"][port] = group
                wired.append(([self.prefix + flat.block, port],
                              [incoming[(flat.path, m)] for m in group]))
        return wired

    def vector_source(self, feeding: list[FlatConnection]) -> str | None:
        """``block.port`` or ``block.port[a:b]`` if the connections take contiguous
        elements of one output port in order, unchanged; else None."""
        if not all(c.linear.is_identity and c.source in self.ports for c in feeding):
            return None
        refs = [self.ports[c.source] for c in feeding]
        first = refs[0]
        if any((r.block, r.port, r.index) != (first.block, first.port, first.index + i)
               for i, r in enumerate(refs)):
            return None
        if first.index == 0 and len(refs) == first.size:
            return f"{first.block}.{first.port}"
        return f"{first.block}.{first.port}[{first.index}:{first.index + len(refs)}]"

    def element(self, key: Key) -> str:
        """One connector as a source signal: ``block.port`` or ``block.port[i]``; a
        top-level input of a ``type: ssp`` block is the boundary's ``inside_<port>``."""
        if key[0] == ():
            return self.boundary_port(key[1])
        ref = self.ports[key]
        return f"{ref.block}.{ref.port}" if ref.size == 1 else \
            f"{ref.block}.{ref.port}[{ref.index}]"

    def boundary_port(self, connector: str) -> str:
        port = self.system_ports.setdefault(connector, port_name(
            connector, set(self.system_ports.values())))
        return f"{self.boundary}.inside_{port}"

    # -- the whole --------------------------------------------------------------------
    def check_top_inputs(self, to_components: list[FlatConnection]) -> None:
        """``cosim run`` has nothing to feed a top-level input connector with."""
        for connection in to_components:
            if connection.source[0] not in self.flat.components and self.boundary is None \
                    and connection.bound is None:
                raise SspError(self.archive.name, f"the top-level system's input connector "
                               f"'{connection.source[1]}' feeds '{connection.target[1]}' "
                               f"but nothing feeds it: a system with inputs runs only as a "
                               f"block of a diagram (type: ssp)",
                               member=self.flat.ssd.member, line=connection.connection.line,
                               element=connection.connection.element())

    def component_connections(self, blocks: dict[str, Any],
                              incoming: dict[Key, FlatConnection]) -> list[list[str]]:
        """Every component input port's connection (a vector one where grouped)."""
        connections: list[list[str]] = []
        for flat in self.flat.components.values():
            for (block, port), feeding in self.inputs(flat, blocks[self.prefix + flat.block],
                                                      incoming):
                target = f"{block}.{port}"
                source = self.vector_source(feeding) if len(feeding) > 1 else None
                if source is not None:
                    connections.append([source, target])
                else:
                    connections += self.wire(self.element(feeding[0].source), target,
                                             feeding[0].linear, blocks)
        return connections

    def data(self) -> dict[str, Any]:
        to_components = [c for c in self.flat.connections if c.target[0] in self.flat.components]
        if self.boundary is None:        # nothing feeds the top level: its bound values
            for c in [c for c in to_components if c.bound is not None]:
                flat = self.flat.components[c.target[0]]
                last = c.connection
                flat.parameters[c.target[1]] = ParameterValue(
                    c.target[1], c.bound, None, self.flat.ssd.member, last.line)
            to_components = [c for c in to_components if c.bound is None]
        self.check_top_inputs(to_components)
        blocks = {self.prefix + flat.block: self.block(flat)
                  for flat in self.flat.components.values()}
        connections = self.component_connections(blocks, {c.target: c for c in to_components})
        if self.boundary is not None:
            for connection in self.flat.connections:
                if connection.target[0] == ():
                    connections += self.wire(self.element(connection.source),
                                             self.boundary_port(connection.target[1]),
                                             connection.linear, blocks)
        data = {"title": self.flat.ssd.name or Path(self.archive.name).stem,
                "simulation": self.settings(), "blocks": blocks, "connections": connections}
        if self.boundary is not None:
            data["system"] = self.system_connectors()
        return data

    def system_connectors(self) -> dict[str, list[str]]:
        """The boundary block's ports: the top-level input connectors (every one) and
        output connectors (those connected inside), as port names."""
        top = self.flat.ssd.system.connectors
        for name, connector in top.items():
            if connector.kind == "input":
                self.boundary_port(name)
        return {kind: [self.system_ports[n] for n, c in top.items()
                       if c.kind == kind and n in self.system_ports]
                for kind in ("input", "output")}

    def wire(self, source: str, target: str, linear, blocks: dict) -> list[list[str]]:
        """``source`` into ``target``, through a polynomial block if ``linear`` is not the
        identity."""
        if linear.is_identity:
            return [[source, target]]
        name = port_name(target.replace(".", "_") + "_map", set(blocks))
        blocks[name] = {"type": "polynomial", "coefficients": [linear.offset, linear.factor]}
        return [[source, f"{name}.u"], [f"{name}.y", target]]

    def settings(self) -> dict[str, Any]:
        ssd: Ssd = self.flat.ssd
        simulation = dict(ssd.settings)
        if ssd.start_time is not None:
            simulation["t_start"] = ssd.start_time
        if ssd.stop_time is not None:
            simulation["t_end"] = ssd.stop_time
        if self.osp_jacobi:
            simulation["coupling"] = "jacobi"
            LOG.warning("%s: coupling jacobi, as libcosim's osp:FixedStepAlgorithm couples the "
                        "FMUs at communication points (simulation.coupling sets another)",
                        self.archive.name)
        if "step" not in simulation and ssd.osp_step is not None:
            simulation["step"] = ssd.osp_step
            LOG.warning("%s: step %g s from libcosim's osp:FixedStepAlgorithm annotation "
                        "(baseStepSize; the SSP gives no other)", self.archive.name,
                        ssd.osp_step)
        if "step" not in simulation:
            steps = [f.description.defaultExperiment.stepSize for f in self.fmus.values()
                     if f.description.defaultExperiment is not None
                     and f.description.defaultExperiment.stepSize]
            if steps:
                simulation["step"] = min(float(s) for s in steps)
        return simulation


def components_of(system: System) -> list[Component]:
    """Every component of ``system`` and of the systems inside it."""
    found = []
    for element in system.elements.values():
        found += components_of(element) if isinstance(element, System) else [element]
    return found


def in_archive_terms(problem: str, root: Path, member: str) -> str:
    """An FMU error naming the member (``resources/x.fmu``) rather than the cache copy."""
    return problem.replace(f"FMU {root / member}", f"FMU {member}")


def bracketed(unit: str) -> str | None:
    """The unit inside brackets (``[m]`` -> ``m``), as some tools write parameter units
    (OMSimulator's embrace test data); None if ``unit`` is not bracketed."""
    unit = unit.strip()
    return unit[1:-1].strip() if len(unit) > 2 and unit[0] == "[" and unit[-1] == "]" \
        else None


def take_units_from_fmus(archive: SspArchive, ssd: Ssd, root: Path) -> None:
    """A component connector without an ssc:Real unit has its FMU variable's unit (as
    SSP 1.0 says), so that unit conversions see it."""
    for component in components_of(ssd.system):
        try:
            fmu = open_fmu(root / component.source)
        except FmuError as error:
            raise SspError(archive.name, in_archive_terms(error.message, root, component.source),
                           member=ssd.member, line=component.line,
                           element=f'<Component name="{component.name}" source="'
                           f'{component.source}">') from None
        for connector in component.connectors.values():
            variable = fmu.variables.get(connector.name)
            if connector.unit is None and variable is not None:
                connector.unit = variable.unit or (variable.declaredType.unit
                                                   if variable.declaredType else None)


def read_ssp(path: str | Path, coupling: str | None = None, fmu_root: Path | None = None,
             relative_to: Path | None = None, boundary: str | None = None) -> dict[str, Any]:
    """The diagram description of the SSP at ``path``.

    The FMUs are read from a cache folder they are extracted to once; with ``fmu_root``
    the block paths point below it instead, and the FMUs are copied there (the archive's
    paths kept) once everything is checked; block paths are absolute, or relative to
    ``relative_to``. ``coupling`` (the one the run will use) decides the interface of
    components whose implementation is "any". With ``boundary`` (the name of a ``type:
    ssp`` block) the blocks are named ``<boundary>__<component>``, the top-level connectors
    are wired to the boundary block's inner side, and ``data["system"]`` lists its ports.
    """
    archive = SspArchive(path)
    ssd = read_ssd(archive)
    if not components_of(ssd.system):
        raise SspError(archive.name, f"system '{ssd.system.name}' holds no component (no FMU "
                       f"to run; cosim runs systems of FMUs)", member=ssd.member,
                       line=ssd.system.line, element=f'<System name="{ssd.system.name}">')
    members = sorted({c.source for c in components_of(ssd.system)})
    root = archive.extracted(members)
    try:
        take_units_from_fmus(archive, ssd, root)
        flat = flatten(archive, ssd)
        data = DescriptionBuilder(archive, flat, root, relative_to, coupling, boundary,
                                  path_root=fmu_root).data()
    except CosimError:
        archive.discard()                         # a refused SSP leaves nothing in the cache
        raise
    if fmu_root is not None:                      # only once the SSP is known to be good
        archive.extract(members, fmu_root)
    return data
