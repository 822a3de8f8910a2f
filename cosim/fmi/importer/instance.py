"""Driving one FMU instance through fmpy: FMI 2.0 and 3.0, Co-Simulation and Model Exchange.

``FmuInstance`` hides the differences between the FMI versions behind one small set of
calls, keeps the messages the FMU logs (the last few), and reuses pre-allocated ctypes
buffers so a communication step adds nothing to fmpy's own ctypes calls. A call that
returns error or discard raises fmpy's ``FMICallException``; ``failure`` turns it into a
``SimulationError`` with the FMU's logged message, the block and the time.
"""
from __future__ import annotations

import ctypes
import shutil
import tempfile
from collections import deque
from typing import Any, Sequence

import fmpy
from fmpy.fmi1 import FMICallException

from cosim.core.errors import FmuError, SimulationError
from cosim.fmi.importer.description import FmuFile

STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")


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
        self.version = fmu.version
        self.messages: deque[str] = deque(maxlen=8)
        self.folder = tempfile.mkdtemp(prefix="cosim-fmu-")
        try:
            fmpy.extract(str(fmu.path), self.folder)
            self.slave = self._load(instance_name)
        except Exception as error:          # fmpy raises plain Exceptions for load problems
            shutil.rmtree(self.folder, ignore_errors=True)
            raise FmuError(f"FMU {fmu.path}: cannot load its binary: {error}")
        self.instantiated = False
        self.in_error = False

    # -- creation and destruction ---------------------------------------------------------
    def _load(self, instance_name: str):
        from fmpy.fmi2 import FMU2Model, FMU2Slave
        from fmpy.fmi3 import FMU3Model, FMU3Slave

        classes = {(2, "cs"): FMU2Slave, (2, "me"): FMU2Model,
                   (3, "cs"): FMU3Slave, (3, "me"): FMU3Model}
        cls = classes[(self.version, self.interface)]
        return cls(guid=self.fmu.description.guid,
                   modelIdentifier=self.fmu.model_identifier(self.interface),
                   unzipDirectory=self.folder, instanceName=instance_name)

    def instantiate(self) -> None:
        try:
            if self.version == 2:
                self.slave.instantiate(callbacks=self._fmi2_callbacks())
            else:
                self.slave.instantiate(logMessage=self._log3)
        except Exception as error:
            raise FmuError(f"FMU {self.fmu.path}: instantiation failed: "
                           f"{self.last_message() or error}")
        self.instantiated = True

    def _fmi2_callbacks(self):
        from fmpy import calloc, free
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )
        from fmpy.logging import addLoggerProxy

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(self._log2)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(callbacks))
        self._callbacks = callbacks          # keep alive while the FMU may call it
        return callbacks

    def _log2(self, environment, instance, status, category, message) -> None:
        self._log(status, message)

    def _log3(self, environment, status, category, message) -> None:
        self._log(status, message)

    def _log(self, status: int, message: bytes | None) -> None:
        text = message.decode("utf-8", "replace") if message else ""
        label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        self.messages.append(f"[{label}] {text.strip()}")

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
    def enter_initialization(self, t0: float, t_stop: float | None,
                             tolerance: float | None) -> None:
        if self.version == 2:
            self.slave.setupExperiment(tolerance=tolerance, startTime=t0, stopTime=t_stop)
            self.slave.enterInitializationMode()
        else:
            self.slave.enterInitializationMode(tolerance=tolerance, startTime=t0,
                                               stopTime=t_stop)

    def exit_initialization(self) -> None:
        self.slave.exitInitializationMode()

    def set_start_values(self, values: Sequence[tuple[Any, Any]]) -> None:
        """Set ``(variable, value)`` pairs by type (FMI 2 or 3 names)."""
        for variable, value in values:
            vr = [variable.valueReference]
            kind = variable.type
            if self.version == 2:
                setter = {"Real": self.slave.setReal, "Integer": self.slave.setInteger,
                          "Enumeration": self.slave.setInteger,
                          "Boolean": self.slave.setBoolean, "String": self.slave.setString}[kind]
            else:
                name = "Int64" if kind == "Enumeration" else kind
                setter = getattr(self.slave, f"set{name}")
            setter(vr, [value])

    # -- values -----------------------------------------------------------------------------
    def real_io(self):
        """(set, get) functions for pre-allocated ``RealBuffer``s: set(buffer, values)."""
        s, c = self.slave, self.slave.component
        if self.version == 2:
            low_set, low_get = s.fmi2SetReal, s.fmi2GetReal

            def set_reals(b: RealBuffer, values: Sequence[float]) -> None:
                b.values[:] = values
                low_set(c, b.vrs, b.n, b.values)

            def get_reals(b: RealBuffer) -> list[float]:
                low_get(c, b.vrs, b.n, b.values)
                return b.values[:]
        else:
            low_set, low_get = s.fmi3SetFloat64, s.fmi3GetFloat64

            def set_reals(b: RealBuffer, values: Sequence[float]) -> None:
                b.values[:] = values
                low_set(c, b.vrs, b.n, b.values, b.n_values)

            def get_reals(b: RealBuffer) -> list[float]:
                low_get(c, b.vrs, b.n, b.values, b.n_values)
                return b.values[:]
        return set_reals, get_reals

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
                               f"while {doing}{detail}", block=block, time=time)
