"""The block contract: ports, parameters, state, outputs and derivatives.

A block is built from a name and parameter values; ``configure`` (written by each block
type) turns validated parameters into ports, feedthrough and state size. The equations
are two methods written against a math namespace ``m`` (see ``cosim.core.mathops``):

    outputs(m, t, x, u)      -> one list per output port
    derivatives(m, t, x, u)  -> list of len(state), for blocks with continuous state

``t`` is time in s, ``x`` the state as a list of floats, ``u`` one list per input port, in
the order the ports are declared. Equations read parameters from ``self.p`` (attribute
access), so the tracer can replace them by symbols. How a block is advanced in time is
the master's business: RK4 with substeps, or the exact zero-order-hold discretisation of
``linear_model`` when a block has one. Blocks that advance themselves (FMUs) set
``self_stepping`` and implement ``advance``; ``start`` and ``stop`` bracket every run.
docs/blocks.md shows how to write, test and export a block.

A *hybrid* block also has a discrete state ``d``, sample instants with ``update``, zero
crossings, time events and ``on_event`` returning a ``Reset`` (``cosim.core.hybrid``: a
block has a discrete state iff ``initial_discrete_state`` is non-empty, and then every
equation method takes ``d`` after ``u``). The ``call_*`` methods call an equation with or
without ``d`` as the block takes it, for the master and the tracer.

A mistake of a block's author (a parameter declared twice, a port named twice, a
feedthrough naming an input that does not exist) is a ``BlockDefinitionError``, raised
when the class is defined or when a block of it is built.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Sequence

from cosim.core.errors import BlockDefinitionError, DiagramError, ParameterError
from cosim.core.hybrid import (AFTER_EVENTS, BEFORE_EVENTS, DIRECTIONS, TIME_EVENT, Reset,
                               ZeroCrossing, check_hybrid, new_zero_crossing, overrides)
from cosim.core.limits import how_to_raise, limit
from cosim.core.parameters import Parameters, freeze

__all__ = ["Block", "Param", "Port", "Reset", "ZeroCrossing", "DIRECTIONS", "TIME_EVENT",
           "BEFORE_EVENTS", "AFTER_EVENTS", "REQUIRED"]

REQUIRED = object()


@dataclass(frozen=True)
class Port:
    """A named vector port of fixed size."""

    name: str
    size: int
    unit: str = ""


@dataclass(frozen=True)
class Param:
    """A parameter declaration: kind, default and the range a value must lie in.

    kinds: ``float``, ``int``, ``bool``, ``str`` (one of ``choices``), ``vector`` (a list
    of floats, or one float to be broadcast), ``matrix`` (a list of rows of floats),
    ``any`` (validated by the block itself).
    ``structural`` parameters shape the block (sizes, modes) and are fixed at export.
    """

    name: str
    kind: str = "float"
    default: Any = REQUIRED
    minimum: float | None = None
    exclusive_minimum: bool = False
    maximum: float | None = None
    choices: tuple = ()
    unit: str = ""
    doc: str = ""
    structural: bool = False

    def describe_range(self) -> str:
        if self.minimum is None:
            return ""
        return ("> " if self.exclusive_minimum else ">= ") + f"{self.minimum:g}"


def _repeated(names: Sequence[str]) -> list[str]:
    """The names that occur more than once, sorted."""
    return sorted({n for n in names if names.count(n) > 1})


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class Block:
    """Base of every block type.

    Subclasses set ``type_name``, ``doc``, ``params`` and implement ``configure``,
    ``outputs`` and, if they have state, ``derivatives``.
    """

    type_name: ClassVar[str] = ""
    doc: ClassVar[str] = ""
    params: ClassVar[tuple[Param, ...]] = ()
    #: True for blocks that advance themselves over a step (``advance``), like FMUs; the
    #: master then does not integrate their state, and the generated engines cannot run them
    self_stepping: ClassVar[bool] = False
    #: True for self-stepping blocks whose states the master may integrate with the rest of
    #: the continuous system instead (model-exchange FMUs): they implement ``outputs`` and
    #: ``derivatives`` on the block contract too, ``join_continuous_system``, the event
    #: hooks of ``cosim.solvers.events.ContinuousModel`` and, for discrete inputs set in
    #: event mode, ``pending_input_event(u)``, ``input_event(t, x)`` and ``step_ended``
    joins_continuous_system: ClassVar[bool] = False
    #: True for a block whose time events only store history (a transport delay's input
    #: samples): ``on_event(..., TIME_EVENT)`` returns a Reset of ``d`` alone, which moves
    #: no output by more than the block's interpolation error. The hybrid master applies
    #: those resets at their instants and evaluates the outputs again, but records them as
    #: no event (no row before and after, not in events.csv): docs/blocks.md "History"
    history_events: ClassVar[bool] = False
    #: True for a history block that sees its inputs just before and just after the events
    #: and instants of every point (``on_event(..., BEFORE_EVENTS)`` and ``AFTER_EVENTS``,
    #: Resets of ``d`` recorded as no event; ``cosim.core.hybrid``): a transport delay's
    #: record of the jumps of its input
    watches_input_jumps: ClassVar[bool] = False
    #: the line of the block's entry in its YAML file (set by the loader), for errors
    #: found when a run starts it
    source_line: int | None = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Check the class-level declarations when a block class is defined."""
        super().__init_subclass__(**kwargs)
        if not isinstance(cls.type_name, str) or not isinstance(cls.doc, str):
            raise BlockDefinitionError(f"block class {cls.__name__}: type_name and doc must "
                                       f"be strings")
        if not isinstance(cls.params, tuple) or not all(isinstance(p, Param)
                                                        for p in cls.params):
            raise BlockDefinitionError(f"block class {cls.__name__}: params must be a tuple "
                                       f"of Param")
        names = [p.name for p in cls.params]
        twice = _repeated(names)
        if twice:
            raise BlockDefinitionError(f"block class {cls.__name__}: parameter(s) "
                                       f"{', '.join(twice)} declared twice")

    def __init__(self, name: str, **values: Any):
        self.name = name
        self.p = Parameters(name, self._validated(values))
        self.input_ports: list[Port] = []
        self.output_ports: list[Port] = []
        self.feedthrough: dict[str, tuple[str, ...]] = {}
        self.initial_state: list[float] = []
        #: the discrete state's initial value; non-empty makes every equation take d
        self.initial_discrete_state: list[float] = []
        #: the sample period and phase (s) of ``update``, for blocks with one
        self.sample_time: float | None = None
        self.sample_offset: float = 0.0
        #: the declared zero crossings, in the order zero_crossings returns their values
        self.zero_crossing_list: list[ZeroCrossing] = []
        self.configure()
        self._check_configured()
        freeze(self.p)                # read-only from now on: Diagram.set changes one

    # -- what subclasses write -------------------------------------------------------
    def configure(self) -> None:
        """Declare ports, feedthrough and initial state from ``self.p``."""
        raise BlockDefinitionError(f"block class {type(self).__name__} must implement "
                                   f"configure() (declare its ports and state)")

    def outputs(self, m, t: float, x: Sequence[float], u: Sequence[Sequence[float]]) -> list:
        """One list per output port, each of the port's size: y(t, x, u)."""
        raise NotImplementedError

    def derivatives(self, m, t: float, x: Sequence[float], u: Sequence[Sequence[float]]) -> list:
        return []

    # -- hybrid equations (cosim.core.hybrid; with a discrete state each takes d after u) --
    def zero_crossings(self, m, t: float, x: Sequence[float], u: Sequence[Sequence[float]],
                       *d) -> list:
        """One value per declared zero crossing (an event when one changes sign)."""
        return []

    def on_event(self, m, t: float, x: Sequence[float], u: Sequence[Sequence[float]],
                 *d_event) -> Reset | None:
        """At one of the block's events (``event``: the crossing's name or ``TIME_EVENT``):
        a ``Reset`` of x, d or a stop, or None (nothing changes)."""
        return None

    def update(self, m, t: float, x: Sequence[float], u: Sequence[Sequence[float]],
               d: Sequence[float]) -> list:
        """The next discrete state, at each sample instant t (s), after the outputs at t."""
        return list(d)

    def next_time_event(self, t: float) -> float | None:
        """The block's next switch time (s) after t, or None: the master cuts the step there."""
        return None

    def linear_model(self):
        """(A, B, C, D) as nested lists if the block is linear time-invariant, else None.

        Inputs and outputs of the model are the concatenation of all ports, in order. A
        block that has one is advanced exactly (zero-order hold) instead of by RK4.
        """
        return None

    # -- run hooks (defaults do nothing; cosim.run calls start and stop on every block) ---
    def start(self, t_start: float, step: float) -> None:
        """Called once before the first evaluation of a run (t_start and step in s)."""

    def advance(self, t: float, h: float, u: Sequence[Sequence[float]]) -> None:
        """Self-stepping blocks only: advance from t to t + h (s) with the inputs u held."""
        raise NotImplementedError(f"block '{self.name}' ({self.type_name}) is not self-stepping")

    def held_inputs(self) -> list[int]:
        """Self-stepping blocks: the positions (in the inputs' flat vector) a master that
        extrapolates inputs over a step gives at their value at the communication point
        instead (discrete ones: an integer or a Boolean has no mean over a step)."""
        return []

    def held_outputs(self) -> list[int]:
        """Self-stepping blocks: the positions (in the outputs' flat vector) a master that
        extrapolates outputs within a step holds at their value at the communication point
        instead (discrete ones change only at points)."""
        return []

    def stop(self) -> None:
        """Called once after the last step of a run, also after a failure."""

    # -- saving and restoring the state a self-stepping block holds (step control) -------
    def can_save_state(self) -> bool:
        """Whether ``save_state``/``restore_state`` work (an FMU that can get and set its
        state); the master keeps native blocks' state itself, so they need not."""
        return False

    def save_state(self) -> Any:
        """A snapshot of the state the block holds, for ``restore_state``."""
        raise NotImplementedError(f"block '{self.name}' cannot save its state")

    def restore_state(self, saved: Any) -> None:
        """Go back to a snapshot of ``save_state`` (a step rolled back)."""
        raise NotImplementedError(f"block '{self.name}' cannot restore its state")

    def discard_state(self, saved: Any) -> None:
        """A snapshot is no longer needed (free what it holds)."""

    # -- the initial values' propagation (libcosim's initialization) -----------------------
    def propagates_initial_inputs(self) -> bool:
        """True for a block whose outputs are read before a point's inputs are set (a CS
        FMU with ``output_dependencies: none``): before the first point the run then
        passes the initial values along the connections, one pass per block, each setting
        such a block's inputs (``initial_inputs``) and reading every block's outputs, as
        libcosim's initialization does (``cosim.solvers.initial_values``)."""
        return False

    def initial_inputs(self, t: float, u: list[list[float]]) -> None:
        """Set every input to ``u`` (per port) at the start time t, in s, before the
        outputs are read again (only called when ``propagates_initial_inputs``)."""

    # -- helpers for subclasses ------------------------------------------------------
    def wide_integer_outputs(self) -> set[str]:
        """The output ports carrying 64-bit integers, which may lie beyond 2**53 (an FMU's
        Int64/UInt64 outputs; ``cosim.core.integer_signals``). Default: none."""
        return set()

    def wide_integer_inputs(self) -> set[str]:
        """The input ports that take 64-bit integers exactly (an FMU's Int64/UInt64
        inputs). Default: none (a double port)."""
        return set()

    def accept_unconnected(self, ports: list[str]) -> str | None:
        """``Diagram.check``: the input ports named are connected to nothing. None: the
        block takes them away and runs without them (an FMU: their start values); else
        why not ('' for no reason): the diagram is refused. Default: refused."""
        return ""

    def add_input(self, name: str, size: int, unit: str = "") -> None:
        self.input_ports.append(Port(name, size, unit))

    def add_output(self, name: str, size: int, unit: str = "",
                   depends_on: Sequence[str] = ()) -> None:
        """Declare an output port; ``depends_on`` names the inputs it feeds through."""
        self.output_ports.append(Port(name, size, unit))
        self.feedthrough[name] = tuple(depends_on)

    def add_zero_crossing(self, name: str, direction: str = "either") -> None:
        """Declare a zero crossing: ``direction`` rising (- to +), falling or either."""
        where = f"block '{self.name}' ({self.type_name or type(self).__name__})"
        self.zero_crossing_list.append(new_zero_crossing(where, self.zero_crossing_list,
                                                         name, direction))

    def vector(self, name: str, size: int) -> list[float]:
        """Parameter ``name`` as a list of ``size`` floats (a single value is broadcast)."""
        value = getattr(self.p, name)
        if len(value) == 1 and size != 1:
            value = value * size
        if len(value) != size:
            raise ParameterError(self.name, name,
                                 f"must have {size} elements, got {len(value)}")
        setattr(self.p, name, value)
        return value

    def fail(self, name: str, problem: str) -> ParameterError:
        """A ParameterError naming this block and parameter ``name``, to raise."""
        return ParameterError(self.name, name, problem)

    # -- introspection used by the diagram and master --------------------------------
    @property
    def state_size(self) -> int:
        return len(self.initial_state)

    @property
    def discrete_size(self) -> int:
        return len(self.initial_discrete_state)

    @property
    def has_discrete_state(self) -> bool:
        """True iff initial_discrete_state is non-empty: then every equation takes d."""
        return bool(self.initial_discrete_state)

    @property
    def has_time_events(self) -> bool:
        return overrides(self, "next_time_event")

    @property
    def has_update(self) -> bool:
        return overrides(self, "update")

    @property
    def is_hybrid(self) -> bool:
        """A discrete state, zero crossings, time events, update or on_event."""
        return bool(self.initial_discrete_state or self.zero_crossing_list
                    or self.has_time_events or self.has_update or overrides(self, "on_event"))

    # -- the equations called with d when the block takes it (master, tracer) ----------
    def call_outputs(self, m, t, x, u, d=()) -> list:
        return self.outputs(m, t, x, u, d) if self.initial_discrete_state \
            else self.outputs(m, t, x, u)

    def call_derivatives(self, m, t, x, u, d=()) -> list:
        return self.derivatives(m, t, x, u, d) if self.initial_discrete_state \
            else self.derivatives(m, t, x, u)

    def call_zero_crossings(self, m, t, x, u, d=()) -> list:
        return self.zero_crossings(m, t, x, u, d) if self.initial_discrete_state \
            else self.zero_crossings(m, t, x, u)

    def call_on_event(self, m, t, x, u, d, event: str) -> Reset | None:
        return self.on_event(m, t, x, u, d, event) if self.initial_discrete_state \
            else self.on_event(m, t, x, u, event)

    def input_index(self, port: str) -> int | None:
        return next((i for i, p in enumerate(self.input_ports) if p.name == port), None)

    def output_index(self, port: str) -> int | None:
        return next((i for i, p in enumerate(self.output_ports) if p.name == port), None)

    def parameter_values(self) -> dict[str, Any]:
        return dict(vars(self.p))

    # -- validation ------------------------------------------------------------------
    @classmethod
    def param_spec(cls, name: str) -> Param | None:
        return next((p for p in cls.params if p.name == name), None)

    def _validated(self, values: dict[str, Any]) -> dict[str, Any]:
        known = {p.name for p in self.params}
        for key in values:
            if key not in known:
                expected = ", ".join(sorted(known)) or "none"
                raise ParameterError(self.name, key, f"is unknown (expected one of: {expected})")
        result = {}
        for spec in self.params:
            if spec.name in values:
                result[spec.name] = self._check(spec, values[spec.name])
            elif spec.default is REQUIRED:
                raise ParameterError(self.name, spec.name, "is missing")
            else:
                result[spec.name] = self._check(spec, spec.default) if spec.default is not None \
                    else None
        return result

    def _check(self, spec: Param, value: Any) -> Any:
        def bad(problem: str) -> ParameterError:
            return ParameterError(self.name, spec.name, problem)

        def check_number(v: Any) -> float:
            if not _is_number(v):
                raise bad(f"must be a number, got {v!r}")
            v = float(v)
            if v != v:
                raise bad("must be a number, got NaN")
            if v in (math.inf, -math.inf):
                raise bad(f"must be a finite number, got {v:g}")
            if spec.minimum is not None:
                if v < spec.minimum or (spec.exclusive_minimum and v == spec.minimum):
                    raise bad(f"must be {spec.describe_range()}, got {v:g}")
            if spec.maximum is not None and v > spec.maximum:
                raise bad(f"must be <= {spec.maximum:g}, got {v:g}")
            return v

        kind = spec.kind
        if kind == "float":
            return check_number(value)
        if kind == "int":
            if not isinstance(value, int) or isinstance(value, bool):
                raise bad(f"must be a whole number, got {value!r}")
            if spec.structural and value > limit("port_size"):    # before any allocation
                raise bad(f"is {value}: more elements than a port may have "
                          f"{how_to_raise('port_size')}")
            return int(check_number(value))
        if kind == "bool":
            if not isinstance(value, bool):
                raise bad(f"must be true or false, got {value!r}")
            return value
        if kind == "str":
            if not isinstance(value, str) or (spec.choices and value not in spec.choices):
                raise bad(f"must be one of {', '.join(map(str, spec.choices))}, got {value!r}")
            return value
        if kind == "vector":
            items = value if isinstance(value, (list, tuple)) else [value]
            if not items:
                raise bad("must not be empty")
            return [check_number(v) for v in items]
        if kind == "matrix":
            if not isinstance(value, (list, tuple)) or not all(
                    isinstance(row, (list, tuple)) for row in value):
                raise bad(f"must be a list of rows, got {value!r}")
            if len({len(row) for row in value}) > 1:
                raise bad("rows must all have the same length")
            return [[check_number(v) for v in row] for row in value]
        return value

    def _check_configured(self) -> None:
        """What ``configure`` declared must be consistent: a BlockDefinitionError if not."""
        where = f"block '{self.name}' ({self.type_name or type(self).__name__})"
        if self.self_stepping and type(self).advance is Block.advance:
            raise BlockDefinitionError(f"{where}: a self_stepping block must implement "
                                       f"advance(t, h, u)")
        if self.output_ports and type(self).outputs is Block.outputs:
            raise BlockDefinitionError(f"{where}: a block with outputs must implement "
                                       f"outputs(m, t, x, u)")
        if self.state_size and not self.self_stepping \
                and type(self).derivatives is Block.derivatives:
            raise BlockDefinitionError(f"{where}: a block with state must implement "
                                       f"derivatives(m, t, x, u)")
        names = [p.name for p in self.input_ports] + [p.name for p in self.output_ports]
        twice = _repeated(names)
        if twice:
            raise BlockDefinitionError(f"{where}: port name(s) {', '.join(twice)} used twice")
        for port in self.input_ports + self.output_ports:
            if not isinstance(port.size, int) or port.size < 1:
                raise BlockDefinitionError(f"{where}: port '{port.name}' has size "
                                           f"{port.size!r} (expected a whole number >= 1)")
            if port.size > limit("port_size"):
                raise DiagramError(f"{where}: port '{port.name}' has {port.size} elements "
                                   f"{how_to_raise('port_size')}")
        for out, deps in self.feedthrough.items():
            unknown = [d for d in deps if self.input_index(d) is None]
            if unknown:
                raise BlockDefinitionError(f"{where}: output '{out}' depends_on unknown "
                                           f"input(s) {', '.join(unknown)}")
        check_hybrid(self, where)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} '{self.name}'>"
