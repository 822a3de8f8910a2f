"""A model-exchange FMU as a block: RK4 on its states, its events handled.

Two ways, chosen by the master:

- on the continuous coupling the FMU *joins the continuous system*
  (``joins_continuous_system``): its states are stacked with the native blocks' and
  integrated together by the master's RK4, its inputs set at every stage (``outputs`` and
  ``derivatives`` on the block contract), its events located for the whole system
  (``cosim.solvers.continuous``);
- on the held-input couplings it steps itself: ``advance`` sets the inputs (held over the
  step) and hands the step to ``cosim.solvers.events.EventIntegrator``.

Either way this block is the ``ContinuousModel`` of the events module: state
derivatives, event indicators, completedIntegratorStep and the FMU's event iteration
(enterEventMode, newDiscreteStates / updateDiscreteStates until no new discrete states are
needed, enterContinuousTimeMode, the states after the event).
"""
from __future__ import annotations

import ctypes

from fmpy.fmi1 import FMICallException

from cosim.core.errors import DivergenceError, SimulationError
from cosim.fmi.importer.adapters import adapter_for
from cosim.fmi.importer.block import FmuBlock
from cosim.solvers.events import EventIntegrator

MAX_EVENT_ITERATIONS = 1000


class ModelExchangeFmu(FmuBlock):
    """A model-exchange FMU integrated by RK4 with ``substeps`` steps per communication step."""

    joins_continuous_system = True

    def start(self, t0: float, h: float) -> None:
        self.joined = False
        super().start(t0, h)

    @property
    def has_state_events(self) -> bool:
        """The FMU declares event indicators (``cosim.solvers.plan.CalledBlock``): its
        state events need the interpreted engine's event integrator."""
        return adapter_for(self.fmu.version).event_indicator_count(self.fmu.description) > 0

    def join_continuous_system(self) -> None:
        """From now on the master integrates the states (``x`` of outputs, derivatives)."""
        self.joined = True

    def initialized(self, t0: float) -> None:
        d = self.fmu.description
        self.nx = len(d.derivatives)
        calls = self.instance.calls
        self.nz = calls.event_indicator_count(d)
        self._x = (ctypes.c_double * max(self.nx, 1))()
        self._dx = (ctypes.c_double * max(self.nx, 1))()
        self._z = (ctypes.c_double * max(self.nz, 1))()
        self._bind()
        self.needs_completed = calls.needs_completed_integrator_step(d)
        try:
            x0, next_time = self._event_iteration(t0)
            self.integrator = EventIntegrator(self, self.p.substeps, self.p.event_tolerance,
                                              block=self.name)
            self.integrator.start(t0, x0, next_time)
            self.initial_state = list(x0)          # for the master, if the FMU joins it
            self.next_event_time = next_time
        except FMICallException as error:
            raise self.instance.failure(error, self.name, t0, "initialising")

    def _bind(self) -> None:
        slave, calls = self.instance.slave, self.instance.calls
        c = slave.component
        f = calls.continuous_calls(slave)
        set_time, set_x, get_dx = f["set_time"], f["set_states"], f["get_derivatives"]
        get_z, get_x = f["get_indicators"], f["get_states"]
        self._update = calls.update_discrete_states(slave)
        nx, nz, xs, dxs, zs = self.nx, self.nz, self._x, self._dx, self._z
        self._set_time = lambda t: set_time(c, t)
        self._set_states = lambda: set_x(c, xs, nx)
        self._get_derivatives = lambda: get_dx(c, dxs, nx)
        self._get_indicators = lambda: get_z(c, zs, nz)
        self._get_states = lambda: get_x(c, xs, nx)

    # -- the block contract, when the master integrates the states -----------------------
    def outputs(self, m, t, x, u):
        if self.joined:
            self._at(t, x, u)
        return super().outputs(m, t, x, u)

    def derivatives(self, m, t, x, u):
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
        self._set_time(t)
        if self.nx:
            self._x[:] = x
            self._set_states()
        if self.nz:
            self._get_indicators()
            return self._z[:self.nz]
        return []

    def step_completed(self) -> bool:
        if not self.needs_completed:
            return False
        enter, terminate = self.instance.slave.completedIntegratorStep()
        if terminate:
            self._terminated()
        return bool(enter)

    def handle_event(self, t: float, x: list[float]) -> tuple[list[float], float | None]:
        self.instance.slave.enterEventMode()
        return self._event_iteration(t)

    def _event_iteration(self, t: float) -> tuple[list[float], float | None]:
        """newDiscreteStates until settled, then continuous-time mode; (x, next time event)."""
        for _ in range(MAX_EVENT_ITERATIONS):
            needed, terminate, time_defined, next_time = self._update()
            if terminate:
                self._terminated()
            if not needed:
                break
        else:
            raise SimulationError(f"the FMU's event iteration did not settle in "
                                  f"{MAX_EVENT_ITERATIONS} rounds", block=self.name, time=t)
        self.instance.slave.enterContinuousTimeMode()
        if self.nx:
            self._get_states()
        return self._x[:self.nx], (next_time if time_defined else None)

    def _terminated(self) -> None:
        t = self.integrator.time if hasattr(self, "integrator") else None
        raise SimulationError(f"FMU {self.fmu.path.name} asked to terminate the simulation",
                              block=self.name, time=t)

    # -- per communication step ------------------------------------------------------------
    def advance(self, t: float, h: float, u) -> None:
        """Integrate from t over h (s) with the inputs u held, handling events."""
        try:
            self._set_inputs(u)
            x = self.integrator.advance(t, h)
        except FMICallException as error:
            raise self.instance.failure(error, self.name, self.integrator.time,
                                        f"integrating from {t:.6g} s over {h:g} s")
        if any(v != v for v in x):
            raise DivergenceError("a state of the FMU became NaN", block=self.name, time=t + h)

    @property
    def event_times(self) -> list[float]:
        """Times (s) at which the FMU's events were handled in the last run."""
        return self.integrator.event_times if hasattr(self, "integrator") else []
