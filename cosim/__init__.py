"""cosim: block-diagram co-simulation with native FMU export.

    import cosim
    diagram = cosim.load("diagrams/figure2.yaml", {"vsc.phi": 10})
    results = cosim.run(diagram)
    results["plant.q"], results.summary["metrics"]
"""
from .block import Block, Param, Port
from .diagram import Diagram
from .errors import CosimError, DiagramError, DivergenceError, ParameterError, SimulationError
from .loader import diagram_from_text, load_diagram as load
from .results import Results
from .run import run, write_outputs

__all__ = ["Block", "Param", "Port", "Diagram", "Results", "load", "diagram_from_text", "run",
           "write_outputs", "CosimError", "DiagramError", "DivergenceError", "ParameterError",
           "SimulationError"]
__version__ = "0.1.0"
