"""Driving one FMU instance through fmpy: FMI 2.0 and 3.0, Co-Simulation and Model Exchange.

``FmuInstance`` drives an FMU through one small set of calls (the differences between the
FMI versions are in ``cosim.fmi.importer.adapters``), keeps the messages the FMU logs (the
last few), and reuses pre-allocated ctypes buffers; the per-step calls are the FMU's own
functions bound once by the adapters. A call that returns error or discard raises fmpy's
``FMICallException``; ``failure`` turns it into a ``SimulationError`` with the FMU's
logged message, the block and the time.
"""
from __future__ import annotations

import ctypes
import logging
import os
import shutil
import tempfile
from collections import deque
from typing import Any, Sequence

from fmpy.fmi1 import FMICallException

from cosim.core.archives import extract_members
from cosim.core.errors import FmuError, SimulationError
from cosim.fmi.importer.adapters import adapter_for
from cosim.fmi.importer.description import FmuFile

STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
#: the logging level of an FMU's message by its FMI status (run.log keeps them all)
LOG_LEVELS = (logging.INFO, logging.WARNING, logging.WARNING, logging.ERROR, logging.CRITICAL,
              logging.INFO)
LOG = logging.getLogger("cosim.fmi")


class RealBuffer:
    """Value references and a value buffer for one fmiGetReal/fmiSetReal call."""

    def __init__(self, value_references: Sequence[int], n_values: int | None = None):
        self.n = len(value_references)
        self.n_values = self.n if n_values is None else n_values   # FMI 3 arrays: more
        self.vrs = (ctypes.c_uint32 * self.n)(*value_references)
        self.values = (ctypes.c_double * self.n_values)()


