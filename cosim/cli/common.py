"""What every subcommand shares: exit statuses, the argument parser class, ``--set``.

Exit status: 0 ok, 2 bad input (a one-line message, never a traceback), 3 the run
diverged, 4 the run failed midway (results up to the failure are still written),
130 interrupted by SIGINT (Ctrl-C), 143 terminated by SIGTERM (results so far written). Subcommand modules import this module only; heavy imports go inside
their command functions, so ``cosim --help`` stays fast.
"""
from __future__ import annotations

import argparse
import contextlib
import signal
import threading
from typing import Any, Iterator

from cosim.core.errors import Terminated, UsageError

EXIT_OK, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_FAILED, EXIT_INTERRUPTED = 0, 2, 3, 4, 130
EXIT_TERMINATED = 143      # 128 + SIGTERM, as a shell reports it


def interrupted_status(signal_name: str) -> int:
    """130 for SIGINT, 143 for SIGTERM."""
    return EXIT_TERMINATED if signal_name == "SIGTERM" else EXIT_INTERRUPTED


def raise_terminated(signum: int, frame: Any) -> None:
    """The SIGTERM handler: stop the way Ctrl-C does (the loop ends, results are written)."""
    raise Terminated()


@contextlib.contextmanager
def interrupts_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM while the results are written (so a second Ctrl-C does not
    leave a folder half written); a signal that came meanwhile is raised afterwards."""
    if threading.current_thread() is not threading.main_thread():   # handlers: main only
        yield
        return
    pending: list[int] = []
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in previous:
        signal.signal(s, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if pending:
            raise Terminated() if pending[0] == signal.SIGTERM else KeyboardInterrupt()


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are a UsageError (one line, exit 2), not a usage dump."""

    def error(self, message: str):
        raise UsageError(f"{self.prog}: {message}")


def overrides(values: list[str] | None) -> dict[str, Any]:
    """The ``--set PATH=VALUE`` options as ``{path: value}`` (values read as YAML)."""
    from cosim.loading.loader import parse_override
    return dict(parse_override(v) for v in values or [])


def add_set_option(parser: argparse.ArgumentParser, help_text: str | None = None) -> None:
    """The ``--set PATH=VALUE`` option, repeatable."""
    parser.add_argument("--set", action="append", metavar="PATH=VALUE", help=help_text or
                        "override a value: <block>.<param>=V or simulation.<key>=V")


def add_force_option(parser: argparse.ArgumentParser) -> None:
    """``--force``: write into an --out that holds files (an earlier run's are replaced)."""
    parser.add_argument("--force", action="store_true",
                        help="write into an --out that already holds files, replacing an "
                             "earlier cosim run's results there")
