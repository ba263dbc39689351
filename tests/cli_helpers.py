"""What the command-line tests share (tests/test_cli.py, tests/test_cli_papercuts.py): this
environment's ``arm-async`` script, run in a subprocess, and the one-line error check."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

#: This environment's script (a bare "arm-async" could be another checkout's, first on PATH).
ARM_ASYNC = str(Path(sys.executable).with_name("arm-async"))


def run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([ARM_ASYNC, *args], capture_output=True, text=True, timeout=timeout, check=False)


def one_line(out: subprocess.CompletedProcess[str], code: int = 2) -> str:
    assert out.returncode == code, (out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    return lines[0]
