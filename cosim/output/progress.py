"""A text progress bar on stderr that appears only when a run takes a while."""
from __future__ import annotations

import sys
import time


class ProgressBar:
    """Call with the fraction done (0..1); draws only after ``delay`` seconds."""

    def __init__(self, label: str = "", delay: float = 2.0, stream=None, width: int = 30):
        self.label = label
        self.delay = delay
        self.stream = stream          # None: sys.stderr as it is when drawing
        self.width = width
        self.started = time.perf_counter()
        self.shown = False

    def __call__(self, fraction: float) -> None:
        elapsed = time.perf_counter() - self.started
        if elapsed < self.delay and not self.shown:
            return
        self.shown = True
        stream = self.stream or sys.stderr
        filled = int(round(self.width * fraction))
        bar = "#" * filled + "-" * (self.width - filled)
        stream.write(f"\r{self.label} [{bar}] {100 * fraction:5.1f}%  {elapsed:6.1f} s")
        if fraction >= 1.0:
            stream.write("\n")
        stream.flush()
