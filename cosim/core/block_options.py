"""How the master treats one block, beside its parameters: sampling and extrapolation.

In a diagram file these sit in the block's entry next to ``type``::

    controller: {type: gain, k: 2.0, sample_time: 0.001, sample_offset: 0.0}
    actuator:   {type: fmu, path: actuator.fmu, extrapolation: 1}

- ``sample_time`` (s): the block is *sampled*: it reads its inputs at t = offset + j T
  and holds its outputs in between (a digital controller); its state, if any, is advanced
  from one sample to the next with the inputs held. T must be a whole multiple of the
  communication step, and so must the offset (docs/master.md).
- ``extrapolation`` (0, 1 or 2): for blocks that step themselves (co-simulation FMUs), the
  order of the polynomial through past communication points from which their inputs over
  a step and their outputs within it are predicted. Default 1 (see ``DEFAULT_EXTRAPOLATION``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from cosim.core.errors import BlockOptionError

#: the option names a block entry may carry beside its parameters
OPTION_NAMES = ("sample_time", "sample_offset", "extrapolation")
#: orders of extrapolation the master implements
EXTRAPOLATION_ORDERS = (0, 1, 2)
#: linear extrapolation: the coupling error of a co-simulation FMU drops from first to
#: second order in the step (measured in tests/system/test_convergence_orders.py) at no
#: extra FMU call; quadratic gains little more and overshoots at every kink of a signal
DEFAULT_EXTRAPOLATION = 1
#: relative slack when checking that a time is a whole multiple of the step
MULTIPLE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class BlockOptions:
    """The master's options of one block (see the module docstring). Times in s."""

    sample_time: float | None = None
    sample_offset: float = 0.0
    extrapolation: int | None = None      # None: DEFAULT_EXTRAPOLATION where it applies

    @property
    def sampled(self) -> bool:
        return self.sample_time is not None


def options_from_entry(block: str, values: dict[str, Any]) -> BlockOptions:
    """BlockOptions from the option keys of a block entry; BlockOptionError if one is wrong."""
    def number(key: str) -> float:
        value = values[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise _error(block, key, f"must be a finite number, got {value!r}")
        return float(value)

    sample_time = number("sample_time") if "sample_time" in values else None
    if sample_time is not None and not sample_time > 0:
        raise _error(block, "sample_time", f"must be > 0, got {sample_time:g}")
    offset = number("sample_offset") if "sample_offset" in values else 0.0
    if "sample_offset" in values and sample_time is None:
        raise _error(block, "sample_offset", "needs a sample_time")
    if not offset >= 0 or (sample_time is not None and offset >= sample_time):
        raise _error(block, "sample_offset", f"must be >= 0 and less than the sample_time, "
                                             f"got {offset:g}")
    extrapolation = values.get("extrapolation")
    if "extrapolation" in values and (type(extrapolation) is not int
                                      or extrapolation not in EXTRAPOLATION_ORDERS):
        raise _error(block, "extrapolation", f"must be one of 0, 1, 2 (the polynomial order), "
                                             f"got {extrapolation!r}")
    return BlockOptions(sample_time, offset, extrapolation)


def whole_multiple(value: float, step: float) -> int | None:
    """``value / step`` if it is a whole number (to rounding), else None."""
    ratio = value / step
    if not math.isfinite(ratio):
        return None
    n = round(ratio)
    return n if abs(ratio - n) <= MULTIPLE_TOLERANCE * max(1.0, ratio) else None


def _error(block: str, key: str, problem: str) -> BlockOptionError:
    return BlockOptionError(block, key, problem)


def check_options(block: str, options: BlockOptions, kind: str, step: float,
                  coupling: str, solver: str = "cosim") -> None:
    """The options fit the block, the communication step (s), the coupling and the solver;
    BlockOptionError if not. ``kind``: "native", "discrete" (a native block with
    ``update``: the option is its sample period, any multiple of the step or none), "cs" (a
    block that steps itself) or "me" (a model-exchange FMU, which joins the continuous
    system)."""
    if options.extrapolation is not None and kind != "cs":
        raise _error(block, "extrapolation", "applies only to co-simulation FMUs (blocks "
                                             "that step themselves)")
    given = "sample_time" if options.sampled else "extrapolation"
    if options.sampled or options.extrapolation is not None:
        if solver != "cosim":
            raise _error(block, given, f"needs solver: cosim (the {solver} solver integrates "
                                       f"every block continuously)")
        if coupling != "continuous":
            raise _error(block, given, f"needs coupling: continuous (coupling {coupling} "
                                       f"holds every input over the step)")
    if not options.sampled:
        return
    if kind == "discrete":               # update at its instants: any period, any phase
        return
    if kind == "me":
        raise _error(block, "sample_time", "cannot be given to a model-exchange FMU block (it "
                                           "joins the continuous system; a co-simulation "
                                           "FMU can be sampled: doStep at its instants)")
    periods = whole_multiple(options.sample_time, step)
    if not periods:
        raise _error(block, "sample_time", f"{options.sample_time:g} s is not a whole multiple "
                                           f"of the communication step {step:g} s")
    if whole_multiple(options.sample_offset, step) is None:
        raise _error(block, "sample_offset", f"{options.sample_offset:g} s is not a whole "
                                             f"multiple of the communication step {step:g} s")


def block_kind(block) -> str:
    """What ``check_options`` calls a block: native, discrete, cs (steps itself) or me."""
    if not block.self_stepping:
        return "discrete" if getattr(block, "has_update", False) else "native"
    return "me" if block.joins_continuous_system else "cs"
