"""modelDescription.xml (FMI 2.0 and 3.0) and buildDescription.xml for an exported group.

Variables follow the value-reference layout of ``cosim.codegen.c_emitter.model_header``: 0 time,
then parameters, inputs, outputs, states and (with Model Exchange) state derivatives.
Names: parameters ``<block>.<param>`` / ``<block>.<param>[i]``, ports
``<block>.<port>[i]``, states ``<block>.state[i]``, derivatives ``der(<block>.state[i])``;
a hybrid group's zero crossings ``<block>.<crossing>`` and discrete states
``<block>.discrete[k]`` (local, variability discrete: an importer can record them).
Output dependencies come from the symbols under each output's expression (element-wise,
so an importer learns exactly which outputs feed an input through); a sampled block's held
output is ``discrete`` and depends on what its expression at the instants reads.
"""
from __future__ import annotations

import datetime
import re
from dataclasses import dataclass
from typing import Iterable
from xml.sax.saxutils import quoteattr

from cosim.codegen.group_model import GroupModel
from cosim.codegen.symbolic import Expr, symbols_in


@dataclass(frozen=True)
class ExportOptions:
    """What to put in the FMU: FMI version ("2" or "3"), interfaces, identifier, GUID."""

    fmi_version: str
    model_exchange: bool
    co_simulation: bool
    identifier: str
    guid: str
    model_name: str
    description: str = ""
    stop_time: float | None = None
    #: fmi2/3GetDirectionalDerivative computed from the traced equations
    #: (cosim.codegen.c_jacobian): false only when an operation has no derivative rule
    directional_derivatives: bool = False
    generation_tool: str = "cosim"


def value_references(model: GroupModel) -> dict[str, int]:
    """First value reference of each kind of variable."""
    p = 1
    u = p + len(model.params)
    y = u + len(model.inputs)
    x = y + len(model.outputs)
    dx = x + len(model.states)
    z = dx + len(model.states)
    return {"time": 0, "p": p, "u": u, "y": y, "x": x, "dx": dx, "z": z,
            "d": z + len(crossings_of(model))}


def crossings_of(model: GroupModel) -> list:
    """The model's zero crossings (its event indicators), none for a model without."""
    return model.hybrid.crossings if model.hybrid is not None else []


def _held_exprs(model: GroupModel) -> dict[int, Expr]:
    """A hybrid group's held outputs: index of ``Symbol("yh", (j,))`` -> the expression
    evaluated at the discrete block's instants."""
    if model.hybrid is None:
        return {}
    return {h.offset + k: e for h in model.hybrid.held for k, e in enumerate(h.exprs)}


def is_held_output(expr: Expr, model: GroupModel) -> bool:
    """An output that changes only at events: it reads held outputs or discrete states
    and no input, state or time (a sampled block's output): variability discrete, so an
    importer holds it between communication points instead of extrapolating it."""
    kinds = {s.kind for s in symbols_in([expr])}
    return bool(kinds & {"yh", "d"}) and not kinds & {"u", "x", "time"}


def dependency_references(expr: Expr, model: GroupModel, with_states: bool) -> list[int]:
    """Value references of the knowns ``expr`` depends on: inputs, states (ME), time; a
    held output counts what its expression at the instants reads (a sampled block that
    feeds its input through: its output at an instant is computed from the input there)."""
    vr = value_references(model)
    refs = set()
    symbols = set(symbols_in([expr]))
    held = _held_exprs(model)
    for s in [s for s in symbols if s.kind == "yh" and s.index[0] in held]:
        symbols |= set(symbols_in([held[s.index[0]]]))
    for s in symbols:
        if s.kind == "u":
            refs.add(vr["u"] + s.index[0])
        elif s.kind == "x" and with_states:
            refs.add(vr["x"] + s.index[0])
        elif s.kind == "time":
            refs.add(vr["time"])
    return sorted(refs)


def units_of(model: GroupModel) -> list[str]:
    """The units the model's variables use, for <UnitDefinitions>."""
    return sorted({v.unit for v in [*model.params, *model.inputs, *model.outputs] if v.unit})


#: characters XML 1.0 cannot hold, not even escaped
NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _attrs(**values) -> str:
    """XML attributes; a character XML cannot hold (a control character) becomes U+FFFD,
    so the file is well-formed whatever a diagram's title holds."""
    return "".join(f" {k}={quoteattr(NOT_XML.sub(chr(0xFFFD), str(v)))}"
                   for k, v in values.items() if v is not None)


