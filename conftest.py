"""Every code block of README.md and docs/*.md runs in the test suite (Sybil; docs/about.md says why).

The rules, one per kind of block (docs/about.md is the user-facing statement of them):

- Python, a complete program: runs as it is, in the document's temporary folder.
- Python with ``await`` / ``async with`` / ``async for`` at the top level (a fragment): runs as the
  body of ``async with arm_async.open_arm(camera=False) as arm:`` in fast mode, with ``anyio`` and
  ``arm_async`` imported.
- Python whose first line is a comment naming a test file (``# tests/test_x.py``): written to a
  temporary folder and run by pytest in a subprocess, which must pass.
- Shell: each command must be a cheap ``arm-async`` one (``--version``, ``--help``, ``params``),
  and is run; any other shell block needs ``<!-- skip: next "reason" -->`` before it.
- TOML must parse; ``<!-- file: PATH -->`` before a block: the block equals that repository file.
- JSON5 (a Zenoh configuration) must be accepted by ``zenoh.Config.from_json5``.
- A block without a language (program output) is not run; any other language fails until it has a
  rule here or a skip.

Each block runs on its own (a fresh namespace); the blocks of one document share its temporary
working folder.
"""

from __future__ import annotations

import ast
import inspect
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import textwrap
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from sybil import Document, Example, Region, Sybil
from sybil.parsers.markdown import SkipParser
from sybil.parsers.markdown.lexers import DirectiveInHTMLCommentLexer, RawFencedCodeBlockLexer

ROOT = Path(__file__).resolve().parent
#: The shell commands cheap enough to run (a few seconds each at most).
CHEAP = re.compile(r"^arm-async( --version| --help| [a-z]+ --help| params( .*)?)$")
_TEST_FILE = re.compile(r"^#\s*(tests/)?(test_\w+\.py)\b")
_PENDING = "_expected_file"


def _bin_path() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


def _python(example: Example, source: str) -> None:
    lines = source.strip().splitlines()
    test_file = _TEST_FILE.match(lines[0]) if lines else None
    if test_file:
        _pytest_file(example, test_file.group(2), source)
        return
    body = textwrap.dedent(source)
    # Blank lines before the code keep the document's line numbers in a traceback.
    code = compile("\n" * example.line + body, str(example.path), "exec", flags=ast.PyCF_ALLOW_TOP_LEVEL_AWAIT)
    namespace: dict[str, Any] = {"__name__": "__main__"}
    if not code.co_flags & inspect.CO_COROUTINE:
        exec(code, namespace)  # noqa: S102 - running the docs' own code is the point
        return
    import anyio

    import arm_async

    async def main() -> None:
        async with arm_async.open_arm(camera=False) as arm:
            namespace.update(anyio=anyio, arm_async=arm_async, arm=arm)
            await eval(code, namespace)

    anyio.run(main)


def _pytest_file(example: Example, name: str, source: str) -> None:
    folder = Path(example.namespace["tmp_path"]) / f"pytest_{example.line}"
    folder.mkdir()
    (folder / name).write_text(source)
    (folder / "pytest.ini").write_text(
        "[pytest]\nasyncio_mode = strict\nasyncio_default_fixture_loop_scope = function\n"
    )
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", name], check=False,
                         cwd=folder,
                         capture_output=True, text=True, env=_bin_path(), timeout=300)
    assert run.returncode == 0, f"{example.path}:{example.line}: the test file failed:\n{run.stdout}\n{run.stderr}"


def _shell(example: Example, source: str) -> None:
    for line in source.splitlines():
        argv = shlex.split(line, comments=True)
        if not argv:
            continue
        command = " ".join(argv)
        assert CHEAP.match(command), (
            f"{example.path}:{example.line}: `{command}` is not a cheap command the docs tests run; "
            "mark the block with <!-- skip: next \"why it is not run\" --> before it"
        )
        run = subprocess.run(argv, check=False, capture_output=True, text=True, env=_bin_path(), timeout=120)
        assert run.returncode == 0, f"{example.path}:{example.line}: `{command}` failed:\n{run.stdout}\n{run.stderr}"


def _json5(example: Example, source: str) -> None:
    import zenoh

    zenoh.Config.from_json5(source)  # raises on a bad key or value


def evaluate_block(example: Example) -> None:
    language, source = example.parsed
    expected = example.namespace.pop(_PENDING, None)
    if expected is not None:
        text = (ROOT / expected).read_text()
        assert source == text, f"{example.path}:{example.line}: the block is not {expected} as shipped"
    if language in ("python", "py"):
        _python(example, source)
    elif language in ("sh", "shell", "bash", "console"):
        _shell(example, source)
    elif language == "toml":
        tomllib.loads(source)
    elif language == "json5":
        _json5(example, source)
    elif language not in ("", "text"):
        raise AssertionError(f"{example.path}:{example.line}: no rule for ```{language} blocks: add one in "
                             "conftest.py, or mark the block <!-- skip: next \"reason\" -->")


class CodeBlockParser:
    """Every fenced block, with its language (the first word of the info string, or "")."""

    def __init__(self) -> None:
        self.lexer = RawFencedCodeBlockLexer(info_pattern=re.compile(r"(?P<language>[\w+-]*)[^\n]*$\n", re.MULTILINE))

    def __call__(self, document: Document) -> Iterator[Region]:
        for region in self.lexer(document):
            region.parsed = (region.lexemes["language"], str(region.lexemes["source"]))
            region.evaluator = evaluate_block
            yield region


class FileDirectiveParser:
    """``<!-- file: PATH -->``: the next block must equal the repository's file PATH."""

    def __init__(self) -> None:
        self.lexer = DirectiveInHTMLCommentLexer(directive="file")

    def __call__(self, document: Document) -> Iterator[Region]:
        for region in self.lexer(document):
            path = region.lexemes["arguments"].strip()

            def expect(example: Example, path: str = path) -> None:
                assert (ROOT / path).is_file(), f"{example.path}:{example.line}: no file {path} in the repository"
                example.namespace[_PENDING] = path

            region.evaluator = expect
            yield region


def _setup(namespace: dict[str, Any]) -> None:
    namespace["_cwd"] = os.getcwd()
    namespace["tmp_path"] = Path(tempfile.mkdtemp(prefix="arm_async_docs_"))
    os.chdir(namespace["tmp_path"])


def _teardown(namespace: dict[str, Any]) -> None:
    os.chdir(namespace["_cwd"])
    shutil.rmtree(namespace["tmp_path"], ignore_errors=True)
    assert _PENDING not in namespace, f"a <!-- file: {namespace[_PENDING]} --> directive has no block after it"


pytest_collect_file = Sybil(
    parsers=[CodeBlockParser(), FileDirectiveParser(), SkipParser()],
    patterns=["README.md", "docs/*.md"],
    setup=_setup,
    teardown=_teardown,
).pytest()
