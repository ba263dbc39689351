"""Faults, with real processes: a client that dies mid-goal, a server that dies or freezes, ten
clients at once. Every check reads the served arm itself (its joint state, its goal events)."""

from __future__ import annotations

import json
import os
import signal
import time
from itertools import pairwise
from pathlib import Path

import anyio
import pytest
from remote_helpers import child, endpoint, served

from arm_async import ConnectionLost, GoalStatus
from arm_async.events import GoalChanged
from arm_async.remote import connect

pytestmark = pytest.mark.anyio

CHILD = str(Path(__file__).with_name("remote_child.py"))


class Goals:
    """An observer of the served arm: every goal status change, from the stepping task."""

    def __init__(self) -> None:
        self.changes: list[GoalChanged] = []

    def on_attach(self, *args: object) -> None:
        pass

    def on_event(self, event: object) -> None:
        if isinstance(event, GoalChanged):
            self.changes.append(event)

    def on_tick(self, *args: object) -> None:
        pass

    def final(self) -> dict[int, GoalChanged]:
        return {c.goal_id: c for c in self.changes if c.status.terminal}


async def readline(proc) -> str:
    line = await anyio.to_thread.run_sync(proc.stdout.readline)  # once per line a child prints
    assert line, proc.stderr.read()
    return line.strip()


def go(*procs) -> None:
    for proc in procs:
        proc.stdin.write("go\n")
        proc.stdin.flush()


@pytest.mark.parametrize("anyio_backend", ["asyncio", "trio"])
async def test_a_client_killed_mid_goal_has_its_goal_canceled_and_the_arm_brakes() -> None:
    async with served() as (arm, server):
        goals = Goals()
        arm.add_observer(goals)
        with child(CHILD, server.endpoints[0], "3.0", "3.0") as proc:
            assert await readline(proc) == "ready"
            go(proc)
            goal_id = int((await readline(proc)).split()[1])
            await arm.sleep(0.5)  # moving at speed now
            assert arm.joint_state.velocity[0] > 0.3
            os.killpg(proc.pid, signal.SIGKILL)
            killed = arm.time
            with anyio.fail_after(5):
                while goal_id not in goals.final():
                    await arm.sleep(0.02)
        end = goals.final()[goal_id]
        assert end.status is GoalStatus.CANCELED
        assert end.tick * arm.dt - killed < 1.5  # braked within about a second of the client's death
        await arm.sleep(0.2)
        assert max(abs(v) for v in arm.joint_state.velocity) <= 0.02 and arm.joint_state.position[0] < 2.0


async def drain(subscription) -> None:
    async for _ in subscription:
        pass


SERVER = ("-m", "arm_async.cli", "serve", "--no-camera", "--listen")


async def _lost_after(kill, seconds: float, *waits) -> list[float]:
    """Run each wait, then ``kill()``; return how long each took to raise ConnectionLost [s of wall time]."""
    took: list[float] = []
    start = time.perf_counter()

    async def one(wait) -> None:
        with pytest.raises(ConnectionLost):
            await wait()
        took.append(time.perf_counter() - start)

    with anyio.fail_after(seconds + 3):  # a hang fails here, well before pytest's timeout
        async with anyio.create_task_group() as tg:
            for wait in waits:
                tg.start_soon(one, wait)
            await anyio.sleep(0.3)  # every wait is waiting now
            start = time.perf_counter()
            kill()
    return took


@pytest.mark.parametrize("how", ["killed", "frozen"])
async def test_a_server_that_disappears_gives_every_client_connection_lost_within_2_s(how: str) -> None:
    ep = endpoint()
    with child(*SERVER, ep) as proc:
        assert (await readline(proc)).startswith("serving simple_arm")
        async with connect(ep) as arm:
            handle = await arm.start_move(3.0, 3.0)
            states = arm.joint_states()

            def kill() -> None:
                os.killpg(proc.pid, signal.SIGKILL if how == "killed" else signal.SIGSTOP)

            took = await _lost_after(
                kill, 2.0, handle.wait, lambda: drain(states), lambda: arm.sleep(60.0), lambda: arm.wait_until(1e5),
            )
            print(f"{how}: ConnectionLost after {max(took):.3f} s")
            assert len(took) == 4 and max(took) < 2.0, took
            with pytest.raises(ConnectionLost, match="went away"):  # and every later call, at once
                arm.command(0.0, 0.0)
            with pytest.raises(ConnectionLost):
                arm.params["max_velocity"] = 0.5
            with pytest.raises(ConnectionLost):
                await arm.start_move(0.0, 0.0)
        if how == "frozen":
            os.killpg(proc.pid, signal.SIGCONT)