class FmuInstance:
    """One instantiated FMU, extracted into a temporary folder until ``free``."""

    def __init__(self, fmu: FmuFile, interface: str, instance_name: str):
        self.fmu = fmu
        self.interface = interface
        self.calls = adapter_for(fmu.version)
        self.messages: deque[str] = deque(maxlen=8)
        self.folder = tempfile.mkdtemp(prefix="cosim-fmu-")
        working_folder = os.getcwd()
        try:
            extract_members(fmu.path, self.folder,      # confined, sizes checked
                            lambda problem: FmuError(f"FMU {fmu.path}: {problem}"))
            self.slave = self._load(instance_name)
        except FmuError:
            shutil.rmtree(self.folder, ignore_errors=True)
            raise
        except Exception as error:          # fmpy raises plain Exceptions for load problems
            os.chdir(working_folder)        # fmpy's load changes into the binary's folder
            shutil.rmtree(self.folder, ignore_errors=True)    # and stays there if it fails
            inside = str(error).replace(self.folder + "/", f"{fmu.path}:")   # not the
            raise FmuError(f"FMU {fmu.path}: cannot load its binary: {inside}") \
                from None                                  # temporary folder's name
        self.instantiated = False
        self.in_error = False
        self.phase = "no instance"   # the FMI state it is in, for failure messages

    # -- creation and destruction ---------------------------------------------------------
    def _load(self, instance_name: str):
        cls = self.calls.slave_classes()[self.interface]
        return cls(guid=self.fmu.description.guid,
                   modelIdentifier=self.fmu.model_identifier(self.interface),
                   unzipDirectory=self.folder, instanceName=instance_name)

    def instantiate(self, event_mode: bool = False) -> None:
        """Instantiate (FMI 3 CS: with ``event_mode`` used and early return allowed)."""
        self.event_mode = event_mode or self.interface == "me"
        try:
            self._callbacks = self.calls.instantiate(self.slave, self._log, event_mode)
        except Exception as error:
            raise FmuError(f"FMU {self.fmu.path}: instantiation failed: "
                           f"{self.last_message() or error}")
        self.instantiated = True
        self.phase = "the instantiated state"

    def _log(self, status: int, message: bytes | None) -> None:
        text = message.decode("utf-8", "replace") if message else ""
        label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        self.messages.append(f"[{label}] {text.strip()}")
        level = LOG_LEVELS[status] if 0 <= status < len(LOG_LEVELS) else logging.ERROR
        LOG.log(level, "FMU %s [%s]: %s", self.fmu.path.name, label, text.strip())

    def last_message(self) -> str:
        """The FMU's logged messages of warning level or worse, the latest last."""
        shown = [m for m in self.messages if not m.startswith("[ok]")]
        return "; ".join(shown[-3:])

    def free(self, terminate: bool) -> None:
        """Terminate (if the FMU is still healthy), free the instance, remove the folder."""
        try:
            if self.instantiated:
                if terminate and not self.in_error:
                    try:
                        self.slave.terminate()
                    except FMICallException:
                        pass
                self.slave.freeInstance()
            else:
                self.slave.freeLibrary()
        finally:
            self.instantiated = False
            shutil.rmtree(self.folder, ignore_errors=True)

    # -- initialization -------------------------------------------------------------------
    def setup_experiment(self, t0: float, t_stop: float | None,
                         tolerance: float | None) -> None:
        """FMI 2: fmi2SetupExperiment (start and stop time in s, relative tolerance); the
        start values are set after it. FMI 3: nothing."""
        self.phase = "the instantiated state (setting up the experiment)"
        self.calls.setup_experiment(self.slave, t0, t_stop, tolerance)
        self.phase = "the instantiated state"

    def enter_initialization(self, t0: float, t_stop: float | None,
                             tolerance: float | None) -> None:
        self.phase = "initialization mode"
        self.calls.enter_initialization(self.slave, t0, t_stop, tolerance)

    def exit_initialization(self) -> None:
        self.slave.exitInitializationMode()
        self.phase = "event mode" if self.event_mode else "step mode"

    def enter_event_mode(self) -> None:
        """Model exchange: from continuous-time mode into event mode."""
        self.calls.enter_event_mode(self.slave)
        self.phase = "event mode"

    def enter_step_mode(self) -> None:
        """Co-simulation with event mode: from event mode into step mode."""
        self.slave.enterStepMode()
        self.phase = "step mode"

    def enter_continuous_time_mode(self) -> None:
        """Model exchange: from event mode into continuous-time mode."""
        self.slave.enterContinuousTimeMode()
        self.phase = "continuous-time mode"

    def set_start_values(self, values: Sequence[tuple[Any, Any]]) -> None:
        """Set ``(variable, value)`` pairs, each with the setter of its type; structural
        parameters first, in configuration mode (FMI 3: the only state they may be set in
        before initialization)."""
        structural = [(v, x) for v, x in values if v.causality == "structuralParameter"]
        if structural:
            self.phase = "configuration mode"
            self.slave.enterConfigurationMode()
            self._set_values(structural)
            self.slave.exitConfigurationMode()
            self.phase = "the instantiated state"
        self._set_values([(v, x) for v, x in values if v.causality != "structuralParameter"])

    def _set_values(self, values: Sequence[tuple[Any, Any]]) -> None:
        for variable, value in values:
            self.calls.start_value_setter(self.slave, variable.type)(
                [variable.valueReference], [value])

    # -- values -----------------------------------------------------------------------------
    def real_io(self):
        """(set, get) functions for pre-allocated ``RealBuffer``s: set(buffer, values)."""
        return self.calls.float_io(self.slave)

    # -- errors -----------------------------------------------------------------------------
    def failure(self, error: Exception, block: str, time: float, doing: str) -> SimulationError:
        """A SimulationError for an FMI call that failed while ``doing`` something."""
        self.in_error = isinstance(error, FMICallException) and error.status >= 3
        status = STATUS[error.status] if isinstance(error, FMICallException) \
            and 0 <= error.status < len(STATUS) else "failure"
        function = getattr(error, "function", type(error).__name__)
        logged = self.last_message()
        detail = f": {logged}" if logged else " (the FMU logged no message)"
        return SimulationError(f"FMU {self.fmu.path.name}: {function} returned {status} "
                               f"while {doing} (FMU in {self.phase}){detail}",
                               block=block, time=time)
