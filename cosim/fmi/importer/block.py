"""An FMU as a block: ``type: fmu`` in YAML.

    actuator:
      type: fmu
      path: ../fmus/actuator.fmu   # relative to the YAML file's folder
      interface: cs                # cs (default when the FMU has it) | me
      inputs:  {u: [u1, u2]}       # block port -> the FMU's input variables, in order
      outputs: {y: [y1, y2]}       # block port -> the FMU's output variables
      parameters: {k: 100}         # start values, set before initialisation

Without ``inputs``/``outputs`` every numeric or Boolean input/output variable becomes a
port named after it (size 1; an FMI 3 array: its elements). Values are converted exactly
at the FMU boundary (``cosim.fmi.importer.values``); discrete inputs are set only where
the FMI state machine allows (co-simulation: at communication points; model exchange: in
event mode, ``model_exchange``). Feedthrough comes from the FMU's ModelStructure. Both kinds step
themselves (``self_stepping``): a co-simulation FMU by ``doStep`` over each communication
step; a model-exchange FMU by RK4 with ``substeps`` steps and its events handled
(``cosim.solvers.events``). The FMU is instantiated in ``start`` and freed in ``stop``.
"""
from __future__ import annotations

import ctypes
import logging
from pathlib import Path
from typing import Any

from fmpy.fmi1 import FMICallException

from cosim.core.block import REQUIRED, Block, Param
from cosim.core.errors import FmuError, SimulationError, SimulationStopped, StoppedInsideStep
from cosim.fmi.importer.clocks import ClockSchedule, check_clocks, no_clocks
from cosim.fmi.importer.description import FmuFile
from cosim.fmi.importer.instance import FmuInstance
from cosim.fmi.importer.port_io import PortValues, is_discrete
from cosim.fmi.importer.values import ConversionError

#: the importer's own warnings (not "cosim.fmi", whose messages, the FMUs', the console
#: shows only with -v)
LOG = logging.getLogger("cosim.fmu")
MAX_EVENT_ITERATIONS = 1000
#: FMI 3 CS with event mode: doStep calls in one communication step, at most
MAX_STEPS_PER_STEP = 10_000


def _slack(t: float) -> float:
    return 1e-12 * max(1.0, abs(t))


