"""A model-exchange FMU as a block: RK4 on its states, its events handled.

Two ways, chosen by the master:

- on the continuous coupling the FMU *joins the continuous system*
  (``joins_continuous_system``): its states are stacked with the native blocks' and
  integrated together by the master's RK4, its inputs set at every stage (``outputs`` and
  ``derivatives`` on the block contract), its events located for the whole system
  (``cosim.solvers.continuous``);
- on the held-input couplings it steps itself: ``advance`` sets the inputs (held over the
  step) and hands the step to ``cosim.solvers.events.EventIntegrator``;
- with ``integrator: bdf`` or ``radau`` it steps itself on every coupling, by scipy's
  implicit methods (``cosim.solvers.implicit``), for stiff FMUs.

Either way this block is the ``ContinuousModel`` of the events module: state
derivatives, event indicators, completedIntegratorStep and the FMU's event iteration
(enterEventMode, newDiscreteStates / updateDiscreteStates until no new discrete states are
needed, enterContinuousTimeMode, the states after the event).

Discrete inputs (variability discrete, or any non-float type) may not be set in
continuous-time mode. They are sampled at communication points: when one changed, the
block enters event mode there, sets them, runs the event iteration and goes back to
continuous-time mode; the integrator continues from the states after it (they may jump).
It happens in ``outputs`` at the communication point, so the outputs recorded there
are the ones after the event (as fmpy records them). Joined to the continuous system, the
states after it reach the master at the start of its step (``pending_input_event`` /
``input_event``, called by ``cosim.solvers.continuous``); an outputs call counts as at a
communication point until a stage's ``derivatives`` (``step_ended`` marks the end of the
master's step); at stages discrete inputs are not read (a change there and gone by the next
point is not seen, as on the held-input couplings). Where ``outputs`` cannot trust them (a
port not fed through, ``FmuBlock._discrete_in_outputs``) they are set at the step instead:
``advance``, or the start of the master's step (``pending_input_event(u)``).
"""
from __future__ import annotations

import ctypes

from fmpy.fmi1 import FMICallException

from cosim.core.errors import DivergenceError, SimulationStopped
from cosim.fmi.importer.adapters import adapter_for
from cosim.fmi.importer.block import FmuBlock
from cosim.fmi.importer.me_stages import stage_calls
from cosim.fmi.importer.port_io import is_discrete
from cosim.fmi.importer.values import ConversionError
from cosim.solvers.events import EventIntegrator
from cosim.solvers.implicit import ImplicitIntegrator


