"""What differs between FMI 2.0 and FMI 3.0 for the importer, in one place per version.

Everything else of the importer (the instance, the co-simulation and model-exchange blocks,
the event integrator) is written once against ``FmiAdapter``; ``adapter_for(version)``
gives the one for an FMU. The per-step calls (set/get Float64, doStep, setTime, the
continuous states, derivatives, event indicators) are bound once as ctypes function
pointers taken from the FMU's shared library with fixed argument types
(``bound_function``), called from small closures over pre-allocated ctypes buffers that
check the status themselves: not through fmpy's per-call wrappers (a method, a dictionary
look-up, the call logger's test), which were most of an FMU block's cost per step.
A call that returns error or discard raises fmpy's ``FMICallException`` with the FMI
function's name (``FmuInstance.failure`` turns it into the message). The calls made once
(instantiation, initialization, the event iteration) stay fmpy's.
"""
from __future__ import annotations

import ctypes
from typing import Any, Callable, Sequence

from fmpy.model_description import ModelDescription

#: get(buffer) -> values and set(buffer, values) through a pre-allocated ``RealBuffer``
Getter = Callable[[Any], list]
Setter = Callable[[Any, Sequence[float]], None]

#: the FMI status above which a call failed (0 ok, 1 warning, 2 discard, 3 error, 4 fatal)
WARNING = 1
_DOUBLES = ctypes.POINTER(ctypes.c_double)
_VRS = ctypes.POINTER(ctypes.c_uint32)
_FLAG = ctypes.POINTER(ctypes.c_bool)
#: the argument types of the bound Float64/Real setters and getters and of doStep
_FMI2_FLOAT_TYPES = [ctypes.c_void_p, _VRS, ctypes.c_size_t, _DOUBLES]
_FMI3_FLOAT_TYPES = [*_FMI2_FLOAT_TYPES, ctypes.c_size_t]        # + nValues
_FMI2_STEP_TYPES = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
_FMI3_STEP_TYPES = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool,
                    _FLAG, _FLAG, _FLAG, _DOUBLES]
#: doStep's noSetFMUStatePriorToCurrentPoint by default: true, no FMU state saved before
#: the current point will be restored (an FMU may then free what it kept for a rollback; a
#: libcosim quarter-truck FMU does not advance otherwise); false only where step control
#: may roll the step back (``FmuBlock.allow_rollback``)
NO_SET_STATE_PRIOR = 1


def _fmi3_step_outputs() -> tuple[ctypes.c_bool, ctypes.c_double, tuple]:
    """fmi3DoStep's out-arguments, allocated once: (terminate, lastSuccessfulTime, the four
    pointers to pass: eventHandlingNeeded, terminateSimulation, earlyReturn, last time)."""
    event, terminate, early = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()
    last = ctypes.c_double()
    return terminate, last, (ctypes.pointer(event), ctypes.pointer(terminate),
                             ctypes.pointer(early), ctypes.pointer(last))


def bound_function(slave, name: str, argtypes: list) -> Any:
    """The FMI function ``name`` of the FMU's loaded library as a ctypes function pointer
    of its own (not fmpy's, whose argument types stay as they are), returning the status."""
    function = slave.dll[name]
    function.argtypes = argtypes
    function.restype = ctypes.c_int
    return function


def checked(function, name: str) -> Callable[..., None]:
    """``function`` called with the same arguments; FMICallException for a failed status."""
    from fmpy.fmi1 import FMICallException

    def call(*args) -> None:
        status = function(*args)
        if status > WARNING:
            raise FMICallException(name, status)
    return call


def _continuous_calls(slave, names: dict[str, str], check: bool = True) -> dict[str, Callable]:
    """The model-exchange calls by role, bound and checked: ``names`` role -> FMI name
    (``check`` False: the bare ctypes functions, returning the status)."""
    argtypes = {"set_time": [ctypes.c_void_p, ctypes.c_double]}
    bound = {role: bound_function(slave, name, argtypes.get(
        role, [ctypes.c_void_p, _DOUBLES, ctypes.c_size_t])) for role, name in names.items()}
    if not check:
        return bound
    return {role: checked(function, names[role]) for role, function in bound.items()}


