"""``run.log``: what the ``cosim`` loggers say during a run, written into its run folder.

Every module logs under the ``cosim`` logger (``logging.getLogger(__name__)``): the engine
chosen, timing, and the FMUs' own messages (``cosim.fmi``, with the FMU's status as the
level). ``run_log(folder)`` copies all of it, debug messages included, into
``folder/run.log`` while a run lasts, whatever the console shows (``-v``/``-q``).
"""
from __future__ import annotations

import logging
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from cosim.output.folder import open_no_follow

LOG_FORMAT = "%(asctime)s %(levelname)-7s %(name)s: %(message)s"


@contextmanager
def run_log(folder: str | Path, name: str = "run.log") -> Iterator[Path]:
    """Write every ``cosim`` log record into ``folder/name`` until the block ends."""
    path = Path(folder) / name
    path.parent.mkdir(parents=True, exist_ok=True)
    stream = open_no_follow(path, "w")     # a planted link is refused, never followed
    handler = logging.StreamHandler(stream)
    handler.setLevel(logging.DEBUG)
    handler.setFormatter(logging.Formatter(LOG_FORMAT))
    logger = logging.getLogger("cosim")
    previous = logger.level
    logger.setLevel(logging.DEBUG)
    logger.addHandler(handler)
    try:
        yield path
    finally:
        logger.removeHandler(handler)
        logger.setLevel(previous)
        handler.close()
        stream.close()
