"""Margins of the paper's loop opened at the actuator input, versus phi and cut-off.

The loop (``cosim.paper.loop_model``) is multivariable (two joints). Margins are loop-at-a-time:
joint i opened, the other joint closed; the loop's margin is the worse of the two joints,
and the worst over frozen times t* spread over one period of the desired trajectory.

* phase margin (deg): at each gain crossover |L(jw)| = 1, 180 deg + angle L(jw), wrapped to
  [-180, 180); the one closest to 0 is reported, with its crossover frequency (rad/s);
* gain margin (dB): at each phase crossover (L(jw) real negative) the gain factor
  1/|L(jw)| that destabilises the loop: ``gain_margin_db`` the smallest increase,
  ``gain_reduction_db`` the smallest decrease (an open-loop unstable plant has one);
  margins over 80 dB count as none;
* ``stable``: the nominal closed loop's poles are all in the left half plane.

``delay`` (s) multiplies L by exp(-s delay): the co-simulation master holds the commanded
torque and the actuator's output over each communication step h, about one step h of
delay in the loop, which the continuous analysis does not see.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Callable, Sequence

import control
import numpy as np

from cosim.paper.loop_model import LoopModel

#: frequencies (rad/s) on which crossings are bracketed before they are refined
FREQUENCY_GRID = np.logspace(-2, 5, 800)
#: order of the Pade approximant of the delay in the closed-loop pole check
PADE_ORDER = 6
#: phase crossings where |L| is below this (gain margins over 80 dB) are not looked at
SMALLEST_GAIN = 1e-4


@dataclass(frozen=True)
class Margins:
    """Margins of one loop; inf where there is no crossing."""

    phase_margin_deg: float
    crossover_rad_s: float | None
    gain_margin_db: float
    gain_reduction_db: float
    stable: bool

    def as_dict(self) -> dict:
        return {k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                for k, v in asdict(self).items()}


class FrequencyResponse:
    """H(jw) of a state-space system, fast for many w: from its modal form when the
    eigenvector matrix is well conditioned, else by a linear solve per frequency."""

    def __init__(self, system: control.StateSpace):
        A, B, C, D = (np.asarray(M, dtype=complex)
                      for M in (system.A, system.B, system.C, system.D))
        self.A, self.B, self.C, self.D = A, B, C, D
        self.modal = False
        if A.shape[0]:
            poles, vectors = np.linalg.eig(A)
            if np.linalg.cond(vectors) < 1e8:
                self.modal = True
                self.poles = poles
                self.C_modal = C @ vectors
                self.B_modal = np.linalg.solve(vectors, B)

    def __call__(self, w: np.ndarray | float) -> np.ndarray:
        """Array (len(w), outputs, inputs) of H(jw), w in rad/s."""
        w = np.atleast_1d(np.asarray(w, dtype=float))
        D = np.broadcast_to(self.D, (w.size,) + self.D.shape)
        if self.A.shape[0] == 0:
            return D.copy()
        if self.modal:
            resolvent = 1.0 / (1j * w[:, None] - self.poles[None, :])
            return np.einsum("ok,wk,ki->woi", self.C_modal, resolvent, self.B_modal) + D
        shifted = 1j * w[:, None, None] * np.eye(self.A.shape[0]) - self.A
        return self.C @ np.linalg.solve(shifted, np.broadcast_to(
            self.B, (w.size,) + self.B.shape)) + D


def closed_loop_matrix(plant_side: control.StateSpace,
                       actuator: control.StateSpace) -> np.ndarray:
    """State matrix of the loop closed as wired, v = R(A(v)): states (actuator, R)."""
    Aa, Ba, Ca, Da = (np.asarray(M, dtype=float) for M in
                      (actuator.A, actuator.B, actuator.C, actuator.D))
    Ar, Br, Cr, Dr = (np.asarray(M, dtype=float) for M in
                      (plant_side.A, plant_side.B, plant_side.C, plant_side.D))
    # v = Cr xr + Dr (Ca xa + Da v)  ->  v = M (Dr Ca xa + Cr xr)
    M = np.linalg.inv(np.eye(Dr.shape[0]) - Dr @ Da)
    v_xa, v_xr = M @ Dr @ Ca, M @ Cr
    ya_xa, ya_xr = Ca + Da @ v_xa, Da @ v_xr
    top = np.hstack([Aa + Ba @ v_xa, Ba @ v_xr])
    bottom = np.hstack([Br @ ya_xa, Ar + Br @ ya_xr])
    return np.vstack([top, bottom])


def loop_at_a_time(G: np.ndarray, channel: int) -> np.ndarray:
    """L_i(jw): the loop through ``channel`` with the other one closed (G = R A, 2x2).

    As wired the loop closes with positive feedback (v = G v), so channel i opened and
    channel j closed gives G_ii + G_ij G_ji / (1 - G_jj); the loop gain is minus that.
    """
    i, j = channel, 1 - channel
    if G.shape[1] == 1:
        return -G[:, 0, 0]
    return -(G[:, i, i] + G[:, i, j] * G[:, j, i] / (1.0 - G[:, j, j]))


def _crossings(values: np.ndarray, w: np.ndarray) -> list[tuple[float, float]]:
    """Brackets [w_k, w_k+1] where ``values`` changes sign."""
    sign = np.sign(values)
    index = np.nonzero(sign[:-1] * sign[1:] < 0)[0]
    return [(float(w[k]), float(w[k + 1])) for k in index]


def _refine(function: Callable[[np.ndarray], np.ndarray], a: float, b: float,
            stages: int = 2, points: int = 24) -> float:
    """A zero of the real ``function`` (vectorised over w) in the bracket [a, b]: two
    geometric sub-grids, then linear interpolation (relative error well under 1e-9)."""
    for _ in range(stages):
        w = np.geomspace(a, b, points)
        values = function(w)
        k = int(np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) <= 0)[0][0])
        a, b = float(w[k]), float(w[k + 1])
    fa, fb = function(np.array([a, b]))
    return a if fa == fb else float(a - fa * (b - a) / (fb - fa))


def margins(loop: Callable[[np.ndarray], np.ndarray], stable: bool,
            w: np.ndarray = FREQUENCY_GRID) -> Margins:
    """Margins of the SISO loop gain ``loop(w) -> L(jw)`` (vectorised over w)."""
    L = loop(w)
    pms, crossovers = [], []
    for a, b in _crossings(np.abs(L) - 1.0, w):
        wc = _refine(lambda x: np.abs(loop(x)) - 1.0, a, b)
        angle = float(np.degrees(np.angle(loop(np.array([wc]))[0])))
        pms.append((angle + 360.0) % 360.0 - 180.0)      # 180 deg + angle, in [-180, 180)
        crossovers.append(wc)
    factors = []
    relevant = np.abs(L) > SMALLEST_GAIN
    for a, b in _crossings(np.where(relevant, L.imag, 0.0), w):
        wp = _refine(lambda x: loop(x).imag, a, b)
        value = loop(np.array([wp]))[0]
        if value.real < 0.0:
            factors.append(1.0 / abs(value))
    if pms:
        k = int(np.argmin(np.abs(pms)))
        pm, wc = float(pms[k]), float(crossovers[k])
    else:
        pm, wc = float("inf"), None
    up = [f for f in factors if f > 1.0]
    down = [f for f in factors if f < 1.0]
    return Margins(phase_margin_deg=pm, crossover_rad_s=wc,
                   gain_margin_db=float(20.0 * np.log10(min(up))) if up else float("inf"),
                   gain_reduction_db=float(-20.0 * np.log10(max(down))) if down
                   else float("inf"),
                   stable=stable)


def worst(candidates: Sequence[Margins]) -> Margins:
    """The margins of the loop that is worst: unstable first, then smallest phase margin."""
    return min(candidates, key=lambda m: (m.stable, m.phase_margin_deg))


class MarginStudy:
    """Margins of a diagram's loop versus phi, actuator cut-off and frozen time."""

    def __init__(self, loop: LoopModel, times: Sequence[float], delay: float = 0.0,
                 w: np.ndarray = FREQUENCY_GRID):
        self.loop = loop
        self.times = list(times)
        self.delay = float(delay)
        if self.delay > 0.0:      # above pi/h a sampled loop's response is aliased
            w = w[w <= np.pi / self.delay]
        self.w = w
        self._plant_side: dict[tuple[float, float | None], tuple] = {}
        self._actuator: dict[float | None, tuple] = {}

    def plant_side(self, t: float, phi: float | None) -> control.StateSpace:
        return self._plant(t, phi)[0]

    def _plant(self, t: float, phi: float | None) -> tuple:
        key = (t, phi)
        if key not in self._plant_side:
            R = self.loop.plant_side(t, phi)
            response = FrequencyResponse(R)
            self._plant_side[key] = (R, response, response(self.w))
        return self._plant_side[key]

    def _actuator_of(self, cutoff: float | None) -> tuple:
        if cutoff not in self._actuator:
            A = self.loop.actuator_system(cutoff)
            response = FrequencyResponse(A)
            self._actuator[cutoff] = (self._with_delay(A), response, response(self.w))
        return self._actuator[cutoff]

    def stable_at(self, t: float, phi: float | None, cutoff: float | None) -> bool:
        """Whether the loop closed as wired (with the delay) is stable at frozen time t."""
        R = self._plant(t, phi)[0]
        delayed = self._actuator_of(cutoff)[0]
        return bool(np.all(np.linalg.eigvals(closed_loop_matrix(R, delayed)).real < 0.0))

    def margins_at(self, t: float, phi: float | None, cutoff: float | None) -> Margins:
        """Worst joint's margins at one frozen time."""
        R, r_of, r_grid = self._plant(t, phi)
        a_of, a_grid = self._actuator_of(cutoff)[1:]
        stable = self.stable_at(t, phi, cutoff)
        delay, w = self.delay, self.w
        G_grid = r_grid @ a_grid

        def gain(channel: int) -> Callable[[np.ndarray], np.ndarray]:
            def L(x: np.ndarray) -> np.ndarray:
                G = G_grid if x is w else r_of(x) @ a_of(x)
                return loop_at_a_time(G, channel) * np.exp(-1j * x * delay)
            return L

        return worst([margins(gain(c), stable, w) for c in range(min(R.ninputs, 2))])

    def _with_delay(self, actuator: control.StateSpace) -> control.StateSpace:
        """The actuator followed by the delay (a Pade approximant), for the pole check."""
        if self.delay == 0.0:
            return actuator
        channel = control.ss(control.tf(*control.pade(self.delay, PADE_ORDER)))
        delays = control.append(*([channel] * actuator.noutputs))
        return control.series(actuator, delays)

    def margins_over_times(self, phi: float | None, cutoff: float | None) -> Margins:
        """Worst margins over the study's frozen times."""
        return worst([self.margins_at(t, phi, cutoff) for t in self.times])

    def table(self, phis: Sequence[float], cutoffs: Sequence[float]) -> list[dict]:
        """One row per (phi, cut-off): the worst margins over the frozen times."""
        rows = []
        for phi in phis:
            for cutoff in cutoffs:
                m = self.margins_over_times(phi, cutoff)
                rows.append({"phi": phi, "cutoff_rad_s": cutoff, **m.as_dict()})
        return rows

    def smallest_cutoff(self, phi: float | None, target_pm_deg: float | None, low: float,
                        high: float, points: int = 13, tolerance: float = 1e-3
                        ) -> float | None:
        """Smallest actuator cut-off (rad/s) in [low, high] from which on (up to ``high``,
        on a log grid of ``points``) the loop is stable at every frozen time with a phase
        margin >= ``target_pm_deg`` (None: stability alone), bisected to a relative
        ``tolerance``; None if ``high`` itself fails."""
        def keeps(cutoff: float) -> bool:
            if target_pm_deg is None:
                return all(self.stable_at(t, phi, cutoff) for t in self.times)
            m = self.margins_over_times(phi, cutoff)
            return m.stable and m.phase_margin_deg >= target_pm_deg

        grid = np.logspace(np.log10(low), np.log10(high), points)
        k = len(grid) - 1
        if not keeps(float(grid[k])):
            return None
        while k > 0 and keeps(float(grid[k - 1])):
            k -= 1
        if k == 0:
            return float(grid[0])
        a, b = float(grid[k - 1]), float(grid[k])
        while b / a - 1.0 > tolerance:
            middle = float(np.sqrt(a * b))
            a, b = (a, middle) if keeps(middle) else (middle, b)
        return b
