"""Reading an FMU file and mapping its scalar variables to a block's vector ports.

``open_fmu(path)`` checks the file (exists, is a zip, has a valid FMI 2.0 / 3.0
modelDescription.xml) and returns an ``FmuFile``; ``FmuFile.ports(...)`` checks a YAML
mapping ``{port: [variable, ...]}`` against the variables' causality and type, and
``FmuFile.feedthrough(...)`` reads which output ports depend directly on which input ports
from the ModelStructure. Every problem is an ``FmuError`` naming the file.
"""
from __future__ import annotations

import logging
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import fmpy
from fmpy.model_description import ModelDescription, ModelVariable, read_model_description

from cosim.core.errors import FmuError
from cosim.fmi.importer.adapters import adapter_for
from cosim.fmi.importer.screening import screened_model_description
from cosim.fmi.importer.values import PORT_TYPES, check_port_type, parameter_value

INTERFACES = {"cs": "Co-Simulation", "me": "Model Exchange"}
SETTABLE_CAUSALITIES = ("parameter", "input", "structuralParameter")


@dataclass(frozen=True)
class PortMap:
    """A block port and the FMU variables behind it, in element order."""

    name: str
    variables: tuple[ModelVariable, ...]
    size: int
    unit: str = ""
    counts: tuple[int, ...] = ()        # elements of each variable (FMI 3 arrays: more than 1)

    @property
    def value_references(self) -> list[int]:
        return [v.valueReference for v in self.variables]

    def elements(self) -> list[tuple[ModelVariable, str]]:
        """(variable, element name) of each element in port order: 'x' or 'x[2]'."""
        counts = self.counts or (1,) * len(self.variables)
        return [(v, v.name if n == 1 and not v.dimensions else f"{v.name}[{k + 1}]")
                for v, n in zip(self.variables, counts) for k in range(n)]


