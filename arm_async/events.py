"""What the stepping task tells observers: each control tick, and each change of motion.

An observer (``Arm.add_observer``) sees the arm the way an outside oracle would: the reference the
servos are commanded with and the measured joints on every tick, and, at tick boundaries, the
public facts that decide what the reference may do: which plan started, for which goal or command,
under which parameter snapshot. ``arm_async.testing.SafetyMonitor`` is one; a recorder or a live
view is another. Observers run inside the stepping task: they must be quick and must not await.
An exception raised by an observer stops the arm and ends its ``open_arm`` block with it.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from trajectories import JointLimits, PlanKind, SafeZone, State

if TYPE_CHECKING:
    from .goals import GoalStatus
    from .params import ParamSet

__all__ = ("Cause", "GoalChanged", "GoalRejection", "GoalRequested", "Observer", "PlanStarted", "TooClose")


class Cause(enum.Enum):
    """Why a plan started."""

    GOAL = "goal"
    """A safe_move goal was accepted (it obeys the goal's parameter snapshot and speed)."""
    COMMAND = "command"
    """A joint command sample (it obeys the parameters live at that tick)."""
    STREAM_END = "stream end"
    """The command stream stopped: come to rest on its last sample (live parameters)."""
    BRAKE = "brake"
    """Cancel, abort, shutdown or a failed command: brake within what is in force."""


@dataclass(frozen=True, slots=True)
class TooClose:
    """Where Safety rule 8 stopped a motion: the first configuration of its plan found closer than
    ``collision_margin``, and the pair there.

    Attributes:
        first: One collision geom of the pair, as the messages name it (its name, or its body's).
        second: The other geom, or the keep-out box (``keep-out box 1 (...)``).
        geoms: The pair's geom ids in ``arm.model`` (-1: a keep-out box, or no geom).
        box: The keep-out box of the pair, as an index into ``arm.keep_out``, or None.
        distance: Their distance there [m] (negative: they overlap by that much).
        margin: The ``collision_margin`` the plan was checked with [m].
        time: Time into the refused plan [s].
        position: The configuration there [rad or m], the arm's joints in order.
    """

    first: str
    second: str
    geoms: tuple[int, int]
    box: int | None
    distance: float
    margin: float
    time: float
    position: tuple[float, ...]


@dataclass(frozen=True, slots=True)
class PlanStarted:
    """A new plan replaces the reference's plan; its first sample is the next tick's.

    Attributes:
        tick: The last tick stepped under the old plan (the new plan starts from its state).
        cause: Why.
        kind: What the plan does.
        goal_id: The goal it serves (GOAL, and BRAKE of a goal), else None.
        params: The parameter snapshot it was planned with (None for BRAKE).
        speed: Fraction of the kinematic limits (GOAL); 1 otherwise.
        target: Where it ends [rad] (where a pass goes through, for a moving command).
        limits: The limits in force while it runs [rad/s, rad/s², rad/s³], as the motion
            envelope decided them (the Safety rules' rule 2: lowered limits under a moving arm
            leave the componentwise wider ones in force); a brake keeps those in force.
        zone: The zone its reference stays in [rad] (rule 3: a goal's safe zone widened to where
            the motion started; ±``MAX_POSITION`` for a command); a brake keeps the one in force.
        message: Why a brake started (cancel, abort, shutdown, ...), else "".
        too_close: A brake Safety rule 8 started (the command stream would have broken it): where,
            and the pair; else None.
    """

    tick: int
    cause: Cause
    kind: PlanKind
    goal_id: int | None
    params: ParamSet | None
    speed: float
    target: tuple[float, ...]
    limits: JointLimits
    zone: SafeZone
    message: str = ""
    too_close: TooClose | None = None


@dataclass(frozen=True, slots=True)
class GoalChanged:
    """A goal changed status at a tick boundary (accepted goals start EXECUTING at once)."""

    tick: int
    goal_id: int
    status: GoalStatus
    message: str


@dataclass(frozen=True, slots=True)
class GoalRejection:
    """A goal was rejected at a tick boundary (``start_move`` raises ``GoalRejected``), told to
    observers that have ``on_rejection``.

    Attributes:
        tick: The tick boundary that decided it.
        goal_id: The id it would have had (``GoalRequested.goal_id``).
        target: Its target [rad] (clamped).
        message: The ``GoalRejected`` message.
        too_close: Safety rule 8 rejected it: where its plan came too close, and the pair; else None.
    """

    tick: int
    goal_id: int
    target: tuple[float, ...]
    message: str
    too_close: TooClose | None = None


@dataclass(frozen=True, slots=True)
class GoalRequested:
    """``start_move`` was called: what the caller asked for, told at the call itself (from the
    caller's task, before the tick that decides the goal), to observers that have ``on_request``.

    Attributes:
        goal_id: The id the goal has if it is accepted (``GoalHandle.id``, ``PlanStarted.goal_id``).
        requested: The target as asked [rad] (before clamping).
        clamp: The call's ``clamp``.
        speed: The call's ``speed``: fraction of the kinematic limits.
        params: The snapshot the goal took (``GoalHandle.params``): the parameters set at the call.
        time: Sim time of the call [s].
    """

    goal_id: int
    requested: tuple[float, ...]
    clamp: bool
    speed: float
    params: ParamSet
    time: float


class Observer(Protocol):
    """What ``Arm.add_observer`` takes. All three are called from the stepping task.

    An observer may also define ``on_request(request: GoalRequested)``: it is called at each
    ``start_move`` call, from the caller's task, before the goal is decided. An exception it
    raises propagates from that ``start_move`` (the goal is not sent). It may define
    ``on_rejection(event: GoalRejection)`` too: called from the stepping task, at the tick boundary
    that rejects a goal.
    """

    def on_attach(self, tick: int, reference: State, params: ParamSet) -> None:
        """Once, when attached: the current tick, reference and live parameters."""

    def on_event(self, event: PlanStarted | GoalChanged) -> None:
        """At a tick boundary, for each change of plan or of goal status."""

    def on_tick(
        self,
        tick: int,
        reference: tuple[list[float], list[float], list[float]],
        position: list[float],
        velocity: list[float],
        effort: list[float],
    ) -> None:
        """After each control tick: the reference commanded for it (position [rad], velocity
        [rad/s], acceleration [rad/s²]) and the measured joint position [rad], velocity [rad/s]
        and actuator effort [N·m] after ``mj_step``."""
