"""Mutants of remote (arm_async/remote/): the client, the server, the wire, liveliness, loopback,
and the cancel priority path."""

from __future__ import annotations

from .mutant import Mutant

#: The client and the server over Zenoh: liveliness, the wire's checks, typed errors, goals, params.
LINK = [
    Mutant(
        "server-withdraws-before-goal-ends-answered",
        "the server withdraws when its arm closes without waiting for its goals' watchers to answer their ends",
        "arm_async/remote/_server_streams.py",
        "        await self._goals_ended()  # each goal's end reaches its clients before the server goes",
        "        pass  # each goal's end reaches its clients before the server goes",
        ("tests/test_remote_faults.py::test_the_server_withdraws_only_once_each_goals_end_is_answered",),
    ),
    Mutant(
        "remote-orphans-kept",
        "the server keeps running the goals of a client whose liveliness token lapsed",
        "arm_async/remote/_server_goals.py",
        "            if goal.client == client and not goal.handle.done:\n                self._orphan(goal)",
        "            if goal.client == client and not goal.handle.done:\n                pass",
        ("tests/test_remote_faults.py::test_a_client_killed_mid_goal_has_its_goal_canceled_and_the_arm_brakes",),
    ),
    Mutant(
        "remote-server-loss-ignored",
        "a client ignores the lapse of the server's liveliness token",
        "arm_async/remote/client.py",
        "        if sample.kind == zenoh.SampleKind.DELETE:\n            self._lose(",
        "        if False:\n            self._lose(",
        ("tests/test_remote_faults.py::test_a_server_that_disappears_gives_every_client_connection_lost_within_2_s",),
    ),
    Mutant(
        "remote-nonfinite-accepted",
        "the wire lets non-finite numbers through",
        "trajectories/validate.py",
        "    if unbounded and not math.isfinite(x):\n        raise error(f\"{name} must be finite, got {x!r}\")",
        "    if False:\n        raise error(f\"{name} must be finite, got {x!r}\")",
        ("tests/test_remote_wire.py", "tests/test_mutation_kills_wire.py"),
    ),
    Mutant(
        "remote-unknown-fields-accepted",
        "the wire accepts fields it does not know",
        "arm_async/remote/wire/codec.py",
        "    unknown = [k for k in obj if k not in required and k not in optional]",
        "    unknown = []",
        ("tests/test_remote_wire.py",),
    ),
    Mutant(
        "remote-cancel-local-only",
        "RemoteGoalHandle.cancel() turns CANCELING locally but never tells the server",
        "arm_async/remote/handles.py",
        "        if requested:\n            self._link.send_cancel(self.goal_id)",
        "        if False:\n            self._link.send_cancel(self.goal_id)",
        ("tests/test_remote_api.py::test_cancel_turns_canceling_at_once_and_the_arm_brakes",),
    ),
    Mutant(
        "remote-params-not-sent",
        "RemoteParams validates and updates its mirror but never sends the change",
        "arm_async/remote/params.py",
        "        self._link.send(self._link.keys.set_parameters, payload, self._applied)",
        "        self._in_flight -= 1\n        self._idle.set()",
        ("tests/test_remote_api.py::test_safe_move_reaches_the_clamped_target",),
    ),
    Mutant(
        "remote-clamp-dropped",
        "the server ignores a goal's clamp=False",
        "arm_async/remote/_server_goals.py",
        "request = self.arm._submit_move(target, req.clamp, req.speed)",
        "request = self.arm._submit_move(target, True, req.speed)",
        ("tests/test_remote_api.py::test_the_served_arms_own_refusals_arrive_typed",),
    ),
    Mutant(
        "remote-errors-untyped",
        "the client raises every server error as a plain ArmError",
        "arm_async/remote/_link.py",
        "        return _ERRORS.get(name, ArmError)(message)",
        "        return ArmError(message)",
        ("tests/test_remote_api.py::test_the_served_arms_own_refusals_arrive_typed",),
    ),
    Mutant(
        "remote-feedback-dropped",
        "the client never hands feedback to the goal's handle",
        "arm_async/remote/_streams.py",
        "            handle._update(fb.status)\n            handle._feedback.publish(fb)",
        "            handle._update(fb.status)",
        ("tests/test_remote_api.py::test_feedback_runs_until_the_goal_ends",),
    ),
    Mutant(
        "remote-frame-header-stamp",
        "a frame's header carries its seq where its stamp belongs",
        "arm_async/remote/wire/sensors.py",
        "h, w, w * 3, frame.seq, frame.stamp)",
        "h, w, w * 3, frame.seq, float(frame.seq))",
        ("tests/test_remote_wire.py",),
    ),
    Mutant(
        "remote-everything-loopback",
        "every endpoint counts as loopback: serving 0.0.0.0 gives no warning",
        "arm_async/remote/_zenoh.py",
        '    return host == "localhost" or host == "::1" or host.startswith("127.")',
        "    return True",
        ("tests/test_remote_security.py",),
    ),
    Mutant(
        "remote-goals-in-parallel",
        "the server's dispatcher starts each goal in its own task: a later parameter change can overtake it",
        "arm_async/remote/_server_requests.py",
        "        async for kind, q, number in self._receive:\n"
        "            keep = False\n"
        "            try:\n"
        "                payload = q.payload.to_bytes() if q.payload is not None else b\"\"\n"
        "                if kind == \"send_goal\":\n"
        "                    await self._on_send_goal(q, payload, number)\n",
        "        async with anyio.create_task_group() as tg:\n"
        "          async for kind, q, number in self._receive:\n"
        "            keep = False\n"
        "            try:\n"
        "                payload = q.payload.to_bytes() if q.payload is not None else b\"\"\n"
        "                if kind == \"send_goal\":\n"
        "                    keep = True\n"
        "                    async def detached(q=q, payload=payload, number=number):\n"
        "                        try:\n"
        "                            await self._on_send_goal(q, payload, number)\n"
        "                        except Exception as exc:\n"
        "                            self.refuse(q, \"send_goal\", exc)\n"
        "                        finally:\n"
        "                            q.drop()\n"
        "                    tg.start_soon(detached)\n",
        ("tests/test_remote_wire.py::test_requests_apply_in_the_order_they_were_sent",),
    ),
    Mutant(
        "remote-outlives-its-arm",
        "the server keeps its liveliness token after the served arm closed: clients never learn",
        "arm_async/remote/_server_streams.py",
        "        self._stop()  # the arm closed (or failed): clients see the server go",
        "        pass",
        ("tests/test_remote_faults.py::test_when_the_served_arm_closes_its_clients_lose_the_server",),
    ),
    Mutant(
        "remote-withdraw-forgotten",
        "a start_move cancelled while waiting for acceptance leaves its goal running on the server",
        "arm_async/remote/_goals.py",
        "                self._link.send_cancel(goal_id)  # it may have been accepted meanwhile",
        "                pass",
        ("tests/test_remote_api.py::test_a_start_move_cancelled_before_acceptance_never_moves_the_arm",),
    ),
    Mutant(
        "remote-cancel-all-noop",
        "cancel_goal with no id cancels nothing",
        "arm_async/remote/_server_goals.py",
        "            goals = [g for g in self._goals.values() if not g.handle.done]",
        "            goals = []",
        ("tests/test_remote_cli.py::test_serve_then_call_echo_param_list_cancel",),
    ),
]

#: A remote cancel overtakes the queued requests.
CANCEL_PRIORITY = [
    # -- issue 21: the remote cancel priority path -----------------------------------------------
    Mutant(
        "remote-cancel-queued",
        "a remote cancel waits in the dispatcher's queue behind the goals that arrived before it",
        "arm_async/remote/server.py",
        '                if kind == "cancel_goal":\n',
        '                if False:\n',
        ("tests/test_remote_priority.py",),
    ),
    Mutant(
        "remote-cancel-all-spares-queued",
        "a cancel of every goal cancels the active ones but lets the goals still queued start after it",
        "arm_async/remote/_server_goals.py",
        "            self._canceled_below = self._arrivals",
        "            pass",
        ("tests/test_remote_priority.py",),
    ),
]
