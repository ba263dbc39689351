"""The goal service of a served arm: ``send_goal``, ``get_result`` and ``cancel_goal``, the table of
goals that came through the server, and their status topic.

* ``send_goal`` is answered once the arm has accepted the goal and it executes, or with the arm's
  ``GoalRejected``; a goal already canceled (by id, or by a cancel of every goal that arrived after
  it) or whose client's token lapsed is refused before it reaches the arm, and one the arm is
  deciding when such a cancel or lapse comes is withdrawn from it;
* one task per accepted goal publishes its feedback (only while somebody subscribes), then answers
  its ``get_result`` queries (held open until then); results of ended goals are kept for late
  queries (``RESULTS_KEPT``);
* ``cancel_goal`` cancels one goal or every goal on arrival (the arm brakes);
* a client whose liveliness token lapsed (``client_left``) has its goals canceled (orphaned).
"""

from __future__ import annotations

import logging
from collections import OrderedDict, deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import anyio.abc

from ..errors import GoalRejected
from ..goals import GoalHandle
from . import wire
from ._server_queries import Replies
from .errors import ProtocolError

if TYPE_CHECKING:  # (the arm's core, MuJoCo with it, is imported by the arm, not by ``arm_async.serve``)
    from .._core import GoalRequest
    from ..arm import Arm

__all__ = ("RESULTS_KEPT", "GoalService")

log = logging.getLogger("arm_async.remote")

#: Results of ended goals a server keeps for late ``get_result`` queries.
RESULTS_KEPT = 1024


class _Goal:
    __slots__ = ("client", "handle", "result", "uuid", "waiters")

    def __init__(self, uuid: str, client: str | None, handle: GoalHandle) -> None:
        self.uuid = uuid
        self.client = client
        self.handle = handle
        self.result: bytes | None = None
        self.waiters: list[Any] = []


