"""What every subcommand shares: exit statuses, the argument parser class, ``--set``.

Exit status: 0 ok, 2 bad input (a one-line message, never a traceback), 3 the run
diverged, 4 the run failed midway (results up to the failure are still written),
130 interrupted. Subcommand modules import this module only; heavy imports go inside
their command functions, so ``cosim --help`` stays fast.
"""
from __future__ import annotations

import argparse
import logging
import sys
from typing import Any

from cosim.core.errors import UsageError

EXIT_OK, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_FAILED, EXIT_INTERRUPTED = 0, 2, 3, 4, 130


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


def add_verbosity_options(parser: argparse.ArgumentParser) -> None:
    """``-v/--verbose`` (repeatable: -vv for debug) and ``-q/--quiet``; given before or
    after the subcommand."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                       help="say more on stderr (-v: what is done, -vv: debug)")
    group.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                       help="print only errors (and what the command is for: a table, "
                            "a schema)")


class ConsoleHandler(logging.StreamHandler):
    """A log handler writing to whatever ``sys.stderr`` is when a message comes."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value) -> None:
        pass


def remove_console_logging() -> None:
    """Remove what ``configure_logging`` added (at the end of a command)."""
    logger = logging.getLogger("cosim")
    for handler in [h for h in logger.handlers if isinstance(h, ConsoleHandler)]:
        logger.removeHandler(handler)
    logger.setLevel(logging.NOTSET)
    logger.propagate = True


def configure_logging(args: argparse.Namespace) -> None:
    """Log ``cosim`` messages to stderr: warnings by default, more with -v (the FMUs' own
    messages too), errors only with -q (run.log, where a command writes one, keeps
    everything)."""
    verbose = getattr(args, "verbose", 0)
    level = logging.ERROR if is_quiet(args) else max(logging.WARNING - 10 * verbose,
                                                    logging.DEBUG)
    remove_console_logging()
    logger = logging.getLogger("cosim")
    handler = ConsoleHandler()
    handler.setLevel(level)
    if not verbose:     # an FMU's own messages: in run.log, and in a failure's message
        handler.addFilter(lambda record: not record.name.startswith("cosim.fmi"))
    handler.setFormatter(logging.Formatter("cosim: %(levelname)s: %(message)s"
                                           if level > logging.DEBUG else
                                           "cosim: %(levelname)s: %(name)s: %(message)s"))
    logger.addHandler(handler)
    logger.setLevel(level)
    logger.propagate = False


def is_quiet(args: argparse.Namespace) -> bool:
    """True if -q was given."""
    return bool(getattr(args, "quiet", False))


def say(args: argparse.Namespace, text: str) -> None:
    """Print a command's report (a run's summary, what was written) unless -q."""
    if not is_quiet(args):
        print(text)