@pytest.mark.parametrize("anyio_backend", ["trio"])
async def test_ten_clients_at_once_follow_the_preemption_rule_and_every_goal_gets_a_result() -> None:
    async with served() as (arm, server):
        goals = Goals()
        arm.add_observer(goals)
        targets = [(2.0 + 0.05 * i, 1.0 + 0.05 * i) for i in range(10)]
        procs = []
        with child(CHILD, server.endpoints[0], *map(str, targets[0])) as first:
            procs.append(first)
            others = [child(CHILD, server.endpoints[0], *map(str, t)) for t in targets[1:]]
            procs.extend(c.__enter__() for c in others)
            try:
                for proc in procs:
                    assert await readline(proc) == "ready"
                go(*procs)  # all at once
                lines = [await readline(p) for p in procs]
                results = [json.loads(await readline(p)) for p in procs]
            finally:
                for c in others:
                    c.__exit__(None, None, None)
        accepted = [int(line.split()[1]) for line in lines]
        assert sorted(accepted) == sorted(r["id"] for r in results)  # each client got its own goal's result
        assert len(set(accepted)) == 10
        # The rule: goals are accepted one after another; each one preempts the goal before it, so
        # every goal but the last accepted ends PREEMPTED naming its successor, and the last succeeds.
        order = sorted(results, key=lambda r: r["id"])
        for before, after in pairwise(order):
            assert before["status"] == "PREEMPTED" and before["message"] == f"preempted by goal #{after['id']}"
        assert order[-1]["status"] == "SUCCEEDED"
        final = goals.final()
        assert sorted(final) == sorted(accepted)  # the arm's own record: every goal ended, once
        assert {final[r["id"]].status.name for r in order[:-1]} == {"PREEMPTED"}
        assert arm.joint_state.position == pytest.approx(tuple(order[-1]["target"]), abs=0.01)


@pytest.mark.parametrize("anyio_backend", ["asyncio"])
async def test_when_the_served_arm_closes_its_clients_lose_the_server() -> None:
    async with served() as (arm, server), connect(server.endpoints[0]) as remote:
        handle = await remote.start_move(2.0, 2.0)
        states = remote.joint_states()
        await arm.aclose()  # the arm in the server's process ends: its goal is canceled, its physics stops
        assert (await handle.wait()).status is GoalStatus.CANCELED  # the goal's end still arrives
        with anyio.fail_after(2), pytest.raises(ConnectionLost, match="went away"):
            await drain(states)  # then the server withdraws
        with pytest.raises(ConnectionLost):
            remote.command(0.0, 0.0)


@pytest.mark.parametrize("anyio_backend", ["asyncio"])
async def test_the_server_withdraws_only_once_each_goals_end_is_answered(monkeypatch) -> None:
    """A goal's watcher that answers its end late (here 0.3 s after the goal ended, as a loaded
    machine may) still reaches the client: the server waits for it before it withdraws."""
    from arm_async.remote import _server_goals

    follow = _server_goals.GoalService._follow

    async def late(self, goal) -> None:
        await goal.handle.wait()
        await anyio.sleep(0.3)
        await follow(self, goal)

    monkeypatch.setattr(_server_goals.GoalService, "_follow", late)
    async with served() as (arm, server), connect(server.endpoints[0]) as remote:
        handle = await remote.start_move(2.0, 2.0)
        await arm.aclose()
        with anyio.fail_after(3):
            result = await handle.wait()  # not ConnectionLost: the server was still there
        assert result.status is GoalStatus.CANCELED


async def test_a_render_process_that_dies_ends_only_the_frames_of_every_client() -> None:
    from arm_async import RenderError

    async with served(camera=True) as (arm, server), connect(server.endpoints[0]) as remote:
        async with remote.frames() as frames:
            with anyio.fail_after(10):
                await frames.receive()
            os.kill(arm._core.camera.processes()[0].pid, signal.SIGKILL)  # the renderer dies
            with anyio.fail_after(10), pytest.raises(RenderError,
                                                     match="camera of simple_arm failed: the camera renderer stopped"):
                async for _ in frames:
                    pass
        with pytest.raises(RenderError):
            async with remote.frames() as again:  # the stream stays broken, and says why
                await again.receive()
        # The server, its arm and every other stream go on.
        result = await remote.safe_move(1.0, 1.0)
        assert result.succeeded
        assert arm.joint_state.position == pytest.approx((1.0, 1.0), abs=0.01)
        async with remote.joint_states() as states:
            with anyio.fail_after(2):
                assert (await states.receive()).position == pytest.approx((1.0, 1.0), abs=0.01)
        # A client that connects after the failure hears it too, within a repeat of the error.
        async with connect(server.endpoints[0]) as late, late.frames() as late_frames:
            with anyio.fail_after(5), pytest.raises(RenderError,
                                                    match="camera of simple_arm failed: the camera renderer stopped"):
                await late_frames.receive()
