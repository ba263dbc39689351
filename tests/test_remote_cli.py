"""The command-line tools of a served arm, end to end in real processes; and what happens without Zenoh."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from remote_helpers import child, endpoint

ARM_ASYNC = str(Path(sys.executable).with_name("arm-async"))


def tool(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run([ARM_ASYNC, *args], capture_output=True, text=True, timeout=timeout, check=False)


def test_serve_then_call_echo_param_list_cancel() -> None:
    ep = endpoint()
    with child("-m", "arm_async.cli", "serve", "--no-camera", "--listen", ep, "--prefix", "bench/arm") as server:
        line = server.stdout.readline()
        assert line.startswith("serving bench/arm (simple_arm: joint_1, joint_2; camera off; realtime)"), line
        where = ("--connect", ep, "--prefix", "bench/arm")
        out = tool("param", "set", "max_joint_2_angle", "0.3", *where)
        assert out.returncode == 0 and out.stdout.strip() == "max_joint_2_angle: 0.3", out.stderr
        out = tool("call", "safe_move", "0.4", "0.8", *where)
        assert out.returncode == 0, out.stderr
        assert "100.0%" in out.stdout and "status: SUCCEEDED" in out.stdout
        assert "target: [0.4, 0.3]  # clamped: joint_2" in out.stdout  # the parameter set above applied
        out = tool("echo", "joint_states", "--once", *where)
        assert out.returncode == 0 and "name: [joint_1, joint_2]" in out.stdout and out.stdout.count("---") == 1
        assert "position: [0.4" in out.stdout
        out = tool("param", "get", "max_joint_2_angle", *where)
        assert out.stdout.strip() == "0.3"
        out = tool("param", "set", "max_velocity", "7", *where)
        assert out.returncode == 2 and "max_velocity must be finite and in [0.01, 1] rad/s, got 7.0" in out.stderr
        out = tool("list", "--connect", ep)
        assert "bench/arm: simple_arm, joints joint_1, joint_2; camera off; realtime" in out.stdout
        assert "bench/arm/joint_states" in out.stdout and "sensor_msgs/msg/JointState" in out.stdout
        out = tool("cancel", *where)
        assert out.returncode == 0 and "canceling 0 goal(s)" in out.stdout
        mover = subprocess.Popen([ARM_ASYNC, "call", "safe_move", "0", "0", "--speed", "0.1", "--no-progress", *where],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            time.sleep(2.0)
            out = tool("cancel", *where)
            assert "canceling 1 goal(s)" in out.stdout, (out.stdout, out.stderr)
            stdout, _ = mover.communicate(timeout=20)
        finally:
            mover.kill()
            mover.wait()
        assert mover.returncode == 1 and "status: CANCELED" in stdout


def test_echo_without_a_server_says_so_on_one_line() -> None:
    out = tool("echo", "joint_states", "--connect", endpoint())
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "cannot reach" in out.stderr and "is `arm-async serve` running there?" in out.stderr


WITHOUT_ZENOH = "import sys; sys.modules['zenoh'] = None; from arm_async.cli import main; sys.exit(main({argv!r}))"


def test_without_eclipse_zenoh_the_demo_runs_and_remote_commands_name_the_extra() -> None:
    for argv in (["echo", "joint_states"], ["serve", "--no-camera"], ["call", "safe_move", "1", "1"]):
        out = subprocess.run([sys.executable, "-c", WITHOUT_ZENOH.format(argv=argv)], capture_output=True, text=True,
                             timeout=60, check=False)
        assert out.returncode == 2, out.stderr
        assert "needs eclipse-zenoh: pip install 'arm_async[remote]'" in out.stderr and "Traceback" not in out.stderr
    out = subprocess.run([sys.executable, "-c", WITHOUT_ZENOH.format(argv=["move", "0.2", "0.1"])],
                         capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 0 and "status: SUCCEEDED" in out.stdout, out.stderr
    probe = ("import sys; sys.modules['zenoh'] = None; import arm_async; arm_async.ConnectionLost; arm_async.serve; "
             "from arm_async.cli import _parser; _parser(); print(sorted(m for m in ('zenoh', 'mujoco') "
             "if sys.modules.get(m)))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60, check=False)
    assert out.stdout.strip() == "[]", out.stderr  # neither is imported by the CLI's parser or the public names


def test_serve_records_and_shows_what_remote_clients_do(tmp_path) -> None:
    """``serve --record`` (and ``--foxglove``) wire the viz extra to a served arm: a goal a remote
    client sends is in the recording, with the joints it moved."""
    import signal

    from arm_async.viz.plot import read_recording

    ep, mcap = endpoint(), tmp_path / "served.mcap"
    with child("-m", "arm_async.cli", "serve", "--no-camera", "--listen", ep, "--record", str(mcap),
               "--foxglove", "--foxglove-port", "0") as server:
        lines = [server.stdout.readline() for _ in range(3)]
        assert any(line.startswith("serving simple_arm") for line in lines), lines
        assert any("live view: ws://127.0.0.1:" in line for line in lines), lines
        out = tool("call", "safe_move", "0.6", "0.3", "--connect", ep, "--no-progress")
        assert out.returncode == 0 and "status: SUCCEEDED" in out.stdout, out.stderr
        server.send_signal(signal.SIGINT)
        server.wait(timeout=30)
    data = read_recording(mcap)
    assert [g.status for g in data.goals] == ["SUCCEEDED"]
    assert tuple(data.position[-1]) == pytest.approx((0.6, 0.3), abs=0.01)
