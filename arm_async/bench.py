"""``arm-async bench``: what the async design costs and gains, measured side by side in one run.

Run ``arm-async bench`` (or ``python -m arm_async.bench``); ``--quick`` for a smoke run, ``--json FILE``
to keep the figures. Speed figures are medians over alternating repetitions of both sides, so
machine noise hits both alike; the ratio is what to read.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import random
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import anyio
import numpy as np
import ruckig

from ._bench_args import DESCRIPTION, add_arguments
from ._mujoco import mujoco
from .arm import Arm, open_arm
from .camera import CameraConfig, Renderer
from .goals import GoalStatus
from .nodes import look_away
from .params import Params
from .scene import load_scene
from .testing import SafetyMonitor

__all__ = ("FIGURES", "main", "run", "run_cli")

#: Keys of the JSON report, one per figure.
FIGURES = (
    "overhead", "realtime", "time_optimality", "cancel_latency", "per_goal", "lesson_vs_ours", "render",
    "planning", "viz",
)

WORKLOAD = [(1.57, 1.57), (0.2, 0.4), (3.0, 1.0), (0.5, 2.5), (2.0, 0.1), (0.0, 0.0)]


def machine() -> str:
    """CPU model and core count of this machine."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}, MuJoCo {mujoco.__version__}"


