"""The live view's services ``/arm_mover/safe_move`` and ``/arm_mover/cancel``, on both sides of
the thread boundary.

A safe_move is handed to the event loop (``Portal``) and queued for the view's own task, which
serves it (``serve``); its SDK thread waits ``WAIT_BOUND`` at most. A cancel takes no queue: it
is answered by the loop at its next turn (``CANCEL_BOUND`` at most), ahead of any queued
safe_move, and never refused busy. Only the clients ``Access`` allows may call either.
"""

from __future__ import annotations

import concurrent.futures
import json
from typing import TYPE_CHECKING, Any

import anyio

from ..errors import ArmError
from ._access import NO_CONTROL, Access
from ._portal import Portal
from ._schemas import SERVICES, result_json
from .channels import TOPICS

if TYPE_CHECKING:
    from ..goals import GoalHandle
    from ..interface import LocalArmLike

__all__ = ("CANCEL_BOUND", "MAX_PENDING", "WAIT_BOUND", "Pending", "Services", "fail")

#: Service calls in flight at most (each holds one of the SDK's threads until answered); a cancel
#: is never counted nor refused.
MAX_PENDING = 64
#: How long a ``wait=true`` safe_move holds its SDK thread at most [s of wall time]: the SDK's
#: Python services answer by returning, so a longer goal is answered at this bound, still running
#: (its end comes on ``/arm_mover/safe_move/status``).
WAIT_BOUND = 30.0
#: How long a cancel holds its SDK thread at most [s of wall time]: the event loop answers it at
#: its next turn, so only a stuck or closing loop reaches this.
CANCEL_BOUND = 5.0
_OPTIONS = ("target", "speed", "clamp", "wait")