class FmiAdapter:
    """The version-specific FMI calls; see ``Fmi2Adapter`` and ``Fmi3Adapter``."""

    version: int
    platform: str                     # the binaries/ folder name of this platform

    def slave_classes(self) -> dict[str, type]:
        """fmpy's classes for the ``cs`` and ``me`` interfaces."""
        raise NotImplementedError

    def instantiate(self, slave, log: Callable[[int, bytes | None], None],
                    event_mode: bool = False) -> Any:
        """Instantiate with a logger ``log(status, message)`` (FMI 3 CS: ``event_mode``
        asks for event mode and allows early return); returns what must be kept alive while
        the FMU may call back."""
        raise NotImplementedError

    def setup_experiment(self, slave, t0: float, t_stop: float | None,
                         tolerance: float | None) -> None:
        """FMI 2: fmi2SetupExperiment, before the start values are set (an FMU may apply
        its defaults there, as libcosim, fmpy and FMI Library expect); FMI 3: nothing
        (enterInitializationMode takes the experiment)."""

    def enter_initialization(self, slave, t0: float, t_stop: float | None,
                             tolerance: float | None) -> None:
        raise NotImplementedError

    def start_value_setter(self, slave, kind: str) -> Callable[[list, list], None]:
        """The setter of a variable of type ``kind`` (this version's type names)."""
        raise NotImplementedError

    def float_io(self, slave) -> tuple[Setter, Getter]:
        """(set, get) of Float64/Real values through a ``RealBuffer``."""
        raise NotImplementedError

    def direct_calls(self, slave) -> dict[str, Any]:
        """The all-Float64 co-simulation step's FMI functions, bound (fixed argtypes, status
        returned, not checked: the caller checks it), for the generated loop to call inline:
        ``set``/``get``(component, *buffer_args(RealBuffer)), ``step``(component, t, h,
        *step_args); ``names``: the three FMI names (for the failure); ``terminated``: the
        c_bool doStep sets when the FMU asks to terminate (None: FMI 2, no such flag),
        ``last``: the c_double of its last successful time."""
        raise NotImplementedError

    def typed_io(self, slave, kind: str) -> tuple[Setter, Getter]:
        """(set, get) of values of FMI type ``kind`` through a ``TypedBuffer`` of it (values
        already converted, ``cosim.fmi.importer.values``); the same shape as ``float_io``."""
        raise NotImplementedError

    def terminated_after_discard(self, slave) -> float | None:
        """After doStep returned discard: the FMU's last successful time (s; NaN if it does
        not say) if it asked to terminate the simulation (FMI 2:
        fmi2GetBooleanStatus(fmi2Terminated)), else None (FMI 3 says so in doStep's own
        terminateSimulation)."""
        return None

    def enter_event_mode(self, slave) -> None:
        """Model exchange: enterEventMode."""
        slave.enterEventMode()

    def do_step(self, slave, no_set_prior: bool = bool(NO_SET_STATE_PRIOR)
                ) -> Callable[[float, float], float | None]:
        """doStep(t, h) with noSetFMUStatePriorToCurrentPoint = ``no_set_prior``; the
        closure returns the time at which the FMU asked to terminate, or None."""
        raise NotImplementedError

    def do_step_with_events(self, slave) -> Callable[[float, float],
                                                     tuple[bool, bool, bool, float]]:
        """FMI 3 CS with event mode: doStep(t, h) -> (event handling needed, terminate,
        early return, last successful time)."""
        raise NotImplementedError(f"FMI {self.version} has no co-simulation event mode")

    def clock_calls(self, slave) -> dict[str, Callable]:
        """FMI 3 clocks: activate(vrs), active(vrs) -> [bool], intervals(vrs) -> [(interval,
        qualifier)] (0 not yet known, 1 unchanged, 2 changed)."""
        raise NotImplementedError(f"FMI {self.version} has no clocks")

    def event_indicator_count(self, description: ModelDescription) -> int:
        raise NotImplementedError

    def needs_completed_integrator_step(self, description: ModelDescription) -> bool:
        raise NotImplementedError

    def continuous_calls(self, slave, check: bool = True) -> dict[str, Callable]:
        """The model-exchange calls by role: set_time(c, t), set_states(c, x, nx),
        get_derivatives(c, dx, nx), get_indicators(c, z, nz), get_states(c, x, nx);
        checked (FMICallException), or with ``check`` False the bare ctypes functions."""
        raise NotImplementedError

    def update_discrete_states(self, slave) -> Callable[[], tuple[bool, bool, bool, float]]:
        """One round of the event iteration: (more needed, terminate, next time defined,
        next time)."""
        raise NotImplementedError


