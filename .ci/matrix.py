#!/usr/bin/env python3
"""CI's install matrix: each install as users make it, in its own clean venv.

Builds ONE wheel from the checkout (``pip wheel --no-deps .``, not editable), then, for each row,
makes a venv without pip (``python -m venv --without-pip``: nothing but the interpreter), installs
only ``WHEEL[EXTRA]`` into it with this interpreter's pip (``pip --python``; pip's cache is shared,
so each dependency is downloaded once per machine) and runs what a user of that install runs:

* base (no extra): ``arm-async --version``, ``demo --fast`` (camera on), ``move 1 1``, ``import
  arm_async`` with none of the extras' packages importable, and the commands of the extras
  refused in one line naming the extra to install;
* ``[viz]``: ``demo --foxglove --hold 3`` watched by a Foxglove WebSocket client that counts the
  joint states and images it gets, ``demo --record run.mcap`` then ``plot run.mcap``;
* ``[remote]``: ``serve`` in one process; ``call safe_move``, ``echo joint_states --once``, ``echo
  rgb_camera/image_raw --once``, ``param set``, ``param get`` from others; then Ctrl-C (SIGINT);
* ``[remote,viz]``: ``serve --foxglove`` watched by the WebSocket client while ``call`` moves the arm;
* ``[ros2]``: ``import arm_async`` without the viz packages and without loading ``arm_async.ros2``,
  then the protocol layer alone: a JointState's CDR round trip, its RIHS01 hash, a token and its GID.

Every command must exit 0 (a refusal: 2, with its one line) with no traceback on stderr. The rows
run side by side; each prints its steps with their wall times, and the matrix its total. Exit
status 1 names the first failure of each row. Run it from anywhere: ``python .ci/matrix.py``;
``python .ci/matrix.py viz remote`` runs those rows only.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import TypeVar

ROOT = Path(__file__).resolve().parents[1]
T = TypeVar("T")
#: (row name, the extras installed)
ROWS = [("base", ""), ("viz", "viz"), ("remote", "remote"), ("remote+viz", "remote,viz"), ("ros2", "ros2")]
#: Import names of each extra's packages: none may be importable in an install without that extra.
#: (websockets is not among them: MuJoCo's own mujoco-studio brings it.)
PACKAGES = {
    "viz": ("foxglove", "mcap", "mcap_protobuf", "matplotlib", "imageio", "imageio_ffmpeg", "PIL"),
    "remote": ("zenoh",),
    "ros2": ("xxhash",),
}
TIMEOUT = 180  # [s] for any one command
ENV = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
_print = threading.Lock()


class Failed(Exception):
    pass


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def clean(what: str, proc_rc: int | None, stderr: str, expect: int = 0) -> None:
    if proc_rc != expect or "Traceback" in stderr:
        tail = "\n".join(stderr.strip().splitlines()[-25:])
        raise Failed(f"{what}: exit {proc_rc} (expected {expect})\n{tail}")


class Row:
    def __init__(self, name: str, extras: str, work: Path, wheel: Path) -> None:
        self.name, self.extras, self.wheel = name, extras, wheel
        self.dir = work / name.replace("+", "_")
        self.venv = self.dir / "venv"
        self.steps: list[tuple[str, float]] = []
        self.procs: list[subprocess.Popen[str]] = []  # the row's background processes, ended with it

    def bin(self, name: str) -> str:
        return str(self.venv / "bin" / name)

    def step(self, title: str, fn: Callable[..., T], *args: object, **kwargs: object) -> T:
        start = time.monotonic()
        result = fn(*args, **kwargs)
        self.steps.append((title, time.monotonic() - start))
        with _print:
            print(f"  {self.name:<10} {time.monotonic() - start:6.1f} s  {title}", flush=True)
        return result

    def run(self, *args: str, expect: int = 0, timeout: float = TIMEOUT) -> subprocess.CompletedProcess[str]:
        out = subprocess.run(list(args), cwd=self.dir, env=ENV, capture_output=True, text=True, timeout=timeout,
                             stdin=subprocess.DEVNULL, check=False)
        clean(" ".join(Path(a).name if i == 0 else a for i, a in enumerate(args)), out.returncode, out.stderr, expect)
        return out

    def arm_async(self, *args: str, expect: int = 0) -> subprocess.CompletedProcess[str]:
        return self.run(self.bin("arm-async"), *args, expect=expect)

    def popen(self, *args: str) -> subprocess.Popen[str]:
        proc = subprocess.Popen(list(args), cwd=self.dir, env=ENV, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, start_new_session=True)
        self.procs.append(proc)
        return proc

    def end_procs(self) -> None:
        """Kill what a failed step left running (a server, a WebSocket client), by its own pid."""
        for proc in self.procs:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()

    # -- the rows ----------------------------------------------------------------------------------

    def install(self) -> None:
        self.dir.mkdir(parents=True)
        subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(self.venv)], check=True)
        spec = f"{self.wheel}[{self.extras}]" if self.extras else str(self.wheel)
        # --no-compile: no .pyc for every module of every dependency (half of the install's time);
        # Python writes those it imports.
        out = subprocess.run([sys.executable, "-m", "pip", "--python", self.bin("python"), "install", "-q",
                              "--no-compile", "--disable-pip-version-check", spec], env=ENV, capture_output=True,
                             text=True,
                             timeout=600, check=False)
        if out.returncode != 0:
            raise Failed(f"pip install {spec}: exit {out.returncode}\n{out.stderr[-3000:]}")

    def absent(self, *extras: str) -> None:
        """None of ``extras``' packages is importable (and arm_async is)."""
        names = [m for e in extras for m in PACKAGES[e]]
        code = ("import importlib.util, sys, arm_async\n"
                f"present = [m for m in {names!r} if importlib.util.find_spec(m)]\n"
                "sys.exit(f'importable without their extra: {present}' if present else 0)\n")
        out = subprocess.run([self.bin("python"), "-c", code], cwd=self.dir, env=ENV, capture_output=True, text=True,
                             timeout=TIMEOUT, check=False)
        clean(f"import arm_async without {'/'.join(extras)}", out.returncode, out.stderr + out.stdout)

    def base(self) -> None:
        version = self.step("arm-async --version", self.arm_async, "--version").stdout.split()[-1]
        if not version[0].isdigit():
            raise Failed(f"arm-async --version printed {version!r}")
        self.step("import arm_async (no extra importable)", self.absent, "viz", "remote", "ros2")
        self.step("arm-async demo --fast (camera on)", self.arm_async, "demo", "--fast", "--out", "out")
        for image in ("before.png", "after.png"):
            if not (self.dir / "out" / image).read_bytes().startswith(b"\x89PNG"):
                raise Failed(f"demo saved no {image}")
        out = self.step("arm-async move 1 1", self.arm_async, "move", "1", "1")
        if "status: SUCCEEDED" not in out.stdout:
            raise Failed(f"move 1 1:\n{out.stdout}")
        for args, extra in ((("demo", "--fast", "--foxglove"), "viz"), (("serve",), "remote")):
            out = self.step(f"arm-async {' '.join(args)} refused", self.arm_async, *args, expect=2)
            lines = out.stderr.strip().splitlines()
            if len(lines) != 1 or f"pip install 'arm_async[{extra}]'" not in lines[0]:
                raise Failed(f"{' '.join(args)} without the {extra} extra: {out.stderr}")

    def watch(self, port: int) -> subprocess.Popen[str]:
        """A Foxglove WebSocket client of ws://127.0.0.1:PORT: it counts each topic's messages."""
        return self.popen(self.bin("python"), "-m", "arm_async.viz.wsclient", f"ws://127.0.0.1:{port}",
                          "--seconds", "60", "--wait", "60")

    def watched(self, client: subprocess.Popen[str], what: str) -> dict[str, int]:
        out, err = client.communicate(timeout=TIMEOUT)
        clean(f"the WebSocket client of {what}", client.returncode, err)
        counts: dict[str, int] = json.loads(out.strip().splitlines()[-1])["messages"]
        images = sum(n for topic, n in counts.items() if topic.startswith("/rgb_camera/"))
        if counts.get("/joint_states", 0) == 0 or images == 0:
            raise Failed(f"the WebSocket client of {what} got {counts}: no joint states or no images")
        return counts

    def viz(self) -> None:
        self.step("import arm_async (no remote importable)", self.absent, "remote")
        port = free_port()
        client = self.watch(port)

        def live() -> dict[str, int]:
            self.arm_async("demo", "--foxglove", "--foxglove-port", str(port), "--hold", "3", "--out", "out")
            return self.watched(client, "demo --foxglove")

        counts = self.step("arm-async demo --foxglove --hold 3 + a WebSocket client", live)
        with _print:
            print(f"  {self.name:<10}          the client got {counts}", flush=True)
        self.step("arm-async demo --fast --record run.mcap", self.arm_async, "demo", "--fast", "--record", "run.mcap",
                  "--out", "out")
        self.step("arm-async plot run.mcap", self.arm_async, "plot", "run.mcap", "-o", "run.png")
        if not (self.dir / "run.png").read_bytes().startswith(b"\x89PNG"):
            raise Failed("plot drew no run.png")

    def serving(self, *extra: str) -> tuple[subprocess.Popen[str], str]:
        """``arm-async serve`` on a free port, once it says it serves."""
        endpoint = f"tcp/127.0.0.1:{free_port()}"
        server = self.popen(self.bin("arm-async"), "serve", "--listen", endpoint, *extra)
        assert server.stdout is not None
        said: list[str] = []
        while not (said and said[-1].startswith("serving ")):  # after the live view's line, with --foxglove
            said.append(server.stdout.readline())
            if not said[-1] or len(said) > 20:
                server.send_signal(signal.SIGINT)
                raise Failed(f"serve did not start: {''.join(said)!r}\n{server.communicate(timeout=60)[1]}")
        return server, endpoint

    def stop(self, server: subprocess.Popen[str]) -> None:
        server.send_signal(signal.SIGINT)
        _, err = server.communicate(timeout=60)
        clean("serve, after Ctrl-C", server.returncode, err)

    def remote(self) -> None:
        self.step("import arm_async (no viz importable)", self.absent, "viz")
        server, ep = self.step("arm-async serve", self.serving)
        try:
            out = self.step("arm-async call safe_move 1 1", self.arm_async, "call", "safe_move", "1", "1",
                            "--connect", ep)
            if "status: SUCCEEDED" not in out.stdout:
                raise Failed(f"call:\n{out.stdout}")
            self.step("arm-async echo joint_states --once", self.arm_async, "echo", "joint_states", "--once",
                      "--connect", ep)
            out = self.step("arm-async echo rgb_camera/image_raw --once", self.arm_async, "echo",
                            "rgb_camera/image_raw", "--once", "--connect", ep)
            if "640x480" not in out.stdout:
                raise Failed(f"echo rgb_camera/image_raw:\n{out.stdout}")
            self.step("arm-async param set max_joint_1_angle 1.0", self.arm_async, "param", "set",
                      "max_joint_1_angle", "1.0", "--connect", ep)
            out = self.step("arm-async param get max_joint_1_angle", self.arm_async, "param", "get",
                            "max_joint_1_angle", "--connect", ep)
            if float(out.stdout.split()[-1]) != 1.0:
                raise Failed(f"param get after set 1.0: {out.stdout}")
        finally:
            self.step("serve: Ctrl-C", self.stop, server)

    def remote_viz(self) -> None:
        port = free_port()
        server, ep = self.step("arm-async serve --foxglove", self.serving, "--foxglove", "--foxglove-port", str(port))
        try:
            client = self.popen(self.bin("python"), "-m", "arm_async.viz.wsclient", f"ws://127.0.0.1:{port}",
                                "--seconds", "4", "--wait", "60")
            self.step("arm-async call safe_move 0.5 0.5 (watched)", self.arm_async, "call", "safe_move", "0.5", "0.5",
                      "--connect", ep)
            counts = self.step("a WebSocket client of serve --foxglove", self.watched, client, "serve --foxglove")
            with _print:
                print(f"  {self.name:<10}          the client got {counts}", flush=True)
        finally:
            self.step("serve --foxglove: Ctrl-C", self.stop, server)

    def ros2(self) -> None:
        self.step("import arm_async (no viz importable)", self.absent, "viz")
        code = (
            "import sys, arm_async\n"
            "assert 'arm_async.ros2' not in sys.modules, 'import arm_async loaded arm_async.ros2'\n"
            "from arm_async import ros2\n"
            "t = 'sensor_msgs/msg/JointState'\n"
            "m = {'name': ['joint_1'], 'position': [0.5]}\n"
            "assert ros2.decode(t, ros2.encode(t, m))['position'] == [0.5]\n"
            "h = ros2.type_hash.type_hash(t)\n"
            "assert h == 'RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e', h\n"
            "tok = ros2.Token(0, 'aa', 0, 1, 'MP', '/', 'arm_mover', '/joint_states', t, h, ros2.DEFAULT_QOS)\n"
            "assert len(tok.gid()) == 16 and ros2.Token.parse(tok.key()) == tok\n"
            "print(tok.key())\n"
        )
        self.step("arm_async.ros2: CDR, type hash, token, GID", self.run, self.bin("python"), "-c", code)

    def go(self) -> str | None:
        start = time.monotonic()
        try:
            self.step(f"install {self.wheel.name}[{self.extras}] in a clean venv", self.install)
            {"base": self.base, "viz": self.viz, "remote": self.remote, "remote+viz": self.remote_viz,
             "ros2": self.ros2}[self.name]()
        except Failed as exc:
            return f"{self.name}: {exc}"
        # a timeout, or output the row could not read (no JSON, no number): the row fails, the others go on
        except (subprocess.SubprocessError, OSError, ValueError, LookupError) as exc:
            return f"{self.name}: {type(exc).__name__}: {exc}"
        finally:
            self.end_procs()
            with _print:
                print(f"  {self.name:<10} {time.monotonic() - start:6.1f} s  row done", flush=True)
        return None