class Services:
    """safe_move and cancel: checked on the SDK's threads, served on the event loop."""

    def __init__(self, arm: LocalArmLike, portal: Portal, send: Any, access: Access) -> None:
        self.arm = arm
        self.access = access
        """Who may call the services."""
        self.portal = portal
        self._send = send
        self.joints = arm.joint_names
        self.pending: set[Pending] = set()
        """The safe_move calls in flight (a cancel is not one)."""
        self.cancels: set[concurrent.futures.Future[bytes]] = set()
        """The cancels handed to the event loop, not answered yet (failed when the view closes)."""
        self.handles: dict[int, GoalHandle] = {}

    # -- on the SDK's threads -----------------------------------------------------------------

    def _call(self, request: dict[str, Any]) -> bytes:
        """A safe_move: queued for the view's task on the event loop; waits WAIT_BOUND at most."""
        if len(self.pending) >= MAX_PENDING:  # racy by a few calls at most: a bound on threads held
            raise ArmError(f"the live view is busy: {MAX_PENDING} safe_move calls are in flight; retry later")
        call = Pending()
        self.pending.add(call)
        try:
            if not self.portal.call(self._enqueue, request, call):
                raise ArmError("the live view has closed")
            try:
                return call.future.result(timeout=WAIT_BOUND)
            except concurrent.futures.TimeoutError:
                accepted = call.accepted
                if accepted is None:
                    raise ArmError(f"safe_move: not accepted within {WAIT_BOUND:g} s; is the arm's "
                                   "event loop stuck?") from None
                return json.dumps({**accepted, "message": (
                    f"still running after {WAIT_BOUND:g} s: its end comes on {TOPICS['status']}; cancel it "
                    f"with {SERVICES['cancel']} {{\"goal_id\": {accepted['goal_id']}}}")}).encode()
        finally:
            self.pending.discard(call)

    def _enqueue(self, request: dict[str, Any], call: Pending) -> None:
        try:
            self._send.send_nowait((request, call))
        except (anyio.WouldBlock, anyio.ClosedResourceError, anyio.BrokenResourceError):
            fail(call.future, ArmError(f"the live view is busy or closed: {MAX_PENDING} calls wait already"))

    def _cancel_now(self, request: dict[str, Any], future: concurrent.futures.Future[bytes]) -> None:
        """On the event loop, at its next turn: a cancel takes no queue and waits for no task."""
        try:
            answer = self._cancel(request)
        except (ArmError, ValueError) as exc:
            fail(future, exc)
        else:
            if not future.done():
                future.set_result(json.dumps(answer).encode())

    def _request(self, payload: bytes, what: str) -> dict[str, Any]:
        try:
            request = json.loads(payload or b"{}")
        except (ValueError, UnicodeDecodeError) as exc:
            raise ValueError(f"{what}: the request is not JSON ({exc}); send an object like "
                             + ('{"joint_1": 1.57, "joint_2": 1.57}' if what == "safe_move" else '{}')) from None
        if not isinstance(request, dict):
            raise ValueError(f"{what}: the request must be a JSON object, got {type(request).__name__}")
        return request

    def safe_move(self, req: Any) -> bytes:
        """``/arm_mover/safe_move``: move, answer when the goal ends (or at acceptance with wait false)."""
        if not self.access.may_control(req.client_id):
            raise ArmError(f"safe_move: {NO_CONTROL}")
        request = self._request(req.payload, "safe_move")
        named = {k: v for k, v in request.items() if k in self.joints}
        unknown = [k for k in request if k not in self.joints and k not in _OPTIONS]
        if unknown:
            raise ValueError(f"safe_move: unknown field {unknown[0]!r}; a request has joint names "
                             f"({', '.join(self.joints)}) or target, and optionally speed, clamp, wait")
        if named and "target" in request:
            raise ValueError("safe_move: give either joint names or target, not both")
        if not named and "target" not in request:
            raise ValueError(f"safe_move: say where to: joint names ({', '.join(self.joints)}) or target: "
                             f"[{len(self.joints)} angles]")
        if not isinstance(request.get("wait", True), bool):
            raise ValueError(f"safe_move: wait must be true or false, got {request['wait']!r}")
        return self._call(request)

    def cancel(self, req: Any) -> bytes:
        """``/arm_mover/cancel``: cancel the active goal (or goal ``goal_id``)."""
        if not self.access.may_control(req.client_id):
            raise ArmError(f"cancel: {NO_CONTROL}")
        request = self._request(req.payload, "cancel")
        unknown = [k for k in request if k != "goal_id"]
        if unknown:
            raise ValueError(f"cancel: unknown field {unknown[0]!r}; a request is {{}} or {{\"goal_id\": N}}")
        goal = request.get("goal_id")
        if goal is not None and (isinstance(goal, bool) or not isinstance(goal, int)):
            raise ValueError(f"cancel: goal_id must be an integer, got {goal!r}")
        future: concurrent.futures.Future[bytes] = concurrent.futures.Future()
        self.cancels.add(future)
        try:
            if not self.portal.call(self._cancel_now, request, future):
                raise ArmError("the live view has closed")
            return future.result(timeout=CANCEL_BOUND)
        except concurrent.futures.TimeoutError:
            raise ArmError(f"cancel: the arm's event loop did not answer within {CANCEL_BOUND:g} s") from None
        finally:
            self.cancels.discard(future)

    # -- on the event loop ---------------------------------------------------------------------

    def note(self, handle: GoalHandle | None) -> None:
        """Remember a goal (the app's, or one the arm runs for code), so cancel can name it."""
        if handle is not None and handle.id not in self.handles:
            self.handles[handle.id] = handle
            if len(self.handles) > 100:
                self.handles.pop(next(iter(self.handles)))

    async def serve(self, request: dict[str, Any], call: Pending) -> None:
        """Serve one queued safe_move and answer its SDK thread (a task of the view's each)."""
        future = call.future
        try:
            answer = await self._safe_move(request, call)
        except (ArmError, ValueError) as exc:
            fail(future, exc)
        except BaseException:
            fail(future, ArmError("the live view closed before the call was answered"))
            raise
        else:
            if not future.done():
                future.set_result(json.dumps(answer).encode())

    async def _safe_move(self, request: dict[str, Any], call: Pending) -> dict[str, Any]:
        arm = self.arm
        target = request["target"] if "target" in request else {k: v for k, v in request.items() if k in self.joints}
        if "target" in request and not isinstance(target, list):
            raise ValueError(f"safe_move: target must be a list of {len(self.joints)} angles, got {target!r}")
        options = {k: request[k] for k in ("speed", "clamp") if k in request}
        handle = await arm.start_move(target, **options)
        self.note(handle)
        call.accepted = {"goal_id": handle.id, "status": handle.status.name, "target": list(handle.target),
                         "clamped": list(handle.clamped), "planned_duration": handle.planned_duration}
        if not request.get("wait", True):
            return call.accepted
        try:
            result = await handle.wait()
        except BaseException:
            handle.cancel()  # as safe_move: the call's end cancels the goal
            raise
        return result_json(result)

    def _cancel(self, request: dict[str, Any]) -> dict[str, Any]:
        goal_id = request.get("goal_id")
        active = self.arm.active_goal
        handle = (active if goal_id is None or (active is not None and active.id == goal_id)
                  else self.handles.get(goal_id))
        if handle is None:
            if goal_id is None:
                return {"canceled": False, "goal_id": None, "status": None, "message": "no goal is active"}
            raise ValueError(f"cancel: no goal #{goal_id} (the active goal is "
                             f"{'none' if active is None else '#' + str(active.id)})")
        canceled = handle.cancel()
        return {"canceled": canceled, "goal_id": handle.id, "status": handle.status.name,
                "message": "cancel requested" if canceled else f"goal #{handle.id} is {handle.status.name}"}


class Pending:
    """One safe_move call in flight: the answer, and the goal once accepted (set on the event loop)."""

    __slots__ = ("accepted", "future")

    def __init__(self) -> None:
        self.future: concurrent.futures.Future[bytes] = concurrent.futures.Future()
        self.accepted: dict[str, Any] | None = None


def fail(future: concurrent.futures.Future[bytes], exc: BaseException) -> None:
    """Answer ``future`` with ``exc``, unless it is answered already."""
    if not future.done():
        future.set_exception(exc)