def _bool(value: bool) -> str:
    return "true" if value else "false"


def _num(value: float) -> str:
    return repr(float(value))


def _variables(model: GroupModel, me: bool) -> Iterable[tuple[int, dict, dict]]:
    """(value reference, common attributes, type attributes) of every variable, in order."""
    vr = value_references(model)
    yield 0, dict(name="time", causality="independent", variability="continuous",
                  description="time"), dict(unit="s")
    for k, p in enumerate(model.params):
        yield vr["p"] + k, dict(name=p.name, causality="parameter",
                                variability="fixed" if p.fixed else "tunable", initial="exact",
                                description=p.doc or None), dict(start=_num(p.value),
                                                                 unit=p.unit or None)
    for k, s in enumerate(model.inputs):
        yield vr["u"] + k, dict(name=s.name, causality="input", variability="continuous"), \
            dict(start="0.0", unit=s.unit or None)
    for k, s in enumerate(model.outputs):
        held = is_held_output(model.output_exprs[k], model)
        yield vr["y"] + k, dict(name=s.name, causality="output",
                                variability="discrete" if held else "continuous",
                                initial="calculated"), dict(unit=s.unit or None)
    for k, s in enumerate(model.states):
        start = model.state_start[k]
        value = start.value if start.op == "const" else model.params[start.value.index[0]].value
        yield vr["x"] + k, dict(name=s.name, causality="local", variability="continuous",
                                initial="exact", description="state"), dict(start=_num(value))
    if me:
        for k, s in enumerate(model.states):
            yield vr["dx"] + k, dict(name=f"der({s.name})", causality="local",
                                     variability="continuous", initial="calculated"), \
                dict(derivative=vr["x"] + k)
    for k, c in enumerate(crossings_of(model)):
        yield vr["z"] + k, dict(name=f"{c.block}.{c.name}", causality="local",
                                variability="continuous", initial="calculated",
                                description=f"zero crossing ({c.direction}): the event "
                                            f"indicator of on_event '{c.name}'"), {}
    for k, name in enumerate(model.hybrid.discrete_names if model.hybrid is not None else []):
        yield vr["d"] + k, dict(name=name, causality="local", variability="discrete",
                                initial="calculated",
                                description="discrete state (after the updates at the last "
                                            "instant reached)"), {}


def _header(options: ExportOptions, version: str, token: str) -> str:
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription'
            + _attrs(fmiVersion=version, modelName=options.model_name, **{token: options.guid},
                     description=options.description or None,
                     generationTool=options.generation_tool, generationDateAndTime=stamp,
                     variableNamingConvention="structured") )


def _experiment(model: GroupModel, options: ExportOptions) -> str:
    return ("  <DefaultExperiment" + _attrs(startTime="0.0", stopTime=None if options.stop_time
                                             is None else _num(options.stop_time),
                                             stepSize=_num(model.step)) + "/>")


def _units_logging_experiment(model: GroupModel, options: ExportOptions) -> list[str]:
    """The elements FMI 2 and FMI 3 write alike: units, log categories, default experiment."""
    units = "".join(f"\n    <Unit name={quoteattr(u)}/>" for u in ["s"] + units_of(model))
    return ["  <UnitDefinitions>" + units + "\n  </UnitDefinitions>",
            '  <LogCategories>\n    <Category name="logStatusError"/>\n  </LogCategories>',
            _experiment(model, options)]


