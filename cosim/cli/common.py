"""What every subcommand shares: exit statuses, the argument parser class, ``--set``.

Exit status: 0 ok, 2 bad input (a one-line message, never a traceback), 3 the run
diverged, 4 the run failed midway (results up to the failure are still written),
130 interrupted. Subcommand modules import this module only; heavy imports go inside
their command functions, so ``cosim --help`` stays fast.
"""
from __future__ import annotations

import argparse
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
