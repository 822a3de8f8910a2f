"""The ``cosim`` command: the parser of every subcommand, and errors turned into messages.

Each subcommand is a module of this package with a ``register(subparsers)``; this module
only assembles them and is the one place where exceptions become one line on stderr and
an exit status (see ``cosim.cli.common``). Nothing else imports the cli package.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import signal
import sys
import threading
from typing import Iterator

from cosim.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_OK,
    Parser,
    add_verbosity_options,
    interrupted_status,
    printable,
    raise_terminated,
)
from cosim.core.errors import CosimError, signal_name

#: the modules that each add one subcommand, in the order ``cosim --help`` lists them
COMMAND_MODULES: tuple[str, ...] = (
    "cosim.cli.run", "cosim.cli.validate", "cosim.cli.blocks", "cosim.cli.export",
    "cosim.cli.ssp", "cosim.cli.inspect", "cosim.cli.sweep", "cosim.cli.reproduce", "cosim.cli.analyze",
    "cosim.cli.draw", "cosim.cli.plot", "cosim.cli.schema")


class VersionShown(Exception):
    """``--version`` was printed: the command ends there, exit 0."""


class VersionAction(argparse.Action):
    """``cosim --version``: print ``cosim <version>`` and stop (before the subcommand,
    which is otherwise required)."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, help="print cosim's version and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        import cosim
        print(f"cosim {cosim.__version__}")
        raise VersionShown()


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = Parser(prog="cosim", description="Block-diagram co-simulation with FMU export.")
    parser.add_argument("--version", action=VersionAction)
    add_verbosity_options(parser)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for module in COMMAND_MODULES:
        importlib.import_module(module).register(commands)
    for command in commands.choices.values():
        add_verbosity_options(command)
    return parser


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """SIGTERM stops a command as Ctrl-C does (the loop ends, the results so far are
    written); the previous handler is put back afterwards (main may run in a test)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: list[str] | None = None) -> int:
    """Run the cosim command; return its exit status (errors become one line on stderr)."""
    try:
        with terminate_as_interrupt():           # first: SIGTERM while parsing is caught too
            parser = build_parser()
            args = parser.parse_args(argv)
            from cosim.cli.console_log import configure_logging
            configure_logging(args)
            return args.handler(args)
    except VersionShown:
        return EXIT_OK
    except CosimError as error:
        print(f"cosim: error: {printable(str(error))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:          # output piped into head, less, ...
        sys.stderr.close()
        return EXIT_OK
    except KeyboardInterrupt as interrupt:       # outside a run's loop: nothing to keep
        name = signal_name(interrupt)
        print(f"cosim: interrupted by {name}", file=sys.stderr)
        return interrupted_status(name)
    finally:
        if "cosim.cli.console_log" in sys.modules:      # not imported: nothing to remove
            sys.modules["cosim.cli.console_log"].remove_console_logging()
