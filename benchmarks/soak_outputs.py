"""Soak test of output folders (not part of the test suite): many ``cosim run`` processes,
some stopped by SIGINT or SIGTERM at random times, some two at once into one folder.

Afterwards every folder must hold one complete, consistent run, or nothing but a clear
refusal: exit 2 (or 130/143 for a signal that came before the loop) with one line on
stderr and no summary; a signal that comes while the Python interpreter itself starts
(before cosim runs) kills the process as the system does by default (exit -2/-15 here,
130/143 in a shell), and then nothing may be written. A complete run is: ``summary.json`` with status ``ok`` (its t_end
the one asked for) or ``interrupted`` (with the signal sent); ``results.csv`` with the
summary's number of points (none for a signal that came before t_start was computed),
its last time the summary's t_end, its rows every ``record_every``-th point; the plots;
a ``.cosim-files`` manifest naming exactly the files there; no temporary file. Runs
into one folder at once ask for different t_end, so a folder mixing two runs would show.

    python benchmarks/soak_outputs.py [--runs 200] [--seed 1] [--keep FOLDER]

Prints the counts per outcome, the problems found (none expected) and the median process
time; exits 1 if any folder is inconsistent.
"""
from __future__ import annotations

import argparse
import csv
import gzip
import json
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FIGURE2 = ROOT / "diagrams" / "figure2.yaml"
PLOTS = ("tracking.png", "estimates.png")


@dataclass
class Launch:
    """One cosim run process and what it was asked."""

    out: Path
    t_end: float
    engine: str
    record_every: int
    force: bool
    process: subprocess.Popen | None = None
    sent: str | None = None
    started: float = 0.0
    wall: float = 0.0
    code: int | None = None
    stderr: str = ""
    notes: list[str] = field(default_factory=list)

    def start(self) -> None:
        command = [sys.executable, "-m", "cosim", "run", str(FIGURE2), "--out", str(self.out),
                   "--engine", self.engine, "--set", f"simulation.t_end={self.t_end}",
                   "--set", f"simulation.record_every={self.record_every}"]
        if self.force:
            command.append("--force")
        self.started = time.perf_counter()
        self.process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.PIPE, text=True,
                                        preexec_fn=default_sigint)

    def send(self, which: signal.Signals) -> None:
        if self.process.poll() is None:
            self.process.send_signal(which)
            self.sent = which.name

    def finish(self) -> None:
        _, self.stderr = self.process.communicate(timeout=600)
        self.code = self.process.returncode
        self.wall = time.perf_counter() - self.started