class FmuFile:
    """A checked FMU file: its model description and what the file contains."""

    def __init__(self, path: Path, description: ModelDescription, names: Sequence[str],
                 problems: Sequence[str] = ()):
        self.path = path
        #: what fmpy's validation of modelDescription.xml found (warned about, not refused,
        #: unless strict)
        self.problems = list(problems)
        self.description = description
        self.names = list(names)
        self.version = description.fmiMajorVersion
        self.variables = {v.name: v for v in description.modelVariables}
        #: structural parameters set in the YAML, sizing arrays (``array_sizes``; before
        #: ``ports`` and ``state_count``)
        self.structural: dict[str, int] = {}

    # -- errors ---------------------------------------------------------------------------
    def error(self, problem: str) -> FmuError:
        return FmuError(f"FMU {self.path}: {problem}")

    # -- interfaces and binaries ----------------------------------------------------------
    def interfaces(self) -> list[str]:
        """The interfaces the FMU offers: 'cs' and/or 'me'."""
        d = self.description
        return [k for k, present in (("cs", d.coSimulation), ("me", d.modelExchange)) if present]

    def choose_interface(self, asked: str | None) -> str:
        """``asked`` if the FMU offers it; by default cs when available, else me."""
        offered = self.interfaces()
        if not offered:
            if getattr(self.description, "scheduledExecution", None) is not None:
                raise self.error("offers only Scheduled Execution, which cosim does not run "
                                 "(it needs Co-Simulation or Model Exchange)")
            raise self.error("offers neither Co-Simulation nor Model Exchange")
        if asked is None:
            return offered[0]
        if asked not in offered:
            have = " and ".join(INTERFACES[k] for k in offered)
            raise self.error(f"has no {INTERFACES[asked]} interface (it offers {have}); "
                             f"set interface: {offered[0]}")
        return asked

    def model_identifier(self, interface: str) -> str:
        d = self.description
        return (d.coSimulation if interface == "cs" else d.modelExchange).modelIdentifier

    def binary_folder(self) -> str:
        """The binaries/ folder of this platform (its name differs between FMI 2 and 3)."""
        return adapter_for(self.version).platform

    def check_binary(self, interface: str) -> None:
        """Raise unless the FMU has a shared library for this platform and interface."""
        wanted = (f"binaries/{self.binary_folder()}/{self.model_identifier(interface)}"
                  f"{fmpy.sharedLibraryExtension}")
        if wanted in self.names:
            return
        platforms = sorted({n.split("/")[1] for n in self.names
                            if n.startswith("binaries/") and n.count("/") >= 2})
        has = ", ".join(platforms) if platforms else "none"
        raise self.error(f"has no binary for this platform ({wanted} is missing; binaries "
                         f"for: {has})")

    # -- port mappings --------------------------------------------------------------------
    def default_mapping(self, causality: str) -> dict[str, list[str]]:
        """One port per numeric or Boolean variable of ``causality`` (an FMI 3 array: one
        vector port), named after the variable."""
        return {_port_name(v.name): [v.name] for v in self.description.modelVariables
                if v.causality == causality and v.type in PORT_TYPES}

    def ports(self, mapping: Any, causality: str, what: str) -> list[PortMap]:
        """Check ``{port: [variable, ...]}`` (``what`` is 'inputs' or 'outputs')."""
        if not isinstance(mapping, Mapping):
            raise self.error(f"'{what}' must map port names to lists of {causality} "
                             f"variables, got {mapping!r}")
        result = []
        for port, names in mapping.items():
            if isinstance(names, str):
                names = [names]
            if not isinstance(port, str) or not re.fullmatch(r"[A-Za-z_]\w*", port):
                raise self.error(f"'{what}': port name {port!r} must be an identifier")
            if not isinstance(names, list) or not names:
                raise self.error(f"'{what}.{port}' must be a non-empty list of variable names")
            variables = tuple(self._mapped(port, name, causality) for name in names)
            units = {v.unit or (v.declaredType.unit if v.declaredType else None) or ""
                     for v in variables}
            counts = tuple(self.element_count(v) for v in variables)
            result.append(PortMap(port, variables, sum(counts),
                                  units.pop() if len(units) == 1 else "", counts))
        return result

    def recorded_ports(self, names: Any, taken: Sequence[str]) -> list[PortMap]:
        """The block's ``record: [variable, ...]``: one output port per variable, of any
        causality (locals, parameters, derivatives such as ``der(h)``), named after it
        (``der(h)`` -> ``der_h_``); ``taken``: the port names already used."""
        if isinstance(names, str):
            names = [names]
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise self.error(f"'record' must be a list of variable names, got {names!r}")
        result, used = [], set(taken)
        for name in names:
            variable = self.variables.get(name)
            if variable is None:
                raise self.error(f"record: no variable '{name}'")
            try:
                check_port_type(variable.type, _port_name(name), name)
            except ValueError as error:
                raise self.error(f"record: {error}") from None
            port = _port_name(name)
            if port in used:
                raise self.error(f"record: '{name}' would be port '{port}', which the block "
                                 f"already has (an output is recorded without 'record')")
            used.add(port)
            unit = variable.unit or (variable.declaredType.unit if variable.declaredType
                                     else None) or ""
            result.append(PortMap(port, (variable,), self.element_count(variable), unit,
                                  (self.element_count(variable),)))
        return result

    def _mapped(self, port: str, name: Any, causality: str) -> ModelVariable:
        variable = self.variables.get(name) if isinstance(name, str) else None
        if variable is None:
            near = [n for n, v in self.variables.items() if v.causality == causality]
            raise self.error(f"port '{port}': no variable '{name}' (its {causality}s: "
                             f"{', '.join(near) or 'none'})")
        if variable.causality != causality:
            raise self.error(f"port '{port}': variable '{name}' has causality "
                             f"'{variable.causality}', expected '{causality}'")
        try:
            check_port_type(variable.type, port, name)
        except ValueError as error:
            raise self.error(str(error)) from None
        return variable

    def element_count(self, variable: ModelVariable) -> int:
        """Scalars in a variable: 1, or the product of an FMI 3 array's dimensions (a
        dimension given by a structural parameter: its value from the YAML, else its
        start)."""
        count = 1
        for dimension in variable.dimensions or ():
            if dimension.start is not None:
                count *= int(dimension.start)
                continue
            size = dimension.variable
            if size is not None and size.name in self.structural:
                count *= self.structural[size.name]
            elif size is not None and size.start is not None:
                count *= int(size.start)
            else:
                raise self.error(f"variable '{variable.name}' has a dimension of unknown size")
        return count

    def state_count(self) -> int:
        """Continuous state elements: each derivative's elements (an array: several)."""
        return sum(self.element_count(u.variable) for u in self.description.derivatives)

    def undeclared_outputs(self) -> list[str]:
        """The outputs whose ModelStructure entry lists no dependencies attribute (FMI 2.0:
        they depend on every input)."""
        declared = {u.variable.name for u in self.description.outputs
                    if u.variable is not None and u.dependencies is not None}
        return [v.name for v in self.description.modelVariables
                if v.causality == "output" and v.name not in declared]

    def feedthrough(self, inputs: Sequence[PortMap], outputs: Sequence[PortMap],
                    interface: str, undeclared_all: bool = True) -> dict[str, list[str]]:
        """Per output port, the input ports it depends on directly (ModelStructure); an
        output listing no dependencies depends on every input (``undeclared_all``, as FMI
        2.0 says) or on none."""
        declared = {u.variable.name: u.dependencies for u in self.description.outputs
                    if u.variable is not None}
        by_variable = {v.name: p.name for p in inputs for v in p.variables}
        result = {}
        for port in outputs:
            deps: set[str] = set()
            for variable in port.variables:
                listed = declared.get(variable.name)
                if listed is None:          # no dependencies attribute: depends on all knowns
                    if undeclared_all:
                        deps.update(p.name for p in inputs)
                else:
                    deps.update(by_variable[d.name] for d in listed if d.name in by_variable)
            result[port.name] = [p.name for p in inputs if p.name in deps]
        return result

    # -- start values ---------------------------------------------------------------------
    def start_values(self, values: Any) -> list[tuple[ModelVariable, Any]]:
        """Check ``{variable: value}`` from the YAML ``parameters``: settable, right type."""
        if not isinstance(values, Mapping):
            raise self.error(f"'parameters' must map variable names to values, got {values!r}")
        result = []
        for name, value in values.items():
            variable = self.variables.get(name)
            if variable is None:
                raise self.error(f"parameters: no variable '{name}' (its parameters: "
                                 f"{', '.join(self._settable_names()) or 'none'})")
            if not _settable(variable):
                raise self.error(f"parameters: variable '{name}' (causality "
                                 f"'{variable.causality}', variability '{variable.variability}'"
                                 f") cannot be given a start value")
            result.append((variable, self._start_value(variable, value)))
        return result

    def _start_value(self, variable: ModelVariable, value: Any) -> Any:
        try:
            typed = parameter_value(variable.type, self.version, variable.name, value)
        except ValueError as error:
            raise self.error(f"parameters: {error}") from None
        if variable.causality == "structuralParameter" and self._sizes_an_array(variable):
            if isinstance(typed, bool) or not isinstance(typed, int) or typed < 1:
                raise self.error(f"parameters: structural parameter '{variable.name}' gives "
                                 f"an array's size: it must be a positive integer, got "
                                 f"{value!r}")
        return typed

    def array_sizes(self, start_values: list[tuple[ModelVariable, Any]]) -> dict[str, int]:
        """The structural parameters among checked start values that size an array."""
        return {variable.name: value for variable, value in start_values
                if variable.causality == "structuralParameter" and self._sizes_an_array(variable)}

    def _sizes_an_array(self, parameter: ModelVariable) -> bool:
        return any(d.variable is parameter for v in self.description.modelVariables
                   for d in v.dimensions or ())

    def _settable_names(self) -> list[str]:
        return [v.name for v in self.description.modelVariables if _settable(v)]


