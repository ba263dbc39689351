"""Every import comes from the install that the README names for it.

A module's third-party imports must be requirements of the core install or of its own extra:
``arm_async/viz/`` may use the ``viz`` extra's, ``arm_async/remote/`` the ``remote`` extra's,
``arm_async/ros2/`` the ``ros2`` extra's,
``arm_async/testing/`` (the pytest plugin) the ``test`` extra's, everything else only the core
dependencies. Imports are read from the source (``import``, ``from ... import``, and the module
names handed to ``need(...)`` / ``import_module(...)``), mapped to the distributions that provide
them in this environment, and compared with the requirement lists in ``pyproject.toml``. An import
inside ``try: ... except ImportError`` is optional: it must be a requirement of some extra.
``.ci/matrix`` runs the same paths in clean installs of each extra.
"""

from __future__ import annotations

import ast
import functools
import importlib.metadata as md
import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
FIRST_PARTY = {"arm_async", "trajectories"}
#: Source folder -> the extra its modules may use besides the core dependencies.
AREAS = {"arm_async/viz": "viz", "arm_async/remote": "remote", "arm_async/ros2": "ros2", "arm_async/testing": "test"}
#: anyio's other backend: imported only inside a trio run, so the user brought it.
BACKENDS = {"trio"}


def canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def requirement_names(requirements: list[str]) -> set[str]:
    return {canonical(re.match(r"[A-Za-z0-9][A-Za-z0-9._-]*", r.strip()).group(0)) for r in requirements}  # type: ignore[union-attr]


CORE = requirement_names(PROJECT["dependencies"])
EXTRAS = {name: requirement_names(reqs) for name, reqs in PROJECT["optional-dependencies"].items()}


def _guarded(node: ast.AST, parents: dict[ast.AST, ast.AST]) -> bool:
    """Whether ``node`` sits in the body of a ``try`` that handles ImportError."""
    while node in parents:
        parent = parents[node]
        if isinstance(parent, ast.Try) and node in parent.body:
            for handler in parent.handlers:
                names = handler.type.elts if isinstance(handler.type, ast.Tuple) else [handler.type]
                if any(isinstance(n, ast.Name) and n.id in ("ImportError", "ModuleNotFoundError") for n in names):
                    return True
        node = parent
    return False


def imports(path: Path) -> list[tuple[str, bool, int]]:
    """(top-level module, optional?, line) of each absolute import in ``path``."""
    tree = ast.parse(path.read_text())
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    found = []
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
              and node.func.id in ("need", "import_module")
              and node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)
              and not node.args[0].value.startswith(".")):
            names = [node.args[0].value]
        for name in names:
            found.append((name.split(".")[0], _guarded(node, parents), node.lineno))
    return found


@functools.cache
def _installed() -> dict[str, list[str]]:
    return md.packages_distributions()  # reads every installed distribution: once


def providers(module: str) -> set[str]:
    """The distributions that provide the top-level ``module`` here (canonical names)."""
    names = set(_installed().get(module, []))
    if not names:  # a lone compiled module (ruckig's) is in no top_level.txt: try its own name
        try:
            names = {md.distribution(module).metadata["Name"]}
        except md.PackageNotFoundError:
            names = set()
    return {canonical(n) for n in names}


def problems() -> list[str]:
    out = []
    anywhere = CORE.union(*EXTRAS.values())
    for path in sorted([*(ROOT / "arm_async").rglob("*.py"), *(ROOT / "trajectories").rglob("*.py")]):
        rel = path.relative_to(ROOT).as_posix()
        extra = next((e for folder, e in AREAS.items() if rel.startswith(folder + "/")), None)
        allowed = CORE | (EXTRAS[extra] if extra else set())
        for module, optional, line in imports(path):
            if module in sys.stdlib_module_names or module in FIRST_PARTY | BACKENDS or module == "__future__":
                continue
            dists = providers(module)
            ok = dists & (anywhere if optional else allowed)
            if not ok:
                where = f"the {extra!r} extra or the core dependencies" if extra else "the core dependencies"
                if optional:
                    where = "any extra"
                out.append(f"{rel}:{line}: import {module} (from {sorted(dists) or 'no installed distribution'}) "
                           f"is not a requirement of {where} in pyproject.toml")
    return out


def test_every_import_is_a_requirement_of_its_install() -> None:
    assert problems() == []


def test_the_check_sees_each_kind_of_import(tmp_path) -> None:
    """The reader finds plain, from, need() and guarded imports, and skips relative ones."""
    source = tmp_path / "m.py"
    source.write_text(
        "import numpy.linalg\nfrom anyio import run\nfrom . import sibling\n"
        "def f():\n    need('PIL.Image', 'x')\n    try:\n        import zenoh\n    except ImportError:\n        pass\n"
    )
    assert sorted((m, o) for m, o, _ in imports(source)) == [("PIL", False), ("anyio", False), ("numpy", False),
                                                            ("zenoh", True)]
    assert providers("PIL") == {"pillow"} and providers("ruckig") == {"ruckig"}