class FmuBlock(Block):
    """Common part of the co-simulation and model-exchange FMU blocks."""

    type_name = "fmu"
    doc = ("An FMU (FMI 2.0/3.0, co-simulation or model exchange) imported with fmpy: "
           "`path`, `interface`, `inputs`/`outputs` ({port: [variables]}), `parameters`.")
    params = (
        Param("path", "str", default=REQUIRED, doc="the .fmu file, relative to the YAML file"),
        Param("interface", "str", default=None, choices=("cs", "me"),
              doc="cs (co-simulation) or me (model exchange); default cs when available"),
        Param("inputs", "any", default=None, doc="{port: [input variables]}"),
        Param("outputs", "any", default=None, doc="{port: [output variables]}"),
        Param("parameters", "any", default=None, doc="{variable: start value}"),
        Param("record", "any", default=None,
              doc="[variables] of any causality (locals, der(x)) as extra output ports, "
                  "named after them (der(x): der_x_), read with the outputs"),
        Param("output_dependencies", "str", default="declared",
              choices=("declared", "declared_only", "none"),
              doc="CS: which inputs the outputs depend on at a communication point: declared "
                  "(the ModelStructure's; an output listing none depends on every input, as "
                  "FMI 2.0 says), declared_only (an output listing none depends on no "
                  "input), none (outputs read before the point's inputs are set: after the "
                  "step, with its inputs, libcosim's ordering)"),
        Param("integrator", "str", default="rk4", choices=("rk4", "bdf", "radau"),
              doc="ME: rk4 (the master's RK4, joined to the continuous system on the "
                  "continuous coupling) or scipy's implicit bdf / radau (variable step, for "
                  "stiff FMUs: the block steps itself, inputs held over each step)"),
        Param("atol", "float", default=None, minimum=0.0, exclusive_minimum=True,
              doc="ME with bdf/radau: solve_ivp's absolute tolerance (default rtol * 1e-3)"),
        Param("strict", "bool", default=False,
              doc="refuse an FMU whose modelDescription.xml has validation problems "
                  "(default: warn and run, as fmpy does)"),
        Param("substeps", "int", default=1, minimum=1, doc="ME: RK4 steps per communication step"),
        Param("tolerance", "float", default=None, minimum=0.0, exclusive_minimum=True,
              doc="relative tolerance passed to the FMU at setup"),
        Param("event_tolerance", "float", default=1e-12, minimum=0.0, exclusive_minimum=True,
              unit="s", doc="ME: time tolerance of state-event location"),
    )
    self_stepping = True

    def __init__(self, name: str, fmu: FmuFile, kind: str, **values: Any):
        self.fmu = fmu
        self.interface = kind               # the interface in use: cs or me
        super().__init__(name, **values)

    def configure(self) -> None:
        try:
            self._map_ports()
        except FmuError as error:       # the loader adds the YAML file and line
            raise FmuError(f"block '{self.name}': {error}") from None

    #: input ports connected to nothing, left out: the FMU keeps their start values
    _unconnected: frozenset[str] = frozenset()

    def accept_unconnected(self, ports: list[str]) -> str | None:
        """Input ports connected to nothing are left out (never set: the FMU keeps their
        start values, those of ``parameters`` where given, as fmpy runs it), with a warning
        naming each; refused (the reason returned) if a variable of one has no start value."""
        maps = {port.name: port for port in self.input_maps}
        given = self.p.parameters or {}
        starts = []
        for name in ports:
            for variable in maps[name].variables:
                start = given.get(variable.name, variable.start)
                if start is None:
                    return f"FMU variable {variable.name} has no start value to run with"
                starts.append(f"{variable.name} = {start}")
        LOG.warning("block '%s': input%s %s not connected: the FMU keeps %s start value%s "
                    "(%s)", self.name, "s" if len(ports) > 1 else "", ", ".join(ports),
                    "their" if len(starts) > 1 else "its", "s" if len(starts) > 1 else "",
                    ", ".join(starts))
        self._unconnected = self._unconnected | set(ports)
        self.input_ports, self.output_ports, self.feedthrough = [], [], {}
        try:
            self._map_ports()
        except FmuError as error:
            raise FmuError(f"block '{self.name}': {error}") from None
        return None

    def _map_ports(self) -> None:
        """The ports, start values and feedthrough from the YAML mapping and the FMU."""
        fmu, p = self.fmu, self.p
        self.start_values = fmu.start_values(p.parameters or {})
        fmu.structural = fmu.array_sizes(self.start_values)        # the ports' sizes use them
        mapping = p.inputs if p.inputs is not None else fmu.default_mapping("input")
        if self._unconnected and isinstance(mapping, dict):
            mapping = {k: v for k, v in mapping.items() if k not in self._unconnected}
        inputs = fmu.ports(mapping, "input", "inputs")
        outputs = fmu.ports(p.outputs if p.outputs is not None
                            else fmu.default_mapping("output"), "output", "outputs")
        if p.integrator != "rk4" and self.interface != "me":
            raise fmu.error(f"integrator: {p.integrator} applies to the model-exchange "
                            f"interface only (a co-simulation FMU integrates itself)")
        if p.output_dependencies != "declared" and self.interface != "cs":
            raise fmu.error(f"output_dependencies: {p.output_dependencies} applies to the "
                            f"co-simulation interface only (a model-exchange FMU's outputs "
                            f"are read at every stage, after its inputs)")
        feedthrough = fmu.feedthrough(inputs, outputs, self.interface,
                                      undeclared_all=p.output_dependencies == "declared")
        if p.output_dependencies == "none":
            feedthrough = {port: [] for port in feedthrough}
        if p.record is not None:            # read, not fed through: recording only
            recorded = fmu.recorded_ports(p.record, [port.name for port in outputs])
            outputs = outputs + recorded
            feedthrough.update({port.name: [] for port in recorded})
        for port in inputs:
            self.add_input(port.name, port.size, port.unit)
        for port in outputs:
            self.add_output(port.name, port.size, port.unit, depends_on=feedthrough[port.name])
        self.input_maps, self.output_maps = inputs, outputs
        cs = fmu.description.coSimulation
        #: FMI 3 CS with event mode: asked for, with early return allowed
        self.event_mode = self.interface == "cs" and fmu.version == 3 \
            and bool(getattr(cs, "hasEventMode", False))
        check_clocks(fmu, self.interface, self.event_mode)
        # the shared library is not loaded here: only a run (``start``) or `cosim validate
        # --load` (``check_binary_loads``) runs an FMU's native code (docs/security.md)
        fed = {d for deps in feedthrough.values() for d in deps}
        self._fed = [i for i, port in enumerate(inputs) if port.name in fed]
        self.initial_state = []
        self.instance: FmuInstance | None = None

    # -- life cycle ------------------------------------------------------------------------
    def start(self, t0: float, h: float) -> None:
        """Instantiate and initialise the FMU; ``h`` is the communication step in s."""
        self.stop()
        self.check_step(h)
        self.h = h
        instance = self.instance = FmuInstance(self.fmu, self.interface, self.name)
        try:
            self._instantiate(instance)
            instance = self.instance               # a second one if the first was refused
            tolerance = self.tolerance
            instance.setup_experiment(t0, None, tolerance)        # FMI 2; then the values
            instance.set_start_values(self.start_values)
            instance.enter_initialization(t0, None, tolerance)
            instance.exit_initialization()
            self._buffers()
            self.clocks = self._clock_schedule(t0)
            self.initialized(t0)
        except FMICallException as error:
            failure = instance.failure(error, self.name, t0, "initialising")
            self.stop()
            raise FmuError(str(failure))
        except FmuError as error:
            self.stop()                      # the master calls stop only after a started run
            raise FmuError(f"block '{self.name}': {error}")
        except Exception:
            self.stop()
            raise

    @property
    def tolerance(self) -> float | None:
        """The relative tolerance passed to the FMU: the block's ``tolerance``, else its
        DefaultExperiment's (as fmpy passes it), else none."""
        if self.p.tolerance is not None:
            return self.p.tolerance
        experiment = self.fmu.description.defaultExperiment
        value = getattr(experiment, "tolerance", None) if experiment is not None else None
        return float(value) if value not in (None, "") else None

    def _instantiate(self, instance: FmuInstance) -> None:
        """Instantiate (FMI 3 CS with event mode: if the FMU refuses instantiation with
        it, again without, as fmpy does, with a warning; the block then steps without
        event mode)."""
        if not self.event_mode:
            instance.instantiate(False)
            return
        try:
            instance.instantiate(True)
        except FmuError as error:
            LOG.warning("block '%s': %s; instantiated again without event mode (as fmpy "
                        "does): the FMU's events are then handled inside its doStep",
                        self.name, error)
            instance.free(terminate=False)
            self.instance = instance = FmuInstance(self.fmu, self.interface, self.name)
            instance.instantiate(False)
            self.event_mode = False

    def stop(self) -> None:
        if self.instance is not None:
            instance, self.instance = self.instance, None
            instance.free(terminate=True)

    def check_step(self, h: float) -> None:
        """Raise FmuError if the FMU cannot take communication steps of ``h``."""

    #: input elements fed by piecewise-constant sources (``hold_inputs``)
    _held_sources: tuple[int, ...] = ()

    def hold_inputs(self, positions: list[int]) -> None:
        """The input elements whose sources are piecewise constant (a sampled block, a CS
        FMU's discrete output; ``cosim.solvers.held_sources``): held, not extrapolated."""
        self._held_sources = tuple(positions)

    def held_inputs(self) -> list[int]:
        """The discrete input elements (integer, Boolean, variability discrete) and those
        fed by piecewise-constant sources: on the continuous coupling they are given at
        their value at the communication point, not extrapolated, as on the held-input
        couplings."""
        return sorted(set(_discrete_positions(self.input_maps)) | set(self._held_sources))

    def held_outputs(self) -> list[int]:
        """The discrete output elements: held between communication points on the
        continuous coupling, not extrapolated (an integer output stays an integer)."""
        return _discrete_positions(self.output_maps)

    def _discrete_at_point(self, t: float, u) -> None:
        """At a communication point, before the outputs: set changed discrete inputs where
        they have their own buffer (in event mode)."""

    def initialized(self, t0: float) -> None:
        """Called after exitInitializationMode."""

    def _clock_schedule(self, t0: float) -> ClockSchedule:
        """The FMU's clocks (FMI 3), their intervals asked now, after initialization."""
        if self.fmu.version == 2:
            return no_clocks(self.name)
        calls = self.instance.calls.clock_calls(self.instance.slave)
        schedule = ClockSchedule(self.fmu.description.modelVariables, calls, self.name)
        schedule.start(t0)
        return schedule

    def _buffers(self) -> None:
        """The ports' value buffers; where discrete inputs are set only in event mode (ME,
        CS with event mode), they have their own."""
        instance = self.instance
        fed_ports = [self.input_maps[i] for i in self._fed]
        split = self.interface == "me" or self.event_mode
        continuous = (lambda v: not is_discrete(v)) if split else None
        self._in = PortValues(instance, self.input_maps, continuous)
        self._in_fed = PortValues(instance, fed_ports, continuous)
        self._in_discrete = PortValues(instance, self.input_maps if split else [], is_discrete)
        self._discrete_set: list | None = None     # the discrete inputs last set
        held = {i for i, port in enumerate(self.input_maps)
                if any(is_discrete(v) for v in port.variables)}
        #: ``outputs`` reads the discrete inputs only if every port holding one is fed through:
        #: another's value there may be the last point's (its source can come after this block
        #: in the evaluation order); they are then set at the step (``advance``; joined ME: the
        #: start of the master's step), with the inputs of the point
        self._discrete_in_outputs = held <= set(self._fed)
        self._out = PortValues(instance, self.output_maps)
        bounds, start = [], 0
        for port in self.output_maps:
            bounds.append((start, start + port.size))
            start += port.size
        self._bounds = bounds
        self._last_inputs: list | None = None

    # -- per communication point -----------------------------------------------------------
    def outputs(self, m, t, x, u):
        fed = [e for i in self._fed for e in u[i]] if self._fed else []
        if self._discrete_in_outputs and not self._in_discrete.empty:
            try:
                if fed:
                    self._in_fed.set(fed)           # first: an event at t sees them
                self._discrete_at_point(t, u)
            except (FMICallException, ConversionError) as error:
                raise self._call_failure(error, t, "reading outputs")
        flat = self.outputs_flat(t, fed)
        return [flat[a:b] for a, b in self._bounds]

    def outputs_flat(self, t: float, fed: list[float]) -> list[float]:
        """Every output element at t, in port order, after setting ``fed``: the elements
        of the inputs the outputs depend on (``fed_ports``), flat (the generated loop's
        call, ``cosim.solvers.plan.CalledBlock``; ``outputs`` cuts it into ports)."""
        try:
            if fed:
                self._in_fed.set(fed)
                if len(self._fed) == len(self.input_ports):
                    self._last_inputs = fed
            return self._out.get()
        except (FMICallException, ConversionError) as error:
            raise self._call_failure(error, t, "reading outputs")

    def _call_failure(self, error: Exception, t: float, doing: str,
                      fmu_time: float | None = None) -> SimulationError:
        """What went wrong in FMI calls at t (s), naming the block and the time: a call that
        failed (FMICallException: the FMU's status and logged message while ``doing``; at
        ``fmu_time`` if the FMU was elsewhere, e.g. within a step) or a value the variable's
        type cannot hold (ConversionError)."""
        if isinstance(error, ConversionError):
            return SimulationError(str(error), block=self.name, time=t)
        return self.instance.failure(error, self.name, t if fmu_time is None else fmu_time,
                                     doing)

    @property
    def called_problem(self) -> str | None:
        """Why the generated loop cannot call this FMU (``cosim.solvers.plan.CalledBlock``),
        or None: it calls ``outputs_flat``/``advance_flat``, which set no discrete inputs
        in event mode and step without it."""
        if getattr(self, "event_mode", False):
            return "uses co-simulation event mode, which the generated loop does not call"
        if any(v.type == "Clock" for v in self.fmu.description.modelVariables):
            return "has clocks, whose ticks only the interpreted engine handles"
        if getattr(self, "discrete_inputs", None):
            return (f"has discrete inputs ({', '.join(self.discrete_inputs)}), set in event "
                    f"mode, which the generated loop does not do")
        return None

    def direct_calls(self) -> dict | None:
        """For the generated loop (``cosim.solvers.plan.CalledBlock``), once started: the FMI
        calls that ``outputs_flat``/``advance_flat`` reduce to, to be written inline, or None
        where they do more (see ``CoSimulationFmu.direct_calls``)."""
        return None

    def propagates_initial_inputs(self) -> bool:
        """``output_dependencies: none``: the initial values are passed along the
        connections before the first point (libcosim's initialization)."""
        return self.p.output_dependencies == "none" and bool(self.input_ports)

    def initial_inputs(self, t: float, u) -> None:
        """Every input set at the start time t (s), before the outputs are read again."""
        try:
            self._set_inputs(u)
        except (FMICallException, ConversionError) as error:
            raise self._call_failure(error, t, "setting the initial inputs")

    @property
    def fed_ports(self) -> list[int]:
        """The input ports the outputs depend on (from the FMU's ModelStructure)."""
        return self._fed

    def _set_inputs(self, u) -> None:
        self._set_flat_inputs([e for port in u for e in port])

    def _set_flat_inputs(self, values: list[float]) -> None:
        if values != self._last_inputs and values:
            self._in.set(values)
            self._last_inputs = values

    def _discrete_change(self, u) -> list | None:
        """Where discrete inputs have their own buffer: the inputs' flat vector if one of
        them differs from the value set, else None."""
        if self._in_discrete.empty:
            return None
        flat = [e for port in u for e in port]
        return None if self._in_discrete.pick(flat) == self._discrete_set else flat

    def _update_discrete_states(self, t: float) -> float | None:
        """In event mode at t: activate the clocks ticking now, newDiscreteStates /
        updateDiscreteStates until settled, read the output clocks; the FMU's next time
        event, or None."""
        due = self.clocks.due(t)
        self.clocks.activate(due)
        for _ in range(MAX_EVENT_ITERATIONS):
            needed, terminate, time_defined, next_time = self._update()
            if terminate:
                self._terminated()
            if not needed:
                break
        else:
            raise SimulationError(f"the FMU's event iteration did not settle in "
                                  f"{MAX_EVENT_ITERATIONS} rounds", block=self.name, time=t)
        self.clocks.after_iteration(t, due)
        return next_time if time_defined else None

    def _terminated(self) -> None:
        raise self._termination(None)

    def _termination(self, time: float | None, at: float | None = None) -> SimulationStopped:
        """The FMU asked to terminate the simulation (at t = ``at`` s, where it says when):
        the run's normal end (status ``stopped``, as fmpy ends it), raised by this block at
        ``time`` (s)."""
        when = "" if at is None or at != at else f" at t = {at:.6g} s"
        return SimulationStopped(f"FMU {self.fmu.path.name} asked to terminate the "
                                 f"simulation{when}", block=self.name, time=time)

    #: the FMI functions the compiled loop calls, in ``cosim_fmu``'s order (None: not this
    #: kind of FMU's); ``cosim.solvers.compiled_fmus.FUNCTIONS`` names them by index
    c_function_names: tuple[str | None, ...] = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep")

    @property
    def c_loop_ready(self) -> bool:
        """The compiled loop can call this FMU (``cosim.solvers.compiled_fmus``): FMI 2
        (FMI 3 too for model exchange), every port Real / Float64 (it calls
        fmi2GetReal/SetReal or fmi3Get/SetFloat64, no conversions), no input or output
        discrete (the C loop gives a CS FMU's inputs their extrapolated mean and
        extrapolates its outputs, an ME FMU's inputs are the stage's values)."""
        version = self.fmu.version
        if version not in ((2, 3) if self.joins_continuous_system else (2,)):
            return False
        real = "Real" if version == 2 else "Float64"
        return not self.held_inputs() and not self.held_outputs() and all(
            variable.type == real for port in (*self.input_maps, *self.output_maps)
            for variable in port.variables)

    def c_value_reference_counts(self) -> tuple[int, int]:
        """The number of input and output value references (FMI 3 arrays: fewer than the
        values)."""
        return self._in.real_buffer.n, self._out.real_buffer.n

    def c_functions(self) -> tuple[int, ...]:
        """For the compiled loop, once started: the component, the addresses of the
        functions ``c_function_names`` in the FMU's loaded library (0 for None), the input
        and output value-reference arrays (kept alive by this block until stop), in
        ``cosim_fmu``'s order."""
        slave = self.instance.slave

        def address(name: str | None) -> int:
            return ctypes.cast(slave.dll[name], ctypes.c_void_p).value if name else 0

        get, set_, step, *more = (address(name) for name in self.c_function_names)
        return (slave.component, get, set_, step, ctypes.addressof(self._in.real_buffer.vrs),
                ctypes.addressof(self._out.real_buffer.vrs), *more)

    def wide_integer_outputs(self) -> set[str]:
        """Output ports of Int64/UInt64 (FMI 3 Enumeration) variables: their values beyond
        2**53 are carried as ints (``cosim.fmi.importer.values``)."""
        return _wide_ports(self.output_maps, self.fmu.version)

    def wide_integer_inputs(self) -> set[str]:
        """Input ports of Int64/UInt64 variables: they take an int signal exactly."""
        return _wide_ports(self.input_maps, self.fmu.version)

    def c_discarded_step(self, t: float, h: float) -> tuple[SimulationError, bool]:
        """The compiled loop's fmi2DoStep(t, h) (s) returned fmi2Discard: the error that
        ends the run and whether the step is complete (the FMU asked to terminate with its
        last successful time at the step's end: the point t + h is kept, as
        ``_stop_after_step`` does on the other engines)."""
        at = self.instance.calls.terminated_after_discard(self.instance.slave)
        if at is None:
            return self.c_failure("fmi2DoStep", 2, t, h), False
        try:
            self._stop_after_step(t, h, at)
        except SimulationStopped as stop:
            return stop, False
        stop, self._stop_box[0] = self._stop_box[0], None
        return stop, True

    def c_failure(self, function: str, status: int, t: float, h: float) -> SimulationError:
        """The failure of an FMI call the compiled loop made at t (s), as the same call
        made from Python reports it; status -2: completedIntegratorStep asked to terminate."""
        if status == -2:
            return self._termination(t)
        if status == 2 and function == "fmi2DoStep":
            terminated_at = self.instance.calls.terminated_after_discard(self.instance.slave)
            if terminated_at is not None:
                return self._termination(t, at=terminated_at)
        if function in ("fmi2GetReal", "fmi3GetFloat64"):
            doing = "reading outputs"
        elif function in ("fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"):
            doing = "computing derivatives"
        elif function.endswith("CompletedIntegratorStep"):
            doing = "completing the integrator step"
        elif self.interface == "me":
            doing = "setting time, inputs, states"
        else:
            doing = f"stepping from {t:.6g} s over {h:g} s"
        return self.instance.failure(FMICallException(function, status), self.name, t, doing)


