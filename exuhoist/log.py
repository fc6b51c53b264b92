"""What the library says: the ``exuhoist`` logger and its children (``exuhoist.run``,
``exuhoist.sweep``, ``exuhoist.identify``, ...), and progress lines through tqdm.

The library only logs (a NullHandler on ``exuhoist``: silent until the application configures
logging) and reports progress when asked (``progress=True``); the command line installs the
handler (:func:`configure`, ``exuhoist -v`` / ``-q``). Warnings go through :mod:`warnings`.
Progress (:func:`progress_line`): on a terminal a tqdm bar redrawn in place, otherwise one line
per update, so that a log file reads line by line. Imports nothing of exuhoist."""
from __future__ import annotations

import logging
import sys

__all__ = ["LOGGER_NAME", "get_logger", "configure", "StderrHandler", "is_terminal",
           "progress_line"]

LOGGER_NAME = "exuhoist"
logging.getLogger(LOGGER_NAME).addHandler(logging.NullHandler())


def get_logger(name: str = "") -> logging.Logger:
    """The ``exuhoist`` logger, or its child ``exuhoist.<name>``."""
    return logging.getLogger(LOGGER_NAME + (f".{name}" if name else ""))


class StderrHandler(logging.StreamHandler):
    """A StreamHandler on whatever ``sys.stderr`` is when a record is emitted (a test's capture,
    a redirected stream), with the bare message as its format."""

    def __init__(self):
        super().__init__(sys.stderr)
        self.setFormatter(logging.Formatter("%(message)s"))

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


def configure(verbosity: int = 0) -> logging.Logger:
    """Install one StderrHandler on the ``exuhoist`` logger (replacing an earlier one of this
    function's): level INFO, DEBUG for verbosity > 0, WARNING for verbosity < 0.

    Parameters
    ----------
    verbosity : int, default 0
        -1 (``-q``), 0, 1 (``-v``).

    Returns
    -------
    logging.Logger
        The ``exuhoist`` logger.
    """
    log = get_logger()
    for h in list(log.handlers):
        if isinstance(h, StderrHandler):
            log.removeHandler(h)
    log.addHandler(StderrHandler())
    log.setLevel(logging.DEBUG if verbosity > 0 else logging.WARNING if verbosity < 0
                 else logging.INFO)
    return log


def is_terminal(stream=None) -> bool:
    """Is ``stream`` (default sys.stderr) a terminal?"""
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def progress_line(text: str, stream=None):
    """One progress line on ``stream`` (default sys.stderr) through tqdm.write (which keeps an
    open tqdm bar intact)."""
    from tqdm import tqdm
    tqdm.write(text, file=sys.stderr if stream is None else stream)
    (sys.stderr if stream is None else stream).flush()
