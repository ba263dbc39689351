"""Joint order when a model declares its actuators in another order than its joints.

``tests/scenes/shuffled_actuators.xml``: joints (qpos) yaw, pitch, extend; servos extend, yaw, pitch.
The documented rule: the arm's joints are its servos' joints in actuator order, and every tuple the
arm takes and gives is in that order. Each check reads MuJoCo's own data by joint name
(``mj_name2id``), independently of the arm's index bookkeeping.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import pytest

from arm_async import open_arm
from arm_async.testing import sim_arm

pytestmark = pytest.mark.anyio

SCENE = str(Path(__file__).parent / "scenes" / "shuffled_actuators.xml")
ORDER = ("extend", "yaw", "pitch")  # actuator order, not joint order
RANGE = {"extend": (-0.05, 0.15), "yaw": (-2.5, 2.5), "pitch": (-1.2, 0.9)}


def _by_name(model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, tuple[float, float, float]]:
    """(qpos, qvel, actuator force) of each joint, looked up by the joint's and its servo's names."""
    out = {}
    for name in ORDER:
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{name}_servo")
        out[name] = (
            float(data.qpos[model.jnt_qposadr[j]]),
            float(data.qvel[model.jnt_dofadr[j]]),
            float(data.actuator_force[a]),
        )
    return out


async def test_the_joints_are_in_actuator_order_with_their_own_ranges() -> None:
    async with open_arm(SCENE, camera=False) as arm:
        assert arm.joint_names == ORDER
        assert arm.joint_state.name == ORDER
        p = arm.params
        for i, name in enumerate(ORDER, start=1):
            assert (p[f"min_joint_{i}_angle"], p[f"max_joint_{i}_angle"]) == pytest.approx(RANGE[name])


async def test_a_move_puts_each_target_on_its_own_joint_and_the_state_reports_it_there() -> None:
    target = {"extend": 0.1, "yaw": 1.0, "pitch": -0.5}
    async with sim_arm(scene=SCENE) as arm:
        result = await arm.safe_move(*(target[n] for n in ORDER))
        assert result.succeeded
        await arm.sleep(0.2)
        measured = await arm.call_in_sim(_by_name)
        for name in ORDER:
            assert measured[name][0] == pytest.approx(target[name], abs=0.01), name
        state = arm.joint_state
        assert state.position == pytest.approx(tuple(measured[n][0] for n in ORDER), abs=0.005)
        assert result.position == pytest.approx(tuple(target[n] for n in ORDER), abs=0.01)


async def test_velocity_and_effort_are_reported_per_joint_in_actuator_order() -> None:
    async with sim_arm(scene=SCENE) as arm:
        arm.command(0.0, 0.0, 0.0)
        arm.command(0.0, 0.0, 0.5)  # only pitch moves
        seen = []
        for _ in range(10):
            await arm.sleep(0.04)
            state = arm.joint_state
            measured = await arm.call_in_sim(_by_name)
            seen.append((state, measured))
        moving = [(s, m) for s, m in seen if abs(m["pitch"][1]) > 0.05]
        assert moving, "pitch never moved"
        for state, measured in moving:
            # the state was published up to one joint-state period before the measurement
            assert abs(state.velocity[2]) > 0.0 and abs(state.velocity[0]) < 1e-3 and abs(state.velocity[1]) < 1e-3
            assert math.copysign(1.0, state.velocity[2]) == math.copysign(1.0, measured["pitch"][1])
        # effort: the servo holding pitch against gravity works hardest
        state, measured = seen[-1]
        assert abs(state.effort[2]) == max(abs(e) for e in state.effort)
        assert max(abs(m[2]) for m in measured.values()) == abs(measured["pitch"][2])


async def test_clamping_and_mappings_by_name_use_each_joints_own_range() -> None:
    async with sim_arm(scene=SCENE) as arm:
        # 0.5 is inside yaw's and pitch's ranges but past extend's (0.15 m): only extend is clamped
        result = await arm.safe_move(0.5, 0.5, 0.5)
        assert result.succeeded and result.target == (0.15, 0.5, 0.5)
        assert result.clamped == (True, False, False)
        result = await arm.safe_move({"pitch": -2.0, "yaw": 2.0})  # past pitch's lower bound; extend keeps its
        assert result.succeeded and result.target == (0.15, 2.0, -1.2)
        measured = await arm.call_in_sim(_by_name)
        assert measured["pitch"][0] == pytest.approx(-1.2, abs=0.01)
        assert measured["extend"][0] == pytest.approx(0.15, abs=0.01)
        assert measured["yaw"][0] == pytest.approx(2.0, abs=0.01)
