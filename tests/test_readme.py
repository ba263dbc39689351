"""What the README and the docs pages tell a user to type from a clone works as written.

(Their code blocks are run by the root conftest.py; these are the lines a block cannot run itself:
install commands and a copy out of the installed package.)"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _docs() -> str:
    return "\n".join(p.read_text() for p in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))])


def test_the_docs_install_extras_from_a_clone_and_they_exist() -> None:
    import tomllib

    text = _docs()
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    for extra in ("viz", "remote", "trio"):
        assert f"pip install '.[{extra}]'" in text, extra  # a clone's install; arm_async is not on an index
        assert extra in extras, extra
    assert "arm_async[" not in text, "arm_async is not on a package index: install extras from the clone"
    assert extras["trio"] == ["trio>=0.26"]


def test_the_docs_say_where_the_shipped_launch_file_is(tmp_path) -> None:
    text = (ROOT / "docs" / "lesson.md").read_text()
    line = next(x for x in text.splitlines() if x.startswith("cp ") and "robot_spawn.toml" in x)
    command = line.replace("my_launch.toml", str(tmp_path / "mine.toml"))
    out = subprocess.run(["sh", "-c", command], capture_output=True, text=True, timeout=60, check=False,
                         env={"PATH": str(Path(sys.executable).parent) + ":/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr
    from arm_async import LaunchConfig

    assert (tmp_path / "mine.toml").read_text().strip() and LaunchConfig.load(tmp_path / "mine.toml").params == \
        LaunchConfig.default().params


def test_the_router_example_of_the_remote_page_uses_the_tools_as_they_are() -> None:
    """Its block is not run (it starts servers in the background; test_remote_cli.py runs the same
    commands on free ports): each of its commands must parse as the CLI parses it."""
    import re
    import shlex

    from arm_async.cli import _parser

    text = (ROOT / "docs" / "remote.md").read_text()
    block = next(b for b in re.findall(r"```sh\n(.*?)```", text, re.DOTALL) if "arm-async router" in b)
    commands = [shlex.split(line, comments=True) for line in block.splitlines()]
    commands = [[a for a in argv if a != "&"] for argv in commands if argv and argv[0] == "arm-async"]
    assert [argv[1] for argv in commands] == ["router", "serve", "serve", "list", "call", "list"]
    for argv in commands:
        args = _parser().parse_args(argv[1:])  # exits 2 on an option the tool does not take
        assert args.command == argv[1]
    serves = [argv for argv in commands if argv[1] == "serve"]
    assert all(argv[argv.index("--connect") + 1] == "tcp/127.0.0.1:7447" for argv in serves)
