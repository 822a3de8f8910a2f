"""Nested SSP systems flattened into components and the connections between them.

Every input connector of a component is traced back through the connectors of the
systems around it to the component output (or the top-level system input) it comes from;
the unit conversions and linear transformations met on the way are composed into one
``Linear`` map, applied in the order of the path (each connection converts from its start
connector's unit to its end connector's, then applies its own transformation, as SSP 1.0
says). Parameter values are gathered per component: those bound to the component first,
then those of each enclosing system, outermost last (a binding higher up overrides one
lower down); within one element a later binding overrides an earlier one. A system's
parameter connector holds the value bound to its name and passes it along connections to
component parameter connectors, overriding the component's own bindings. A value bound
to a system's input connector (SSP 1.0 lets every kind be parameterised) is the start value
of the component inputs it reaches, converted on the way, where nothing outside feeds the
connector (``FlatConnection.bound``: the top-level system's inputs under ``cosim run``).
"""
from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field, replace

from cosim.core.errors import SspError
from cosim.ssp.archive import SspArchive
from cosim.ssp.ssd import Component, Connection, Connector, Linear, ParameterValue, Ssd, System

Key = tuple[tuple[str, ...], str]          # (path of the element owning it, connector name)


@dataclass
class FlatComponent:
    """A component of some (sub)system, with the block name it will have."""

    block: str
    path: tuple[str, ...]
    component: Component
    parameters: dict[str, ParameterValue] = field(default_factory=dict)


@dataclass
class FlatConnection:
    """Where one component input (or top-level output) gets its value from."""

    source: Key                      # a component output, or a top-level system input
    target: Key                      # a component input, or a top-level system output
    linear: Linear
    connection: Connection           # the last connection of the path, for messages
    system_path: tuple[str, ...]     # the system holding it
    #: a value bound to the system input connector it comes from (SSP 1.0 lets every kind
    #: of system connector be parameterised), converted along the path: the input's start
    #: value where nothing outside feeds that connector
    bound: float | None = None


@dataclass
class FlatSystem:
    ssd: Ssd
    components: dict[tuple[str, ...], FlatComponent]
    connections: list[FlatConnection]

    def block_of(self, key: Key) -> str | None:
        flat = self.components.get(key[0])
        return flat.block if flat else None


