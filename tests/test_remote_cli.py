"""The command-line tools of a served arm, end to end in real processes; and what happens without Zenoh."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from remote_helpers import child, endpoint, free_port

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
        assert "status: SUCCEEDED" in out.stdout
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
        assert ("needs eclipse-zenoh: pip install 'arm_async[remote]'" in out.stderr and "'.[remote]'" in out.stderr
                and "Traceback" not in out.stderr)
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


# -- the command line, consistent (issue 20) ------------------------------------------------------

def one_line(out: subprocess.CompletedProcess[str], code: int = 2) -> str:
    assert out.returncode == code, (out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    return lines[0]


def test_serve_takes_param_as_every_arm_command_does() -> None:
    ep = endpoint()
    with child("-m", "arm_async.cli", "serve", "--no-camera", "--fast", "--listen", ep, "--param",
               "max_joint_2_angle=0.3", "--param", "max_velocity=0.5,0.25") as server:
        line = server.stdout.readline()
        assert line.startswith("serving simple_arm (simple_arm: joint_1, joint_2; camera off; fast"), line
        out = tool("param", "get", "max_joint_2_angle", "--connect", ep)
        assert out.returncode == 0 and out.stdout.strip() == "0.3", out.stderr
        out = tool("param", "get", "max_velocity", "--connect", ep)
        assert out.returncode == 0 and out.stdout.strip() == "[0.5, 0.25]", out.stdout


def test_endpoint_and_zenoh_config_errors_say_what_is_wrong(tmp_path) -> None:
    line = one_line(tool("echo", "joint_states", "--connect", "127.0.0.1:7447"))
    assert "--connect 127.0.0.1:7447: an endpoint is PROTOCOL/ADDRESS" in line and "Json5Err" not in line
    line = one_line(tool("serve", "--no-camera", "--listen", "tpc/127.0.0.1:7447"))
    assert "--listen tpc/127.0.0.1:7447: unknown protocol 'tpc'" in line and "tcp" in line
    missing = tmp_path / "missing.json5"
    line = one_line(tool("list", "--zenoh-config", str(missing)))
    assert f"--zenoh-config {missing}: no such file" in line


def test_param_list_refuses_an_extra_argument() -> None:
    line = one_line(tool("param", "list", "extra", "--connect", endpoint()))
    assert "param list takes no argument, got 'extra'" in line


def test_list_finds_every_arm_through_a_router_and_prefix_filters() -> None:
    router_ep, direct = endpoint(), endpoint()
    with child("-m", "arm_async.cli", "router", "--listen", router_ep) as router:
        assert router.stdout.readline().startswith(f"Zenoh router listening on {router_ep}")
        with (
            child("-m", "arm_async.cli", "serve", "--no-camera", "--connect", router_ep, "--prefix", "lab/left") as a,
            child("-m", "arm_async.cli", "serve", "--no-camera", "--connect", router_ep, "--prefix", "lab/right") as b,
            child("-m", "arm_async.cli", "serve", "--no-camera", "--listen", direct, "--prefix", "bench") as c,
        ):
            for server in (a, b, c):
                assert server.stdout.readline().startswith("serving "), server.stderr.read()
            deadline = time.monotonic() + 20
            while True:  # the routes to the servers are up within a moment of their start
                out = tool("list", "--connect", router_ep, "--connect", direct)
                if out.stdout.count("joints joint_1, joint_2") == 3 or time.monotonic() > deadline:
                    break
                time.sleep(0.3)
            assert out.returncode == 0, out.stderr
            for prefix, where in (("lab/left", router_ep), ("lab/right", router_ep), ("bench", direct)):
                assert f"  {prefix} (at {where}): simple_arm, joints joint_1, joint_2" in out.stdout, out.stdout
            # camera off: no frames key is listed (nothing would ever be published on it)
            assert out.stdout.count("camera off") == 3 and "rgb_camera/image_raw" not in out.stdout, out.stdout
            dead = endpoint()  # nobody listens there: the others are listed all the same
            out = tool("list", "--connect", dead, "--connect", router_ep, "--prefix", "lab/left")
            assert out.returncode == 0 and f"cannot reach {dead}" in out.stderr and "  lab/left (at " in out.stdout
            out = tool("list", "--connect", router_ep, "--connect", direct, "--prefix", "lab")
            shown = [line.split()[0] for line in out.stdout.splitlines() if line.startswith("  ") and
                     not line.startswith("    ")]
            assert shown == ["lab/left", "lab/right"], out.stdout
            out = tool("call", "safe_move", "0.3", "0.2", "--connect", router_ep, "--prefix", "lab/right")
            assert out.returncode == 0 and "status: SUCCEEDED" in out.stdout, out.stderr


def test_router_listening_beyond_this_machine_warns() -> None:
    with child("-m", "arm_async.cli", "router", "--listen", f"tcp/0.0.0.0:{free_port()}") as router:
        line = router.stderr.readline()
        assert "arm-async router: warning: listening on tcp/0.0.0.0:" in line and "--zenoh-config" in line


@pytest.fixture(scope="module")
def served_ep() -> Iterator[str]:
    """One served arm (realtime, no camera) for the tests below; its endpoint."""
    ep = endpoint()
    with child("-m", "arm_async.cli", "serve", "--no-camera", "--listen", ep) as server:
        assert server.stdout.readline().startswith("serving ")
        yield ep


@pytest.mark.parametrize("argv", [["echo", "joint_states"], ["list"], ["call", "safe_move", "0.4", "0.1"]])
def test_a_pipe_closed_early_ends_the_tool_quietly(served_ep, argv) -> None:
    proc = subprocess.Popen([ARM_ASYNC, *argv, "--connect", served_ep], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    first = proc.stdout.readline()  # `arm-async echo joint_states | head -1`
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=30) == 0 and first and err == "", err


def test_calls_progress_bar_is_off_when_stdout_is_not_a_terminal(served_ep) -> None:
    out = tool("call", "safe_move", "0.2", "0.2", "--connect", served_ep)  # stdout is a pipe
    assert out.returncode == 0 and "status: SUCCEEDED" in out.stdout
    assert "%" not in out.stdout and "\r" not in out.stdout and "[#" not in out.stdout, out.stdout


def test_ctrl_c_in_call_cancels_the_goal_and_says_so(served_ep) -> None:
    import signal

    call = subprocess.Popen([ARM_ASYNC, "call", "safe_move", "1.5", "1.5", "--speed", "0.1", "--connect", served_ep],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(3.0)  # mid-goal (about 30 s at this speed)
    call.send_signal(signal.SIGINT)
    stdout, stderr = call.communicate(timeout=30)
    assert call.returncode == 130, (stdout, stderr)
    assert "status: CANCELED" in stdout and "Traceback" not in stderr
    line = stderr.strip().splitlines()[-1]
    assert line.startswith("arm-async call: SIGINT: goal ") and "canceled; the arm braked to a stop at" in line
    assert "closed" not in line
    position = [float(v) for v in stdout.split("position: [")[1].split("]")[0].split(",")]
    assert all(0.01 < q < 1.4 for q in position), position  # stopped on the way, well short of 1.5
    reported = [float(x.split("=")[1]) for x in line.split("stop at ")[1].split(", ")]
    assert reported == pytest.approx(position, abs=1e-4)


def test_ctrl_c_in_echo_says_interrupted_and_nothing_about_an_arm(served_ep) -> None:
    import signal

    echo = subprocess.Popen([ARM_ASYNC, "echo", "joint_states", "--connect", served_ep], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert echo.stdout is not None and echo.stdout.readline().startswith("stamp: ")
    echo.send_signal(signal.SIGINT)
    _, stderr = echo.communicate(timeout=30)
    assert echo.returncode == 130 and stderr.strip().splitlines()[-1] == "arm-async echo: interrupted", stderr
