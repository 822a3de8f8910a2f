"""cosim: block-diagram co-simulation with native FMU export.

    import cosim
    diagram = cosim.load("diagrams/figure2.yaml", {"vsc.phi": 10})
    results = cosim.run(diagram)
    results["plant.q"], results.summary["metrics"]

The names below are the public API. The block contract, the diagram and the errors
(``cosim.core``) are imported with the package; loading, running, writing and the FMU and
analysis tools are imported when first used, so ``import cosim`` stays fast (no scipy,
python-control, matplotlib or dask until a run needs them).
"""
from __future__ import annotations

import importlib

from cosim.core.errors import (
    AlgebraicLoopError,
    BlockDefinitionError,
    CosimError,
    DiagramError,
    DivergenceError,
    ExportError,
    FmuError,
    LinearizationError,
    NotLinearError,
    OutputError,
    ParameterError,
    ReproduceError,
    ResultSizeError,
    RunFolderError,
    RunInterrupted,
    SettingError,
    SimulationError,
    SspError,
    SweepError,
    TracingError,
    UsageError,
)

#: public names imported on first use: name -> (module, attribute); the block contract
#: too, so that ``cosim --help`` (which imports only the errors) stays fast
_LAZY = {
    "Block": ("cosim.core.block", "Block"),
    "Param": ("cosim.core.block", "Param"),
    "Port": ("cosim.core.block", "Port"),
    "Diagram": ("cosim.core.diagram", "Diagram"),
    "SimulationSettings": ("cosim.core.settings", "SimulationSettings"),
    "load": ("cosim.api", "load"),
    "diagram_from_text": ("cosim.loading.loader", "diagram_from_text"),
    "run": ("cosim.api", "run"),
    "run_batch": ("cosim.api", "run_batch"),
    "write_outputs": ("cosim.output.writer", "write_outputs"),
    "Results": ("cosim.output.results", "Results"),
    "export_fmu": ("cosim.fmi.exporter.package", "export_fmu"),
    "export_ssp": ("cosim.ssp.writer", "export_ssp"),
    "import_ssp": ("cosim.ssp.importer", "import_ssp"),
    "linearize": ("cosim.analysis.linearize", "linearize"),
}

__all__ = ["Block", "Param", "Port", "Diagram", "SimulationSettings", "load",
           "diagram_from_text", "run", "run_batch", "write_outputs", "Results", "export_fmu", "export_ssp",
           "import_ssp", "linearize",
           "CosimError", "DiagramError", "ParameterError", "SettingError", "AlgebraicLoopError",
           "BlockDefinitionError", "TracingError", "SimulationError", "DivergenceError",
           "FmuError", "ExportError", "SspError", "NotLinearError", "LinearizationError", "UsageError",
           "ReproduceError", "RunFolderError", "SweepError", "OutputError", "ResultSizeError",
           "RunInterrupted", "__version__"]


def _version() -> str:
    """The installed distribution's version (importlib.metadata is slow to import: lazily)."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("cosim")
    except PackageNotFoundError:      # a source tree that was never installed
        return "0+unknown"


def __getattr__(name: str):
    """Import a lazily loaded public name on first use (PEP 562)."""
    if name == "__version__":
        globals()[name] = _version()
        return globals()[name]
    if name not in _LAZY:
        raise AttributeError(f"module 'cosim' has no attribute '{name}'")
    module, attribute = _LAZY[name]
    value = getattr(importlib.import_module(module), attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
