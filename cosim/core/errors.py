"""Error types of cosim.

Every error is raised where it is detected, with what is known there (block, port,
parameter, time); the YAML loader adds the file and line, and the command line turns the
error into one line on stderr. Nothing here prints.
"""
from __future__ import annotations


class CosimError(Exception):
    """Base of all errors cosim reports to a user.

    ``file`` and ``line`` say where in a diagram file the error is known to come from; they
    are filled in by the loader when it can, and shown in front of the message.
    """

    def __init__(self, message: str, *, file: str | None = None, line: int | None = None):
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line

    def located(self, file: str | None, line: int | None) -> "CosimError":
        """Attach a file and line (keeping any already set) and return self."""
        if self.file is None:
            self.file = file
        if self.line is None:
            self.line = line
        return self

    def __str__(self) -> str:
        where = ""
        if self.file:
            where = f"{self.file}:{self.line}: " if self.line else f"{self.file}: "
        return where + self.message


class DiagramError(CosimError):
    """The diagram is malformed: YAML syntax, unknown names, wiring, sizes."""


class ParameterError(DiagramError):
    """A block parameter is unknown, missing, of the wrong type or out of range."""

    def __init__(self, block: str, parameter: str, problem: str, **location):
        super().__init__(f"block '{block}': parameter '{parameter}' {problem}", **location)
        self.block = block
        self.parameter = parameter


class BlockOptionError(DiagramError):
    """A block's master option (sample_time, sample_offset, extrapolation) is wrong."""

    def __init__(self, block: str, option: str, problem: str, **location):
        super().__init__(f"block '{block}': '{option}' {problem}", **location)
        self.block = block
        self.option = option


class AlgebraicLoopError(DiagramError):
    """The fed-through edges of the diagram form a cycle."""


class SimulationError(CosimError):
    """A run failed midway; ``time`` and ``block`` say where."""

    def __init__(self, message: str, *, block: str | None = None, time: float | None = None):
        prefix = []
        if block is not None:
            prefix.append(f"block '{block}'")
        if time is not None:
            prefix.append(f"t = {time:.6g} s")
        super().__init__(", ".join(prefix) + (": " if prefix else "") + message)
        self.block = block
        self.time = time


class SimulationStopped(SimulationError):
    """A block asked to end the run (an FMU's terminate request): a normal end, not a
    failure. The run's status is ``stopped``, the message says who asked and when, and the
    results hold every communication point up to the step in which it asked."""


class StoppedInsideStep(SimulationStopped):
    """A co-simulation FMU asked to terminate inside the communication step from ``start``
    (s), its last successful time ``at`` (s) before the step's end: the master takes the
    other blocks to ``at`` (a last, shorter step), records a row there and ends the run
    (``time`` is ``at``)."""

    def __init__(self, message: str, *, block: str | None, start: float, at: float):
        super().__init__(message, block=block, time=at)
        self.start = start
        self.at = at


class EngineCannotRun(SimulationError):
    """Once the blocks started, the engine found something only the interpreted engine
    does (an FMU's time event, known only after its initialization); when the engine was
    not asked for, the run starts again on the interpreted engine."""


class LoopNotSolvedError(SimulationError):
    """An algebraic loop's equations were not solved at some time (Newton iteration did not
    converge, or the loop's Jacobian is singular); ``block`` names every block of the loop."""

    def __init__(self, message: str, *, blocks: tuple[str, ...], time: float | None = None):
        super().__init__(message, time=time)
        self.block = ", ".join(blocks)
        self.blocks = blocks


class DivergenceError(SimulationError):
    """A state became NaN, infinite or larger than the divergence bound."""


class RunInterrupted(SimulationError):
    """A run stopped by SIGINT (Ctrl-C) or SIGTERM; the results up to ``time`` are kept."""

    def __init__(self, signal_name: str = "SIGINT", *, time: float | None = None):
        super().__init__(f"interrupted by {signal_name}", time=time)
        self.signal_name = signal_name


class Terminated(KeyboardInterrupt):
    """Raised by the command line's SIGTERM handler, so a terminated run stops the way an
    interrupted one does (the loop ends, the results so far are written); not an error of
    the input, hence not a CosimError."""


def signal_name(interrupt: BaseException) -> str:
    """SIGTERM for a ``Terminated``, SIGINT for any other KeyboardInterrupt."""
    return "SIGTERM" if isinstance(interrupt, Terminated) else "SIGINT"


class OutputError(CosimError):
    """An output location (``--out``, ``-o``, a plot's file) cannot be written, or is in
    use by another run; found before any work starts."""


class FmuError(CosimError):
    """An FMU file is missing, malformed, or not usable as asked."""


class SspError(CosimError):
    """An SSP file (System Structure and Parameterization) is malformed, refers to
    something missing, or asks for what cosim does not do; the message names the .ssp file,
    the file inside it, the element and its line."""

    def __init__(self, ssp: str, problem: str, *, member: str | None = None,
                 line: int | None = None, element: str | None = None):
        where = "".join([f"{member}" if member else "",
                         f":{line}" if member and line else "",
                         ": " if member else "",
                         f"{element}: " if element else ""])
        super().__init__(where + problem, file=ssp)
        self.ssp = ssp
        self.member = member
        self.element = element


class ExportError(CosimError):
    """A block or group cannot be exported, or the C compiler failed."""


class SettingError(DiagramError):
    """A run setting (the ``simulation:`` section) is unknown, out of range, or contradicts
    another."""

    def __init__(self, key: str, problem: str):
        super().__init__(f"simulation: '{key}' {problem}")
        self.key = key


class ResultSizeError(DiagramError):
    """The recorded results of a run would be larger than ``simulation.max_result_bytes``."""


class BlockDefinitionError(CosimError):
    """A block class breaks the block contract (a mistake of the block's author, found
    when the class is defined or a block of it is built)."""


class TracingError(CosimError):
    """A block's equations cannot be traced (value-dependent Python control flow)."""


class UsageError(CosimError):
    """The command line itself is wrong, or asks for something contradictory."""


class NotLinearError(CosimError):
    """A block without a linear model was asked for a linear analysis without an
    operating point."""


class LinearizationError(CosimError):
    """An operating point or a linearisation request cannot be met."""


class ReproduceError(CosimError):
    """A reproduction was asked for something it cannot do (unknown figure, bad folder)."""


class SweepError(CosimError):
    """The sweep's own arguments or its output folder are wrong."""


class RunFolderError(CosimError):
    """The folder of a finished run cannot be read, or lacks a signal asked for."""
