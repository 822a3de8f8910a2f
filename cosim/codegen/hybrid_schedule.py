"""When an exported hybrid model's events happen: what ``GroupModel.hybrid``
(``cosim.codegen.hybrid_group``) leaves to the exporter, for ``cosim.codegen.
hybrid_emitter`` and the hybrid master in C (``runtime/cosim_hybrid.c``).

- each discrete block's sample period and phase (its own ``sample_time``, or its diagram
  entry's ``sample_time`` option);
- each block's time events: ``next_time_event(t)`` is a function of time alone (and of
  parameters fixed at export), so its chain from the diagram's t_start (t1 = f(t_start),
  t2 = f(t1), ...) is tabulated at export, up to the first time after the diagram's t_end
  (at most ``MAX_TIME_EVENTS``); past the table the FMU has no more time events;
- the master's event settings: event_tolerance, max_event_iterations, min_event_interval.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from cosim.core.errors import ExportError

#: more time events than this before the diagram's t_end are refused at export
MAX_TIME_EVENTS = 100_000


@dataclass
class HybridSchedule:
    """The sample periods, time-event tables and event settings of a hybrid model."""

    periods: dict[str, tuple[float, float]]       # discrete block -> (period, offset), s
    time_events: dict[str, list[float]] = field(default_factory=dict)   # block -> times, s
    event_tolerance: float = 1e-12
    max_event_iterations: int = 100
    min_event_interval: float = 1e-12


def time_event_table(block, t_start: float, t_end: float) -> list[float]:
    """The chain of ``block.next_time_event`` from t_start (s) to the first time past t_end."""
    times: list[float] = []
    t = t_start
    while len(times) <= MAX_TIME_EVENTS:
        value = block.next_time_event(t)
        if value is None:
            return times
        value = float(value)
        if not value > t:
            raise ExportError(f"block '{block.name}': next_time_event({t:.12g}) returned "
                              f"{value!r}, not a time after t")
        times.append(value)
        if value > t_end:
            return times
        t = value
    raise ExportError(f"block '{block.name}': more than {MAX_TIME_EVENTS} time events before "
                      f"t_end = {t_end:g} s cannot be tabulated in an FMU")


def hybrid_schedule(model, diagram) -> HybridSchedule:
    """The schedule of ``model`` (a GroupModel with ``hybrid``) from its ``diagram``."""
    settings, periods = diagram.settings, {}
    for update in model.hybrid.updates:
        block = diagram.blocks[update.block]
        options = diagram.options_of(update.block)
        if block.sample_time is not None:
            periods[update.block] = (float(block.sample_time), float(block.sample_offset))
        elif options.sampled:
            periods[update.block] = (float(options.sample_time), float(options.sample_offset))
        else:
            raise ExportError(f"block '{update.block}' ({block.type_name}) has update but no "
                              f"sample_time", file=diagram.file, line=block.source_line)
    tables = {name: time_event_table(diagram.blocks[name], settings.t_start, settings.t_end)
              for name in model.hybrid.time_event_blocks}
    return HybridSchedule(periods, tables, settings.event_tolerance,
                          settings.max_event_iterations, settings.min_event_interval)
