"""The record of one mutant: a named, deliberately broken version of one piece of source."""

from __future__ import annotations

from typing import NamedTuple


class Mutant(NamedTuple):
    """One mutant. ``old`` must occur exactly once in ``path``; the runner replaces it by ``new`` in a
    copy of the tree and runs ``tests`` (files or ``file::test`` ids, in that order) against the copy."""

    name: str
    what: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]
