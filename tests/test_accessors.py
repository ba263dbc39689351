"""Arm.model and Arm.active_goal: what a viewer beside the arm reads."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from arm_async import GoalStatus, open_arm


@pytest.mark.anyio
async def test_forward_kinematics_on_your_own_data_of_arm_model_matches_the_arm() -> None:
    async with open_arm(camera=False, params={"max_joint_1_angle": 1.57, "max_joint_2_angle": 1.57}) as arm:
        await arm.start_move(1.2, 0.7)
        await arm.wait_until(0.6)  # moving, at a joint-state tick
        state = arm.joint_state
        truth = await arm.call_in_sim(lambda m, d: (mujoco.mj_kinematics(m, d), d.xpos.copy())[1])
        mine = mujoco.MjData(arm.model)
        for name, q in zip(state.name, state.position, strict=True):
            mine.qpos[arm.model.jnt_qposadr[mujoco.mj_name2id(arm.model, mujoco.mjtObj.mjOBJ_JOINT, name)]] = q
        mujoco.mj_kinematics(arm.model, mine)
        assert state.stamp == pytest.approx(0.6) and np.allclose(mine.xpos, truth, atol=1e-12)
        assert arm.model.nbody == 7 and arm.model.opt.timestep == arm.dt  # world, 3 links, 3 numbered boxes


@pytest.mark.anyio
async def test_active_goal_is_the_goal_running_whoever_sent_it() -> None:
    async with open_arm(camera=False) as arm:
        assert arm.active_goal is None
        first = await arm.start_move(1.0, 1.0)
        assert arm.active_goal is first and first.status is GoalStatus.EXECUTING
        second = await arm.start_move(0.5, 0.5)  # preempts
        assert arm.active_goal is second and first.status is GoalStatus.PREEMPTED
        second.cancel()
        assert arm.active_goal is second  # CANCELING: still active until it has stopped
        await second.wait()
        assert arm.active_goal is None