def _settable(variable: ModelVariable) -> bool:
    if variable.variability == "constant":
        return False
    return variable.causality in SETTABLE_CAUSALITIES or variable.initial in ("exact", "approx")


def _port_name(variable: str) -> str:
    name = re.sub(r"\W", "_", variable)
    return name if re.match(r"[A-Za-z_]", name) else "_" + name


def open_fmu(path: str | Path, strict: bool = False) -> FmuFile:
    """Open and check an FMU file; raise ``FmuError`` naming it and what is wrong. A
    modelDescription.xml that fmpy's validation finds problems in (schema, structure) is
    read anyway, the problems logged as a warning and kept in ``FmuFile.problems``, as
    fmpy and the other tools run such FMUs; ``strict``: refused instead."""
    path = Path(path)
    if not path.is_file():
        raise FmuError(f"FMU {path}: file not found" if not path.exists()
                       else f"FMU {path}: is not a file")
    if not zipfile.is_zipfile(path):
        raise FmuError(f"FMU {path}: is not an FMU (not a zip archive)")
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
            if "modelDescription.xml" not in names:
                raise FmuError(f"FMU {path}: has no modelDescription.xml")
            version = _fmi_version(path, screened_model_description(path, archive))
    except zipfile.BadZipFile as error:
        raise FmuError(f"FMU {path}: is not a valid zip archive ({error})")
    if version == "1.0":
        raise FmuError(f"FMU {path}: is an FMI 1.0 FMU; only FMI 2.0 and 3.0 are supported")
    if version != "2.0" and not version.startswith("3."):
        raise FmuError(f"FMU {path}: unsupported fmiVersion '{version}' (expected 2.0 or 3.0)")
    problems: list[str] = []
    try:
        description = read_model_description(str(path), validate=True)
    except Exception as error:          # fmpy raises ValidationError, lxml or plain errors
        problems = _problems(error)
        if strict:
            raise _invalid(path, problems, " (strict)")
        try:
            description = read_model_description(str(path), validate=False)
        except Exception as unreadable:
            raise _invalid(path, _problems(unreadable), "")
        _warn_once(path, problems)
    return FmuFile(path, description, names, problems)


