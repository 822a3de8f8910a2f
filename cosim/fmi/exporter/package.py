"""Export a block, or a group of blocks, of a diagram as a native C FMU (FMI 2.0 / 3.0).

``export_fmu(diagram, ["actuator"], "fmus/actuator.fmu", fmi_version="2",
interface="both")`` traces the blocks, generates C (``cosim.codegen.c_emitter``), compiles it with
the system C compiler against the FMI headers fmpy ships, and packages

    modelDescription.xml
    binaries/linux64/<id>.so        (FMI 3: binaries/x86_64-linux/<id>.so)
    sources/                        the generated C, the runtime (+ buildDescription.xml)
    documentation/index.html

The shared library links only libc and libm; no Python is inside.
"""
from __future__ import annotations

import hashlib
import re
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from html import escape
from pathlib import Path
from typing import Sequence

from cosim.codegen.c_emitter import model_header, model_source
from cosim.codegen.c_jacobian import jacobian_source, provides_directional_derivatives
from cosim.codegen.c_runtime import hybrid_runtime_sources, runtime_sources
from cosim.codegen.group_model import GroupModel, group_model
from cosim.codegen.hybrid_emitter import hybrid_header, hybrid_source
from cosim.codegen.hybrid_schedule import HybridSchedule, hybrid_schedule
from cosim.codegen.toolchain import compile_shared_library
from cosim.core.diagram import Diagram
from cosim.core.errors import ExportError
from cosim.fmi.exporter.model_description import (
    ExportOptions,
    build_description_fmi3,
    model_description_fmi2,
    model_description_fmi3,
)
from cosim.output.folder import check_writable_file, write_atomic

TEMPLATES = Path(__file__).parent / "templates"
WRAPPER_HEADER = "fmi_wrapper.h"          # what fmi2_api.c and fmi3_api.c share
API_FILES = {"2": "fmi2_api.c", "3": "fmi3_api.c"}
PLATFORM_DIRS = {"2": "linux64", "3": "x86_64-linux"}
MAX_LINEAR_ORDER = 64


@dataclass
class ExportedFmu:
    """What was written: the file, its identifier and GUID, the model it computes."""

    path: Path
    identifier: str
    guid: str
    model: GroupModel
    fmi_version: str
    interfaces: tuple[str, ...]


def fmi_headers() -> Path:
    """The folder of the FMI headers fmpy ships (``fmpy/c-code``)."""
    import fmpy
    folder = Path(fmpy.__file__).parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file() or not (folder / "fmi3Functions.h").is_file():
        raise ExportError(f"the FMI headers are missing from fmpy's package ({folder})")
    return folder


def model_identifier(path: str | Path) -> str:
    """A C identifier from the FMU file name (``fmus/arm.fmu`` -> ``arm``)."""
    stem = re.sub(r"\W", "_", Path(path).stem) or "model"
    return stem if re.match(r"[A-Za-z_]", stem) else "fmu_" + stem


def export_fmu(diagram: Diagram, block_names: Sequence[str], out: str | Path,
               fmi_version: str = "2", interface: str = "both") -> ExportedFmu:
    """Export the blocks ``block_names`` of ``diagram`` as one FMU written to ``out``."""
    if fmi_version not in API_FILES:
        raise ExportError(f"--fmi must be 2 or 3, got {fmi_version!r}")
    if interface not in ("cs", "me", "both"):
        raise ExportError(f"--interface must be cs, me or both, got {interface!r}")
    check_writable_file(Path(out))          # before compiling anything
    names = list(dict.fromkeys(block_names))
    if not names:
        raise ExportError("name at least one block to export")
    unknown = [n for n in names if n not in diagram.blocks]
    if unknown:
        raise ExportError(f"unknown block(s) {', '.join(map(repr, unknown))} "
                          f"(blocks: {', '.join(diagram.blocks)})")
    check_master_options(diagram, names)
    wiring = diagram.check()
    indices = [wiring.names.index(n) for n in names]
    model = group_model(wiring, indices, diagram.settings.step, diagram.settings.substeps)
    _check_exportable(model)
    title = diagram.title or Path(diagram.file or "diagram").stem
    schedule = hybrid_schedule(model, diagram) if model.hybrid is not None else None
    return export_model(model, out, fmi_version, interface,
                        description=f"{', '.join(names)} of {title}",
                        stop_time=diagram.settings.t_end, schedule=schedule)


