"""Mutants of any MuJoCo arm (issue 12): the hot loop's servo writes and feed-forward, the scene's
joints, servos and home keyframe, joint mappings and per-joint limits."""

from __future__ import annotations

from .mutant import Mutant

MUTANTS = [
    # -- any MuJoCo arm (issue 12) -----------------------------------------------------------------
    Mutant(
        "no-setpoint-feedforward",
        "an arm without velocity servos gets the bare position setpoint (no kv·v + bias feed-forward)",
        "arm_async/_core/servo.py",
        "                    setpoint[:] = p_row + (kv_row + bias - gravcomp) / kp",
        "                    setpoint[:] = p_row",
        ("tests/test_any_arm.py", "tests/test_any_arm_drive.py"),
    ),
    Mutant(
        "no-setpoint-feedforward-scattered",
        "an arm without velocity servos whose joints do not lie in one block of MjData gets the bare "
        "position setpoint",
        "arm_async/_core/servo.py",
        "                    ctrl[pos_act] = p_row + (kv_row + bias[dof] - gravcomp[dof]) / kp",
        "                    ctrl[pos_act] = p_row",
        ("tests/test_any_arm.py", "tests/test_any_arm_drive.py"),
    ),
    Mutant(
        "hot-loop-without-velocity-servos",
        "the hot loop writes the position servos but not the velocity servos (not in one block)",
        "arm_async/_core/servo.py",
        "                ctrl[vel_act] = v\n",
        "                pass\n",
        ("tests/test_any_arm.py", "tests/test_any_arm_drive.py"),
    ),
    Mutant(
        "servo-block-zero-velocity",
        "the one-write servo block (simple_arm) sets the velocity servos to zero",
        "arm_async/_core/servo.py",
        "                ctrl[block] = p + v\n",
        "                ctrl[block] = p + [0.0] * len(v)\n",
        ("tests/test_any_arm.py", "tests/test_any_arm_drive.py"),
    ),
    Mutant(
        "home-ignored",
        "the arm starts at zeros even when the scene has a home keyframe",
        "arm_async/scene.py",
        "        if self.home_key < 0:\n            return (0.0,) * self.dofs",
        "        if True:\n            return (0.0,) * self.dofs",
        ("tests/test_any_arm.py", "tests/test_any_arm_drive.py"),
    ),
    Mutant(
        "mapping-zeroes-the-rest",
        "a target by joint name sends the joints it does not name to 0",
        "arm_async/_intake.py",
        "        current = list(self._core.envelope.plan.target)",
        "        current = [0.0] * len(self.joint_names)",
        ("tests/test_any_arm.py", "tests/test_any_arm_drive.py"),
    ),
    Mutant(
        "per-joint-limit-first-only",
        "a per-joint limit list applies its first value to every joint",
        "arm_async/params.py",
        "    return value if isinstance(value, tuple) else (float(value),) * n",
        "    return (value[0],) * n if isinstance(value, tuple) else (float(value),) * n",
        ("tests/test_any_arm.py", "tests/test_any_arm_drive.py"),
    ),
    Mutant(
        "ball-joint-accepted",
        "a ball joint with a position servo is taken as an arm joint",
        "arm_async/scene.py",
        "        if jtype not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):",
        "        if False:",
        ("tests/test_any_arm.py", "tests/test_any_arm_drive.py"),
    ),
    Mutant(
        "velocity-servo-as-position",
        "a velocity servo counts as a position servo",
        "arm_async/scene.py",
        "    if bias[1] == 0 and bias[0] == 0 and math.isclose(bias[2], -kp, rel_tol=_REL):\n"
        "        return \"velocity\"",
        "    if bias[1] == 0 and bias[0] == 0 and math.isclose(bias[2], -kp, rel_tol=_REL):\n"
        "        return \"position\"",
        ("tests/test_any_arm.py", "tests/test_any_arm_drive.py"),
    ),
]
