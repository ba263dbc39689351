"""Mutation testing by a tool (mutmut 3), one module at a time, scored against a triage file.

Not part of the default run (pytest does not collect it), nor of CI (too slow). Install the
``mutation`` extra (``pip install -e '.[test,mutation]'``), then, from the repository root:

    python tests/mutation.py                          # every module of MODULES
    python tests/mutation.py trajectories/plan.py     # some modules
    python tests/mutation.py --score                  # only print the scores of the cached runs
    python tests/mutation.py --show trajectories/plan.py   # the diff of each untriaged survivor
    python tests/mutation.py --template trajectories/plan.py  # triage entries to fill in, as TOML

Each module gets its own mutmut project in ``.mutation/<module>/`` (git-ignored): links to the
packages and the tests, and a ``pyproject.toml`` whose ``[tool.mutmut]`` mutates only that module
and runs only that module's tests (``MODULES``). mutmut records which of those tests reach each
mutated function and runs only them against each mutant; the recorded baseline and every verdict
stay in that folder, so a second run re-tests only what changed (delete the folder to start over).

A mutant is *caught* when one of its tests fails (mutmut: killed) or hangs past mutmut's timeout;
the two are counted apart. Every other mutant (survived, no test reached it) must be triaged in
``tests/mutation_triage.toml``: killed by a named new test, or equivalent with a one-line reason.
Score = caught / (total - equivalent). The script exits 1 when a module has an untriaged survivor
or scores below ``GOAL``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WORK = ROOT / ".mutation"
TRIAGE = ROOT / "tests" / "mutation_triage.toml"
GOAL = 0.90

# module -> the tests that cover it (mutmut narrows each mutant down to those that reach it)
_TRAJ = (
    "tests/test_trajectories_plan.py",
    "tests/test_trajectories_stepper.py",
    "tests/test_trajectories_limits.py",
    "tests/test_mutation_kills_trajectories.py",
    "tests/test_mutation_kills_plan.py",
    "tests/test_mutation_kills_plan_jerk.py",
)
_WIRE = (
    "tests/test_remote_wire.py",
    "tests/test_mutation_kills_wire.py",
    "tests/test_mutation_kills_wire_fields.py",
)
MODULES: dict[str, tuple[str, ...]] = {
    "trajectories/plan.py": _TRAJ,
    "trajectories/stepper.py": _TRAJ,
    "trajectories/validate.py": _TRAJ,
    "trajectories/limits.py": _TRAJ,
    "arm_async/params.py": (
        "tests/test_mutation_kills_params.py",
        "tests/test_action.py::test_params_validation_is_atomic_and_names_the_range",
        "tests/test_action.py::test_params_load_from_toml",
        # each parameter's default, range and source as the model and the docs state them
        "tests/test_docs.py::test_the_safety_page_gives_every_parameter_its_range_as_the_specs_have_it",
        "tests/test_any_arm_drive.py::test_max_velocity_comes_from_the_velocity_servos_ctrlrange_and_is_bounded_by_it",
        "tests/test_any_arm_drive.py::test_a_force_range_is_no_velocity_limit_and_the_caller_owns_max_velocity",
        "tests/test_cli_papercuts.py::test_params_shows_what_move_and_demo_apply_and_where_it_came_from",
        "tests/test_cli_papercuts.py::test_params_shows_each_valid_range_and_where_it_comes_from",
    ),
    "arm_async/_core/envelope.py": ("tests/test_mutation_kills_envelope.py",),
    "arm_async/_core/supervisor.py": ("tests/test_action.py", "tests/test_safety.py", "tests/test_lifecycle.py"),
    "arm_async/_core/follower.py": (
        "tests/test_stream.py",
        "tests/test_safety.py",
    ),
    "arm_async/_core/clock.py": (
        "tests/test_harness.py",
        "tests/test_lifecycle.py",
    ),
    "arm_async/testing/monitor.py": ("tests/test_mutation_kills_monitor.py",),
    "arm_async/nodes.py": ("tests/test_nodes.py",),
    # the wire: its codec and each group of payload schemas
    **{f"arm_async/remote/wire/{part}.py": _WIRE
       for part in ("codec", "keys", "sensors", "action", "requests", "params", "info")},
    # Safety rule 8's checker and guard
    "arm_async/_core/clearance.py": ("tests/test_rule8_bounds.py", "tests/test_rule8.py"),
    "arm_async/_core/guard.py": ("tests/test_rule8_bounds.py", "tests/test_rule8.py"),
    # the remote client's goal and parameter paths
    **{f"arm_async/remote/{part}.py": ("tests/test_remote_api.py", "tests/test_remote_faults.py")
       for part in ("client", "_link", "_goals", "handles", "params")},
}

# Casing a string duplicates the `string.wrap` mutant ("x" -> "XXxXX"): a test that pins the string
# kills all three, so only the wrap is made.
DISABLED = ("string.lower", "string.upper")

_CAUGHT = {1: "killed", 3: "killed"}  # 3: pytest's internal error, a failing run all the same
_TIMEOUT = {36, 24, -24, 152, 255}
_UNREACHED = {5, 33}


def _slug(module: str) -> str:
    return module.removesuffix(".py").replace("/", ".")


def _project(module: str) -> Path:
    """The mutmut project of ``module``: links to the tree and a pyproject with its config."""
    here = WORK / _slug(module)
    here.mkdir(parents=True, exist_ok=True)
    for name in ("arm_async", "trajectories", "tests", "scenes", "docs"):  # (the scenes; the pages some tests read)
        link = here / name
        if not link.is_symlink():
            link.symlink_to(ROOT / name, target_is_directory=True)
    base = (ROOT / "pyproject.toml").read_text()
    tests = [t for t in MODULES[module] if (ROOT / t.split("::")[0]).exists()]
    config = {
        "source_paths": ["arm_async/", "trajectories/"],
        "only_mutate": [module],
        "pytest_add_cli_args_test_selection": tests,
        "disable_mutation_types": list(DISABLED),
        "use_git_change_detection": False,
        "also_copy": ["scenes/", "docs/"],  # the scenes beside arm_async/; the pages some tests read
    }
    text = base + "\n[tool.mutmut]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in config.items())
    target = here / "pyproject.toml"
    if not target.exists() or target.read_text() != text:
        target.write_text(text)
    return here


def _mutmut(here: Path, *args: str, capture: bool = False) -> subprocess.CompletedProcess[str]:
    exe = Path(sys.executable).with_name("mutmut")
    return subprocess.run([str(exe), *args], cwd=here, text=True, capture_output=capture, check=False)


def _verdicts(module: str) -> dict[str, int | None]:
    meta = WORK / _slug(module) / "mutants" / (module + ".meta")
    if not meta.exists():
        return {}
    try:
        data: dict[str, int | None] = json.loads(meta.read_text())["exit_code_by_key"]
    except (ValueError, KeyError):
        # mutmut rewrites this file after each mutant: a run killed mid-write leaves it cut short
        print(f"  {module}: {meta} is unreadable (a run stopped mid-write): delete {WORK / _slug(module) / 'mutants'} "
              "and run the module again")
        return {}
    return data


def _triage() -> dict[str, dict[str, dict[str, str]]]:
    if not TRIAGE.exists():
        return {}
    return tomllib.loads(TRIAGE.read_text())


def _diff(module: str, short: str) -> list[str]:
    out = _mutmut(WORK / _slug(module), "show", f"{_slug(module)}.{short}", capture=True).stdout
    return [d for d in out.splitlines() if re.match(r"^[-+][^-+]", d)]


def score(module: str, *, show: bool = False, template: bool = False) -> tuple[bool, str]:
    """(meets the goal with every survivor triaged, one line of figures) for ``module``."""
    verdicts = _verdicts(module)
    if not verdicts:
        return False, f"{module:34} not run yet"
    prefix = _slug(module) + "."
    notes = _triage().get(module, {})
    killed = timeout = equivalent = 0
    untriaged: list[str] = []
    for key, code in verdicts.items():
        short = key.removeprefix(prefix)
        note = {k: v for k, v in notes.get(short, {}).items() if str(v).strip()}  # an empty reason is none
        if code in _CAUGHT:
            killed += 1
            if "equivalent" in note:
                print(f"  {module}: {short} is killed but triaged as equivalent: drop that entry")
        elif code in _TIMEOUT:
            timeout += 1
        elif "equivalent" in note:
            equivalent += 1
        else:
            status = "no test reaches it" if code in _UNREACHED else "survived" if code == 0 else f"exit {code}"
            if "killed_by" in note:
                status += f", though triaged as killed by {note['killed_by']} (rerun?)"
            untriaged.append(f"{short} ({status})")
    total = len(verdicts)
    denominator = total - equivalent
    value = (killed + timeout) / denominator if denominator else 1.0
    if template and untriaged:
        print(f'\n["{module}"]')
    for line in untriaged:
        short = line.split(" ")[0]
        if template:
            print("".join(f"# {d}\n" for d in _diff(module, short)), end="")
            print(f'"{short}" = {{ equivalent = "" }}  # or killed_by = "tests/...::test_..."')
            continue
        print(f"  untriaged {module}: {line}")
        if show:
            print("".join(f"      {d}\n" for d in _diff(module, short)), end="")
    ok = not untriaged and value >= GOAL
    figures = (
        f"{module:34} {value:7.1%}  killed {killed:3}  timeout {timeout:2}  equivalent {equivalent:3}  "
        f"untriaged {len(untriaged):3}  of {total:3}"
    )
    return ok, figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("modules", nargs="*", help=f"modules to mutate (default: all {len(MODULES)})")
    parser.add_argument("--score", action="store_true", help="print the scores of the cached runs only")
    parser.add_argument("--show", action="store_true", help="print the diff of each untriaged survivor")
    parser.add_argument("--template", action="store_true", help="print triage entries for the untriaged survivors")
    parser.add_argument("--max-children", type=int, default=os.cpu_count() or 1, help="mutants run at once")
    args = parser.parse_args(argv)
    modules = args.modules or list(MODULES)
    unknown = [m for m in modules if m not in MODULES]
    if unknown:
        parser.error(f"unknown module(s) {unknown}; known: {', '.join(MODULES)}")
    lines = []
    for module in modules:
        if not (args.score or args.show or args.template):
            here = _project(module)
            started = time.monotonic()
            run = _mutmut(here, "run", "--max-children", str(args.max_children))
            took = time.monotonic() - started
            print(f"{module}: mutmut ran for {took:.0f} s (exit {run.returncode})", flush=True)
        lines.append(score(module, show=args.show, template=args.template))
    print()
    for _, line in lines:
        print(line)
    return 0 if all(ok for ok, _ in lines) else 1


if __name__ == "__main__":
    sys.exit(main())