class Fmi2Adapter(FmiAdapter):
    """FMI 2.0: setupExperiment, fmi2CallbackFunctions, Real/Integer/Boolean/String."""

    version = 2

    @property
    def platform(self) -> str:
        import fmpy
        return fmpy.platform

    def slave_classes(self) -> dict[str, type]:
        from fmpy.fmi2 import FMU2Model, FMU2Slave
        return {"cs": FMU2Slave, "me": FMU2Model}

    def instantiate(self, slave, log, event_mode=False) -> Any:
        from fmpy import calloc, free
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )
        from fmpy.logging import addLoggerProxy

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(
            lambda environment, instance, status, category, message: log(status, message))
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(callbacks))
        slave.instantiate(callbacks=callbacks)
        return callbacks

    def setup_experiment(self, slave, t0, t_stop, tolerance) -> None:
        slave.setupExperiment(tolerance=tolerance, startTime=t0, stopTime=t_stop)

    def enter_initialization(self, slave, t0, t_stop, tolerance) -> None:
        slave.enterInitializationMode()

    def start_value_setter(self, slave, kind):
        return {"Real": slave.setReal, "Integer": slave.setInteger,
                "Enumeration": slave.setInteger, "Boolean": slave.setBoolean,
                "String": slave.setString}[kind]

    def float_io(self, slave):
        from fmpy.fmi1 import FMICallException
        low_set = bound_function(slave, "fmi2SetReal", _FMI2_FLOAT_TYPES)
        low_get = bound_function(slave, "fmi2GetReal", _FMI2_FLOAT_TYPES)
        c = ctypes.c_void_p(slave.component)

        def set_reals(b, values: Sequence[float]) -> None:
            b.values[:] = values
            status = low_set(c, b.vrs, b.n, b.values)
            if status > WARNING:
                raise FMICallException("fmi2SetReal", status)

        def get_reals(b) -> list[float]:
            status = low_get(c, b.vrs, b.n, b.values)
            if status > WARNING:
                raise FMICallException("fmi2GetReal", status)
            return b.values[:]
        return set_reals, get_reals

    def direct_calls(self, slave):
        return {"set": bound_function(slave, "fmi2SetReal", _FMI2_FLOAT_TYPES),
                "get": bound_function(slave, "fmi2GetReal", _FMI2_FLOAT_TYPES),
                "step": bound_function(slave, "fmi2DoStep", _FMI2_STEP_TYPES),
                "component": ctypes.c_void_p(slave.component),
                "buffer_args": lambda b: (b.vrs, b.n, b.values),
                "step_args": (NO_SET_STATE_PRIOR,),
                "names": ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep"),
                "terminated": None, "last": None}

    def typed_io(self, slave, kind):
        name = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer",
                "Boolean": "Boolean"}[kind]
        low_set, low_get = getattr(slave, f"fmi2Set{name}"), getattr(slave, f"fmi2Get{name}")
        c = slave.component

        def set_values(b, values: Sequence) -> None:
            b.values[:] = values
            low_set(c, b.vrs, b.n, b.values)

        def get_values(b) -> list:
            low_get(c, b.vrs, b.n, b.values)
            return b.values[:]
        return set_values, get_values

    def do_step(self, slave, no_set_prior=bool(NO_SET_STATE_PRIOR)):
        from fmpy.fmi1 import FMICallException
        low = bound_function(slave, "fmi2DoStep", _FMI2_STEP_TYPES)
        c = ctypes.c_void_p(slave.component)
        flag = int(no_set_prior)

        def step(t: float, h: float) -> float | None:
            status = low(c, t, h, flag)
            if status > WARNING:
                terminated_at = self.terminated_after_discard(slave) if status == 2 else None
                if terminated_at is None:
                    raise FMICallException("fmi2DoStep", status)
                return terminated_at
            return None
        return step

    def terminated_after_discard(self, slave) -> float | None:
        from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated
        terminated = ctypes.c_int(0)
        status = slave.dll.fmi2GetBooleanStatus(ctypes.c_void_p(slave.component),
                                                fmi2Terminated, ctypes.byref(terminated))
        if status > WARNING or not terminated.value:
            return None
        last = ctypes.c_double(float("nan"))
        status = slave.dll.fmi2GetRealStatus(ctypes.c_void_p(slave.component),
                                             fmi2LastSuccessfulTime, ctypes.byref(last))
        return last.value if status <= WARNING else float("nan")     # when: not known

    def event_indicator_count(self, description) -> int:
        return description.numberOfEventIndicators

    def needs_completed_integrator_step(self, description) -> bool:
        return bool(description.modelExchange.needsCompletedIntegratorStep)

    CONTINUOUS = {"set_time": "fmi2SetTime", "set_states": "fmi2SetContinuousStates",
                  "get_derivatives": "fmi2GetDerivatives",
                  "get_indicators": "fmi2GetEventIndicators",
                  "get_states": "fmi2GetContinuousStates"}

    def continuous_calls(self, slave, check: bool = True):
        return _continuous_calls(slave, self.CONTINUOUS, check)

    def update_discrete_states(self, slave):
        def update():
            needed, terminate, _, _, defined, next_time = slave.newDiscreteStates()
            return needed, terminate, defined, next_time
        return update


