"""The mutants tests/mutants.py runs, defined by area, one module each (not collected by pytest: no
``test_`` prefix). Each Mutant keeps its fields on their own lines, so a script can retarget them.

``MUTANTS`` is every mutant in the order the runner applies them: the order they were written in
(the areas' lists interleave), which is the order of the table the runner prints.
"""

from __future__ import annotations

from . import any_arm, camera, core, remote, rule8, safety, viz
from .mutant import Mutant

MUTANTS: list[Mutant] = [
    *viz.EXTRA,
    *core.GOALS,
    *remote.LINK,
    *core.EDGE_CASES,
    *camera.MUTANTS,
    *any_arm.MUTANTS,
    *viz.CONSENT,
    *safety.MUTANTS,
    *remote.CANCEL_PRIORITY,
    *rule8.MUTANTS,
]

__all__ = ("MUTANTS", "Mutant")