def model_description_fmi2(model: GroupModel, options: ExportOptions,
                           sources: list[str]) -> str:
    """modelDescription.xml for FMI 2.0."""
    me, cs = options.model_exchange, options.co_simulation
    files = "".join(f'\n      <File name="{f}"/>' for f in sources)
    flags = dict(modelIdentifier=options.identifier, canGetAndSetFMUstate="true",
                 canSerializeFMUstate="true",
                 providesDirectionalDerivative=_bool(options.directional_derivatives))
    lines = [_header(options, "2.0", "guid")
             + _attrs(numberOfEventIndicators=str(len(crossings_of(model)) if me else 0)) + ">"]
    if me:
        lines.append(f"  <ModelExchange{_attrs(**flags, completedIntegratorStepNotNeeded='true')}>"
                     f"\n    <SourceFiles>{files}\n    </SourceFiles>\n  </ModelExchange>")
    if cs:
        lines.append(f"  <CoSimulation{_attrs(**flags, canHandleVariableCommunicationStepSize='true', canInterpolateInputs='false', maxOutputDerivativeOrder='0')}>"
                     f"\n    <SourceFiles>{files}\n    </SourceFiles>\n  </CoSimulation>")
    lines += _units_logging_experiment(model, options)
    lines.append("  <ModelVariables>")
    index_of = {}
    variables = list(_variables(model, me))
    for index, (vr, _, _) in enumerate(variables, start=1):
        index_of[vr] = index
    for vr, common, typed in variables:
        if "derivative" in typed:       # FMI 2: the state's ScalarVariable index, not its vr
            typed = dict(typed, derivative=index_of[typed["derivative"]])
        lines.append(f"    <ScalarVariable{_attrs(valueReference=vr, **common)}>"
                     f"<Real{_attrs(**typed)}/></ScalarVariable>")
    lines.append("  </ModelVariables>\n  <ModelStructure>")
    vr = value_references(model)

    def unknown(ref: int, expr: Expr | None) -> str:
        deps = "" if expr is None else _attrs(dependencies=" ".join(
            str(index_of[d]) for d in dependency_references(expr, model, me)))
        return f'      <Unknown index="{index_of[ref]}"{deps}/>'

    outputs = [unknown(vr["y"] + k, e) for k, e in enumerate(model.output_exprs)]
    lines += ["    <Outputs>", *outputs, "    </Outputs>"] if outputs else []
    if me and model.states:
        lines += ["    <Derivatives>", *[unknown(vr["dx"] + k, e) for k, e in
                                         enumerate(model.derivative_exprs)], "    </Derivatives>"]
    initial = [unknown(vr["y"] + k, None) for k in range(len(model.outputs))]
    if me:
        initial += [unknown(vr["dx"] + k, None) for k in range(len(model.states))]
    lines += ["    <InitialUnknowns>", *initial, "    </InitialUnknowns>"] if initial else []
    lines.append("  </ModelStructure>\n</fmiModelDescription>\n")
    return "\n".join(lines)


def model_description_fmi3(model: GroupModel, options: ExportOptions) -> str:
    """modelDescription.xml for FMI 3.0."""
    me, cs = options.model_exchange, options.co_simulation
    flags = dict(modelIdentifier=options.identifier, canGetAndSetFMUState="true",
                 canSerializeFMUState="true",
                 providesDirectionalDerivatives=_bool(options.directional_derivatives))
    lines = [_header(options, "3.0", "instantiationToken") + ">"]
    if me:
        lines.append(f"  <ModelExchange{_attrs(**flags, needsCompletedIntegratorStep='false')}/>")
    if cs:
        lines.append(f"  <CoSimulation{_attrs(**flags, canHandleVariableCommunicationStepSize='true', hasEventMode='false', providesIntermediateUpdate='false', maxOutputDerivativeOrder='0')}/>")
    lines += _units_logging_experiment(model, options)
    lines.append("  <ModelVariables>")
    for vr, common, typed in _variables(model, me):
        lines.append(f"    <Float64{_attrs(valueReference=vr, **common, **typed)}/>")
    lines.append("  </ModelVariables>\n  <ModelStructure>")
    vr = value_references(model)
    for k, e in enumerate(model.output_exprs):
        deps = " ".join(map(str, dependency_references(e, model, me)))
        lines.append(f'    <Output valueReference="{vr["y"] + k}" dependencies="{deps}"/>')
    if me:
        for k, e in enumerate(model.derivative_exprs):
            deps = " ".join(map(str, dependency_references(e, model, me)))
            lines.append(f'    <ContinuousStateDerivative valueReference="{vr["dx"] + k}" '
                         f'dependencies="{deps}"/>')
    for k in range(len(model.outputs)):
        lines.append(f'    <InitialUnknown valueReference="{vr["y"] + k}"/>')
    if me:
        for k in range(len(model.states)):
            lines.append(f'    <InitialUnknown valueReference="{vr["dx"] + k}"/>')
        for k in range(len(crossings_of(model))):
            lines.append(f'    <EventIndicator valueReference="{vr["z"] + k}"/>')
    lines.append("  </ModelStructure>\n</fmiModelDescription>\n")
    return "\n".join(lines)


def build_description_fmi3(identifier: str, sources: list[str]) -> str:
    """sources/buildDescription.xml for FMI 3.0."""
    files = "".join(f'\n      <SourceFile name="{f}"/>' for f in sources)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
            f'  <BuildConfiguration modelIdentifier="{identifier}">\n'
            f'    <SourceFileSet language="C99">{files}\n    </SourceFileSet>\n'
            '  </BuildConfiguration>\n</fmiBuildDescription>\n')
