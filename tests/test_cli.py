"""The arm-async command line and the launch config: the lesson's commands (demo, move, mover, params),
bad arguments, logging, the config file and Ctrl-C. Its papercuts and its consistency across
commands: tests/test_cli_papercuts.py."""

from __future__ import annotations

import signal
import subprocess
import time

import pytest
from cli_helpers import ARM_ASYNC, run

from arm_async import CameraConfig, ConfigError, LaunchConfig
from arm_async.cli import main


def test_demo_looks_away_and_saves_before_and_after(tmp_path) -> None:
    out = run("demo", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "the camera sees a uniform image (the sky)" in out.stdout
    assert "safe_move SUCCEEDED: time_elapsed 2.2" in out.stdout
    assert "final pose: joint_1=1.57" in out.stdout and "joint_2=1.57" in out.stdout
    assert "the numbered boards, no longer the sky" in out.stdout
    assert "Camera detecting uniform image. Elapsed time to look at something nicer" in out.stderr
    assert "GoToPositionRequest Received - j1:1.57, j2:1.57" in out.stdout
    for name in ("before.png", "after.png"):
        data = (tmp_path / name).read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 1000
    assert "Traceback" not in out.stderr


def test_demo_without_camera_still_moves(tmp_path, capsys) -> None:
    assert main(["demo", "--no-camera", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "camera off" in text and "safe_move SUCCEEDED" in text
    assert not (tmp_path / "before.png").exists()


def test_move_prints_the_response_like_rosservice_call(capsys) -> None:
    assert main(["move", "1.57", "1.57", "--param", "max_joint_2_angle=1.0"]) == 0
    text = capsys.readouterr().out
    assert "time_elapsed: 2.27" in text
    assert "target: [1.57, 1]  # clamped: joint_2" in text
    assert "status: SUCCEEDED" in text


def test_move_from_another_start(capsys) -> None:
    assert main(["move", "0.5", "0.5", "--from", "1", "1"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("position:"))
    j1, j2 = (float(v) for v in line.split("[")[1].rstrip("]").split(","))
    assert j1 == pytest.approx(0.5, abs=0.002) and j2 == pytest.approx(0.5, abs=0.002)


def test_move_no_clamp_rejects_with_a_clear_error(capsys) -> None:
    code = main(["move", "7", "0", "--no-clamp"])
    err = capsys.readouterr().err
    assert code == 2 and "outside the safe zone [0, 1.57] rad (clamp=False)" in err


def test_mover_prints_joint_states(capsys) -> None:
    assert main(["mover", "--duration", "2", "--print-rate", "2"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 5 and lines[-1].startswith("t=   2.00 s  joint_1=")


def test_params_lists_names_defaults_and_units(capsys, tmp_path) -> None:
    assert main(["params"]) == 0
    text = capsys.readouterr().out
    assert "max_joint_2_angle" in text and "6.28319" in text and "rad/s" in text
    cfg = tmp_path / "c.toml"
    cfg.write_text("[arm_mover]\nmax_joint_2_angle = 1.0\n")
    assert main(["params", "--config", str(cfg)]) == 0
    text = capsys.readouterr().out
    assert "*max_joint_2_angle" in text and "set by the config file" in text


@pytest.mark.parametrize(
    "argv,message",
    [
        (["move", "x", "1"], "invalid float value: 'x'"),
        (["move", "1"], r"start_move takes 2 joint angles [rad] (joint_1, joint_2)"),
        (["move"], "the following arguments are required: Q"),
        (["move", "1", "1", "--scene", "tests/scenes/three_joint.xml"], "takes 3 joint angles"),
        (["move", "1", "1", "--scene", "no/such.xml"], "scene file 'no/such.xml' does not exist"),
        (["move", "1", "1", "--param", "foo=1"], "unknown parameter 'foo'"),
        (["move", "1", "1", "--param", "max_velocity"], "--param needs NAME=VALUE"),
        (["move", "nan", "1"], "joint_1 must be finite"),
        (["mover", "--duration", "-1"], "--duration must be a positive number"),
        (["demo", "--config", "/nonexistent.toml"], "no such file"),
        (["demo", "--log-level", "LOUD"], "unknown log level 'LOUD'"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
        ([], "the following arguments are required: COMMAND"),
    ],
)
def test_bad_arguments_give_one_line_and_exit_2(argv, message) -> None:
    out = run(*argv)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], out.stderr
    assert "Traceback" not in out.stderr


def test_help_on_every_command() -> None:
    for command in ("demo", "move", "mover", "params", "bench"):
        out = run(command, "--help")
        assert out.returncode == 0 and "usage: arm-async" in out.stdout


def test_log_file_gets_everything_and_console_is_filtered(tmp_path) -> None:
    log = tmp_path / "arm.log"
    out = run("move", "1", "1", "--log-level", "WARNING", "--log-file", str(log))
    assert out.returncode == 0
    assert "GoToPositionRequest" not in out.stdout  # info filtered on the console
    text = log.read_text()
    assert "[INFO] [0.000] arm_async.arm_mover: GoToPositionRequest Received - j1:1.0, j2:1.0" in text
    assert "[DEBUG]" in text and "SUCCEEDED" in text


def test_config_with_a_bad_value_names_the_key(tmp_path) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[arm_mover]\nmax_joint_2_angle = 'wide'\n")
    with pytest.raises(ConfigError, match=r"bad.toml: \[arm_mover\] max_joint_2_angle must be a number"):
        LaunchConfig.load(cfg)
    out = run("demo", "--config", str(cfg))
    assert out.returncode == 2 and "max_joint_2_angle" in out.stderr and "Traceback" not in out.stderr
    for text, message in [
        ("[arm]\nrealtime = 1\n", r"\[arm\] realtime must be true or false"),
        ("[arm]\nstart = [0]\n", r"\[arm\] start must have 2 angles, one per joint of 'simple_arm'"),
        ("[arm]\nstart = ['a']\n", r"\[arm\] start must be a list of finite joint angles"),
        ("[arm_mover]\nmax_joint_3_angle = 1.0\n", r"\[arm_mover\] unknown parameter 'max_joint_3_angle'"),
        ("[camera]\nwidth = 5\n", r"bad.toml: \[camera\] width must be an int in \[16, 4096\] px, got 5$"),
        ("[camera]\nshadows = 1\n", r"\[camera\] shadows must be true or false, got 1$"),
        ("[camera]\nfov = 4.0\n", r"\[camera\] fov must be a number in \(0, π\) rad, got 4.0$"),
        ("[nodes]\nlook_away = 'yes'\n", r"\[nodes\] look_away must be true or false"),
        ("[arm]\nspeed = 2\n", r"unknown key 'speed' in \[arm\]; valid keys: scene, joints, realtime, start"),
        ("[robot]\n", r"unknown table \[robot\]"),
        ("[arm\n", "not valid TOML"),
        ("[arm_mover]\nmin_joint_1_angle = 2.0\nmax_joint_1_angle = 1.0\n", "must be <= max_joint_1_angle"),
    ]:
        cfg.write_text(text)
        with pytest.raises(ConfigError, match=message):
            LaunchConfig.load(cfg)


def test_default_config_is_the_lessons_final_launch() -> None:
    cfg = LaunchConfig.default()
    assert cfg.params["max_joint_1_angle"] == 1.57 and cfg.params["max_joint_2_angle"] == 1.57
    assert cfg.look_away and not cfg.simple_mover and cfg.start == (0.0, 0.0)
    assert cfg.camera is not None and (cfg.camera.width, cfg.camera.height, cfg.camera.rate) == (640, 480, 30.0)


def test_camera_shadows_are_a_launch_option(tmp_path) -> None:
    assert LaunchConfig.default().camera == CameraConfig(shadows=False)  # off: fast on llvmpipe
    cfg = tmp_path / "shadows.toml"
    cfg.write_text("[camera]\nshadows = true\nwidth = 320\n")
    assert LaunchConfig.load(cfg).camera == CameraConfig(width=320, shadows=True)


def test_keyboard_interrupt_in_the_demo_brakes_and_exits_cleanly(tmp_path) -> None:
    log = tmp_path / "demo.log"
    proc = subprocess.Popen(
        [ARM_ASYNC, "demo", "--realtime", "--out", str(tmp_path), "--log-file", str(log)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    deadline = time.monotonic() + 60
    while not (tmp_path / "before.png").exists():  # the arm is up and about to move
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.05)
    time.sleep(0.8)  # mid-move, in realtime
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (out, err)
    assert "interrupted; the arm braked to a stop and closed" in err
    assert "Traceback" not in err
    # What happened, from the log rather than the message: look_away's goal was canceled and
    # the arm braked to a stop short of the target, mid-move.
    ended = [line for line in log.read_text().splitlines() if "goal #1 " in line and "braked to a stop" in line]
    assert len(ended) == 1 and "CANCELED" in ended[0], log.read_text()[-2000:]
    stopped = [float(x) for x in ended[0].split("stop at (")[1].rstrip(")").split(",")]
    assert 0.05 < stopped[0] < 1.5 and 0.05 < stopped[1] < 1.5
