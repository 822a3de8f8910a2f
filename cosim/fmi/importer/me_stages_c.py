"""A joined model-exchange FMU's stage calls in C: ``me_stage.c``, a CPython extension
that calls the FMU's FMI functions directly (issue 25: an ME FMU swapped in for a native
block ran at 2.4x the native diagram with the ctypes calls of ``me_stages``).

``c_stage_calls(block)`` returns ``(outputs, derivatives)``, the methods of one
``me_stage.Stage`` made for the block's instance, for the FMUs ``me_stages.stage_calls``
takes (Float64/Real ports, no event indicators, no discrete inputs): the same FMI calls
with the same values in the same order, so the same numbers bit for bit, without a Python
object per call (tests/unit/fmi/test_me_stages_c.py compares both).

The extension is compiled on first use (``cosim.core.toolchain``, not counted in its
``COMPILES``) into ``$COSIM_CACHE`` (else ~/.cache/cosim/compiled) under a hash of its
source, the compiler and the Python version. Without a C compiler or Python's headers, or
where it cannot be built or loaded, ``c_stage_calls`` returns None and the block keeps the
ctypes calls of ``me_stages``; ``COSIM_ME_STAGES=python`` asks for those.
"""
from __future__ import annotations

import ctypes
import functools
import importlib.machinery
import importlib.util
import logging
import os
import sys
import sysconfig
from importlib import resources
from pathlib import Path
from types import ModuleType
from typing import Callable

from fmpy.fmi1 import FMICallException

from cosim.core.cache import helper_library
from cosim.core.errors import CosimError

log = logging.getLogger(__name__)

#: what the C failures' ``doing`` index means (me_stage.c's D_*)
DOING = ("setting time, inputs, states", "reading outputs", "computing derivatives")
#: the most values (inputs, outputs, states) the C calls take (me_stage.c's MAX_VALUES):
#: a larger FMU keeps the ctypes calls
MAX_VALUES = 4096


@functools.lru_cache(maxsize=None)
def extension() -> ModuleType | None:
    """The compiled ``me_stage`` module, built on first use; None where it cannot be."""
    include = sysconfig.get_paths().get("include")
    try:
        if not include or not (Path(include) / "Python.h").is_file():
            raise OSError(f"no Python.h in {include}")
        source = resources.files("cosim.fmi.importer").joinpath("me_stage.c").read_bytes()
        target = helper_library("me_stage", source, importlib.machinery.EXTENSION_SUFFIXES[0],
                                [Path(include)], sys.version.encode())
        loader = importlib.machinery.ExtensionFileLoader("me_stage", str(target))
        spec = importlib.util.spec_from_file_location("me_stage", str(target), loader=loader)
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
        return module
    except (CosimError, OSError, ImportError) as error:
        log.debug("me_stage: the ctypes stage calls (%s)", error)
        return None


def c_stage_calls(block, names: dict[str, str]) -> tuple[Callable, Callable] | None:
    """The C ``outputs`` and ``derivatives`` of a joined ``ModelExchangeFmu`` that
    ``me_stages.stage_calls`` takes (``names``: its FMI function names by role: get, set,
    set_time, set_states, get_derivatives), or None without the extension."""
    if os.environ.get("COSIM_ME_STAGES") == "python":
        return None
    full, fed, out = block._in.real_buffer, block._in_fed.real_buffer, block._out.real_buffer
    if max(full.n_values, out.n_values, block.nx) > MAX_VALUES:
        return None
    module = extension()
    if module is None:
        return None
    instance = block.instance
    dll = instance.slave.dll

    def address(name: str) -> int:
        return ctypes.cast(dll[name], ctypes.c_void_p).value

    def fail(function: int, status: int, t: float, doing: int) -> None:
        name = names[("get", "set", "set_time", "set_states", "get_derivatives")[function]]
        raise instance.failure(FMICallException(name, status), block.name, t, DOING[doing])

    functions = (instance.slave.component or 0, *(address(names[role]) for role in
                 ("get", "set", "set_time", "set_states", "get_derivatives")))
    references = tuple(ctypes.addressof(b.vrs) for b in (full, fed, out))
    counts = (full.n, full.n_values, fed.n, fed.n_values, out.n, out.n_values, block.nx)
    bounds = [e for pair in block._bounds for e in pair]
    # the Stage holds the block (a cycle through the block's __dict__, which the Stage,
    # no GC type, does not show the collector): ModelExchangeFmu.stop drops the calls
    stage = module.make(block, block._point, fail, _HELD, functions, references, counts,
                        list(block._fed), bounds, len(block.input_ports), block.fmu.version)
    return stage.outputs, stage.derivatives


class _Held:
    """The marker the C calls leave in the block's ``_point`` and ``_last_inputs``: the
    values are the C object's own copy (a Python path that moves the FMU replaces it)."""

    def __repr__(self) -> str:
        return "<held by me_stage>"


_HELD = _Held()