def build_wheel(dist: Path) -> Path:
    """The one wheel of the matrix, built from the checkout into ``dist``."""
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--disable-pip-version-check",
                    "-w", str(dist), str(ROOT)], check=True, env=ENV)
    (wheel,) = dist.glob("arm_async-*.whl")
    return wheel


def main(argv: list[str]) -> int:
    names = [name for name, _ in ROWS]
    unknown = [a for a in argv if a not in names]
    if unknown:
        print(f"unknown row {unknown[0]!r}: the rows are {', '.join(names)} (none given: all)", file=sys.stderr)
        return 2
    start = time.monotonic()
    work = Path(tempfile.mkdtemp(prefix="arm-async-matrix-"))
    try:
        wheel = build_wheel(work / "dist")
        print(f"install matrix: {wheel.name}, built in {time.monotonic() - start:.1f} s", flush=True)
        rows = [Row(name, extras, work, wheel) for name, extras in ROWS if not argv or name in argv]
        with ThreadPoolExecutor(len(rows)) as pool:  # each row waits on its subprocesses
            failures = [f for f in pool.map(Row.go, rows) if f]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    for failure in failures:
        print(f"FAILED {failure}", file=sys.stderr, flush=True)
    print(f"install matrix: {len(rows)} rows in {time.monotonic() - start:.1f} s (one wheel, clean venvs)")
    print(f"matrix: {len(rows) - len(failures)} passed, {len(failures)} failed", flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