class CoSimulationFmu(FmuBlock):
    """A co-simulation FMU: set inputs, doStep(t, h), read outputs."""

    def can_save_state(self) -> bool:
        """Not with event mode: the FMU's state would come back, but not what this block
        keeps of its events (the clocks' ticks, the FMU's next time event, the discrete
        inputs set); step control then goes forward only."""
        return bool(self.fmu.description.coSimulation.canGetAndSetFMUstate) \
            and not self.event_mode

    def save_state(self) -> Any:
        slave = self.instance.slave
        try:
            return slave.getFMUstate() if self.fmu.version == 2 else slave.getFMUState()
        except FMICallException as error:
            raise self.instance.failure(error, self.name, None, "saving its state")

    def restore_state(self, saved: Any) -> None:
        slave = self.instance.slave
        try:
            if self.fmu.version == 2:
                slave.setFMUstate(saved)
            else:
                slave.setFMUState(saved)
        except FMICallException as error:
            raise self.instance.failure(error, self.name, None, "restoring its state")
        self._last_inputs = None            # set them again: the FMU's are the saved ones
        self._discrete_set = None
        self._stop_box[0] = None            # a terminate in the step taken back is undone
        self._stopped_at = None

    def discard_state(self, saved: Any) -> None:
        slave = self.instance.slave
        if self.fmu.version == 2:
            slave.freeFMUstate(saved)
        else:
            slave.freeFMUState(saved)

    #: (sample_time, sample_offset) in s when the block is sampled, else None
    sampling: tuple[float, float] | None = None

    def sample_at(self, period: float, offset: float) -> None:
        """``sample_time``/``sample_offset`` (s, whole multiples of the communication step,
        checked by the loader): doStep(t_j, period) at each instant t_j = offset + j
        period with the inputs at t_j, the outputs read at t_j and held until the next
        instant (as a sampled native block); nothing in between."""
        self.sampling = (period, offset)

    def _instant(self, t: float) -> bool:
        """Whether t (s) is a sample instant (always, when not sampled)."""
        if self.sampling is None:
            return True
        period, offset = self.sampling
        j = (t - self.t0 - offset) / period
        return j > -1e-9 and abs(j - round(j)) <= 1e-9 * max(1.0, abs(j))

    def held_inputs(self) -> list[int]:
        """Sampled: every input element is taken at its value at the instant."""
        if self.sampling is not None:
            return list(range(sum(port.size for port in self.input_maps)))
        return super().held_inputs()

    def held_outputs(self) -> list[int]:
        """Sampled: every output element is held between instants."""
        if self.sampling is not None:
            return list(range(sum(port.size for port in self.output_maps)))
        return super().held_outputs()

    def check_step(self, h: float) -> None:
        """An FMI 3 fixedInternalStepSize f (s) is the FMU's internal step, not a step the
        importer must communicate at (FMI 3: informative, "can be used" to synchronise; fmpy
        ignores it): the FMU is stepped at the communication step h (s) always; a warning
        when h is not a whole multiple of f, naming a step that would be."""
        fixed = self.fmu.description.coSimulation.fixedInternalStepSize
        if not fixed:
            return
        fixed = float(fixed)
        ratio = h / fixed
        if abs(ratio - round(ratio)) <= 1e-9 * max(1.0, ratio) and round(ratio) >= 1:
            return
        compatible = max(1, round(ratio)) * fixed
        LOG.warning("block '%s': FMU %s: the communication step %g s is not a multiple of "
                    "its fixedInternalStepSize %g s (its internal step): doStep is called "
                    "at %g s as asked (the FMU decides what it does within a step; its "
                    "outputs may lag by up to %g s); simulation.step: %g would be "
                    "compatible", self.name, self.fmu.path.name, h, fixed, h, fixed,
                    compatible)


    def allow_rollback(self) -> None:
        """Step control may restore a state saved before the current point: doStep gets
        noSetFMUStatePriorToCurrentPoint false from now on (true otherwise, as fmpy and
        libcosim pass it)."""
        self._do_step = self.instance.calls.do_step(self.instance.slave, no_set_prior=False)

    def initialized(self, t0: float) -> None:
        calls, slave = self.instance.calls, self.instance.slave
        self.t0 = t0
        self._held_outputs: list[float] | None = None       # sampled: since the instant
        self._do_step = calls.do_step(slave)
        self._fmu_time_event: float | None = None
        self._stop_box: list[SimulationStopped | None] = [None]     # see _stop_after_step
        self._stopped_at: float | None = None   # terminated inside a step, at this time (s)
        if self.event_mode:
            self._step_with_events = calls.do_step_with_events(slave)
            self._update = calls.update_discrete_states(slave)
            try:                                  # initialization ends in event mode
                self._fmu_time_event = self._update_discrete_states(t0)
                self.instance.enter_step_mode()
            except FMICallException as error:
                raise self.instance.failure(error, self.name, t0, "initialising")

    def _discrete_at_point(self, t: float, u) -> None:
        flat = self._discrete_change(u)
        if flat is not None:
            self._event(t, flat)

    def _event(self, t: float, discrete: list | None = None) -> None:
        """Event mode at t (CS with event mode): set the discrete inputs (if given), the
        event iteration with the clocks ticking now, back to step mode."""
        try:
            self.instance.enter_event_mode()
            if discrete is not None:
                self._in_discrete.set(discrete)
                self._discrete_set = self._in_discrete.pick(discrete)
            self._fmu_time_event = self._update_discrete_states(t)
            self.instance.enter_step_mode()
        except (FMICallException, ConversionError) as error:
            raise self._call_failure(error, t, "in an event")

    def _advance_with_events(self, t: float, h: float) -> None:
        """doStep from t to t + h, cut at clock ticks and the FMU's time events; after an
        early return (lastSuccessfulTime < the end asked) go on from there, through event
        mode if the FMU asked for it."""
        end, time = t + h, t
        for _ in range(MAX_STEPS_PER_STEP):
            if time >= end - _slack(end):
                return
            stop = end
            for candidate in (self.clocks.next_tick(), self._fmu_time_event):
                if candidate is not None and time + _slack(time) < candidate < stop:
                    stop = candidate
            needed, terminate, early, last = self._step_with_events(time, stop - time)
            if terminate:
                self._stop_after_step(time, end - time, last)
                return
            time = last if early and last < stop else stop
            timed = self._fmu_time_event is not None \
                and abs(self._fmu_time_event - time) <= _slack(time)
            if needed or timed or self.clocks.due(time):
                try:
                    self._event(time)
                except SimulationStopped:
                    if time < end - _slack(end):
                        raise
                    self._stop_box[0] = self._termination(end, at=end)  # as in a doStep
                    return
        raise SimulationError(f"more than {MAX_STEPS_PER_STEP} doStep calls (early returns, "
                              f"events) in one communication step", block=self.name, time=t)

    def direct_calls(self) -> dict | None:
        """Where ``outputs_flat`` and ``advance_flat`` are only SetReal (the fed inputs),
        GetReal, SetReal (every input, skipped when equal to the last set) and doStep, on
        one Float64/Real buffer each (every port Float64/Real, no event mode, no clocks, no
        discrete inputs or outputs): the bound FMI functions (``FmiAdapter.direct_calls``),
        the component, each buffer's call arguments (``inputs``, ``fed``: None if no input
        is fed through, ``outputs``; ``values``: its ctypes double array), ``step_args``,
        ``terminated``, ``last_inputs`` (the inputs last set, a tuple, or None), ``stop`` (a
        one-element list: the SimulationStopped to raise before the next step, or None) and
        ``fail(function, status, t, h, doing)``, which raises what the block's own path
        raises for that call's status (``doing``: "outputs" or "step"). The caller keeps
        the skip of ``_set_flat_inputs`` itself, so the FMU sees the same calls. Else None."""
        if self.called_problem is not None or self.event_mode or self.held_inputs() \
                or self.held_outputs() or self.sampling is not None:
            return None
        buffers = (self._in.real_buffer, self._out.real_buffer,
                   self._in_fed.real_buffer if self._fed else None)
        if buffers[0] is None and self.input_maps or buffers[1] is None \
                or self._fed and buffers[2] is None:
            return None
        calls = self.instance.calls.direct_calls(self.instance.slave)
        args = calls.pop("buffer_args")

        def buffer(b):
            return None if b is None else {"args": args(b), "values": b.values}

        last_time = calls["last"]

        def fail(function: str, status: int, t: float, h: float, doing: str) -> None:
            self._direct_failure(function, status, t, h, doing, last_time)

        last = self._last_inputs
        return {**calls, "inputs": buffer(buffers[0]), "outputs": buffer(buffers[1]),
                "fed": buffer(buffers[2]), "stop": self._stop_box,
                "last_inputs": None if last is None else tuple(last), "fail": fail}

    def _direct_failure(self, function: str, status: int, t: float, h: float,
                        doing: str, last_time) -> None:
        """Raise what ``outputs_flat`` (``doing`` "outputs") or ``advance_flat`` ("step")
        raises when the FMI call ``function`` returned ``status`` (a status of warning or
        better at the step: the FMU asked to terminate at ``last_time.value``)."""
        terminated_at = self.instance.calls.terminated_after_discard(self.instance.slave) \
            if status == 2 and doing == "step" else None
        if terminated_at is not None:
            self._stop_after_step(t, h, terminated_at)
            return
        if status > 1:
            words = "reading outputs" if doing == "outputs" \
                else f"stepping from {t:.6g} s over {h:g} s"
            raise self._call_failure(FMICallException(function, status), t, words)
        self._stop_after_step(t, h, last_time.value)

    def _stop_after_step(self, t: float, h: float, at: float | None) -> None:
        """The FMU asked to terminate in doStep(t, h) (s), its last successful time ``at``
        (s; None or NaN: not known). Where that is the step's end the step is complete: it
        returns, the point t + h is recorded (fmpy's last row, at the FMU's own last time)
        and the run stops at the next step (``_stop_box``); else the run stops at t."""
        end = t + h
        if at is not None and at == at and abs(at - end) <= _slack(end) * 1e3:
            self._stop_box[0] = self._termination(end, at=at)
            return
        if at is not None and at == at and t < at < end:      # inside the step: the master
            self._stopped_at = at                                # ends the run at ``at``
            raise StoppedInsideStep(f"FMU {self.fmu.path.name} asked to terminate the "
                                    f"simulation at t = {at:.6g} s", block=self.name,
                                    start=t, at=at)
        raise self._termination(t, at=at)

    def advance(self, t: float, h: float, u) -> None:
        """doStep from t over h (s) with the inputs u held (with event mode: possibly
        several, ``_advance_with_events``)."""
        if self.event_mode:
            self._discrete_at_point(t, u)
        self.advance_flat(t, h, [e for port in u for e in port])

    def outputs_flat(self, t: float, fed: list[float]) -> list[float]:
        """As ``FmuBlock.outputs_flat``; sampled: read at an instant, held in between."""
        if self.sampling is None:
            return super().outputs_flat(t, fed)
        if self._instant(t) or self._held_outputs is None:
            self._held_outputs = super().outputs_flat(t, fed)
        return self._held_outputs

    def advance_flat(self, t: float, h: float, inputs: list[float]) -> None:
        """doStep from t over h (s) with every input element (flat, in port order) held
        (the discrete inputs of an FMU with event mode are set by ``advance``); sampled:
        doStep(t, sample_time) at an instant t, nothing otherwise."""
        if self._stop_box[0] is not None:        # the last step ended the run
            raise self._stop_box[0]
        if self._stopped_at is not None:         # the master's last, shorter step: the
            return                               # FMU is at its last time already
        if self.sampling is not None:
            if not self._instant(t):
                return
            h = self.sampling[0]
        try:
            self._set_flat_inputs(inputs)
            if self.event_mode:
                self._advance_with_events(t, h)
                return
            terminated_at = self._do_step(t, h)
        except (FMICallException, ConversionError) as error:
            raise self._call_failure(error, t, f"stepping from {t:.6g} s over {h:g} s")
        if terminated_at is not None:
            self._stop_after_step(t, h, terminated_at)