class Fmi3Adapter(FmiAdapter):
    """FMI 3.0: initialization in one call, Float64/Int64/..., doStep with early return."""

    version = 3

    @property
    def platform(self) -> str:
        import fmpy
        return fmpy.platform_tuple

    def slave_classes(self) -> dict[str, type]:
        from fmpy.fmi3 import FMU3Model, FMU3Slave
        return {"cs": FMU3Slave, "me": FMU3Model}

    def instantiate(self, slave, log, event_mode=False) -> Any:
        def log_message(environment, status, category, message) -> None:
            log(status, message)
        if event_mode:
            slave.instantiate(logMessage=log_message, eventModeUsed=True,
                              earlyReturnAllowed=True)
        else:
            slave.instantiate(logMessage=log_message)
        return log_message

    def enter_initialization(self, slave, t0, t_stop, tolerance) -> None:
        slave.enterInitializationMode(tolerance=tolerance, startTime=t0, stopTime=t_stop)

    def start_value_setter(self, slave, kind):
        return getattr(slave, f"set{'Int64' if kind == 'Enumeration' else kind}")

    def float_io(self, slave):
        from fmpy.fmi1 import FMICallException
        low_set = bound_function(slave, "fmi3SetFloat64", _FMI3_FLOAT_TYPES)
        low_get = bound_function(slave, "fmi3GetFloat64", _FMI3_FLOAT_TYPES)
        c = ctypes.c_void_p(slave.component)

        def set_reals(b, values: Sequence[float]) -> None:
            b.values[:] = values
            status = low_set(c, b.vrs, b.n, b.values, b.n_values)
            if status > WARNING:
                raise FMICallException("fmi3SetFloat64", status)

        def get_reals(b) -> list[float]:
            status = low_get(c, b.vrs, b.n, b.values, b.n_values)
            if status > WARNING:
                raise FMICallException("fmi3GetFloat64", status)
            return b.values[:]
        return set_reals, get_reals

    def direct_calls(self, slave):
        terminate, last, pointers = _fmi3_step_outputs()
        return {"set": bound_function(slave, "fmi3SetFloat64", _FMI3_FLOAT_TYPES),
                "get": bound_function(slave, "fmi3GetFloat64", _FMI3_FLOAT_TYPES),
                "step": bound_function(slave, "fmi3DoStep", _FMI3_STEP_TYPES),
                "component": ctypes.c_void_p(slave.component),
                "buffer_args": lambda b: (b.vrs, b.n, b.values, b.n_values),
                "step_args": (bool(NO_SET_STATE_PRIOR), *pointers),      # as do_step
                "names": ("fmi3SetFloat64", "fmi3GetFloat64", "fmi3DoStep"),
                "terminated": terminate, "last": last}

    def typed_io(self, slave, kind):
        name = "Int64" if kind == "Enumeration" else kind
        low_set, low_get = getattr(slave, f"fmi3Set{name}"), getattr(slave, f"fmi3Get{name}")
        c = slave.component

        def set_values(b, values: Sequence) -> None:
            b.values[:] = values
            low_set(c, b.vrs, b.n, b.values, b.n_values)

        def get_values(b) -> list:
            low_get(c, b.vrs, b.n, b.values, b.n_values)
            return b.values[:]
        return set_values, get_values

    def do_step(self, slave, no_set_prior=bool(NO_SET_STATE_PRIOR)):
        from fmpy.fmi1 import FMICallException
        low = bound_function(slave, "fmi3DoStep", _FMI3_STEP_TYPES)
        c = ctypes.c_void_p(slave.component)
        terminate, last, pointers = _fmi3_step_outputs()
        no_set_state_prior = bool(no_set_prior)

        def step(t: float, h: float) -> float | None:
            status = low(c, t, h, no_set_state_prior, *pointers)
            if status > WARNING:
                raise FMICallException("fmi3DoStep", status)
            return last.value if terminate.value else None
        return step

    def do_step_with_events(self, slave):
        def step(t: float, h: float) -> tuple[bool, bool, bool, float]:
            needed, terminate, early, last = slave.doStep(t, h)
            return bool(needed), bool(terminate), bool(early), last
        return step

    def clock_calls(self, slave):
        from fmpy.fmi3 import fmi3Clock, fmi3Float64, fmi3IntervalQualifier, fmi3ValueReference
        c = slave.component

        def activate(vrs: Sequence[int]) -> None:
            n = len(vrs)
            slave.fmi3SetClock(c, (fmi3ValueReference * n)(*vrs), n, (fmi3Clock * n)(*[True] * n))

        def active(vrs: Sequence[int]) -> list[bool]:
            n = len(vrs)
            values = (fmi3Clock * n)()
            slave.fmi3GetClock(c, (fmi3ValueReference * n)(*vrs), n, values)
            return [bool(v) for v in values]

        def intervals(vrs: Sequence[int]) -> list[tuple[float, int]]:
            n = len(vrs)
            values, qualifiers = (fmi3Float64 * n)(), (fmi3IntervalQualifier * n)()
            slave.fmi3GetIntervalDecimal(c, (fmi3ValueReference * n)(*vrs), n, values,
                                         qualifiers)
            return list(zip(values, qualifiers))
        return {"activate": activate, "active": active, "intervals": intervals}

    def event_indicator_count(self, description) -> int:
        return len(description.eventIndicators)

    def needs_completed_integrator_step(self, description) -> bool:
        return True        # FMI 3: completedIntegratorStep may always be called

    CONTINUOUS = {"set_time": "fmi3SetTime", "set_states": "fmi3SetContinuousStates",
                  "get_derivatives": "fmi3GetContinuousStateDerivatives",
                  "get_indicators": "fmi3GetEventIndicators",
                  "get_states": "fmi3GetContinuousStates"}

    def continuous_calls(self, slave, check: bool = True):
        return _continuous_calls(slave, self.CONTINUOUS, check)

    def update_discrete_states(self, slave):
        def update():
            needed, terminate, _, _, defined, next_time = slave.updateDiscreteStates()
            return needed, terminate, defined, next_time
        return update


_ADAPTERS: dict[int, FmiAdapter] = {2: Fmi2Adapter(), 3: Fmi3Adapter()}


def adapter_for(version: int) -> FmiAdapter:
    """The adapter of FMI major version 2 or 3."""
    return _ADAPTERS[version]
