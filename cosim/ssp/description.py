"""An SSP as a diagram description: the YAML format's mapping (``blocks``,
``connections``, ``simulation``), which ``cosim.loading`` builds into a Diagram (``cosim run
X.ssp``) and ``cosim import-ssp`` writes out as YAML.

- each component is a ``type: fmu`` block; each of its connectors a port of size 1 (SSP
  connectors are scalar), named after the connector (``tf.y[0]`` -> ``tf_y_0``); the
  inputs are those connected, the outputs every output connector (every Real output of
  the FMU if the SSD declares none);
- parameter values bound to it become the block's ``parameters`` (start values);
- a connection whose composed unit conversion and linear transformation is not the
  identity gets a ``polynomial`` block ``[offset, factor]`` (y = factor u + offset) in it;
- the interface: ``implementation="CoSimulation"`` or ``"ModelExchange"`` as the SSD says;
  ``"any"`` (the default): model exchange where the FMU has it and the coupling is the
  continuous one (so the FMU joins the continuous system, as a native block would), else
  co-simulation;
- the run settings: DefaultExperiment's startTime and stopTime, the step and the other
  settings from cosim's annotation where there is one; else the smallest default step of
  the FMUs.
"""
from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from cosim.core.errors import FmuError, SspError
from cosim.fmi.importer.description import FmuFile, open_fmu
from cosim.ssp.archive import SspArchive
from cosim.ssp.flatten import FlatComponent, FlatConnection, FlatSystem, Key, flatten
from cosim.ssp.ssd import Component, Ssd, System, read_ssd