def _wide_ports(maps, version: int) -> set[str]:
    """The ports whose every variable is of a 64-bit integer type."""
    from cosim.fmi.importer.values import WIDE_INTEGERS
    wide = WIDE_INTEGERS if version == 3 else ()
    return {port.name for port in maps
            if port.variables and all(v.type in wide for v in port.variables)}


#: FMU files whose binary was loaded once in this process: (path, size, mtime, interface)
_LOADED: set[tuple[str, int, int, str]] = set()


def check_binary_loads(fmu: FmuFile, interface: str, name: str) -> None:
    """Load the FMU's shared library once (and free it): ``cosim validate --load``. This
    runs the library's native code (its initialisers). Done once per file and interface in
    a process (about 25 ms each: extracting and loading)."""
    stat = Path(fmu.path).stat()
    key = (str(Path(fmu.path).resolve()), stat.st_size, stat.st_mtime_ns, interface)
    if key in _LOADED:
        return
    FmuInstance(fmu, interface, name).free(terminate=False)
    _LOADED.add(key)


def _discrete_positions(ports) -> list[int]:
    """The positions, in the ports' flat vector of elements, of the discrete variables."""
    elements = [v for port in ports for v, _ in port.elements()]
    return [k for k, variable in enumerate(elements) if is_discrete(variable)]