class Flattener:
    """Collects the connectors and connections of every (sub)system, then traces them."""

    def __init__(self, archive: SspArchive, ssd: Ssd):
        self.archive, self.ssd = archive, ssd
        self.components: dict[tuple[str, ...], FlatComponent] = {}
        self.systems: dict[tuple[str, ...], System] = {}
        self.connectors: dict[Key, Connector] = {}
        self.incoming: dict[Key, tuple[Key, Connection, tuple[str, ...]]] = {}
        self.parameter_links: dict[Key, Connection] = {}    # component parameter connectors
        self.system_values: dict[Key, ParameterValue] = {}  # bound to system connectors

    def error(self, problem: str, connection: Connection | None = None, line=None):
        where = connection.element() if connection else None
        return SspError(self.archive.name, problem, member=self.ssd.member,
                        line=connection.line if connection else line, element=where)

    # -- collecting -------------------------------------------------------------------
    def collect(self, system: System, path: tuple[str, ...]) -> None:
        self.systems[path] = system
        for name, connector in system.connectors.items():
            self.connectors[(path, name)] = connector
        for name, element in system.elements.items():
            child = path + (name,)
            if isinstance(element, System):
                self.collect(element, child)
            else:
                self.components[child] = FlatComponent(block_name(child, self.components),
                                                       child, element)
                for cname, connector in element.connectors.items():
                    self.connectors[(child, cname)] = connector
        for connection in system.connections:
            start = self.key(path, connection.start_element, connection.start_connector,
                             connection)
            end = self.key(path, connection.end_element, connection.end_connector, connection)
            if self.role(path, start) == "sink" and self.role(path, end) == "source":
                connection = self.reversed(connection)      # written end-to-start
                start, end = end, start
            kind = self.connectors[end].kind
            if end[0] in self.components and kind == "parameter":
                self.check_parameter_link(start, end, connection)
                self.parameter_links[end] = connection
            elif end[0] in self.components and kind != "input":
                article = "an" if kind[0] in "aeiou" else "a"
                raise self.error(f"'{end[1]}' is {article} {kind} connector of component "
                                 f"'{end[0][-1]}'; a connection ends at an input", connection)
            if end in self.incoming:
                raise self.error(f"'{connection.end_connector}' is the end of two connections "
                                 f"(the other at line {self.incoming[end][1].line})", connection)
            self.incoming[end] = (start, connection, path)

    def role(self, path: tuple[str, ...], key: Key) -> str:
        """What a connector is to a connection of the system at ``path``: a ``source``
        (the system's own input or parameter, an element's output or calculated
        parameter) or a ``sink`` (the system's own output, an element's input or
        parameter)."""
        kind = self.connectors[key].kind
        if key[0] == path:
            return "sink" if kind == "output" else "source"
        return "source" if kind in ("output", "calculatedParameter") else "sink"

    def reversed(self, connection: Connection) -> Connection:
        """A connection written from its sink to its source (SSP 1.0: start and end "do
        not denote directionality"), turned around; a linear transformation (end = factor
        start + offset) becomes its inverse, since the data flow from end to start."""
        linear = connection.transformation
        if linear is not None:
            if linear.factor == 0:
                raise self.error("a connection written from its input to its output has a "
                                 "linear transformation of factor 0, which cannot be "
                                 "turned around", connection)
            linear = Linear(1.0 / linear.factor, -linear.offset / linear.factor)
        logging.getLogger("cosim.ssp").info(
            "%s: %s:%s: %s written from its input to its output: read the other way (SSP "
            "1.0: start and end do not denote direction)", self.archive.name,
            self.ssd.member, connection.line, connection.element())
        return Connection(connection.end_element, connection.end_connector,
                          connection.start_element, connection.start_connector, linear,
                          connection.suppress_unit_conversion, connection.line)

    def check_parameter_link(self, start: Key, end: Key, connection: Connection) -> None:
        """A component parameter connector is fed only by a system's parameter connector
        (its bound value); anything else would be a signal, which a parameter is not."""
        if start[0] in self.components or self.connectors[start].kind != "parameter":
            raise self.error(f"parameter connector '{end[1]}' of component '{end[0][-1]}' "
                             f"can only be connected from a system's parameter connector "
                             f"(its bound value), not from '{start[1]}' "
                             f"({self.connectors[start].kind})", connection)

    def key(self, path: tuple[str, ...], element: str | None, connector: str,
            connection: Connection) -> Key:
        owner = path if not element else path + (element,)
        if element and element not in self.systems[path].elements:
            raise self.error(f"no element '{element}' in system "
                             f"'{self.systems[path].name}' (elements: "
                             f"{', '.join(self.systems[path].elements) or 'none'})", connection)
        if (owner, connector) not in self.connectors:
            known = sorted(c for (o, c) in self.connectors if o == owner)
            where = f"element '{element}'" if element else f"system '{self.systems[path].name}'"
            raise self.error(f"{where} has no connector '{connector}' (its connectors: "
                             f"{', '.join(known) or 'none'})", connection)
        return owner, connector

    # -- tracing ----------------------------------------------------------------------
    def trace(self, end: Key) -> FlatConnection | None:
        """The source of ``end`` through system connectors, with the composed map; None
        where the path ends at a system connector connected to nothing further (legal SSP:
        the input keeps its start value, as an unconnected component input does)."""
        if end not in self.incoming:
            return None
        linear, seen, last = Linear(), {end}, self.incoming[end]
        path: list[tuple[Key, Key, Connection]] = []
        key = end
        while key in self.incoming:
            start, connection, _ = self.incoming[key]
            path.append((start, key, connection))
            if start[0] in self.components or start[0] == ():
                break
            if start in seen:
                raise self.error("the connections through system connectors form a cycle",
                                 connection)
            seen.add(start)
            key = start
        else:
            if self.connectors[path[-1][0]].kind == "parameter":
                raise self.error(f"system parameter connector '{path[-1][0][1]}' feeds an "
                                 f"input: parameter connectors feed only component parameter "
                                 f"connectors", path[-1][2])
            return None
        source = path[-1][0]
        unit = self.unit_of(source)
        for start, stop, connection in reversed(path):
            end_unit = self.unit_of(stop)
            if unit and end_unit and unit != end_unit and not connection.suppress_unit_conversion:
                linear = linear.then(self.conversion(unit, end_unit, connection))
            if end_unit:
                unit = end_unit
            if connection.transformation is not None:
                linear = linear.then(connection.transformation)
        return FlatConnection(source, end, linear, last[1], last[2])

    def bound_input(self, end: Key) -> tuple[ParameterValue, Linear] | None:
        """The value bound to a system input connector on the way to component input
        ``end`` (the outermost one where several are), and the map from it to ``end``
        (the unit conversions and transformations between), or None."""
        path: list[tuple[Key, Key, Connection]] = []
        key, seen, found = end, {end}, None
        while key in self.incoming:
            start, connection, _ = self.incoming[key]
            path.append((start, key, connection))
            if start in self.system_values and self.connectors[start].kind == "input":
                found = len(path)
            if start[0] in self.components or start in seen:
                break
            seen.add(start)
            key = start
        if found is None:
            return None
        value = self.system_values[path[found - 1][0]]
        if not isinstance(value.value, (int, float)) or isinstance(value.value, bool):
            return value, Linear()
        return value, self.composed(path[:found])

    def composed(self, path: list[tuple[Key, Key, Connection]]) -> Linear:
        """The unit conversions and transformations of ``path`` (end first), composed."""
        linear = Linear()
        unit = self.unit_of(path[-1][0])
        for start, stop, connection in reversed(path):
            end_unit = self.unit_of(stop)
            if unit and end_unit and unit != end_unit and not connection.suppress_unit_conversion:
                linear = linear.then(self.conversion(unit, end_unit, connection))
            if end_unit:
                unit = end_unit
            if connection.transformation is not None:
                linear = linear.then(connection.transformation)
        return linear

    def unit_of(self, key: Key) -> str | None:
        return self.connectors[key].unit

    def conversion(self, start: str, end: str, connection: Connection) -> Linear:
        units = self.ssd.units
        missing = [u for u in (start, end) if u not in units]
        if missing:
            raise self.error(f"unit '{missing[0]}' is not defined in the SSD's ssd:Units, "
                             f"so '{start}' cannot be converted to '{end}'", connection)
        a, b = units[start], units[end]
        if a.exponents != b.exponents:
            raise self.error(f"units '{start}' and '{end}' are of different dimensions",
                             connection)
        # value_SI = f_a v + o_a = f_b w + o_b  ->  w = (f_a / f_b) v + (o_a - o_b) / f_b
        return Linear(a.factor / b.factor, (a.offset - b.offset) / b.factor)

    # -- parameters -------------------------------------------------------------------
    def parameters(self) -> None:
        for path, flat in self.components.items():
            for value in flat.component.parameters:
                flat.parameters[value.name] = value
        for path in sorted(self.systems, key=len, reverse=True):     # innermost first
            for value in self.systems[path].parameters:
                found = self.parameter_target(path, value)
                if found is not None:
                    found[0].parameters[found[1]] = value
        self.link_parameters()

    def link_parameters(self) -> None:
        """Each connected component parameter connector takes the value bound to the system
        parameter connector it is connected from (through enclosing systems' parameter
        connectors). A connection rules over a binding where both give a value: the
        outermost connector with a bound value gives it, and it overrides the component's
        own bindings. No value bound along the way: none set."""
        for end in self.parameter_links:
            value, key, seen = None, end, {end}
            while key in self.incoming and self.incoming[key][0] not in seen:
                key = self.incoming[key][0]
                seen.add(key)
                value = self.system_values.get(key, value)
            if value is not None:
                self.components[end[0]].parameters[end[1]] = ParameterValue(
                    end[1], value.value, value.unit, value.member, value.line)

    def parameter_target(self, path: tuple[str, ...], value: ParameterValue):
        """The component and variable a system-level parameter name addresses; None (and a
        warning) for a name that matches no element: SSP 1.0 says such names are ignored."""
        system = self.systems[path]
        connector = system.connectors.get(value.name)
        if connector is not None and connector.kind in ("parameter", "input"):
            self.system_values[(path, value.name)] = value    # outer bindings come later
            return None
        for name, element in system.elements.items():
            if value.name.startswith(name + "."):
                rest = value.name[len(name) + 1:]
                if isinstance(element, System):
                    return self.parameter_target(path + (name,), replace(value, name=rest))
                return self.components[path + (name,)], rest
        problem = f"parameter '{value.name}' names no element of system '{system.name}' " \
                  f"(a system's parameters are <element>.<variable>; elements: " \
                  f"{', '.join(system.elements)})"
        if value.entry is not None:           # a mapping's target must name a parameter
            raise SspError(self.archive.name, f"mapping target: {problem}",
                           member=value.member, line=value.line, element=value.entry)
        ignored(SspError(self.archive.name, f"{problem}; ignored", member=value.member,
                         line=value.line, element=f'<Parameter name="{value.name}">'))
        return None


