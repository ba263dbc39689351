"""The lesson's servo as Gazebo runs it (udacity/simple_arm): ``LessonJoint``, ros_control's
``soft_limited_effort`` and ``lesson_motion``, the lesson's safe_move simulated tick by tick.

Figure 6 (``lesson_vs_ours``) and ``arm-async plot --lesson`` draw on it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._mujoco import mujoco
from ..scene import load_scene

__all__ = ("LESSON_JOINT", "LessonJoint", "lesson_at_goal", "lesson_motion", "soft_limited_effort")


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

    def clamp(x: float, low: float, high: float) -> float:
        return min(max(x, low), high)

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
        effort = [soft_limited_effort(float(c), float(x), float(w), joint)
                  for c, x, w in zip(command, q, v, strict=True)]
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
