"""The servo setpoints: the reference written into ``ctrl`` each control tick, then ``mj_step``.

Each arm joint has a position servo (stiffness ``kp``, damping ``kv``). With a velocity servo as
well, the reference position ``p`` [rad] goes to the position servo and its velocity ``v`` [rad/s]
to the velocity servo. Without one (``Scene.feedforward``), the velocity feed-forward and the bias
go through the position setpoint: ``p + (kv·v + qfrc_bias − qfrc_gravcomp) / kp``, so the servo's
force is ``kp·(p − q) + kv·(v − q̇)`` plus the bias (gravity, Coriolis: what gravity compensation
does not already cover), a PD on the reference's position and velocity.

``Servos._write`` is the general, slow form (one tick, any scene); ``Servos.advance`` steps a
batch of ticks with as little Python per tick as there can be, and the same setpoints: one loop
per servo layout (a servo block written at once; position and velocity servos apart; the
feed-forward, on views of ``MjData`` when the joints lie in a block). One indexed write for the
first two layouts measured 2-3 % slower on the second, so they stay apart.
"""

from __future__ import annotations

import numpy as np

from trajectories import Stepper

from .._mujoco import mujoco
from ..events import Observer
from ..scene import Scene
from .clock import SimClock

__all__ = ("Servos",)


class Servos:
    """The servo setpoints of one arm's ``MjData``, from its reference.

    Args:
        scene: The arm's scene (its servos' indices and gains).
        data: The stepping task's ``MjData``.
        position: The reference position at rest at the start [rad].
    """

    __slots__ = ("_damping", "_servo_block", "data", "desired", "model", "scene")

    def __init__(self, scene: Scene, data: mujoco.MjData, position: tuple[float, ...]) -> None:
        self.scene, self.model, self.data = scene, scene.model, data
        self._servo_block = scene.servo_block
        self._damping = scene.kv / scene.kp  # the velocity feed-forward per unit of setpoint [s]
        self._write(position, (0.0,) * scene.dofs)
        self.desired: list[float] = list(position)
        """The reference position of the last tick stepped [rad]."""

    def _write(self, p: list[float] | tuple[float, ...], v: list[float] | tuple[float, ...]) -> None:
        """Write the servo setpoints for reference position ``p`` and velocity ``v`` (the slow,
        general form of what ``advance`` does each tick)."""
        s, d = self.scene, self.data
        if s.feedforward:  # (the terms in ``advance``'s order: the same setpoints to the last bit)
            base = np.asarray(p) + np.asarray(v) * self._damping
            d.ctrl[s.position_actuators] = base + (d.qfrc_bias[s.dof] - d.qfrc_gravcomp[s.dof]) / s.kp
        else:
            d.ctrl[s.position_actuators] = p
            d.ctrl[s.velocity_actuators] = v

    def advance(self, n: int, stepper: Stepper, observers: list[Observer], clock: SimClock) -> None:
        """Step ``n`` control ticks of ``clock``: ``stepper``'s reference, servo setpoints,
        ``mj_step``; each tick's reference and measured joints go to the ``observers``."""
        m, d = self.model, self.data
        if stepper.done and not observers:
            mujoco.mj_step(m, d, n)  # holding still: setpoints are already written
            clock.tick += n
            return
        ctrl = d.ctrl
        scene = self.scene
        pos_act, vel_act = scene.position_actuators, scene.velocity_actuators
        step, mj_step = stepper.step, mujoco.mj_step
        p: list[float] = []
        if observers:
            for _ in range(n):
                p, v, a = step()
                self._write(p, v)
                mj_step(m, d)
                clock.tick += 1
                q, qd = d.qpos[scene.qpos].tolist(), d.qvel[scene.dof].tolist()
                effort = d.qfrc_actuator[scene.dof].tolist()
                for observer in observers:
                    observer.on_tick(clock.tick, (p, v, a), q, qd, effort)
            self.desired = p
            return
        block = self._servo_block
        samples = stepper.advance(n)
        if block is not None:  # the hot loop: as little Python per tick as there can be
            for p, v, _ in samples:
                ctrl[block] = p + v
                mj_step(m, d)
        elif vel_act is not None:
            for p, v, _ in samples:
                ctrl[pos_act] = p
                ctrl[vel_act] = v
                mj_step(m, d)
        else:  # the velocity feed-forward and the bias go through the setpoint
            dof, kp, n_dof = scene.dof, scene.kp, scene.dofs
            # The batch's reference part ``p + v·kv/kp`` for all its ticks at once (one array of
            # every tick's p and v): per tick only the bias (which mj_step changes) is left,
            # ``(bias − gravcomp) / kp``, computed in place on views of MjData when the joints lie
            # in a block (two or three ufuncs, no allocation; MuJoCo computes no gravcomp in a
            # model without it, ``ngravcomp == 0``). The same operations in the same order as
            # ``_write``: the same setpoints, to the last bit.
            rows = np.array([sample[0] + sample[1] for sample in samples])
            bases = rows[:, :n_dof] + rows[:, n_dof:] * self._damping
            if isinstance(dof, slice) and isinstance(pos_act, slice):
                bias, gravcomp, setpoint = d.qfrc_bias[dof], d.qfrc_gravcomp[dof], ctrl[pos_act]
                term = np.empty(n_dof)
                subtract, divide, add = np.subtract, np.divide, np.add
                if m.ngravcomp:
                    for base in bases:
                        subtract(bias, gravcomp, out=term)
                        divide(term, kp, out=term)
                        add(base, term, out=setpoint)
                        mj_step(m, d)
                else:  # (bias − 0 is bias, bit for bit)
                    for base in bases:
                        divide(bias, kp, out=term)
                        add(base, term, out=setpoint)
                        mj_step(m, d)
            else:
                bias, gravcomp = d.qfrc_bias, d.qfrc_gravcomp
                for base in bases:
                    ctrl[pos_act] = base + (bias[dof] - gravcomp[dof]) / kp
                    mj_step(m, d)
            p = samples[-1][0]
        self.desired = p
        clock.tick += n
