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
import sys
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


def printable(text: str) -> str:
    """``text`` safe to print on a terminal on one line: control characters (an ESC that
    would start a terminal sequence, a newline, a carriage return), Unicode format
    characters (a right-to-left override) and lone surrogates shown as escapes (``\\x1b``,
    ``\\u202e``); everything else, accented letters included, as it is."""
    import unicodedata

    def shown(character: str) -> str:
        if unicodedata.category(character) in ("Cc", "Cf", "Cs", "Co", "Cn") \
                and character not in "\t":
            return repr(character)[1:-1] if character.isascii() or ord(character) < 0x100 \
                else f"\\u{ord(character):04x}"
        return character
    return "".join(shown(c) for c in text)


def fmu_blocks(diagram) -> list:
    """The diagram's FMU blocks (``type: fmu``, and those an SSP brought): each one's
    shared library is native code a run loads."""
    return [b for b in diagram.blocks.values() if getattr(b, "fmu", None) is not None]


def native_code_note(blocks: list) -> str:
    """``runs native code: the binaries of FMUs a.fmu (block 'x', made by Tool), ...``."""
    shown = [f"{b.fmu.path.name} (block '{b.name}', made by "
             f"{printable(b.fmu.description.generationTool or 'an unnamed tool')})"
             for b in blocks]
    return (f"running this diagram loads and runs native code, the shared libraries of "
            f"{', '.join(shown)}, with your rights (docs/security.md)")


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


def add_replace_option(parser: argparse.ArgumentParser) -> None:
    """``--force`` of a command writing one file: replace an existing file there (a link,
    a FIFO or a device is refused all the same; docs/security.md)."""
    parser.add_argument("--force", action="store_true",
                        help="replace the output file if it exists (a symbolic link, a "
                             "FIFO or a device is refused even so)")


def add_verbosity_options(parser: argparse.ArgumentParser) -> None:
    """``-v/--verbose`` (repeatable: -vv for debug) and ``-q/--quiet``; given before or
    after the subcommand."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                       help="say more on stderr (-v: what is done, -vv: debug)")
    group.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                       help="print only errors (and what the command is for: a table, "
                            "a schema)")


def is_quiet(args: argparse.Namespace) -> bool:
    """True if -q was given."""
    return bool(getattr(args, "quiet", False))


def say(args: argparse.Namespace, text: str) -> None:
    """Print a command's report (a run's summary, what was written) unless -q."""
    if not is_quiet(args):
        print(text)
