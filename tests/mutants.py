"""Mutation check: every named, deliberately broken version of arm_async must fail its tests.

Not part of the default run (pytest does not collect it). Run it from the repository root:

    python tests/mutants.py            # every mutant
    python tests/mutants.py clamp-off  # some, by name

For each mutant the tree is copied to a temporary folder, one piece of source is replaced by its
broken version (the script checks that the original text occurs exactly once, so a mutant can
never silently apply nothing), and the tests that guard that piece run against the copy. Each
mutant gets one verdict, read from pytest's exit code and its JUnit XML report:

- KILLED: pytest exited 1 and at least one test failed (an assertion or an exception in the
  test's own call), other than by its wall-clock bound.
- SURVIVED: every test passed.
- TIMEOUT: the only failures were tests that ran out of their wall-clock bound (pytest-timeout,
  ``timeout`` in pyproject.toml), or the whole run outlived ``TIMEOUT``: a hang is not a kill.
- ERROR: anything else: a collection error, an error in a fixture's setup or teardown, no test
  ran, pytest exit 2-5, a crash (a signal), no report. The tests did not say the mutant is wrong.

The script prints a table and the counts, and exits 1 unless every mutant is KILLED. The mutants
themselves are defined by area in tests/mutant_defs/ (its ``MUTANTS`` is the order they run in).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

from mutant_defs import MUTANTS, Mutant  # tests/mutant_defs/: tests/ is sys.path[0] when run as a script

ROOT = Path(__file__).resolve().parent.parent
TIMEOUT = 1800  # [s] per mutant, a backstop: each test is bounded by pyproject's `timeout` first
VERDICTS = ("KILLED", "SURVIVED", "TIMEOUT", "ERROR")


def copy_tree(dest: Path) -> None:
    for name in ("arm_async", "trajectories", "scenes", "tests", "pyproject.toml"):
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns("__pycache__", ".hypothesis"))
        else:
            shutil.copy2(src, dest / name)


def verdict_of(returncode: int, report: Path, output: str) -> tuple[str, str]:
    """The verdict (one of ``VERDICTS``) of a pytest run and a detail: the first failed test's id,
    or why it is not a kill. ``report`` is the run's JUnit XML file, ``output`` its stdout+stderr."""
    if returncode == 0:
        return "SURVIVED", ""
    if returncode != 1:
        reason = f"killed by signal {-returncode}" if returncode < 0 else f"pytest exit {returncode}"
        return "ERROR", reason
    if not report.is_file():  # pytest-timeout's thread method ends the process without a report
        if "+ Timeout +" in output:
            return "TIMEOUT", "a test ran out of its wall-clock bound (no report)"
        return "ERROR", "pytest exit 1 and no report"
    failed, timed_out, errors = [], [], []
    for case in ET.parse(report).iter("testcase"):
        test = f"{case.get('classname', '')}::{case.get('name', '')}"
        for failure in case.iter("failure"):
            message = failure.get("message", "")
            (timed_out if message.startswith("Failed: Timeout") else failed).append(test)
        for error in case.iter("error"):
            errors.append(f"{test}: {error.get('message', '')[:120]}")
    if failed:
        return "KILLED", failed[0]
    if timed_out:
        return "TIMEOUT", f"{timed_out[0]} ran out of its wall-clock bound"
    return "ERROR", errors[0] if errors else "pytest exit 1 and no failed test"


def run(mutant: Mutant) -> tuple[str, str, float]:
    """Apply ``mutant`` to a copy of the tree, run its tests there: (verdict, detail, seconds)."""
    with tempfile.TemporaryDirectory(prefix=f"mutant-{mutant.name}-") as tmp:
        work = Path(tmp)
        copy_tree(work)
        target = work / mutant.path
        text = target.read_text()
        count = text.count(mutant.old)
        if count != 1:
            return "ERROR", f"the original text occurs {count} times in {mutant.path}", 0.0
        target.write_text(text.replace(mutant.old, mutant.new))
        env = dict(os.environ, PYTHONPATH=str(work), HYPOTHESIS_PROFILE="default")
        check = subprocess.run([sys.executable, "-c", "import arm_async; print(arm_async.__file__)"],
                               cwd=work, env=env, capture_output=True, text=True, check=True)
        assert check.stdout.startswith(str(work)), check.stdout  # the copy, not the installed tree
        report = work / "junit.xml"
        start = time.perf_counter()
        # Its own process group, so that a run outliving TIMEOUT is ended with every child it started.
        proc = subprocess.Popen(
            [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
             f"--junitxml={report}", *mutant.tests],
            cwd=work, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            start_new_session=True,
        )
        try:
            output, _ = proc.communicate(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            return "TIMEOUT", f"the run outlived {TIMEOUT} s", time.perf_counter() - start
        took = time.perf_counter() - start
        verdict, detail = verdict_of(proc.returncode, report, output)
        return verdict, detail, took


def main(names: list[str]) -> int:
    unknown = [n for n in names if n not in {m.name for m in MUTANTS}]
    if unknown:
        print(f"no mutant named {', '.join(unknown)}; the mutants are: {', '.join(m.name for m in MUTANTS)}")
        return 2
    chosen = [m for m in MUTANTS if not names or m.name in names]
    rows = []
    start = time.perf_counter()
    for mutant in chosen:
        verdict, detail, took = run(mutant)
        rows.append((mutant.name, mutant.what, verdict, detail, took))
        print(f"{mutant.name:<34} {verdict:<8} {detail} ({took:.1f} s)", flush=True)
    print()
    print("| mutant | what is broken | verdict | s |")
    print("|---|---|---|---|")
    for name, what, verdict, detail, took in rows:
        shown = f"{verdict}: {detail}" if detail else verdict
        print(f"| {name} | {what} | {shown} | {took:.0f} |")
    counts = {v: sum(row[2] == v for row in rows) for v in VERDICTS}
    print("\n" + ", ".join(f"{counts[v]} {v}" for v in VERDICTS)
          + f" of {len(rows)} mutants in {time.perf_counter() - start:.0f} s")
    return 0 if counts["KILLED"] == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
