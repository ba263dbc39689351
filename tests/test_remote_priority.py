"""Cancels first: a cancel reaches the served arm on arrival, however many requests wait for the
server's dispatcher. Every check reads the served arm itself (its plans, its goal events, its joint
state), through a real Zenoh session on loopback."""

from __future__ import annotations

import uuid

import pytest
from remote_helpers import served, zenoh  # noqa: F401 - skips without eclipse-zenoh

from arm_async import GoalStatus
from arm_async.events import Cause, GoalChanged, PlanStarted
from arm_async.remote import wire
from arm_async.remote._zenoh import LoopHandoff, get, open_session, session_config

pytestmark = pytest.mark.anyio


class Events:
    """An observer of the served arm: every plan and goal change, from the stepping task."""

    def __init__(self) -> None:
        self.plans: list[PlanStarted] = []
        self.changes: list[GoalChanged] = []

    def on_attach(self, *args: object) -> None:
        pass

    def on_event(self, event: object) -> None:
        if isinstance(event, PlanStarted):
            self.plans.append(event)
        elif isinstance(event, GoalChanged):
            self.changes.append(event)

    def on_tick(self, *args: object) -> None:
        pass


def _goal(target: tuple[float, float]) -> bytes:
    return wire.encode_goal(uuid.uuid4().hex, None, target, True, 1.0)


@pytest.mark.parametrize("anyio_backend", ["asyncio", "trio"])
async def test_a_cancel_of_every_goal_overtakes_300_queued_goals_and_the_arm_brakes_at_once() -> None:
    events = Events()
    async with served() as (arm, server):
        arm.add_observer(events)
        session = open_session(session_config("client", connect=[server.endpoints[0]]), RuntimeError)
        try:
            bridge = LoopHandoff()
            first = get(session, bridge, server.keys.send_goal, _goal((3.0, 1.0)), 10.0)  # a long move
            await first.done.wait()
            assert first.replies and first.replies[0][0], first.replies
            burst = [get(session, bridge, server.keys.send_goal, _goal((0.5 + 0.01 * (k % 50), 0.5)), 20.0)
                     for k in range(300)]
            sent = arm.time
            cancel = get(session, bridge, server.keys.cancel_goal, wire.encode_goal_ref(None), 20.0)
            await cancel.done.wait()
            assert len(cancel.replies) == 1
            ok, data = cancel.replies[0]
            assert ok, wire.decode_error(data)  # never Busy
            code, _canceling, stamp = wire.decode_cancel_reply(data)
            assert code == wire.CANCEL_OK
            # Answered on arrival: not after the goals queued before it (about 1.3 s of them).
            assert stamp - sent < 0.1, (sent, stamp)
            for pending in burst:
                await pending.done.wait()
            await arm.sleep(1.5)
        finally:
            session.close()
        state = arm.joint_state
    dt = arm.dt
    cancel_tick = round(stamp / dt)
    # Every reply came: accepted, refused as canceled before acceptance, or Busy (the queue is 256).
    errors = [wire.decode_error(p.replies[0][1])[0] for p in burst if not p.replies[0][0]]
    assert set(errors) <= {"GoalRejected", "Busy"}, set(errors)
    # No goal executes after the cancel; the one executing at it brakes within one control tick.
    executing = [c.tick for c in events.changes if c.status is GoalStatus.EXECUTING]
    assert executing and max(executing) <= cancel_tick + 1, (executing[-3:], cancel_tick)
    assert not [p for p in events.plans if p.cause is Cause.GOAL and p.tick > cancel_tick + 1]
    brakes = [p.tick for p in events.plans if p.cause is Cause.BRAKE and p.tick >= cancel_tick - 1]
    assert brakes and brakes[0] <= cancel_tick + 1, (brakes[:3], cancel_tick)
    ends = {c.goal_id: c.status for c in events.changes if c.status.terminal}
    started = {c.goal_id for c in events.changes if c.status is GoalStatus.EXECUTING}
    assert set(ends) == started  # every accepted goal ended
    assert ends[max(started)] is GoalStatus.CANCELED  # the last one was canceled, not left running
    # ... and the arm is still (the published joint state, 1.5 s later).
    assert max(abs(v) for v in state.velocity) < 1e-3, state