def default_sigint() -> None:
    """In the child: SIGINT to its default, as in a terminal (a job started in the
    background of a non-interactive shell inherits it ignored, and Python then keeps
    ignoring Ctrl-C)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


#: killed by the signal before Python installed its handlers (interpreter start-up)
KILLED_AT_START = (-signal.SIGINT, -signal.SIGTERM)


def check_folder(out: Path, launches: list[Launch]) -> tuple[str, list[str]]:
    """The folder's outcome (which run's results it holds, or none) and any problems."""
    problems = []
    for launch in launches:
        lines = launch.stderr.strip().splitlines()
        if launch.code in KILLED_AT_START:
            if launch.stderr.strip():
                problems.append(f"killed at start-up, but it wrote {lines}")
            continue
        if launch.code not in (0, 2, 130, 143):
            problems.append(f"exit {launch.code}: {launch.stderr.strip()[-300:]}")
        if launch.code != 0 and len(lines) != 1:
            problems.append(f"exit {launch.code} with {len(lines)} lines on stderr: {lines}")
        if "Traceback" in launch.stderr:
            problems.append("a traceback")
    summary_path = out / "summary.json"
    if not summary_path.exists():
        left = [p.name for p in out.iterdir()] if out.exists() else []
        if [n for n in left if n != ".cosim.lock"]:
            problems.append(f"no summary.json but files {left}")
        if any(launch.code == 0 for launch in launches):
            problems.append("a run exited 0 but wrote no summary")
        if all(launch.code in KILLED_AT_START for launch in launches):
            return "nothing written (killed during interpreter start-up)", problems
        return "nothing written", problems
    summary = json.loads(summary_path.read_text())
    with gzip.open(out / "results.csv.gz", "rt") as f:         # cosim run's default
        rows = list(csv.reader(f))[1:]
    times = [float(r[0]) for r in rows]
    if len(rows) != summary["points"]:
        problems.append(f"{len(rows)} rows, the summary says {summary['points']} points")
    if times and abs(times[-1] - summary["t_end"]) > 1e-9:
        problems.append(f"results.csv ends at {times[-1]}, summary says {summary['t_end']}")
    if not times and summary["status"] == "ok":
        problems.append("ok with no rows")
    every = summary["record_every"]
    expected = summary["steps"] // every + 1 + (summary["steps"] % every != 0) if times else 0
    if len(rows) != expected:
        problems.append(f"{len(rows)} rows, expected {expected} (steps {summary['steps']}, "
                        f"every {every})")
    status = summary["status"]
    if status == "ok":
        asked = [launch for launch in launches if abs(launch.t_end - summary["t_end"]) < 1e-9]
        if not asked:
            problems.append(f"ok at t_end {summary['t_end']}: no run asked for it")
        elif asked[0].record_every != every:
            problems.append("record_every of another run")
    elif status == "interrupted":
        if not any(launch.sent == summary.get("signal") for launch in launches):
            problems.append(f"interrupted by {summary.get('signal')}, but it was not sent")
    else:
        problems.append(f"status {status}")
    present = sorted(p.name for p in out.iterdir()
                     if p.name not in (".cosim.lock", ".cosim-files"))
    if [n for n in present if n.startswith(".tmp-")]:
        problems.append(f"temporary files left: {present}")
    manifest = sorted(json.loads((out / ".cosim-files").read_text()))
    if manifest != present:
        problems.append(f"manifest {manifest} but files {present}")
    if len(rows) > 1 and not all((out / p).exists() for p in PLOTS):
        problems.append("plots missing")
    return f"one run, {status}", problems


def soak(runs: int, seed: int, base: Path) -> int:
    rng = random.Random(seed)
    outcomes: Counter = Counter()
    exits: Counter = Counter()
    problems: list[str] = []
    walls: list[float] = []
    done, folder_number = 0, 0
    while done < runs:
        folder_number += 1
        out = base / f"run{folder_number:03d}"
        kind = rng.choices(["plain", "interrupted", "together"], [0.35, 0.35, 0.30])[0]
        if kind == "together" and runs - done < 2:
            kind = "plain"
        if kind == "together":          # two at once, both with --force: only the lock guards
            launches = [Launch(out, rng.choice([4.0, 8.0, 12.0]) + i * 0.5, "generated",
                               rng.choice([1, 5, 10]), force=True) for i in range(2)]
            launches[0].start()
            time.sleep(rng.uniform(0.0, 0.8))
            launches[1].start()
        else:
            engine = "interpreted" if kind == "interrupted" else rng.choice(
                ["generated", "interpreted"])
            t_end = rng.choice([5.0, 10.0, 20.0]) if kind == "interrupted" else rng.choice(
                [2.0, 5.0, 10.0])
            launches = [Launch(out, t_end, engine, rng.choice([1, 3, 10]), force=False)]
            launches[0].start()
            if kind == "interrupted":
                time.sleep(rng.uniform(0.2, 3.0))
                launches[0].send(rng.choice([signal.SIGINT, signal.SIGTERM]))
        for launch in launches:
            launch.finish()
            exits[launch.code] += 1
            walls.append(launch.wall)
        outcome, found = check_folder(out, launches)
        outcomes[f"{kind}: {outcome}"] += 1
        problems += [f"{out.name} ({kind}): {p}" for p in found]
        done += len(launches)
    print(f"{done} runs into {folder_number} folders (seed {seed})")
    for name, count in sorted(outcomes.items()):
        print(f"  {count:4d}  {name}")
    print("exit statuses: " + ", ".join(f"{k}: {v}" for k, v in sorted(exits.items())))
    print(f"process wall time: median {statistics.median(walls):.2f} s, "
          f"max {max(walls):.2f} s")
    print(f"problems: {len(problems)}")
    for problem in problems:
        print("  " + problem)
    return 1 if problems else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--keep", help="folder to keep the run folders in (default: a "
                                       "temporary one, removed)")
    args = parser.parse_args()
    if args.keep:
        base = Path(args.keep)
        base.mkdir(parents=True, exist_ok=True)
        return soak(args.runs, args.seed, base)
    with tempfile.TemporaryDirectory(prefix="cosim-soak-") as base:
        return soak(args.runs, args.seed, Path(base))


if __name__ == "__main__":
    sys.exit(main())