INTERFACE_OF_IMPLEMENTATION = {"CoSimulation": "cs", "ModelExchange": "me"}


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
                 relative_to: Path | None, coupling: str | None, boundary: str | None = None):
        self.archive, self.flat = archive, flat
        self.boundary = boundary                   # the type: ssp block's name, if one
        self.prefix = f"{boundary}__" if boundary else ""
        self.system_ports: dict[str, str] = {}    # top-level connector -> boundary port
        self.fmu_root, self.relative_to = fmu_root, relative_to
        self.coupling = coupling or str(flat.ssd.settings.get("coupling", "continuous"))
        self.fmus: dict[tuple[str, ...], FmuFile] = {}
        self.ports: dict[Key, str] = {}            # connector -> port name of its block

    def component_error(self, flat: FlatComponent, problem: str) -> SspError:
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
            causality = {"calculatedParameter": "calculatedParameter"}.get(connector.kind,
                                                                          connector.kind)
            if variable.causality != causality:
                raise SspError(self.archive.name, f"component '{flat.component.name}': "
                               f"variable '{connector.name}' has causality "
                               f"'{variable.causality}', not '{connector.kind}'", **where)

    def check_parameters(self, flat: FlatComponent, fmu: FmuFile) -> dict[str, Any]:
        values = {}
        for name, value in flat.parameters.items():
            variable = fmu.variables.get(name)
            where = dict(member=value.member, line=value.line,
                         element=f'<Parameter name="{name}">')
            if variable is None:
                raise SspError(self.archive.name, f"component '{flat.component.name}': its FMU "
                               f"has no variable '{name}'", **where)
            unit = variable.unit or (variable.declaredType.unit if variable.declaredType
                                     else None)
            if value.unit and unit and value.unit != unit:
                raise SspError(self.archive.name, f"unit '{value.unit}' differs from the "
                               f"variable's '{unit}' (parameter values are not converted)",
                               **where)
            values[name] = value.value
        return values

    def interface(self, flat: FlatComponent, fmu: FmuFile) -> str:
        asked = INTERFACE_OF_IMPLEMENTATION.get(flat.component.implementation)
        offered = fmu.interfaces()
        if asked is None:
            asked = "me" if self.coupling == "continuous" and "me" in offered else (
                "cs" if "cs" in offered else "me")
        try:
            fmu.choose_interface(asked)
        except FmuError as error:
            raise self.component_error(flat, error.message) from None
        return asked

    # -- blocks -----------------------------------------------------------------------
    def fmu_path(self, flat: FlatComponent) -> str:
        path = (self.fmu_root / flat.component.source).resolve()
        if self.relative_to is None:
            return str(path)
        return Path(os.path.relpath(path, self.relative_to.resolve())).as_posix()

    def block(self, flat: FlatComponent, fed: set[str]) -> dict[str, Any]:
        fmu = self.fmus[flat.path] = self.open(flat)
        self.check_connectors(flat, fmu)
        parameters = self.check_parameters(flat, fmu)
        taken: set[str] = set()
        inputs, outputs = {}, {}
        connectors = flat.component.connectors
        output_names = [c.name for c in connectors.values() if c.kind == "output"] or [
            v.name for v in fmu.description.modelVariables
            if v.causality == "output" and v.type in ("Real", "Float64")]
        for name in [c.name for c in connectors.values() if c.kind == "input" and c.name in fed]:
            inputs[self.port(flat, name, taken)] = [name]
        for name in output_names:
            outputs[self.port(flat, name, taken)] = [name]
        entry: dict[str, Any] = {"type": "fmu", "path": self.fmu_path(flat),
                                 "interface": self.interface(flat, fmu),
                                 "inputs": inputs, "outputs": outputs}
        if parameters:
            entry["parameters"] = parameters
        return entry

    def port(self, flat: FlatComponent, connector: str, taken: set[str]) -> str:
        name = port_name(connector, taken)
        self.ports[(flat.path, connector)] = name
        return name

    def signal(self, key: Key) -> str:
        """A connector as a signal: ``block.port``; a top-level connector of a ``type: ssp``
        block is the boundary block's inner side, ``<name>.inside_<port>``."""
        if key[0] == ():
            port = self.system_ports.setdefault(key[1], port_name(
                key[1], set(self.system_ports.values())))
            return f"{self.boundary}.inside_{port}"
        flat = self.flat.components[key[0]]
        return f"{self.prefix}{flat.block}.{self.ports[key]}"

    # -- the whole --------------------------------------------------------------------
    def data(self) -> dict[str, Any]:
        to_components = [c for c in self.flat.connections if c.target[0] in self.flat.components]
        for connection in to_components:
            if connection.source[0] not in self.flat.components and self.boundary is None:
                raise SspError(self.archive.name, f"the top-level system's input connector "
                               f"'{connection.source[1]}' feeds '{connection.target[1]}' "
                               f"but nothing feeds it: a system with inputs runs only as a "
                               f"block of a diagram (type: ssp)",
                               member=self.flat.ssd.member, line=connection.connection.line,
                               element=connection.connection.element())
        fed: dict[tuple[str, ...], set[str]] = {}
        for connection in to_components:
            fed.setdefault(connection.target[0], set()).add(connection.target[1])
        blocks = {self.prefix + flat.block: self.block(flat, fed.get(path, set()))
                  for path, flat in self.flat.components.items()}
        connections = []
        wired = to_components if self.boundary is None else self.flat.connections
        for connection in wired:
            connections += self.wire(connection, blocks)
        data = {"title": self.flat.ssd.name or Path(self.archive.name).stem,
                "simulation": self.settings(), "blocks": blocks, "connections": connections}
        if self.boundary is not None:
            data["system"] = self.system_connectors()
        return data

    def system_connectors(self) -> dict[str, list[str]]:
        """The boundary block's ports: the top-level input connectors (every one) and
        output connectors (those connected inside), as port names."""
        top = self.flat.ssd.system.connectors
        for kind in ("input", "output"):
            for name, connector in top.items():
                if connector.kind == kind and (kind == "input" or name in self.system_ports):
                    self.signal(((), name))
        return {kind: [self.system_ports[n] for n, c in top.items()
                       if c.kind == kind and n in self.system_ports]
                for kind in ("input", "output")}

    def wire(self, connection: FlatConnection, blocks: dict) -> list[list[str]]:
        source, target = self.signal(connection.source), self.signal(connection.target)
        if connection.linear.is_identity:
            return [[source, target]]
        name = port_name(target.replace(".", "_") + "_map", set(blocks))
        blocks[name] = {"type": "polynomial",
                        "coefficients": [connection.linear.offset, connection.linear.factor]}
        return [[source, f"{name}.u"], [f"{name}.y", target]]

    def settings(self) -> dict[str, Any]:
        ssd: Ssd = self.flat.ssd
        simulation = dict(ssd.settings)
        if ssd.start_time is not None:
            simulation["t_start"] = ssd.start_time
        if ssd.stop_time is not None:
            simulation["t_end"] = ssd.stop_time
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


def take_units_from_fmus(archive: SspArchive, ssd: Ssd, root: Path) -> None:
    """A component connector without an ssc:Real unit has its FMU variable's unit (as
    SSP 1.0 says), so that unit conversions see it."""
    for component in components_of(ssd.system):
        try:
            fmu = open_fmu(root / component.source)
        except FmuError as error:
            raise SspError(archive.name, error.message, member=ssd.member, line=component.line,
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

    The FMUs are read from ``fmu_root`` (the archive's members below it; by default a cache
    folder they are extracted to once); block paths are absolute, or relative to
    ``relative_to``. ``coupling`` (the one the run will use) decides the interface of
    components whose implementation is "any". With ``boundary`` (the name of a ``type:
    ssp`` block) the blocks are named ``<boundary>__<component>``, the top-level connectors
    are wired to the boundary block's inner side, and ``data["system"]`` lists its ports.
    """
    archive = SspArchive(path)
    ssd = read_ssd(archive)
    members = sorted({c.source for c in components_of(ssd.system)})
    root = fmu_root if fmu_root is not None else archive.extracted(members)
    if fmu_root is not None:
        archive.extract(members, fmu_root)
    take_units_from_fmus(archive, ssd, root)
    flat = flatten(archive, ssd)
    return DescriptionBuilder(archive, flat, root, relative_to, coupling, boundary).data()
