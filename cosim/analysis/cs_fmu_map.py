"""A co-simulation FMU's one-step map, identified through FMU state get/set, for the
stability predictor (``cosim.analysis.stability``).

A co-simulation FMU keeps its state to itself: the master can neither read nor perturb it,
so the master's one-step map cannot be differentiated with respect to it directly. What the
master can do, when the FMU says ``canGetAndSetFMUState`` (FMI 2 ``fmi2GetFMUstate`` /
``fmi2SetFMUstate``, FMI 3 ``fmi3GetFMUState`` / ``fmi3SetFMUState``), is to save the FMU at
the operating point and step it again and again from there. ``identify`` does so:

1. at the operating point (t0, the FMU's inputs u0 and outputs y0 there) the state S0 is
   saved;
2. for each input element j and sign s: S0 restored, one ``doStep(t0, h)`` with
   u0 + s d e_j, then ``MARKOV - 1`` more with u0, the outputs read after each: central
   differences give the Markov parameters M_i = H F^(i-1) G of the FMU's step map at h
   (z_k+1 = F z_k + G (u_k - u0), y_k = y0 + H z_k);
3. a realisation (F, G, H) of the least order that reproduces them (Ho-Kalman: the SVD of
   the block Hankel matrix of the M_i, singular values above ``RANK_TOLERANCE`` of the
   largest kept).

The realisation holds the FMU's modes the coupling can see (observable from its outputs,
reachable from its inputs); the modes it cannot see are the FMU's own, whatever the
master does. The Markov parameters it reproduces are checked against those measured
(``fit``, relative): a nonlinear FMU or one whose step is not a fixed map of its input
shows there. ``SteppedSurrogate`` is the realisation as a block that steps itself, put in
the FMU's place in a copy of the diagram, with its state z readable and settable, so the
predictor differentiates the master's step over it as over any other state.

At an operating time T other than t_start (``identified_diagram(diagram, k0)``), the
master of the diagram's coupling first runs the diagram with the real FMUs from t_start to
T (``run_to``); each FMU is identified from the state it has there, with its inputs there,
and the map is taken from the native states the run reached. A nonlinear FMU is then
linearised about its state at T.

An FMU that cannot get and set its state, has feedthrough from inputs to outputs at a
communication point, is sampled, or has event mode is refused with the reason.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from cosim.core.block import Block
from cosim.core.errors import LinearizationError

#: Markov parameters measured (doSteps after the perturbed one, plus one)
MARKOV = 40
#: singular values of the Hankel matrix kept, relative to the largest
RANK_TOLERANCE = 1e-9
#: the input perturbation, relative to 1 + |u0|
PERTURBATION = 1e-4


@dataclass
class StepRealisation:
    """z_k+1 = F z_k + G (u_k - u0), y_k = y0 + H z_k at the step h (s)."""

    F: np.ndarray
    G: np.ndarray
    H: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    fit: float                  # largest |M_i - H F^(i-1) G| / max |M_i|


def check_identifiable(block) -> None:
    """A LinearizationError unless the co-simulation FMU block's step map can be
    identified (see module doc)."""
    name = f"block '{block.name}' (a co-simulation FMU)"
    if getattr(block, "sampling", None) is not None:
        raise LinearizationError(f"{name} is sampled (sample_time): the stability predictor "
                                 f"does not identify a sampled FMU's map")
    if getattr(block, "event_mode", False):
        raise LinearizationError(f"{name} has event mode: its step is not one map")
    if any(block.feedthrough.values()):
        raise LinearizationError(f"{name}: its outputs depend on its inputs at a "
                                 f"communication point (feedthrough); the predictor "
                                 f"identifies FMUs without it")
    cs = block.fmu.description.coSimulation
    if not getattr(cs, "canGetAndSetFMUstate", False):
        raise LinearizationError(f"{name} does not declare canGetAndSetFMUState: the "
                                 f"predictor steps it again and again from the operating "
                                 f"point, which needs its state saved and restored")


def _outputs(block, t: float) -> np.ndarray:
    return np.asarray(block.outputs_flat(t, []), dtype=float)


def identify(block, t0: float, h: float, u0: np.ndarray) -> StepRealisation:
    """The realisation of a started co-simulation FMU block's step map at h (s) about its
    state at t0 with inputs ``u0`` (flat), by its state saved and restored (module doc);
    the FMU is left in its saved state."""
    saved = block.save_state()
    sizes = [port.size for port in block.input_ports]

    def ports(flat: np.ndarray) -> list[list[float]]:
        out, start = [], 0
        for size in sizes:
            out.append([float(v) for v in flat[start:start + size]])
            start += size
        return out

    def response(first: np.ndarray) -> np.ndarray:
        block.restore_state(saved)
        ys = []
        for k in range(MARKOV):
            block.advance(t0 + k * h, h, ports(first if k == 0 else u0))
            ys.append(_outputs(block, t0 + (k + 1) * h))
        return np.array(ys)                             # (MARKOV, n_y)

    try:
        block.restore_state(saved)
        y0 = _outputs(block, t0)
        n_u, n_y = len(u0), len(y0)
        markov = np.zeros((MARKOV, n_y, n_u))
        for j in range(n_u):
            d = PERTURBATION * (1.0 + abs(u0[j]))
            e = np.zeros(n_u)
            e[j] = d
            markov[:, :, j] = (response(u0 + e) - response(u0 - e)) / (2 * d)
        block.restore_state(saved)
    finally:
        block.discard_state(saved)
    return _realise(markov, u0, y0)


def _realise(markov: np.ndarray, u0: np.ndarray, y0: np.ndarray) -> StepRealisation:
    """Ho-Kalman on M_1..M_K (``markov[i]`` is M_(i+1))."""
    K, n_y, n_u = markov.shape
    L = K // 2
    hankel = np.block([[markov[i + j] for j in range(L)] for i in range(L)])
    U, s, Vt = np.linalg.svd(hankel)
    scale = np.max(np.abs(markov)) if markov.size else 0.0
    if not s.size or s[0] <= 1e-14 * max(1.0, scale):
        n = 0
    else:
        n = int(np.sum(s > RANK_TOLERANCE * s[0]))
    if n == 0:                                 # the outputs do not depend on the inputs
        return StepRealisation(np.zeros((0, 0)), np.zeros((0, n_u)), np.zeros((n_y, 0)),
                               u0, y0, 0.0)
    if n > (L - 1) * min(n_u, n_y):
        raise LinearizationError(f"the FMU's step map needs more than {n - 1} states to "
                                 f"reproduce its response over {K} steps: not identified")
    root = np.sqrt(s[:n])
    O = U[:, :n] * root                        # observability matrix
    Q = (Vt[:n, :].T * root).T                 # controllability matrix
    rows = (L - 1) * n_y
    F = np.linalg.pinv(O[:rows]) @ O[n_y:rows + n_y]      # the shift invariance of O
    G, H = Q[:, :n_u], O[:n_y, :]
    fit = _fit(markov, F, G, H)
    return StepRealisation(F, G, H, u0, y0, fit)


def _fit(markov: np.ndarray, F: np.ndarray, G: np.ndarray, H: np.ndarray) -> float:
    """Largest deviation of H F^(i-1) G from the measured M_i, relative to max |M_i|."""
    worst, power = 0.0, np.eye(F.shape[0])
    for M in markov:
        worst = max(worst, float(np.max(np.abs(H @ power @ G - M))))
        power = F @ power
    return worst / max(float(np.max(np.abs(markov))), 1e-300)


class SteppedSurrogate(Block):
    """The identified realisation in the FMU's place: a block that steps itself, with its
    state ``z`` (the realisation's coordinates) settable for the predictor."""

    type_name = "fmu"
    self_stepping = True

    def __init__(self, original, realisation: StepRealisation):
        self._original, self.realisation = original, realisation
        self.z = np.zeros(realisation.F.shape[0])
        self._held_in, self._held_out = original.held_inputs(), original.held_outputs()
        super().__init__(original.name)

    def configure(self) -> None:
        for port in self._original.input_ports:
            self.add_input(port.name, port.size, port.unit)
        for port in self._original.output_ports:
            self.add_output(port.name, port.size, port.unit, depends_on=[])

    @property
    def state_dimension(self) -> int:
        return int(self.z.size)

    def outputs(self, m, t, x, u):
        r = self.realisation
        flat = r.y0 + r.H @ self.z
        out, start = [], 0
        for port in self.output_ports:
            out.append([float(v) for v in flat[start:start + port.size]])
            start += port.size
        return out

    def advance(self, t: float, h: float, u) -> None:
        r = self.realisation
        flat = np.array([e for port in u for e in port], dtype=float)
        self.z = r.F @ self.z + r.G @ (flat - r.u0)

    def held_inputs(self) -> list[int]:
        return list(self._held_in)

    def held_outputs(self) -> list[int]:
        return list(self._held_out)


def identified_diagram(diagram, k0: int = 0, run_settings=None):
    """The diagram with each co-simulation FMU replaced by its identified step map at the
    diagram's step (``SteppedSurrogate``), per FMU (name, order of the realisation,
    relative fit), and the native blocks' states at the operating point (one list per
    block, in wiring order; None when there are no FMUs).

    With ``k0`` > 0 the master of the diagram's coupling is first run with the real FMUs
    from t_start over ``k0`` steps of ``run_settings`` (the diagram's own settings: the
    operating point is the state the diagram's run reaches, whatever step is then
    judged; ``run_to``); each FMU is then identified, at the step judged, from the state
    it has there, with its inputs there."""
    from cosim.analysis.evaluation import Evaluator

    fmus = [b for b in diagram.blocks.values() if b.self_stepping]
    if not fmus:
        return diagram, [], None
    settings = diagram.settings
    run = settings if k0 <= 0 or run_settings is None else dataclasses.replace(
        run_settings, t_end=run_settings.t_start + (k0 + 2) * run_settings.step)
    wiring = diagram.check()
    replaced, identified = dict(diagram.blocks), []
    t0 = run.t_start + max(k0, 0) * run.step
    try:
        for block in fmus:
            block.start(run.t_start, run.step)
        states = run_to(dataclasses.replace(diagram, settings=run), wiring, k0)
        _, inputs = Evaluator(wiring).evaluate(t0, states)
        for block in fmus:
            i = wiring.names.index(block.name)
            u0 = np.array([e for port in inputs[i] for e in port], dtype=float)
            realisation = identify(block, t0, settings.step, u0)
            replaced[block.name] = SteppedSurrogate(block, realisation)
            identified.append((block.name, realisation.F.shape[0], realisation.fit))
    finally:
        for block in fmus:
            block.stop()
    return dataclasses.replace(diagram, blocks=replaced), identified, states


def run_to(diagram, wiring, k0: int) -> list[list[float]]:
    """The native blocks' states after the master of the diagram's coupling ran its
    started blocks (the real FMUs among them) from t_start over ``k0`` communication
    steps; the FMUs are left in their state at t_k0."""
    from cosim.analysis.master_maps import MapLayout, continuous_map, held_map

    template = [list(map(float, b.initial_state)) for b in wiring.blocks]
    if k0 <= 0:
        return template
    layout = MapLayout(template, [])
    make = continuous_map if diagram.settings.coupling == "continuous" else held_map
    vector = make(diagram, wiring, 0, k0, layout)(layout.initial())
    states, _, _ = layout.unpack(vector)
    return states
