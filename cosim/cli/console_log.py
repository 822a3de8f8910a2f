"""cosim's messages on stderr during a command (``-v``/``-q``): the console log handler.

Apart from ``cosim.cli.common`` so that ``cosim --help`` does not import ``logging``
(with traceback, string and threading: ~10 % of the help's start-up); ``cosim.cli.main``
imports it once the arguments are parsed.
"""
from __future__ import annotations

import argparse
import logging
import sys

from cosim.cli.common import is_quiet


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