def ignored(problem: SspError) -> None:
    """Log a parameter value that SSP 1.0 says to ignore (it matches nothing)."""
    logging.getLogger("cosim.ssp").warning("%s", problem)


def block_name(path: tuple[str, ...], taken: dict) -> str:
    """The block a component becomes: its name, prefixed by its systems' below the top
    (``sub_plant``), made a valid block name."""
    name = re.sub(r"[^A-Za-z0-9_-]+", "_", "_".join(path)).strip("_") or "component"
    if not re.match(r"[A-Za-z_]", name):
        name = "_" + name
    used = {c.block for c in taken.values()}
    candidate, n = name, 2
    while candidate in used:
        candidate, n = f"{name}_{n}", n + 1
    return candidate


def flatten(archive: SspArchive, ssd: Ssd) -> FlatSystem:
    """The components of ``ssd`` and, for each connected component input and each
    top-level output, its source and composed map."""
    flattener = Flattener(archive, ssd)
    flattener.collect(ssd.system, ())
    flattener.parameters()
    connections = []
    for key in sorted(flattener.connectors, key=lambda k: (len(k[0]), k)):
        owner, name = key
        connector = flattener.connectors[key]
        sink = (owner in flattener.components and connector.kind == "input") or \
            (owner == () and connector.kind == "output")
        if sink:
            traced = flattener.trace(key)
            bound = flattener.bound_input(key) if owner in flattener.components else None
            if traced is not None:
                check_source(flattener, traced)
                connections.append(traced)
            if bound is not None and (traced is None or traced.source[0] == ()):
                value, linear = bound          # nothing feeds it, or only the top level
                start = value.value if linear.is_identity else \
                    linear.factor * float(value.value) + linear.offset
                if traced is not None:
                    traced.bound = start
                else:
                    flattener.components[owner].parameters[name] = ParameterValue(
                        name, start, None, value.member, value.line)
    return FlatSystem(ssd, flattener.components, connections)


def check_source(flattener: Flattener, traced: FlatConnection) -> None:
    """A traced signal starts at a component output or a top-level system input."""
    owner, name = traced.source
    kind = flattener.connectors[traced.source].kind
    wanted = "output" if owner in flattener.components else "input"
    if kind != wanted:
        what = "a component's" if owner in flattener.components else "the system's"
        raise flattener.error(f"'{name}' is {what} {kind} connector; a signal starts at a "
                              f"component output or a system input", traced.connection)
