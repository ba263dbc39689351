"""Figure 1: the overhead of arm_async against a bare synchronous loop, same workload, camera off and on."""

from __future__ import annotations

import statistics
import time
from typing import Any

import anyio
import numpy as np
import ruckig

from .._mujoco import mujoco
from ..arm import open_arm
from ..camera import CameraConfig, Renderer
from ..params import Params
from ..scene import load_scene
from .workload import UR5E_WORKLOAD, WORKLOAD, drain_frames, ur5e_scene

__all__ = ("bare_loop", "ours", "overhead")


def bare_loop(
    targets: list[tuple[float, ...]], camera: CameraConfig | None, scene_name: str = "simple_arm"
) -> tuple[float, float]:
    """The same workload without arm_async: ruckig update + servo setpoints + mj_step (+ render,
    serially), no event loop. The setpoints are written as arm_async writes them for this scene
    (velocity servos, or the feed-forward through the setpoint). Returns (sim s, wall s)."""
    from ..params import specs_for

    scene = load_scene(scene_name)
    m, d = scene.model, mujoco.MjData(scene.model)
    if scene.home_key >= 0:
        mujoco.mj_resetDataKeyframe(m, d, scene.home_key)
    mujoco.mj_forward(m, d)
    n = scene.dofs
    limits = Params(None, specs_for(scene)).snapshot().limits
    otg = ruckig.Ruckig(n, scene.timestep)
    inp, out = ruckig.InputParameter(n), ruckig.OutputParameter(n)
    inp.current_position = list(scene.home())
    inp.max_velocity = list(limits.max_velocity)
    inp.max_acceleration = list(limits.max_acceleration)
    inp.max_jerk = list(limits.max_jerk)
    renderer = Renderer(scene.model, camera, scene.name) if camera else None
    pos, vel, block = scene.position_actuators, scene.velocity_actuators, scene.servo_block
    dof, damping, kp, bias, gravcomp = scene.dof, scene.kv / scene.kp, scene.kp, d.qfrc_bias, d.qfrc_gravcomp
    ctrl, step, update, finished = d.ctrl, mujoco.mj_step, otg.update, ruckig.Result.Finished
    ticks, frame_k, frame_tick = 0, 0, 0
    try:
        start = time.perf_counter()
        for target in targets:
            inp.target_position = list(target)
            while True:
                result = update(inp, out)
                if block is not None:
                    ctrl[block] = out.new_position + out.new_velocity
                elif vel is not None:
                    ctrl[pos] = out.new_position
                    ctrl[vel] = out.new_velocity
                else:
                    ctrl[pos] = (np.asarray(out.new_position) + np.asarray(out.new_velocity) * damping
                                 + (bias[dof] - gravcomp[dof]) / kp)
                step(m, d)
                ticks += 1
                if renderer is not None and ticks >= frame_tick:
                    renderer.render(d)
                    frame_k += 1
                    frame_tick = round(frame_k / (camera.rate * scene.timestep))  # type: ignore[union-attr]
                out.pass_to_input(inp)
                if result == finished:
                    break
        wall = time.perf_counter() - start
    finally:
        if renderer is not None:
            renderer.close()
    return ticks * scene.timestep, wall


async def ours(
    targets: list[tuple[float, ...]], camera: CameraConfig | None, scene_name: str = "simple_arm"
) -> tuple[float, float]:
    """The workload through arm_async: safe_move goals, fast mode (+ a frame subscriber). Like
    the bare loop's renderer, the render worker is up before the clock starts (its first frame is
    in). Returns (sim s, wall s) of the workload."""
    async with open_arm(scene_name, camera=camera or False) as arm:
        async with anyio.create_task_group() as tg:
            if camera is not None:
                async with arm.frames() as first:
                    await first.receive()
                tg.start_soon(drain_frames, arm)
            sim0, start = arm.time, time.perf_counter()
            for target in targets:
                await arm.safe_move(*target)
            wall = time.perf_counter() - start
            tg.cancel_scope.cancel()
        return arm.time - sim0, wall


def overhead(reps: int, rounds: int, camera: bool = True) -> dict[str, Any]:
    targets = WORKLOAD * rounds
    out: dict[str, Any] = {"how": (
        f"fast-mode real-time factor (sim s / wall s) of {len(targets)} safe_move goals through arm_async, "
        "against a bare synchronous loop (ruckig update + ctrl + mj_step, same scene and limits, no event "
        f"loop); {reps} alternating repetitions ({2 * reps - 1} with the camera off), medians; camera on = "
        "640x480 RGB at 30 Hz on both sides")}
    sides: list[tuple[str, CameraConfig | None, str, list[tuple[float, ...]]]] = [
        ("camera_off", None, "simple_arm", targets)]
    if camera:  # a quick run renders two goals' worth (rendering is the slow part of the bench)
        sides.append(("camera_on", CameraConfig(), "simple_arm", targets if rounds > 1 else targets[:2]))
    ur5e = ur5e_scene()
    if ur5e is not None:
        sides.append(("ur5e_camera_off", None, ur5e, UR5E_WORKLOAD * rounds))
        out["how"] += "; ur5e = the same on Menagerie's UR5e (6 joints, 2 ms step) against a bare loop on that model"
    for label, cam, scene, work in sides:
        bare_loop(work[:1], cam, scene)  # warm-up, untimed: first-call costs on both sides
        anyio.run(ours, work[:1], cam, scene)
        bare, asynced = [], []
        # A camera-off repetition lasts a fraction of a second of wall time, so this shared
        # machine's bursts of noise move its median: it gets twice the repetitions.
        for _ in range(reps if cam is not None else 2 * reps - 1):
            sim, wall = bare_loop(work, cam, scene)
            bare.append(sim / wall)
            sim, wall = anyio.run(ours, work, cam, scene)
            asynced.append(sim / wall)
        b, a = statistics.median(bare), statistics.median(asynced)
        out[label] = {"bare_rtf": b, "arm_async_rtf": a, "ratio": a / b}
    return out