def rss_bytes() -> int:
    """Current resident set size of this process [bytes]."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


# -- 1. overhead -------------------------------------------------------------------------------

def bare_loop(targets: list[tuple[float, float]], camera: CameraConfig | None) -> tuple[float, float]:
    """The same workload without arm_async: ruckig update + ctrl + mj_step (+ render), no event
    loop. Returns (sim seconds, wall seconds)."""
    scene = load_scene()
    m, d = scene.model, mujoco.MjData(scene.model)
    mujoco.mj_forward(m, d)
    limits = Params().snapshot().limits
    otg = ruckig.Ruckig(2, scene.timestep)
    inp, out = ruckig.InputParameter(2), ruckig.OutputParameter(2)
    inp.current_position = [0.0, 0.0]
    inp.max_velocity = list(limits.max_velocity)
    inp.max_acceleration = list(limits.max_acceleration)
    inp.max_jerk = list(limits.max_jerk)
    renderer = Renderer(scene, camera) if camera else None
    pos, vel = scene.position_actuators, scene.velocity_actuators
    ctrl, step, update, finished = d.ctrl, mujoco.mj_step, otg.update, ruckig.Result.Finished
    ticks, frame_k, frame_tick = 0, 0, 0
    try:
        start = time.perf_counter()
        for target in targets:
            inp.target_position = list(target)
            while True:
                result = update(inp, out)
                ctrl[pos] = out.new_position
                ctrl[vel] = out.new_velocity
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


async def drain_frames(arm: Arm) -> None:
    """Read and discard every camera frame, so the arm renders at the camera rate."""
    async with arm.frames() as frames:
        async for _ in frames:
            pass


async def ours(targets: list[tuple[float, float]], camera: CameraConfig | None) -> tuple[float, float]:
    """The workload through arm_async: safe_move goals, fast mode (+ a frame subscriber)."""
    async with open_arm(camera=camera or False) as arm:
        async with anyio.create_task_group() as tg:
            if camera is not None:
                tg.start_soon(drain_frames, arm)
            start = time.perf_counter()
            for target in targets:
                await arm.safe_move(*target)
            wall = time.perf_counter() - start
            tg.cancel_scope.cancel()
        return arm.time, wall


def overhead(reps: int, rounds: int, camera: bool = True) -> dict[str, Any]:
    targets = WORKLOAD * rounds
    out: dict[str, Any] = {"how": (
        f"fast-mode real-time factor (sim s / wall s) of {len(targets)} safe_move goals through arm_async, "
        "against a bare synchronous loop (ruckig update + ctrl + mj_step, same scene and limits, no event "
        f"loop); {reps} alternating repetitions, medians; camera on = 640x480 RGB at 30 Hz on both sides")}
    sides = [("camera_off", None)] + ([("camera_on", CameraConfig())] if camera else [])
    for label, cam in sides:
        bare_loop(WORKLOAD[:1], cam)  # warm-up, untimed: first-call costs on both sides
        anyio.run(ours, WORKLOAD[:1], cam)
        bare, asynced = [], []
        for _ in range(reps):
            sim, wall = bare_loop(targets, cam)
            bare.append(sim / wall)
            sim, wall = anyio.run(ours, targets, cam)
            asynced.append(sim / wall)
        b, a = statistics.median(bare), statistics.median(asynced)
        out[label] = {"bare_rtf": b, "arm_async_rtf": a, "ratio": a / b}
    return out


# -- 2. realtime pacing ------------------------------------------------------------------------

async def _timer_baseline(seconds: float, period: float) -> dict[str, float]:
    """Lateness of a bare event-loop sleep loop at the same cadence: what this machine allows."""
    late = []
    start = anyio.current_time()
    for k in range(1, int(seconds / period) + 1):
        deadline = start + k * period
        wait = deadline - anyio.current_time()
        if wait > 0:
            await anyio.sleep(wait)
        late.append(max(anyio.current_time() - deadline, 0.0))
    arr = np.array(late)
    return {"p50_ms": float(np.percentile(arr, 50) * 1e3), "p99_ms": float(np.percentile(arr, 99) * 1e3),
            "max_ms": float(arr.max() * 1e3)}


async def _paced(seconds: float, camera: bool) -> tuple[float, Any]:
    """Run realtime for ``seconds`` of sim time (look_away on with the camera); (RTF, statistics)."""
    params = {"max_joint_1_angle": 1.57, "max_joint_2_angle": 1.57}
    async with open_arm(realtime=True, camera=camera, params=params) as arm:
        async with anyio.create_task_group() as tg:
            if camera:
                tg.start_soon(look_away, arm)
            start = time.perf_counter()
            await arm.sleep(seconds)
            wall = time.perf_counter() - start
            tg.cancel_scope.cancel()
        return seconds / wall, arm.statistics()


async def _realtime(seconds: float, camera: bool) -> dict[str, Any]:
    rtf, s = await _paced(seconds, camera)
    side = seconds / 2
    _, off = await _paced(side, False)
    baseline = await _timer_baseline(side, 0.005)
    ms = lambda st: {"p50_ms": st.lateness_p50 * 1e3, "p99_ms": st.lateness_p99 * 1e3,
                     "max_ms": st.lateness_max * 1e3}
    return {
        "how": f"realtime mode for {seconds:g} s of sim time, camera "
               f"{'on (640x480, 30 Hz) with look_away' if camera else 'off'}; lateness = how late each batch's "
               "first control tick starts behind the wall clock; right after it, for comparison, "
               f"{side:g} s with the camera off and {side:g} s of a bare event-loop sleep loop at the same 5 ms "
               "cadence (what this machine's scheduler allows any program)",
        "rtf": rtf, "lateness_p50_ms": s.lateness_p50 * 1e3, "lateness_p99_ms": s.lateness_p99 * 1e3,
        "lateness_max_ms": s.lateness_max * 1e3, "resyncs": s.resyncs, "frames_rendered": s.frames_rendered,
        "camera_off_lateness": ms(off), "bare_timer_lateness": baseline,
    }


# -- 3. time-optimality --------------------------------------------------------------------------

async def _optimality(n: int, seed: int) -> dict[str, Any]:
    rng = random.Random(seed)
    ratios = []
    async with open_arm(camera=False) as arm:
        monitor = SafetyMonitor.attach(arm, record=False)
        for _ in range(n):
            target = (rng.uniform(0.0, 3.0), rng.uniform(0.0, 3.0))
            result = await arm.safe_move(*target)
            if result.planned_duration > 0.05:
                ratios.append(result.time_elapsed / result.planned_duration)
    return {
        "how": f"{n} random safe_move goals in [0, 3] rad (seed {seed}); time_elapsed / planned optimal "
               "duration, and the largest |measured - commanded| over every tick (SafetyMonitor)",
        "ratio_median": statistics.median(ratios), "ratio_max": max(ratios),
        "max_tracking_error_rad": monitor.max_tracking_error,
    }


# -- 4. cancel latency ---------------------------------------------------------------------------

async def _cancel(n: int) -> dict[str, Any]:
    from .events import Cause

    latencies, brake_ratios, stop_times = [], [], []
    async with open_arm(camera=False) as arm:
        monitor = SafetyMonitor.attach(arm)  # records every tick's reference and every plan
        for i in range(n):
            target = (3.0, 3.0) if i % 2 == 0 else (0.0, 0.0)
            handle = await arm.start_move(*target)
            await arm.sleep(1.2)  # at full speed (1 rad/s) by now
            monitor.plans.clear()
            monitor.commanded.clear()
            tick = round(arm.time / arm.dt)
            handle.cancel()
            canceled_time = arm.time
            result = await handle.wait()
            assert result.status is GoalStatus.CANCELED
            brake = next(e for e in monitor.plans if e.cause is Cause.BRAKE)
            latencies.append(brake.tick + 1 - tick)  # its first setpoint is the next tick's
            ref = np.array(monitor.commanded)
            speed = np.abs(ref[:, 3:5]).max(axis=1)  # commanded |velocity| per tick
            v = float(speed[0])
            stopped = float(ref[np.flatnonzero(speed <= 1e-9)[0], 0]) - canceled_time
            lim = arm.params
            optimum = v / lim["max_acceleration"] + lim["max_acceleration"] / lim["max_jerk"]
            brake_ratios.append(stopped / optimum)
            stop_times.append(arm.time - canceled_time)
    return {
        "how": f"{n} goals canceled at full speed: control ticks from cancel() to the first braking setpoint, "
               "and the time the commanded velocity takes to reach 0 against the optimum v/a + a/j "
               "(both from the safety monitor's record of every tick)",
        "ticks_to_brake_max": max(latencies), "ticks_to_brake_median": statistics.median(latencies),
        "brake_over_optimum_max": max(brake_ratios), "canceled_after_s_median": statistics.median(stop_times),
    }


# -- 5. per-goal cost --------------------------------------------------------------------------

async def _per_goal(short: int, soak: int) -> dict[str, Any]:
    async with open_arm(camera=False) as arm:
        for i in range(200):  # warm-up: caches, allocator
            await arm.safe_move(0.1 + 0.001 * (i % 2), 0.1)
        start = time.perf_counter()
        sim0 = arm.time
        for i in range(short):
            await arm.safe_move(0.1 + 0.001 * (i % 2), 0.1)
        wall = time.perf_counter() - start
        sim = arm.time - sim0
        before = rss_bytes()
        for i in range(soak):
            await arm.safe_move(0.1 + 0.001 * (i % 2), 0.1)
        growth = rss_bytes() - before
    return {
        "how": f"{short} short goals (0.001 rad) after 200 warm-up goals: wall µs per goal, including the "
               f"{sim / short * 1e3:.0f} ms of sim each needs; then RSS growth over {soak} more goals",
        "wall_us_per_goal": wall / short * 1e6, "sim_ms_per_goal": sim / short * 1e3,
        "rss_growth_mb": growth / 2**20, "goals_soaked": soak,
    }


# -- 6. the lesson's way vs ours -------------------------------------------------------------

@dataclass(frozen=True)
class LessonJoint:
    """One joint of the lesson's arm as Gazebo drives it (udacity/simple_arm).

    config/controllers.yaml: effort_controllers/JointPositionController, ``pid: {p: 100.0, i: 0.01,
    d: 10.0}`` (no ``i_clamp``, so control_toolbox clamps the integral term to [0, 0]: no integral
    action). The URDF: ``<limit effort="30" velocity="1.0"/>`` and ``<safety_controller
    k_velocity="10" k_position="15" soft_lower_limit="-2.0" soft_upper_limit="0.5"/>`` on both
    continuous joints, which gazebo_ros_control enforces through an EffortJointSoftLimitsHandle.
    """

    p: float = 100.0
    d: float = 10.0
    max_effort: float = 30.0  # [N·m]
    max_velocity: float = 1.0  # [rad/s]
    k_velocity: float = 10.0  # [N·m / (rad/s)]
    k_position: float = 15.0  # [1/s]; unused: a continuous joint has no position limits
    soft_limits: tuple[float, float] | None = None  # [rad]; None: a continuous joint


LESSON_JOINT = LessonJoint()


def soft_limited_effort(command: float, position: float, velocity: float, joint: LessonJoint) -> float:
    """joint_limits_interface::EffortJointSoftLimitsHandle::enforceLimits (ros_control).

    The velocity bounds are the velocity limit, pulled towards the soft position limits by
    ``k_position`` when the joint has position limits (a continuous joint has none: the URDF's soft
    limits are then unused); the effort bounds follow from the velocity bounds with
    ``k_velocity``, within the effort limit; the command is clamped into them [N·m].
    """
    clamp = lambda x, low, high: min(max(x, low), high)
    v_max, e_max = joint.max_velocity, joint.max_effort
    if joint.soft_limits is not None:
        low, high = joint.soft_limits
        min_vel = clamp(-joint.k_position * (position - low), -v_max, v_max)
        max_vel = clamp(-joint.k_position * (position - high), -v_max, v_max)
    else:
        min_vel, max_vel = -v_max, v_max
    min_eff = clamp(-joint.k_velocity * (velocity - min_vel), -e_max, e_max)
    max_eff = clamp(-joint.k_velocity * (velocity - max_vel), -e_max, e_max)
    return clamp(command, min_eff, max_eff)


def _lesson_model() -> tuple[Any, Any]:
    """The scene with the lesson's actuation: none of ours (no servo, no gravity compensation, no
    joint damping or armature: the URDF has no <dynamics>); efforts come through qfrc_applied."""
    scene = load_scene()
    m = scene.model
    m.actuator_gainprm[:] = 0.0
    m.actuator_biasprm[:] = 0.0
    m.body_gravcomp[:] = 0.0  # the lesson's controller has no gravity compensation
    m.dof_damping[:] = 0.0
    m.dof_armature[:] = 0.0
    return scene, m


def lesson_motion(target: tuple[float, float], horizon: float, joint: LessonJoint = LESSON_JOINT,
                  ) -> tuple[float, np.ndarray, np.ndarray]:
    """The lesson's safe_move in Gazebo, tick by tick: (dt [s], positions (n+1, 2) [rad], efforts (n, 2) [N·m]).

    arm_mover publishes the target once (a step). Each 1 ms tick, as gazebo_ros_control does:
    read the joint states, run each JointPositionController (error = shortest angular distance,
    error_dot = difference of errors over the period, effort = p * error + d * error_dot), clamp
    the effort in the soft-limits handle, apply it, step the physics (gravity 9.8, no compensation).
    """
    scene, m = _lesson_model()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    dt = float(m.opt.timestep)
    qi, vi = scene.qpos, scene.dof
    goal = np.asarray(target, dtype=float)
    last_error = np.zeros(2)  # the controllers start at the current position: error 0
    qs, efforts = [d.qpos[qi].copy()], []
    for _ in range(round(horizon / dt)):
        q, v = d.qpos[qi].copy(), d.qvel[vi].copy()
        error = (goal - q + math.pi) % (2 * math.pi) - math.pi  # angles::shortest_angular_distance
        command = joint.p * error + joint.d * (error - last_error) / dt
        last_error = error
        effort = [soft_limited_effort(float(c), float(x), float(w), joint) for c, x, w in zip(command, q, v)]
        d.qfrc_applied[vi] = effort
        mujoco.mj_step(m, d)
        qs.append(d.qpos[qi].copy())
        efforts.append(effort)
    return dt, np.array(qs), np.array(efforts)


def lesson_at_goal(qs: np.ndarray, dt: float, target: tuple[float, float], rate: float = 50.0) -> float | None:
    """The lesson's time_elapsed: the stamp of the first joint state (joint_state_controller
    publishes at 50 Hz) with both joints within 0.05 rad of the target (its at_goal) [s], or None."""
    every = round(1.0 / (rate * dt))
    for k in range(0, len(qs), every):
        if np.all(np.abs(qs[k] - np.asarray(target)) <= 0.05):
            return k * dt
    return None


def _motion_figures(qs: np.ndarray, dt: float, target: np.ndarray, reached: float | None,
                    efforts: np.ndarray) -> dict[str, Any]:
    """``qs``: measured positions from t = 0, one row per tick; ``efforts``: applied joint efforts."""
    vel = np.diff(qs, axis=0) / dt
    acc = np.diff(vel, axis=0) / dt
    jerk = np.diff(acc, axis=0) / dt
    travel = np.sign(target - qs[0])
    overshoot = float(np.max((qs - target) * travel, initial=0.0))
    return {
        "time_to_goal_s": reached, "at_goal_0_05_s": lesson_at_goal(qs, dt, tuple(target)),
        "peak_jerk_rad_s3": float(np.abs(jerk).max()),
        "overshoot_rad": max(overshoot, 0.0), "peak_velocity_rad_s": float(np.abs(vel).max()),
        "final_error_rad": float(np.abs(qs[-1] - target).max()), "peak_effort_nm": float(np.abs(efforts).max()),
    }


def _lesson_way(target: tuple[float, float], horizon: float) -> dict[str, Any]:
    dt, qs, efforts = lesson_motion(target, horizon)
    return _motion_figures(qs, dt, np.asarray(target), lesson_at_goal(qs, dt, target), efforts)


async def _our_way(target: tuple[float, float], horizon: float) -> dict[str, Any]:
    async with open_arm(camera=False) as arm:
        monitor = SafetyMonitor.attach(arm)  # records every tick's measured state
        result = await arm.safe_move(*target)
        await arm.wait_until(horizon)
    _, measured = monitor.arrays()
    n = len(arm.joint_names)
    start = np.array([[0.0] * n])  # the arm starts at rest at 0
    qs, efforts = np.vstack([start, measured[:, 1 : 1 + n]]), measured[:, 1 + 2 * n : 1 + 3 * n]
    return _motion_figures(qs, arm.dt, np.array(target), result.time_elapsed, efforts)


def lesson_vs_ours() -> dict[str, Any]:
    target, horizon = (1.57, 1.57), 6.0
    return {
        "how": "the same move (0,0) -> (1.57,1.57): the lesson's arm_mover as Gazebo runs it (one step setpoint "
               "to effort_controllers/JointPositionController p 100, d 10, no integral (i_clamp 0), no gravity "
               "compensation; the effort clamped each 1 ms tick by ros_control's EffortJointSoftLimitsHandle with "
               "the URDF's velocity 1 rad/s, effort 30 N·m, k_velocity 10; done at the first 50 Hz joint state "
               "within 0.05 rad) against a ruckig safe_move (done when within goal_tolerance and still); "
               f"measured joint motion over {horizon:g} s, jerk by finite differences of measured positions",
        "lesson": _lesson_way(target, horizon),
        "arm_async": anyio.run(_our_way, target, horizon),
    }


# -- 7. renderer cost ----------------------------------------------------------------------------

def render_cost(frames: int) -> dict[str, Any]:
    out: dict[str, Any] = {"how": f"median wall ms of update_scene + render + read-back over {frames} frames, "
                                  "at q = (1.57, 1.57) (the boards in view), shadows/reflections off, no MSAA"}
    for width, height in ((320, 240), (640, 480), (1280, 960)):
        scene = load_scene()
        d = mujoco.MjData(scene.model)
        d.qpos[scene.qpos] = (1.57, 1.57)
        mujoco.mj_forward(scene.model, d)
        renderer = Renderer(scene, CameraConfig(width=width, height=height))
        try:
            for _ in range(3):
                renderer.render(d)
            times = []
            for _ in range(frames):
                start = time.perf_counter()
                renderer.render(d)
                times.append(time.perf_counter() - start)
        finally:
            renderer.close()
        out[f"{width}x{height}_ms"] = statistics.median(times) * 1e3
    return out


# -- 8. planning cost (the trajectories package alone) ----------------------------------------

def planning_cost(n: int) -> dict[str, Any]:
    """Wall µs of the trajectories package's calls, from Python, 2 joints."""
    from trajectories import JointLimits, SafeZone, State, Stepper, plan_move

    limits = JointLimits.uniform(2, 1.0, 2.0, 10.0)
    zone = SafeZone((0.0, 0.0), (3.0, 3.0))

    def per_call(fn: Callable[[int], object], count: int, setup: Callable[[], object] = lambda: None) -> float:
        samples = []
        for _ in range(5):
            setup()
            start = time.perf_counter()
            for k in range(count):
                fn(k)
            samples.append((time.perf_counter() - start) / count * 1e6)
        return statistics.median(samples)

    fresh: list[Stepper] = []

    def long_move() -> None:  # a plan that lasts longer than n ticks, from rest
        fresh[:] = [Stepper(limits, 0.001, (0.0, 0.0))]
        fresh[0].move_to((n / 1000 + 2.0, 1.0))

    step_us = per_call(lambda k: fresh[0].step(), n, long_move)
    follower = Stepper(limits, 0.001, (0.0, 0.0))
    follow_us = per_call(lambda k: (follower.follow((1.0 + 1e-4 * k, 1.0), zone=zone), follower.step()), n // 10)
    passer = Stepper(limits, 0.001, (0.0, 0.0))
    pass_us = per_call(
        lambda k: (passer.follow((1e-3 * k, 1e-3 * k), (0.5, 0.5)), passer.step()), n // 10
    )
    moving = State((1.0, 0.5), (0.8, -0.3), (0.5, 0.2))
    plan_us = per_call(lambda k: plan_move(moving, (2.0 + 1e-4 * k, 0.1), limits, zone), n // 10)
    return {
        "how": f"trajectories from Python, 2 joints, medians of 5 runs: Stepper.step() along a plan ({n} ticks); "
               "a tick that retargets (follow to a new target + step), to rest with the safe-zone check "
               "and passing through at a velocity (the command stream); one plan_move from a moving state",
        "step_us": step_us, "retarget_tick_us": follow_us, "stream_tick_us": pass_us, "plan_us": plan_us,
    }


# -- running it --------------------------------------------------------------------------------

def run(quick: bool = False, camera: bool = True, progress: Callable[[str], None] = lambda s: None) -> dict[str, Any]:
    """Measure every figure; returns the report (as written by ``--json``)."""
    report: dict[str, Any] = {"machine": machine(), "quick": quick, "command": "arm-async bench" + (" --quick" if quick else "")}
    progress("1/9 overhead against the bare loop")
    report["overhead"] = overhead(reps=1 if quick else 5, rounds=1 if quick else 4, camera=camera)
    progress("2/9 realtime pacing")
    report["realtime"] = anyio.run(_realtime, 2.0 if quick else 20.0, camera)
    progress("3/9 time-optimality")
    report["time_optimality"] = anyio.run(_optimality, 5 if quick else 40, 7)
    progress("4/9 cancel latency")
    report["cancel_latency"] = anyio.run(_cancel, 2 if quick else 10)
    progress("5/9 per-goal cost and memory")
    report["per_goal"] = anyio.run(_per_goal, 100 if quick else 1000, 200 if quick else 10_000)
    progress("6/9 the lesson's way vs ours")
    report["lesson_vs_ours"] = lesson_vs_ours()
    progress("7/9 renderer cost")
    report["render"] = render_cost(5 if quick else 50) if camera else {"how": "skipped (--no-camera)"}
    progress("8/9 planning cost")
    report["planning"] = planning_cost(2000 if quick else 20_000)
    progress("9/9 live view and recording (the viz extra)")
    report["viz"] = viz_cost(quick, camera)
    return report


def viz_cost(quick: bool, camera: bool) -> dict[str, Any]:
    """Figure 9 (``arm_async.viz.bench``), or a note saying why it was skipped."""
    try:
        from .viz._deps import need

        for module in ("foxglove", "websockets", "PIL", "imageio_ffmpeg"):
            need(module, "figure 9 (the live view's cost)")
        from .viz.bench import live_view_cost
    except ImportError as exc:
        return {"how": f"skipped: {exc}", "skipped": True}
    return live_view_cost(quick, camera)


def table(report: dict[str, Any]) -> str:
    """The report as a plain-text table."""
    rows = [f"arm-async bench on {report['machine']}" + ("  (--quick: rough figures)" if report["quick"] else "")]

    def add(figure: str, name: str, value: Any, goal: str = "") -> None:
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        rows.append(f"  {figure:<16} {name:<34} {text:>12}  {goal}")

    o = report["overhead"]
    for label in ("camera_off", "camera_on"):
        if label in o:
            goal = "goal >= 0.6" if label == "camera_off" else "goal >= 0.8"
            add("1 overhead", f"{label}: bare loop RTF", o[label]["bare_rtf"])
            add("", f"{label}: arm_async RTF", o[label]["arm_async_rtf"])
            add("", f"{label}: ratio", o[label]["ratio"], goal)
    r = report["realtime"]
    add("2 realtime", "achieved real-time factor", r["rtf"], "goal 1.00 ± 0.01")
    add("", "tick lateness p50 [ms]", r["lateness_p50_ms"])
    add("", "tick lateness p99 [ms]", r["lateness_p99_ms"], "goal <= 2 ms")
    add("", "tick lateness max [ms]", r["lateness_max_ms"])
    off = r["camera_off_lateness"]
    add("", "camera off: lateness p50 [ms]", off["p50_ms"])
    add("", "camera off: lateness p99 [ms]", off["p99_ms"])
    add("", "camera off: lateness max [ms]", off["max_ms"])
    base = r["bare_timer_lateness"]
    add("", "bare sleep loop lateness p50 [ms]", base["p50_ms"])
    add("", "bare sleep loop lateness p99 [ms]", base["p99_ms"])
    add("", "bare sleep loop lateness max [ms]", base["max_ms"])
    t = report["time_optimality"]
    add("3 optimality", "time_elapsed / optimal (median)", t["ratio_median"])
    add("", "time_elapsed / optimal (max)", t["ratio_max"], "goal <= 1.05")
    add("", "max tracking error [rad]", t["max_tracking_error_rad"], "goal <= 0.01")
    c = report["cancel_latency"]
    add("4 cancel", "ticks cancel() -> brake (max)", c["ticks_to_brake_max"], "goal <= 1")
    add("", "brake duration / optimum (max)", c["brake_over_optimum_max"])
    add("", "cancel() -> CANCELED [s]", c["canceled_after_s_median"])
    g = report["per_goal"]
    add("5 per goal", "wall µs per short goal", g["wall_us_per_goal"])
    add("", f"RSS growth over {g['goals_soaked']} goals [MB]", g["rss_growth_mb"], "goal < 5 MB")
    lv = report["lesson_vs_ours"]
    for key in ("time_to_goal_s", "at_goal_0_05_s", "peak_velocity_rad_s", "peak_jerk_rad_s3", "overshoot_rad", "final_error_rad",
                "peak_effort_nm"):
        add("6 lesson vs us" if key == "time_to_goal_s" else "", f"{key}: lesson", lv["lesson"][key])
        add("", f"{key}: arm_async", lv["arm_async"][key])
    rc = report["render"]
    for key, value in rc.items():
        if key.endswith("_ms"):
            add("7 render" if key.startswith("320") else "", f"{key[:-3]} per frame [ms]", value)
    p = report["planning"]
    add("8 planning", "µs per tick, following a plan", p["step_us"])
    add("", "µs per tick, retargeting every tick", p["retarget_tick_us"])
    add("", "µs per tick, streaming (pass-through)", p["stream_tick_us"])
    add("", "µs per full plan (from a moving state)", p["plan_us"])
    v = report["viz"]
    if v.get("skipped"):
        add("9 live view", "skipped (the viz extra is missing)", "")
    else:
        first = True
        for case, f in v["realtime"].items():
            add("9 live view" if first else "", case, f"{f['lateness_p50_ms']:.3g} / {f['lateness_p99_ms']:.3g}",
                "lateness p50 / p99 [ms]")
            first = False
        for case, rtf in v["fast_rtf"].items():
            add("", f"fast {case}", rtf, "real-time factor")
    rows.append("How each figure was measured:")
    for key in FIGURES:
        rows.append(f"  {key}: {report[key]['how']}")
    return "\n".join(rows)


def _clean(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    return obj


def run_cli(args: argparse.Namespace) -> int:
    """``arm-async bench`` after argument parsing."""
    report = run(quick=args.quick, camera=not args.no_camera, progress=lambda s: print(s, file=sys.stderr, flush=True))
    print(table(report))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(_clean(report), f, indent=2)
        print(f"figures written to {args.json}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m arm_async.bench [--quick] [--json FILE] [--no-camera]``."""
    parser = argparse.ArgumentParser(prog="python -m arm_async.bench", description=DESCRIPTION)
    add_arguments(parser)
    return run_cli(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
