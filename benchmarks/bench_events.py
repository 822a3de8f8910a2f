"""What events cost on the hybrid master, and that a diagram without events did not slow down.

1. Cost per located event: a room heated through a relay with a tight hysteresis band
   (19.9..20.1 degC: about 1 event per 30 ms) against the same diagram with a band it
   never leaves (the crossings evaluated at every step, never firing), both 10 s at 1 ms on
   the engine ``--engine`` (interpreted by default; generated and compiled run a relay
   written with its mode in d, tests/hybrid_traceable_blocks.py). The difference of the
   median loop times (summary wall_time_s) divided by the number of events is the cost of
   one event: its search (RK4 re-integrations of the segment), on_event, the outputs again,
   the two rows. Also: the crossings' cost per step when nothing fires, against the plain
   continuous master on the same diagram with the relay replaced by a constant heater.
2. figure2 on the generated engine (no hybrid block: the generated loop is unchanged), this
   tree against a reference tree (``--base``, e.g. ``git archive <commit> | tar -x -C
   /tmp/base``), alternating runs in subprocesses, medians and their ratio.

    python benchmarks/bench_events.py [--runs 5] [--engine compiled] [--base /tmp/base]

Say the machine's load (``uptime``) with the figures: on a shared machine the spread of
single runs is larger than 5 %.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import cosim  # noqa: E402
from cosim.core.block import Block  # noqa: E402
from tests.hybrid_blocks import Relay, Room, diagram  # noqa: E402
from tests.hybrid_traceable_blocks import HysteresisRelay  # noqa: E402

FIGURE2 = """
import sys, cosim
d = cosim.load(sys.argv[1], {"simulation.engine": "generated",
                             "simulation.error_estimate": "none"})
print(cosim.run(d).summary["wall_time_s"])
"""


class Heater(Block):
    """q = 1: the relay's place in the diagram without any crossing."""

    type_name = "bench_heater"

    def configure(self):
        self.add_output("y", 1, depends_on=[])

    def outputs(self, m, t, x, u):
        return [[1.0]]


def thermostat(low: float, high: float, engine: str = "interpreted"):
    relay = Relay if engine == "interpreted" else HysteresisRelay
    d = diagram(Room("room", t0=20.0), relay("relay", low=low, high=high),
                connections=[("room.temperature", "relay.u"), ("relay.y", "room.q")],
                t_end=10.0)
    d.settings.engine = engine
    return d


def median_run(make, runs: int) -> tuple[float, int]:
    """Median loop time (s) of ``runs`` runs of make(), and the events of the last."""
    times, events = [], 0
    for _ in range(runs):
        results = cosim.run(make())
        assert results.summary["status"] == "ok", results.summary
        times.append(results.summary["wall_time_s"])
        events = len(results.events)
    return statistics.median(times), events


def event_cost(runs: int, engine: str = "interpreted") -> None:
    busy, n_busy = median_run(lambda: thermostat(19.9, 20.1, engine), runs)
    quiet, n_quiet = median_run(lambda: thermostat(-1e9, 1e9, engine), runs)

    def plain():
        d = diagram(Room("room", t0=20.0), Heater("relay"),
                    connections=[("relay.y", "room.q")], t_end=10.0)
        d.settings.engine = engine
        return d
    continuous, _ = median_run(plain, runs)
    print(f"engine {engine}: relay band 19.9..20.1: {busy:.4f} s, {n_busy} events; band never left: "
          f"{quiet:.4f} s, {n_quiet} events; continuous master, no relay: {continuous:.4f} s")
    print(f"cost per located event: {(busy - quiet) / max(n_busy, 1) * 1e6:.3g} us; "
          f"crossings per step when none fires: {(quiet - continuous) / 10_000 * 1e6:.3g} us "
          f"(10 000 steps)")


def figure2(base: str, runs: int) -> None:
    path = str(ROOT / "diagrams" / "figure2.yaml")
    walls: dict[str, list[float]] = {"this tree": [], "base": []}
    for _ in range(runs):
        for label, tree in (("base", base), ("this tree", str(ROOT))):
            env = dict(os.environ, PYTHONPATH=tree)
            out = subprocess.run([sys.executable, "-c", FIGURE2, path], env=env, cwd=tree,
                                 capture_output=True, text=True, check=True).stdout
            walls[label].append(float(out.split()[-1]))
    mine, theirs = statistics.median(walls["this tree"]), statistics.median(walls["base"])
    print(f"figure2, generated engine, median of {runs}: this tree {mine:.3f} s, base "
          f"{theirs:.3f} s, ratio {mine / theirs:.3f} (runs: {walls})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--base", help="a tree of an earlier commit, for figure2's ratio")
    parser.add_argument("--engine", default="interpreted",
                        choices=("interpreted", "generated", "compiled"))
    args = parser.parse_args()
    print("load:", os.getloadavg())
    event_cost(args.runs, args.engine)
    if args.base:
        figure2(args.base, args.runs)


if __name__ == "__main__":
    main()