class GoalService:
    """The goals that came through one server, and the handlers of its goal queries.

    Args:
        arm: The served arm.
        session: The server's Zenoh session (feedback timestamps).
        keys: The server's key expressions.
        counts: The server's counters (``goals``, ``orphaned``, ``feedback``).
        pubs: The server's publishers (``feedback`` and ``status`` are used), declared once it runs.
        replies: Where replies go.
        arrivals: The number of the next request handed to the dispatcher.
    """

    def __init__(
        self,
        arm: Arm,
        session: Any,
        keys: wire.Keys,
        counts: dict[str, int],
        pubs: dict[str, Any],
        replies: Replies,
        arrivals: Callable[[], int],
    ) -> None:
        self.arm = arm
        self.keys = keys
        self._session = session
        self._counts = counts
        self._pubs = pubs
        self._replies = replies
        self._reply, self._reply_error, self._hold = replies.reply, replies.error, replies.hold
        self._count_arrivals = arrivals
        self.tg: anyio.abc.TaskGroup | None = None
        """The server's task group, where each accepted goal's watcher runs (set once the server runs)."""
        self._goals: OrderedDict[str, _Goal] = OrderedDict()
        self._early_cancels: deque[str] = deque(maxlen=1024)
        self._departed: deque[str] = deque(maxlen=4096)
        self._canceled_below = 0  # goals that arrived before this number were canceled (cancel of all)
        self._deciding: tuple[int, wire.SendGoal, GoalRequest] | None = None  # the goal the arm decides now
        self._watching = 0  # goals whose watcher has not yet answered their end
        self._watched = anyio.Event()  # set while no watcher runs
        self._watched.set()

    @property
    def departed(self) -> int:
        """Clients whose liveliness token lapsed (the last 4096 are remembered, to refuse their goals)."""
        return len(self._departed)

    @property
    def _arrivals(self) -> int:
        return self._count_arrivals()

    async def on_send_goal(self, q: Any, payload: bytes, number: int) -> None:
        """``send_goal`` (the ``number``-th request to arrive): accepted, or an error reply."""
        req = wire.decode_goal(payload)
        if req.goal_id in self._goals:
            raise ProtocolError(f"goal_id {req.goal_id} is already used by goal #{self._goals[req.goal_id].handle.id}")
        if req.goal_id in self._early_cancels:
            raise GoalRejected(f"goal {req.goal_id} was canceled before it arrived")
        if number < self._canceled_below:
            raise GoalRejected(f"goal {req.goal_id} was canceled (a cancel of every goal) before it was accepted")
        if req.client is not None and req.client in self._departed:
            raise GoalRejected(f"goal {req.goal_id}: its client {req.client} disappeared before it was accepted")
        target = (req.target,) if isinstance(req.target, dict) else req.target
        request = self.arm._submit_move(target, req.clamp, req.speed)
        self._deciding = (number, req, request)  # for a cancel that overtakes it
        try:
            handle = await self.arm._decided(request)
        finally:
            self._deciding = None
        goal = _Goal(req.goal_id, req.client, handle)
        self._goals[req.goal_id] = goal
        self._counts["goals"] += 1
        self._reply(q, wire.encode_accepted(req.goal_id, handle, self.arm.time))
        q.drop()  # now: the client's start_move returns without waiting for the bookkeeping below
        assert self.tg is not None
        self._watching += 1
        if self._watched.is_set():
            self._watched = anyio.Event()
        self.tg.start_soon(self._watch, goal)
        if req.client is not None and req.client in self._departed:  # it went while the arm decided
            self._orphan(goal)
        self._publish_status()
        self._forget_old()

    async def watchers_done(self, bound: float = 1.0) -> None:
        """Wait until every goal's watcher has answered its end (results, status), at most ``bound`` [s]."""
        with anyio.move_on_after(bound):
            await self._watched.wait()

    async def _watch(self, goal: _Goal) -> None:
        try:
            await self._follow(goal)
        finally:
            self._watching -= 1
            if not self._watching:
                self._watched.set()

    async def _follow(self, goal: _Goal) -> None:
        pub, uuid = self._pubs["feedback"], goal.uuid
        async with goal.handle.feedback(queue_size=64) as feedback:
            async for fb in feedback:
                if pub.matching_status.matching:  # a MatchingStatus object (always truthy): read its flag
                    pub.put(wire.encode_feedback(uuid, fb), timestamp=self._session.new_timestamp())
                    self._counts["feedback"] += 1
        result = await goal.handle.wait()
        goal.result = wire.encode_result(uuid, result)
        for q in goal.waiters:
            self._reply(q, goal.result)
            q.drop()
        self._replies.release(len(goal.waiters))
        goal.waiters.clear()
        self._publish_status()

    async def on_get_result(self, q: Any, payload: bytes) -> bool:
        """``get_result``: answered now when the goal has ended, else held open until it ends."""
        uuid = wire.decode_goal_ref(payload, "get_result")
        goal = self._goals.get(uuid)  # type: ignore[arg-type]
        if goal is None:
            self._reply_error(q, "UnknownGoal", f"no goal {uuid} on {self.keys.prefix} (or its result has expired)")
            return False
        if goal.result is not None:
            self._reply(q, goal.result)
            return False
        self._hold()
        goal.waiters.append(q)
        return True

    def on_cancel(self, q: Any, payload: bytes) -> None:
        """``cancel_goal`` of one goal or (no id) of every goal, on arrival."""
        uuid = wire.decode_goal_ref(payload, "cancel_goal", allow_all=True)
        deciding = self._deciding
        if uuid is None:
            self._canceled_below = self._arrivals  # and the goals waiting for the dispatcher
            if deciding is not None:
                deciding[2].withdraw(GoalRejected(f"goal {deciding[1].goal_id} was canceled (a cancel of every "
                                                  "goal) before it was accepted"))
            goals = [g for g in self._goals.values() if not g.handle.done]
        elif uuid in self._goals:
            goals = [self._goals[uuid]]
        else:
            self._early_cancels.append(uuid)
            if deciding is not None and deciding[1].goal_id == uuid:
                deciding[2].withdraw(GoalRejected(f"goal {uuid} was canceled before it was accepted"))
            self._reply(q, wire.encode_cancel_reply(wire.CANCEL_UNKNOWN_GOAL, [], self.arm.time))
            return
        if uuid is not None and goals[0].handle.done:
            self._reply(q, wire.encode_cancel_reply(wire.CANCEL_TERMINATED, [], self.arm.time))
            return
        for goal in goals:
            goal.handle.cancel()
        canceling = [g.uuid for g in goals]
        self._reply(q, wire.encode_cancel_reply(wire.CANCEL_OK, canceling, self.arm.time))
        if goals:
            self._publish_status()

    def cancel_all(self) -> None:
        """Cancel every goal that came through the server (the server stops: the arm brakes)."""
        for goal in self._goals.values():
            goal.handle.cancel()

    def drop_waiters(self) -> None:
        """Finalise every ``get_result`` query still held open (the server closes)."""
        for goal in self._goals.values():
            for q in goal.waiters:
                q.drop()
            goal.waiters.clear()

    def _publish_status(self) -> None:
        infos = [wire.GoalInfo(g.uuid, g.handle.id, g.handle.status, g.handle.accepted_at, g.client)
                 for g in list(self._goals.values())[-32:]]
        self._pubs["status"].put(wire.encode_status(infos, self.arm.time))

    def _forget_old(self) -> None:
        while len(self._goals) > RESULTS_KEPT:
            uuid, oldest = next(iter(self._goals.items()))
            if not oldest.handle.done:
                break
            del self._goals[uuid]

    def client_left(self, client: str) -> None:
        """The liveliness token of ``client`` lapsed: cancel its goals, refuse those still to come."""
        self._departed.append(client)
        deciding = self._deciding
        if deciding is not None and deciding[1].client == client:
            deciding[2].withdraw(GoalRejected(f"goal {deciding[1].goal_id}: its client {client} disappeared "
                                              "before it was accepted"))
        for goal in self._goals.values():
            if goal.client == client and not goal.handle.done:
                self._orphan(goal)

    def _orphan(self, goal: _Goal) -> None:
        if goal.handle.cancel():
            self._counts["orphaned"] += 1
            log.warning("client %s disappeared: canceling its goal #%d", goal.client, goal.handle.id,
                        extra={"sim_time": self.arm.time})
            self._publish_status()
