"""The mode each switching block is in at the stability predictor's operating point, and
how far it is from switching: the prediction is that of this mode only (local).

The hybrid master is at the point (``cosim.analysis.hybrid_map.HybridStepMap``); each
block's zero crossings are evaluated there. A block is linearised in the mode its
crossings' signs select (the master's map is differentiated about the point, where the
equations' branches, ``clip``, ``where``, are those of the mode), and the prediction holds
while no crossing changes sign. Read per block:

* limits (crossings ``upper_i``/``lower_i``: saturation; ``high_i``/``low_i``: a PID's
  output limits): "within the limits", "at the upper limit", "at the lower limit";
* a mode in the discrete state (crossings ``on_i``/``off_i``: relay): "on" / "off";
* a transport delay whose history does not reach back to t - delay yet: "emits its
  initial value until t = ...": the loop through it is open at the point;
* any other crossing: its value and sign.

``distance``: the smallest |crossing value| over the blocks (unit of the crossing), a
rough measure of how far the point is from a switch.
"""
from __future__ import annotations

import math

from cosim.core.mathops import FLOAT_MATH

_PAIRS = (("upper", "lower"), ("high", "low"))


def operating_modes(master) -> tuple[list[str], float]:
    """One sentence per switching block at the master's point, and the smallest
    |crossing value| (inf if there is no crossing)."""
    lines, nearest = [], math.inf
    t = master.t
    for i, block in enumerate(master.blocks):
        name = master.names[i]
        delay = _delay_mode(master, i, block, t)
        if delay:
            lines.append(f"{name}: {delay}")
        crossings = block.zero_crossing_list
        if not crossings:
            continue
        values = [float(v) for v in block.call_zero_crossings(
            FLOAT_MATH, t, master.x[i], master.inputs_of(i), master.d[i])]
        nearest = min([nearest] + [abs(v) for v in values])
        named = {c.name: v for c, v in zip(crossings, values)}
        lines.append(f"{name}: {_describe(named, master.d[i])}")
    return lines, nearest


def _describe(named: dict[str, float], d: list[float]) -> str:
    elements = sorted({key.rsplit("_", 1)[1] for key in named if "_" in key})
    words = []
    for e in elements:
        for high, low in _PAIRS:
            if f"{high}_{e}" in named and f"{low}_{e}" in named:
                up, down = named[f"{high}_{e}"], named[f"{low}_{e}"]
                where = ("at the upper limit" if up > 0 else "at the lower limit" if down < 0
                         else "within the limits")
                words.append(f"[{e}] {where} ({high} {up:+.4g}, {low} {down:+.4g})")
                break
        else:
            if f"on_{e}" in named and f"off_{e}" in named and int(e) < len(d):
                words.append(f"[{e}] {'on' if d[int(e)] > 0.5 else 'off'} (on {named[f'on_{e}']:+.4g}, "
                             f"off {named[f'off_{e}']:+.4g})")
            else:
                words.append(", ".join(f"{k} {v:+.4g}" for k, v in named.items()
                                       if k.endswith(f"_{e}")))
    rest = [k for k in named if "_" not in k]
    words += [f"{k} {named[k]:+.4g}" for k in rest]
    return "; ".join(words) or "no crossing"


def _delay_mode(master, i: int, block, t: float) -> str | None:
    """A transport delay still emitting its initial value at t."""
    if not hasattr(block, "transport_delay") or not block.initial_discrete_state:
        return None
    tau = block.transport_delay(master.inputs_of(i))
    reaches = master.t_start + tau
    if t < reaches - 1e-12 * max(1.0, abs(reaches)):
        return (f"emits its initial value until t = {reaches:g} s (its history does not "
                f"reach back {tau:g} s yet): the loop through it is open at the point")
    return None
