"""Logging the lesson's way: info to stdout, warnings and above to stderr, stamped with sim time.

Every arm_async node logs through its own logger (``arm_async.arm_mover``,
``arm_async.look_away``, ``arm_async.simple_mover``) and passes the sim time as the record
attribute ``sim_time``; ``configure`` installs handlers that print it.
"""

from __future__ import annotations

import logging
import sys

__all__ = ("SimTimeFormatter", "configure")

FORMAT = "[%(levelname)s] [%(sim_time)s] %(name)s: %(message)s"


class SimTimeFormatter(logging.Formatter):
    """Formats ``sim_time`` as seconds with 3 decimals (``-`` for records without one)."""

    def format(self, record: logging.LogRecord) -> str:
        t = getattr(record, "sim_time", None)
        record.sim_time = "-" if t is None else f"{t:.3f}"
        try:
            return super().format(record)
        finally:
            if t is None:
                delattr(record, "sim_time")  # set above; LogRecord declares no such attribute
            else:
                record.sim_time = t


class _Below(logging.Filter):
    def __init__(self, level: int) -> None:
        super().__init__()
        self.level = level

    def filter(self, record: logging.LogRecord) -> bool:
        return record.levelno < self.level


def configure(level: str | int = "INFO", log_file: str | None = None) -> None:
    """Route the ``arm_async`` loggers: console at ``level`` (stdout below WARNING, stderr from
    WARNING), and with ``log_file`` every record, debug included, to that file."""
    root = logging.getLogger("arm_async")
    for handler in list(root.handlers):
        root.removeHandler(handler)
        handler.close()
    numeric = logging.getLevelName(level.upper()) if isinstance(level, str) else level
    if not isinstance(numeric, int):
        raise ValueError(f"unknown log level {level!r}; use DEBUG, INFO, WARNING, ERROR or CRITICAL")
    formatter = SimTimeFormatter(FORMAT)
    out = logging.StreamHandler(sys.stdout)
    out.setLevel(numeric)
    out.addFilter(_Below(logging.WARNING))
    err = logging.StreamHandler(sys.stderr)
    err.setLevel(max(numeric, logging.WARNING))
    for handler in (out, err):
        handler.setFormatter(formatter)
        root.addHandler(handler)
    if log_file:
        f = logging.FileHandler(log_file)
        f.setLevel(logging.DEBUG)
        f.setFormatter(formatter)
        root.addHandler(f)
    root.setLevel(logging.DEBUG if log_file else numeric)
    root.propagate = False
