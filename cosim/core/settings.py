"""Run settings: the ``simulation:`` section of a diagram."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from cosim.core.errors import DiagramError, SettingError
from cosim.core.names import SOLVERS
#: how blocks are coupled over a communication step (docs/master.md):
#: continuous  blocks with continuous state and the fed-through blocks between them solved
#:             together as one ODE (their outputs re-evaluated at every stage of the method);
#: jacobi      every block advanced on its own with its inputs held from the step's start;
#: gauss-seidel  as jacobi, in evaluation order, each seeing the new outputs of those before
COUPLINGS = ("continuous", "jacobi", "gauss-seidel")
#: how a run estimates its error (cosim.solvers.error_estimate): richardson (the run at 2h
#: with the order of the diagram's structure: 0.5x the run's work), observed (runs at 2h
#: and 8h, the order observed from the three: 0.63x), halving (the run repeated at h/2:
#: twice the run's work), or not at all
ERROR_ESTIMATES = ("richardson", "observed", "halving", "none")
#: what to do with an algebraic loop: refuse it (naming the cycle), or solve it by Newton
ALGEBRAIC_LOOPS = ("refuse", "solve")
#: how the co-simulation master's loop runs (the numbers are the same in each)
ENGINES = ("generated", "interpreted", "compiled")
#: settings that were renamed: old key -> what to write instead
REPLACED = {
    "loop": "simulation.engine: generated | interpreted",
    "compiled": "simulation.engine: compiled",
}
MONOLITHIC_METHODS = ("LSODA", "adams", "BDF", "Radau", "RK45", "DOP853")
#: the co-simulation master's continuous system integrated by scipy's implicit variable-step
#: methods instead of RK4 (``cosim.solvers.implicit``; stiff systems), on the interpreted
#: engine, continuous coupling; ``rk4`` (or the monolithic default left as it is) is RK4
IMPLICIT_METHODS = ("bdf", "radau")
METHODS = MONOLITHIC_METHODS + ("rk4",) + IMPLICIT_METHODS


@dataclass(frozen=True)
class StepControl:
    """``simulation.step_control``: the communication step adapted to an error estimate.

    ``tolerance``: the largest error accepted per step, mixed absolute and relative
    (|e| <= tolerance (1 + |x|)); ``min_step`` and ``max_step`` (s) bound the step (defaults
    step / 1e6 and ``step``, the output interval: steps never cross an output point)."""

    tolerance: float
    min_step: float | None = None
    max_step: float | None = None

    @classmethod
    def from_value(cls, value: Any) -> "StepControl | None":
        if value is None:
            return None
        if not isinstance(value, dict) or "tolerance" not in value:
            raise SettingError("step_control", f"must be a mapping with a tolerance (and "
                                               f"min_step, max_step), got {value!r}")
        known = ("tolerance", "min_step", "max_step")
        for key, item in value.items():
            if key not in known:
                raise SettingError("step_control", f"has an unknown key '{key}' (expected "
                                                   f"one of: {', '.join(known)})")
            if isinstance(item, bool) or not isinstance(item, (int, float)) \
                    or not 0 < item < float("inf"):
                raise SettingError("step_control", f"{key} must be a finite number > 0, "
                                                   f"got {item!r}")
        return cls(**{k: float(v) for k, v in value.items()})


@dataclass
class SimulationSettings:
    """How a diagram is run. Times in s."""

    t_start: float = 0.0
    t_end: float = 20.0
    step: float = 1e-3           # communication step h
    solver: str = "cosim"        # cosim (the fixed-step master) or monolithic (scipy)
    substeps: int = 1            # RK4 substeps per communication step for native blocks
    coupling: str = "continuous"  # continuous (solved together), jacobi or gauss-seidel
    algebraic_loops: str = "refuse"  # refuse (name the cycle) or solve (Newton iteration)
    error_estimate: str = "richardson"  # richardson (2h), observed (2h, 8h), halving (h/2), none
    step_control: StepControl | None = None  # adapt the step to an error estimate
    method: str = "LSODA"        # monolithic solver's method; solver cosim: rk4 | bdf | radau
    rtol: float = 1e-8           # monolithic relative tolerance
    atol: float = 1e-10          # monolithic absolute tolerance
    max_step: float = 0.0        # monolithic largest step (0: no limit)
    divergence_bound: float = 1e6  # a state beyond this is divergence
    engine: str | None = None    # generated | interpreted | compiled; None: generated where
                                 # every block traces, else interpreted (solver cosim only)
    record_every: int = 1        # record every n-th communication point (and the last)
    max_result_bytes: float = 2e9  # refuse a run whose recorded results would be larger
    event_tolerance: float = 1e-12  # a zero crossing is located to within this (s)
    max_event_iterations: int = 100  # event iterations at one instant before it is an error
    min_event_interval: float = 1e-12  # events of a block closer than this x max(1,|t|) s: Zeno

    @classmethod
    def from_dict(cls, values: dict[str, Any] | None) -> "SimulationSettings":
        """Build and check settings; an error names the setting (the loader adds the line)."""
        values = values or {}
        if not isinstance(values, dict):
            raise DiagramError("'simulation' must be a mapping of settings")
        known = {f.name: f for f in fields(cls)}
        settings = cls()
        for key, value in values.items():
            if key in REPLACED:
                raise SettingError(key, f"was replaced: write {REPLACED[key]}")
            if key not in known:
                raise SettingError(key, f"is unknown (expected one of: {', '.join(known)})")
            if key == "engine" and value is None:      # engine: null, as if unset
                continue
            if key == "step_control":
                settings.step_control = StepControl.from_value(value)
                continue
            kind = str if key == "engine" else type(getattr(settings, key))
            setattr(settings, key, _coerce(key, value, kind))
        settings.check()
        return settings

    def check(self) -> None:
        """Raise SettingError for a setting out of range or settings that contradict."""
        self._check_finite()
        positive = ("step", "rtol", "atol", "divergence_bound", "max_result_bytes",
                    "event_tolerance", "min_event_interval")
        for key in positive:
            if not getattr(self, key) > 0:
                raise SettingError(key, f"must be > 0, got {getattr(self, key):g}")
        if self.max_step < 0:
            raise SettingError("max_step", f"must be >= 0, got {self.max_step:g}")
        if not self.t_end > self.t_start:
            raise SettingError("t_end", f"must be greater than t_start ({self.t_start:g}), "
                                        f"got {self.t_end:g}")
        self._check_grid()
        for key in ("substeps", "record_every", "max_event_iterations"):
            if getattr(self, key) < 1:
                raise SettingError(key, f"must be >= 1, got {getattr(self, key)}")
        for key, allowed in (("solver", SOLVERS), ("coupling", COUPLINGS),
                             ("algebraic_loops", ALGEBRAIC_LOOPS),
                             ("error_estimate", ERROR_ESTIMATES),
                             ("method", METHODS)):
            if getattr(self, key) not in allowed:
                raise SettingError(key, f"must be one of {', '.join(allowed)}, "
                                        f"got {getattr(self, key)!r}")
        self._check_method()
        self._check_engine()
        self._check_step_control()

    @property
    def implicit_method(self) -> str | None:
        """``bdf`` or ``radau`` where the master integrates its continuous system by scipy's
        implicit method (``method`` on solver cosim), else None (RK4)."""
        method = self.method.lower()
        return method if self.solver == "cosim" and method in IMPLICIT_METHODS else None

    def _check_method(self) -> None:
        """rk4 is the master's; bdf / radau on the monolithic solver are scipy's BDF / Radau;
        the master's implicit methods need the continuous coupling, without step control."""
        if self.solver == "monolithic":
            if self.method == "rk4":
                raise SettingError("method", "rk4 is the co-simulation master's method; the "
                                             "monolithic solver takes one of "
                                             f"{', '.join(MONOLITHIC_METHODS)}")
            self.method = {"bdf": "BDF", "radau": "Radau"}.get(self.method, self.method)
            return
        if self.implicit_method is None:
            return
        if self.coupling != "continuous":
            raise SettingError("method", f"{self.method} integrates the continuous system of "
                                         f"the continuous coupling, but 'coupling' is "
                                         f"{self.coupling} (an FMU block's own integrator: "
                                         f"bdf sets it for a model-exchange FMU)")
        if self.step_control is not None:
            raise SettingError("method", f"{self.method} chooses its own steps within each "
                                         f"communication step: drop step_control")
        if self.engine not in (None, "interpreted"):
            raise SettingError("method", f"{self.method} runs on the interpreted engine, but "
                                         f"'engine' is {self.engine} (drop one of the two)")

    def _check_step_control(self) -> None:
        control = self.step_control
        if control is None:
            return
        if self.solver != "cosim" or self.coupling != "continuous":
            raise SettingError("step_control", "needs solver: cosim and coupling: continuous")
        if self.engine not in (None, "interpreted"):
            raise SettingError("step_control", f"runs on the interpreted engine, but 'engine' "
                                               f"is {self.engine} (drop one of the two)")
        largest = control.max_step if control.max_step is not None else self.step
        if largest > self.step * (1 + 1e-12):
            raise SettingError("step_control", f"max_step {largest:g} s is larger than the "
                                               f"output interval 'step' {self.step:g} s")
        if control.min_step is not None and control.min_step > largest:
            raise SettingError("step_control", f"min_step {control.min_step:g} s is larger "
                                               f"than max_step {largest:g} s")

    def _check_finite(self) -> None:
        """Times, steps and tolerances are finite numbers (``divergence_bound: .inf`` is
        allowed: then only NaN counts as divergence)."""
        for key in ("t_start", "t_end", "step", "rtol", "atol", "max_step", "max_result_bytes",
                    "event_tolerance", "min_event_interval"):
            value = getattr(self, key)
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise SettingError(key, f"must be a number, got {value!r}")
            if not math.isfinite(value):
                raise SettingError(key, f"must be a finite number, got {value!r}")

    def _check_grid(self) -> None:
        """The communication grid t_start + k h ends exactly at t_end: the step is no longer
        than the span and divides it (to 1e-9 of a step)."""
        span = self.t_end - self.t_start
        if self.step > span:
            raise SettingError("step", f"{self.step:g} s is longer than the run "
                                       f"(t_end - t_start = {span:g} s)")
        count = span / self.step
        if abs(count - round(count)) > 1e-9 * max(1.0, count):
            below = self.t_start + math.floor(count) * self.step
            raise SettingError("step", f"{self.step:g} s does not divide t_end - t_start = "
                                       f"{span:g} s ({count:.6g} steps); the last point would "
                                       f"not be t_end: choose a step that divides the span, "
                                       f"or t_end = {below:.12g}")

    def _check_engine(self) -> None:
        """The engine exists and fits the solver and the coupling (contradictions name both)."""
        if self.engine is None:
            return
        if self.engine not in ENGINES:
            raise SettingError("engine", f"must be one of {', '.join(ENGINES)}, "
                                         f"got {self.engine!r}")
        if self.solver == "monolithic":
            raise SettingError("engine", f"'{self.engine}' is an engine of solver: cosim, but "
                                         f"'solver' is monolithic (drop one of the two)")
        if self.coupling == "gauss-seidel" and self.engine != "interpreted":
            raise SettingError("engine", f"'{self.engine}' runs Jacobi coupling only, but "
                                         f"'coupling' is gauss-seidel (use engine: interpreted)")

    @property
    def steps(self) -> int:
        """Number of communication steps from t_start to t_end."""
        return int(round((self.t_end - self.t_start) / self.step))

    @property
    def recorded_points(self) -> int:
        """Communication points recorded: every ``record_every``-th from t_start, and t_end."""
        return self.steps // self.record_every + 1 + (self.steps % self.record_every != 0)



def _coerce(key: str, value: Any, kind: type) -> Any:
    if kind is bool:
        if not isinstance(value, bool):
            raise SettingError(key, f"must be true or false, got {value!r}")
        return value
    if kind in (int, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SettingError(key, f"must be a number, got {value!r}")
        if kind is int and value != int(value):
            raise SettingError(key, f"must be a whole number, got {value!r}")
        return kind(value)
    if not isinstance(value, str):
        raise SettingError(key, f"must be a string, got {value!r}")
    return value