def _problems(error: Exception) -> list[str]:
    return [str(p) for p in getattr(error, "problems", None) or [str(error)]]


def _invalid(path: Path, problems: list[str], why: str) -> FmuError:
    more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
    return FmuError(f"FMU {path}: invalid modelDescription.xml{why}: {problems[0]}{more}")


#: FMU files whose validation problems were warned about in this process
_WARNED: set[str] = set()


def _warn_once(path: Path, problems: list[str]) -> None:
    """Log the validation problems as a warning, once per file in a process."""
    key = str(path.resolve())
    if key in _WARNED:
        return
    _WARNED.add(key)
    more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
    logging.getLogger("cosim.fmu").warning(
        "FMU %s: modelDescription.xml does not validate: %s%s; run anyway, as fmpy does "
        "(strict: true on the block, or cosim validate --strict, refuses it)",
        path, problems[0], more)


def _fmi_version(path: Path, xml: bytes) -> str:
    from xml.etree import ElementTree

    try:
        root = ElementTree.fromstring(xml)
    except ElementTree.ParseError as error:
        raise FmuError(f"FMU {path}: invalid modelDescription.xml: {error}")
    version = root.get("fmiVersion")
    if root.tag != "fmiModelDescription" or version is None:
        raise FmuError(f"FMU {path}: invalid modelDescription.xml: no <fmiModelDescription "
                       f"fmiVersion=...> root element")
    return version