class ModelExchangeFmu(FmuBlock):
    """A model-exchange FMU integrated by RK4 with ``substeps`` steps per communication step."""

    joins_continuous_system = True

    @property
    def c_function_names(self) -> tuple[str | None, ...]:
        """The FMI functions the compiled loop calls (``FmuBlock.c_functions``)."""
        if self.fmu.version == 3:
            return ("fmi3GetFloat64", "fmi3SetFloat64", None, "fmi3SetTime",
                    "fmi3SetContinuousStates", "fmi3GetContinuousStateDerivatives",
                    "fmi3CompletedIntegratorStep")
        return ("fmi2GetReal", "fmi2SetReal", None, "fmi2SetTime", "fmi2SetContinuousStates",
                "fmi2GetDerivatives", "fmi2CompletedIntegratorStep")

    def configure(self) -> None:
        #: rk4 on the continuous coupling joins the master's RK4; bdf/radau step themselves
        self.joins_continuous_system = self.p.integrator == "rk4"
        super().configure()
        if not self.fmu.state_count() and self._has_events():
            # no continuous state but events: the master's event handling only sees blocks
            # with states; stepping itself, its time events (and events of its indicators)
            # are handled at each step (Stair, Ticker). A stateless FMU without events (a
            # gain) stays joined: its outputs are evaluated at every stage
            self.joins_continuous_system = False
        #: the discrete input variables: set in event mode only
        self.discrete_inputs = [v.name for port in self.input_maps for v in port.variables
                                if is_discrete(v)]

    def _has_events(self) -> bool:
        """Event indicators, or a discrete output (which changes only at events: the
        FMU's time events, as Reference FMUs' Stair's counter)."""
        return bool(adapter_for(self.fmu.version).event_indicator_count(self.fmu.description)) \
            or any(is_discrete(v) for port in self.output_maps for v in port.variables)

    def start(self, t0: float, h: float) -> None:
        self.joined = False
        self._pending_stop: SimulationStopped | None = None
        self._drop_stage_calls()
        super().start(t0, h)

    def stop(self) -> None:
        self._drop_stage_calls()
        super().stop()

    def _drop_stage_calls(self) -> None:
        """The last run's fast stage calls (``me_stages``) go with its instance."""
        self.__dict__.pop("outputs", None)
        self.__dict__.pop("derivatives", None)

    def _buffers(self) -> None:
        super()._buffers()
        self._pending: list | None = None           # joined: changed ones, not yet set
        self._jump: tuple[list[float], float | None] | None = None   # joined: handled
        self._at_point = True          # joined: no stage since the last communication point

    @property
    def has_state_events(self) -> bool:
        """The FMU declares event indicators (``cosim.solvers.plan.CalledBlock``): its
        state events need the interpreted engine's event integrator."""
        return adapter_for(self.fmu.version).event_indicator_count(self.fmu.description) > 0

    def join_continuous_system(self) -> None:
        """From now on the master integrates the states (``x`` of outputs, derivatives);
        where they apply, ``outputs`` and ``derivatives`` become the fast stage calls of
        ``cosim.fmi.importer.me_stages`` (bound by whoever binds them from now on: the
        generated loop)."""
        self.joined = True
        if "outputs" not in self.__dict__:
            fast = stage_calls(self)
            if fast is not None:
                self.outputs, self.derivatives = fast

    def step_ended(self) -> None:
        """Joined: the master's step ended; its next outputs call is at a communication
        point (until a stage's derivatives)."""
        self._at_point = True

    def initialized(self, t0: float) -> None:
        d = self.fmu.description
        self.nx = self.fmu.state_count()          # elements: an array state counts each
        calls = self.instance.calls
        self.nz = calls.event_indicator_count(d)
        self._x = (ctypes.c_double * max(self.nx, 1))()
        self._dx = (ctypes.c_double * max(self.nx, 1))()
        self._z = (ctypes.c_double * max(self.nz, 1))()
        self._bind()
        self.needs_completed = calls.needs_completed_integrator_step(d)
        try:
            x0, next_time = self._event_iteration(t0)
            self.integrator = self._integrator()
            self.integrator.start(t0, x0, next_time)
            self.initial_state = list(x0)          # for the master, if the FMU joins it
            self.next_event_time = next_time
            if not self.nx and next_time is not None:
                # a time event known only now (no state, indicator or discrete output
                # said so: an exported sampled block's instants): it steps itself, as
                # configure makes those with events do
                self.joins_continuous_system = False
                self.integrator.defer_end_events = self.p.integrator == "rk4"
        except FMICallException as error:
            raise self.instance.failure(error, self.name, t0, "initialising")

    def _integrator(self):
        """RK4 with ``substeps`` (``EventIntegrator``), or scipy's BDF/Radau with rtol the
        block's tolerance (else the FMU's default experiment's, else 1e-6)."""
        if self.p.integrator == "rk4":
            integrator = EventIntegrator(self, self.p.substeps, self.p.event_tolerance,
                                         block=self.name)
            integrator.defer_end_events = not self.joins_continuous_system
            return integrator
        rtol = self.tolerance or 1e-6
        atol = self.p.atol if self.p.atol is not None else rtol * 1e-3
        return ImplicitIntegrator(self, self.p.integrator, rtol, atol, block=self.name)

    @property
    def called_problem(self) -> str | None:
        if self.p.integrator != "rk4":
            return (f"integrates itself with scipy's {self.p.integrator}, which only the "
                    f"interpreted engine calls")
        if not self.joins_continuous_system:
            return ("has no continuous state: it steps itself through its events, which "
                    "only the interpreted engine calls")
        return super().called_problem

    @property
    def c_loop_ready(self) -> bool:
        return self.joins_continuous_system and super().c_loop_ready

    def _bind(self) -> None:
        slave, calls = self.instance.slave, self.instance.calls
        c = slave.component
        f = calls.continuous_calls(slave)
        set_time, set_x, get_dx = f["set_time"], f["set_states"], f["get_derivatives"]
        get_z, get_x = f["get_indicators"], f["get_states"]
        self._update = calls.update_discrete_states(slave)
        nx, nz, xs, dxs, zs = self.nx, self.nz, self._x, self._dx, self._z
        point = self._point = [None, None]    # what the fast stage calls last set
        def set_model_time(t: float) -> None:
            self.model_time = t            # for a failure's time: a joined FMU's own
            point[0] = point[1] = None     # integrator does not advance
            set_time(c, t)
        self._set_time = set_model_time
        self._set_states = lambda: set_x(c, xs, nx)
        self._get_derivatives = lambda: get_dx(c, dxs, nx)
        self._get_indicators = lambda: get_z(c, zs, nz)
        self._get_states = lambda: get_x(c, xs, nx)

    # -- the block contract, when the master integrates the states -----------------------
    def outputs(self, m, t, x, u):
        if self.joined:
            self._at(t, x, u)
        elif getattr(getattr(self, "integrator", None), "defer_end_events", False) \
                and self.integrator.due(t):
            before = super().outputs(m, t, x, u)
            self._point_time_event(t, u)
            if self._pending_stop is not None:       # terminated there: fmpy's last row
                return before                        # is the point before the event
        return super().outputs(m, t, x, u)

    def _point_time_event(self, t: float, u) -> None:
        """Stepping itself, a time event at communication point t (left by the step that
        ended there) is handled now, before the outputs are read, with the inputs the
        outputs depend on at t (as fmpy applies the inputs at the event time and records
        after it; those not fed through keep the values of the step before)."""
        fed = [e for i in self._fed for e in u[i]] if self._fed else []
        try:
            if fed:
                self._in_fed.set(fed)
                self._last_inputs = None
            integrator = self.integrator
            self.indicators(t, integrator.x)              # the FMU at (t, x)
            x, next_time = self.handle_event(t, integrator.x)
            integrator.jumped(t, x, next_time)
            self.next_event_time = next_time
        except SimulationStopped as stop:
            # the FMU asks to terminate at t: the point's outputs are still recorded (as
            # fmpy's last row is at the event time), the run stops at the next step
            self._pending_stop = stop
            self.integrator.next_time = None
        except (FMICallException, ConversionError) as error:
            raise self._call_failure(error, t, "handling a time event")

    # -- discrete inputs: in event mode --------------------------------------------------
    def _discrete_at_point(self, t: float, u) -> None:
        if self.joined:
            self._joined_input_event(t, u)
        else:
            self._self_stepping_input_event(t, u)

    def _joined_input_event(self, t: float, u) -> None:
        """At a communication point (no stage since the master's step ended) a changed
        discrete input is set now, in event mode, so the outputs read next are the ones
        after it; the states after it wait for the master (``input_event``). At a stage
        discrete inputs are not read: they are sampled at communication points only."""
        if not self._at_point:
            return
        flat = self._discrete_change(u)
        if flat is None:
            return
        self._jump = self._set_discrete(t, self._x[:self.nx], flat)
        self.integrator.event_times.append(t)

    def pending_input_event(self, u) -> bool:
        """Joined, at the start of the master's step, u the inputs at its communication
        point (every output there evaluated): whether there is a discrete input event to
        hand over (set when the outputs were evaluated, or a change not seen then: an
        input ``outputs`` does not read)."""
        self._pending = self._discrete_change(u)
        return self._pending is not None or self._jump is not None

    def input_event(self, t: float, x: list[float]) -> tuple[list[float], float | None]:
        """Joined, at the start of the master's step from t: the states after the event of
        a discrete input (set now if it was seen only at a stage) and the next time
        event."""
        if self._jump is not None:
            jump, self._jump = self._jump, None
            if self._pending is None:
                return jump
            x = jump[0]
        flat, self._pending = self._pending, None
        self.integrator.event_times.append(t)
        return self._set_discrete(t, x, flat)

    def _self_stepping_input_event(self, t: float, u) -> None:
        flat = self._discrete_change(u)
        if flat is None:
            return
        integrator = self.integrator
        x, next_time = self._set_discrete(t, integrator.x, flat)
        integrator.jumped(t, x, next_time)
        self.next_event_time = next_time

    def _set_discrete(self, t: float, x: list[float], flat: list) -> tuple[list[float],
                                                                        float | None]:
        try:
            self.indicators(t, x)                      # the FMU at (t, x)
            self.instance.enter_event_mode()
            self._in_discrete.set(flat)
            self._discrete_set = self._in_discrete.pick(flat)
            return self._event_iteration(t)
        except (FMICallException, ConversionError) as error:
            raise self._call_failure(error, t, "setting discrete inputs")

    def derivatives(self, m, t, x, u):
        self._at_point = False
        self._at(t, x, u)
        if not self.nx:
            return []
        try:
            self._get_derivatives()
        except FMICallException as error:
            raise self.instance.failure(error, self.name, t, "computing derivatives")
        return self._dx[:self.nx]

    def _at(self, t: float, x, u) -> None:
        """Put the FMU at time t, state x, inputs u (continuous-time mode)."""
        try:
            self._set_time(t)
            self._set_inputs(u)
            if self.nx:
                self._x[:] = x
                self._set_states()
        except FMICallException as error:
            raise self.instance.failure(error, self.name, t, "setting time, inputs, states")

    # -- the ContinuousModel protocol ------------------------------------------------------
    def state_derivatives(self, t: float, x: list[float]) -> list[float]:
        self._set_time(t)
        if self.nx:
            self._x[:] = x
            self._set_states()
            self._get_derivatives()
            return self._dx[:self.nx]
        return []

    def indicators(self, t: float, x: list[float]) -> list[float]:
        try:
            self._set_time(t)
            if self.nx:
                self._x[:] = x
                self._set_states()
            if self.nz:
                self._get_indicators()
                return self._z[:self.nz]
        except FMICallException as error:
            raise self.instance.failure(error, self.name, t, "computing event indicators")
        return []

    def step_completed(self) -> bool:
        if not self.needs_completed:
            return False
        try:
            enter, terminate = self.instance.slave.completedIntegratorStep()
        except FMICallException as error:
            raise self.instance.failure(error, self.name, getattr(self, "model_time", None),
                                        "completing an integrator step")
        if terminate:
            self._terminated()
        return bool(enter)

    def handle_event(self, t: float, x: list[float]) -> tuple[list[float], float | None]:
        self.instance.enter_event_mode()
        return self._event_iteration(t)

    def _event_iteration(self, t: float) -> tuple[list[float], float | None]:
        """The event iteration (clocks ticking at t activated), then continuous-time mode;
        (x, the next time event: the FMU's or a clock tick)."""
        next_time = self._update_discrete_states(t)
        self._point[0] = self._point[1] = None
        self.instance.enter_continuous_time_mode()
        if self.nx:
            self._get_states()
        tick = self.clocks.next_tick()
        if tick is not None and (next_time is None or tick < next_time):
            next_time = tick
        return self._x[:self.nx], next_time

    def _terminated(self) -> None:
        raise self._termination(getattr(self, "model_time", None))

    # -- per communication step ------------------------------------------------------------
    def advance(self, t: float, h: float, u) -> None:
        """Integrate from t over h (s) with the inputs u held, handling events."""
        stop, self._pending_stop = getattr(self, "_pending_stop", None), None
        if stop is not None:
            raise stop
        try:
            flat = [e for port in u for e in port]
            same = flat == getattr(self, "_advanced_with", None)
            self._advanced_with = flat
            self._set_inputs(u)                 # first: an input event at t sees them
            self._self_stepping_input_event(t, u)
            if self.p.integrator == "rk4":
                x = self.integrator.advance(t, h)
            else:                               # the same inputs: the solver goes on
                x = self.integrator.advance(t, h, same_inputs=same)
        except (FMICallException, ConversionError) as error:
            raise self._call_failure(error, t, f"integrating from {t:.6g} s over {h:g} s",
                                     fmu_time=self.integrator.time)
        if any(v != v for v in x):
            raise DivergenceError("a state of the FMU became NaN", block=self.name, time=t + h)

    @property
    def event_times(self) -> list[float]:
        """Times (s) at which the FMU's events were handled in the last run."""
        return self.integrator.event_times if hasattr(self, "integrator") else []