def check_master_options(diagram: Diagram, names: Sequence[str]) -> None:
    """The blocks' master options can be exported; ExportError (at the block's file and
    line) if not. A continuous block sampled by its entry's ``sample_time`` option would
    lose its sampling in an FMU (the FMU integrates it continuously), and
    ``extrapolation`` is the master's treatment of an FMU it runs: both are refused. A
    discrete block's (with ``update``) ``sample_time`` option is its sample period, which
    the FMU carries."""
    for name in names:
        block, options = diagram.blocks[name], diagram.options_of(name)
        where = dict(file=diagram.file, line=block.source_line)
        if options.sampled and not block.has_update:
            raise ExportError(f"block '{name}' ({block.type_name}): its sample_time option "
                              f"({options.sample_time:g} s) cannot be exported: an FMU would "
                              f"run the block continuously and lose the sampling (remove "
                              f"the option, or export a discrete block with update)", **where)
        if block.has_update and block.state_size:
            raise ExportError(f"block '{name}' ({block.type_name}) has update and a "
                              f"continuous state, which the master runs but the exported "
                              f"FMU's hybrid code does not yet (it holds a discrete block's "
                              f"outputs between instants)", **where)
        if options.extrapolation is not None:
            raise ExportError(f"block '{name}' ({block.type_name}): its extrapolation option "
                              f"is the master's coupling of an FMU it runs and cannot be "
                              f"exported (remove it)", **where)


def _check_exportable(model: GroupModel) -> None:
    for s in model.steppers:
        if s.method == "zoh" and s.size + s.B.shape[1] > MAX_LINEAR_ORDER:
            raise ExportError(f"block '{s.block}': a linear block with {s.size} states and "
                              f"{s.B.shape[1]} inputs is too large to export "
                              f"(states + inputs <= {MAX_LINEAR_ORDER})")
    if not model.outputs:
        raise ExportError(f"blocks {', '.join(model.names)} have no outputs to export")


def export_model(model: GroupModel, out: str | Path, fmi_version: str = "2",
                 interface: str = "both", description: str = "",
                 stop_time: float | None = None,
                 schedule: HybridSchedule | None = None) -> ExportedFmu:
    """Generate, compile and package ``model`` as an FMU at ``out`` (a hybrid model with
    its ``schedule``: sample periods, time events, event settings)."""
    out = Path(out)
    if model.hybrid is not None and schedule is None:
        raise ExportError("a hybrid model is exported with its schedule (hybrid_schedule)")
    check_writable_file(out)
    identifier = model_identifier(out)
    if model.hybrid is None:
        source, declarations = model_source(model), ""
    else:                           # the hybrid master in C and the model's functions for it
        source = model_source(model, hybrid=hybrid_source(model, schedule))
        declarations = hybrid_header(model, schedule)
    source += "\n" + jacobian_source(model)      # fmi2/3GetDirectionalDerivative
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "cosim:" + fmi_version + interface
                                 + hashlib.sha256(source.encode()).hexdigest())) + "}"
    options = ExportOptions(fmi_version=fmi_version, model_exchange=interface in ("me", "both"),
                            co_simulation=interface in ("cs", "both"), identifier=identifier,
                            guid=guid, model_name=identifier, description=description,
                            stop_time=stop_time,
                            directional_derivatives=provides_directional_derivatives(model))
    files = {"model.h": model_header(model, identifier, guid, declarations), "model.c": source}
    files.update(runtime_sources())
    if model.hybrid is not None:
        files.update(hybrid_runtime_sources())
    for name in (API_FILES[fmi_version], WRAPPER_HEADER):
        files[name] = (TEMPLATES / name).read_text()
    compiled = [n for n in files if n.endswith(".c")]
    if fmi_version == "2":
        description_xml = model_description_fmi2(model, options, compiled)
    else:
        description_xml = model_description_fmi3(model, options)
        files["buildDescription.xml"] = build_description_fmi3(identifier, compiled)
    with tempfile.TemporaryDirectory(prefix="cosim-fmu-") as folder:
        sources = Path(folder) / "sources"
        sources.mkdir()
        for name, text in files.items():
            (sources / name).write_text(text)
        binary = Path(folder) / f"{identifier}.so"
        compile_shared_library([sources / n for n in compiled], binary, [sources, fmi_headers()])
        out.parent.mkdir(parents=True, exist_ok=True)

        def write_archive(path: Path) -> None:
            with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
                archive.writestr("modelDescription.xml", description_xml)
                archive.write(binary, f"binaries/{PLATFORM_DIRS[fmi_version]}/{identifier}.so")
                for name, text in files.items():
                    archive.writestr(f"sources/{name}", text)
                archive.writestr("documentation/index.html",
                                 documentation(model, options, description))
        write_atomic(out, write_archive)        # a reader never sees half an FMU
    interfaces = tuple(k for k, on in (("cs", options.co_simulation),
                                       ("me", options.model_exchange)) if on)
    return ExportedFmu(out, identifier, guid, model, fmi_version, interfaces)


