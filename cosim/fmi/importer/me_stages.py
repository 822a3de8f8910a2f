"""A joined model-exchange FMU's calls at the stages of the generated loop, without the
Python layers between the loop and ctypes (issue: an ME FMU swapped in for a native block
ran at 4.1x the native diagram).

``stage_calls(block)`` returns ``(outputs, derivatives)`` with the block contract's
signatures, for an FMU whose ports are all Float64/Real, without event indicators and
without discrete inputs (everything else keeps the block's own methods). At each stage of
RK4 the loop calls ``outputs`` then ``derivatives`` at the same (t, x): each FMI setter is
called only when its values changed since the last call (time and states once per stage,
not twice); ``outputs`` sets only the inputs the outputs depend on (the ModelStructure's),
``derivatives`` every input, each as one fmi2SetReal / fmi3SetFloat64 of its buffer. The
numbers are the methods' own: the same values reach the FMU before each get.

The calls remember what they set in ``block._point`` ([t, x]); every other path that moves
the FMU (``ModelExchangeFmu._set_time``, the event iteration) clears it.

Where the C extension of ``me_stages_c`` can be built, ``stage_calls`` returns its calls
instead: the same FMI calls with the same values, made from C (no ctypes call, no Python
object per FMI call); the Python functions below are the fallback and the reference.
"""
from __future__ import annotations

import ctypes
from typing import Callable

from fmpy.fmi1 import FMICallException

from cosim.fmi.importer.adapters import WARNING
from cosim.fmi.importer.me_stages_c import c_stage_calls


def stage_calls(block) -> tuple[Callable, Callable] | None:
    """The fast ``outputs`` and ``derivatives`` of a joined ``ModelExchangeFmu``, or None
    where they do not apply (typed ports, event indicators, discrete inputs)."""
    if block.nz or not block._in_discrete.empty or None in (
            block._in.real_buffer, block._in_fed.real_buffer, block._out.real_buffer):
        return None
    instance = block.instance
    names = dict(instance.calls.CONTINUOUS)
    version = block.fmu.version
    names["set"], names["get"] = (("fmi3SetFloat64", "fmi3GetFloat64") if version == 3
                                  else ("fmi2SetReal", "fmi2GetReal"))
    compiled = c_stage_calls(block, names)
    if compiled is not None:
        return compiled
    dll = instance.slave.dll
    bare = {role: _bare(dll, names[role]) for role in
            ("set", "get", "set_states", "get_derivatives")}
    set_time = instance.calls.continuous_calls(instance.slave, check=False)["set_time"]
    c = ctypes.c_void_p(instance.slave.component)
    full, fed_buffer, out = block._in.real_buffer, block._in_fed.real_buffer, \
        block._out.real_buffer

    def io(role: str, buffer):
        """fmi2SetReal / GetReal (fmi3 Set / GetFloat64, with nValues) of one buffer:
        the bare function and its arguments, made once."""
        args = (c, buffer.vrs, ctypes.c_size_t(buffer.n), buffer.values)
        if version == 3:                   # nValues: an array's elements count each
            args += (ctypes.c_size_t(buffer.n_values),)
        return bare[role], args

    def set_reals(call, values) -> None:
        function, args = call
        args[3][:] = values
        status = function(*args)
        if status > WARNING:
            raise FMICallException(names["set"], status)

    def get_reals(call) -> list[float]:
        function, args = call
        status = function(*args)
        if status > WARNING:
            raise FMICallException(names["get"], status)
        return args[3][:]

    full, fed_buffer, out = io("set", full), io("set", fed_buffer), io("get", out)
    set_states, get_dx = bare["set_states"], bare["get_derivatives"]
    n_states = ctypes.c_size_t(block.nx)
    fed_ports = list(block._fed)
    all_fed = len(fed_ports) == len(block.input_ports)
    nx, xs, dxs = block.nx, block._x, block._dx
    bounds = block._bounds
    point = block._point
    last_fed: list = [None]

    def failed(status: int, name: str, t: float, doing: str):
        return instance.failure(FMICallException(name, status), block.name, t, doing)

    def at(t: float, x) -> None:
        if t != point[0]:
            block.model_time = t
            status = set_time(c, t)
            if status > WARNING:
                raise failed(status, names["set_time"], t, "setting time, inputs, states")
            point[0] = t
        if nx and x != point[1]:
            xs[:] = x
            status = set_states(c, xs, n_states)
            if status > WARNING:
                raise failed(status, names["set_states"], t, "setting time, inputs, states")
            point[1] = list(x)

    def outputs(m, t, x, u):
        at(t, x)
        try:
            if fed_ports:
                fed = [e for i in fed_ports for e in u[i]]
                if fed != last_fed[0]:
                    set_reals(fed_buffer, fed)
                    last_fed[0] = fed
                    block._last_inputs = fed if all_fed else None
            flat = get_reals(out)
        except FMICallException as error:
            raise instance.failure(error, block.name, t, "reading outputs")
        return [flat[a:b] for a, b in bounds]

    def derivatives(m, t, x, u):
        block._at_point = False
        at(t, x)
        values = [e for port in u for e in port]
        if values and values != block._last_inputs:
            try:
                set_reals(full, values)
            except FMICallException as error:
                raise instance.failure(error, block.name, t, "setting time, inputs, states")
            block._last_inputs = values
            last_fed[0] = None
        if not nx:
            return []
        status = get_dx(c, dxs, n_states)
        if status > WARNING:
            raise failed(status, names["get_derivatives"], t, "computing derivatives")
        return dxs[:nx]

    return outputs, derivatives


def _bare(dll, name: str):
    """The FMI function ``name`` as a ctypes function of its own without argtypes (its
    arguments are made as ctypes objects once: no conversion per call), returning the
    status."""
    function = dll[name]
    function.restype = ctypes.c_int
    return function