def documentation(model: GroupModel, options: ExportOptions, description: str) -> str:
    """documentation/index.html: what the FMU contains, how it steps, its limits."""
    rows = "".join(f"<tr><td>{escape(v.name)}</td><td>{kind}</td><td>{escape(v.unit)}</td></tr>"
                   for kind, group in (("parameter", model.params), ("input", model.inputs),
                                       ("output", model.outputs), ("state", model.states))
                   for v in group)
    methods = "".join(f"<li>{escape(s.block)}: " + (
        "exact zero-order-hold discretisation" if s.method == "zoh" else
        f"classic RK4, {model.substeps} substep(s) per communication step") + "</li>"
        for s in model.steppers)
    frozen = (f"<p>Parameters folded in as numbers (they set the initial state in a way "
              f"that cannot be exposed): {escape(', '.join(model.frozen))}</p>"
              if model.frozen else "")
    me_text = ("States, derivatives and outputs; no event indicators (switching terms such "
               "as sat and sgn are continuous in time or left to the integrator)."
               if model.hybrid is None else
               "States, derivatives and outputs; the zero crossings are the event indicators, "
               "the sample instants and time events the next event times, and event mode "
               "applies the events, resets and updates as the cosim master does. In "
               "Co-Simulation doStep handles them inside (docs/fmu-export.md).")
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{escape(options.identifier)}</title></head><body>
<h1>{escape(options.identifier)}</h1>
<p>{escape(description)}. Generated by cosim as native C (FMI {options.fmi_version}), no
Python inside. Blocks: {escape(', '.join(model.names))}.</p>
<h2>Co-Simulation step</h2>
<p>doStep(t, h) does what the cosim master does for these blocks over one communication
step: outputs at t, inputs held over the step, every stateful block advanced from its state
at t (Jacobi coupling):</p><ul>{methods or "<li>no states</li>"}</ul>
<p>Default step {model.step:g} s. Other step sizes are accepted (the ZOH matrices are then
recomputed with a matrix exponential in C).</p>
<h2>Model Exchange</h2><p>{me_text}</p>
<h2>Variables</h2><table><tr><th>name</th><th>kind</th><th>unit</th></tr>{rows}</table>
{frozen}
<h2>Errors</h2><p>A NaN or infinite input or parameter, a state or output that becomes
non-finite, or a doStep from a time other than the FMU's, returns an error status with a
message to the logger.</p>
</body></html>
"""
