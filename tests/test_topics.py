"""Topics: bounded drop-oldest queues, closing, unsubscribing, abandoned subscriptions."""

from __future__ import annotations

import gc

import anyio
import anyio.lowlevel
import pytest

from arm_async.topics import Topic

pytestmark = pytest.mark.anyio


async def test_a_full_queue_drops_its_oldest_items_only_for_that_subscriber() -> None:
    topic: Topic[int] = Topic("t")
    slow, fast = topic.subscribe(2), topic.subscribe(10)
    for i in range(5):
        topic.publish(i)
    assert [slow.receive_nowait() for _ in range(2)] == [3, 4] and slow.dropped == 3
    assert [await fast.receive() for _ in range(5)] == [0, 1, 2, 3, 4] and fast.dropped == 0
    assert topic.published == 5


async def test_close_ends_iteration_after_the_queue_drains() -> None:
    topic: Topic[int] = Topic("t")
    sub = topic.subscribe(5)
    topic.publish(1)
    topic.close()
    assert [x async for x in sub] == [1]
    late = topic.subscribe(1)
    with pytest.raises(anyio.EndOfStream):
        await late.receive()


async def test_a_waiting_receiver_is_woken_by_publish() -> None:
    topic: Topic[str] = Topic("t")
    got = []
    with anyio.fail_after(5):  # (a receiver never woken would hang here)
        async with anyio.create_task_group() as tg:
            async def receiver() -> None:
                async with topic.subscribe(1) as sub:
                    got.append(await sub.receive())

            tg.start_soon(receiver)
            await anyio.wait_all_tasks_blocked()
            topic.publish("hello")
    assert got == ["hello"]


async def test_unsubscribing_and_dropping_a_subscription_stop_delivery() -> None:
    topic: Topic[int] = Topic("t")
    sub = topic.subscribe(1)
    assert topic.subscribed
    await sub.aclose()
    assert not topic.subscribed
    abandoned = topic.subscribe(1)
    del abandoned
    gc.collect()
    assert not topic.subscribed  # nobody holds it: the camera would stop rendering


def test_queue_size_is_validated() -> None:
    topic: Topic[int] = Topic("t")
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="queue_size must be an int >= 1"):
            topic.subscribe(bad)  # type: ignore[arg-type]


async def test_several_receivers_share_a_subscription_and_all_end_at_close() -> None:
    topic: Topic[int] = Topic("t")
    sub = topic.subscribe(100)
    got: dict[str, list[int]] = {"a": [], "b": [], "c": []}

    async def receiver(name: str) -> None:
        async for item in sub:
            got[name].append(item)
            await anyio.lowlevel.checkpoint()

    with anyio.fail_after(5):  # a receiver that never ends would hang here: fail instead
        async with anyio.create_task_group() as tg:
            for name in got:
                tg.start_soon(receiver, name)
            await anyio.wait_all_tasks_blocked()
            for i in range(30):
                topic.publish(i)
                await anyio.lowlevel.checkpoint()
            await anyio.wait_all_tasks_blocked()
            topic.close()
    items = sorted(x for xs in got.values() for x in xs)
    assert items == list(range(30))  # each item to exactly one receiver
    assert all(got.values())  # and every receiver got some: they were all woken


async def test_closing_a_shared_subscription_ends_every_receiver() -> None:
    topic: Topic[int] = Topic("t")
    sub = topic.subscribe(1)
    ended = []

    async def receiver() -> None:
        with pytest.raises(anyio.EndOfStream):
            await sub.receive()
        ended.append(True)

    with anyio.fail_after(5):
        async with anyio.create_task_group() as tg:
            for _ in range(4):
                tg.start_soon(receiver)
            await anyio.wait_all_tasks_blocked()
            sub.close()
    assert ended == [True] * 4


async def test_a_cancelled_receiver_leaves_the_queue_of_waiters() -> None:
    topic: Topic[int] = Topic("t")
    sub = topic.subscribe(5)
    got = []
    doomed = anyio.CancelScope()
    with anyio.move_on_after(5):  # (an item lost into the void would leave "second" waiting)
        async with anyio.create_task_group() as tg:
            async def first() -> None:
                with doomed:
                    got.append(("first", await sub.receive()))

            async def second() -> None:
                got.append(("second", await sub.receive()))

            tg.start_soon(first)
            await anyio.wait_all_tasks_blocked()
            tg.start_soon(second)
            await anyio.wait_all_tasks_blocked()
            doomed.cancel()  # the longest waiter gives up ...
            await anyio.wait_all_tasks_blocked()
            topic.publish(7)  # ... so the item goes to the next one, not into the void
    assert got == [("second", 7)]
    assert not sub._waiters


async def test_an_item_handed_back_by_a_cancelled_receiver_is_the_oldest_and_a_full_queue_drops_it() -> None:
    topic: Topic[int] = Topic("t")
    sub = topic.subscribe(2)
    scope = anyio.CancelScope()
    async with anyio.create_task_group() as tg:
        async def receiver() -> None:
            with scope:
                await sub.receive()

        tg.start_soon(receiver)
        await anyio.wait_all_tasks_blocked()
        scope.cancel()  # the receiver is cancelled, but runs only later: meanwhile
        topic.publish(1)  # it is handed an item (it still waits, as far as the topic knows)
        topic.publish(2)  # and two newer items fill the queue
        topic.publish(3)
    assert [sub.receive_nowait(), sub.receive_nowait()] == [2, 3]  # drop-oldest: 1 is the one lost
    assert sub.dropped == 1


@pytest.mark.parametrize("seed", range(40))
async def test_receivers_cancelled_at_any_point_end_cleanly_and_lose_no_item(seed: int) -> None:
    """Many receivers of one subscription, each cancelled at a random point among publishes,
    closes and scheduling points (cancelled, then handed an item or closed before it runs again:
    the crash of issue 21's ``serve``): every task ends, no error but the cancel, and each item
    is received once, still queued, or counted as dropped."""
    import random

    rng = random.Random(seed)
    topic: Topic[int] = Topic("t")
    sub = topic.subscribe(rng.choice((1, 2, 5)))
    receivers = 8
    scopes = [anyio.CancelScope() for _ in range(receivers)]
    got: list[int] = []
    published = 0

    async def receiver(scope: anyio.CancelScope) -> None:
        with scope:
            async for item in sub:
                got.append(item)
                if rng.random() < 0.5:
                    await anyio.lowlevel.checkpoint()

    with anyio.fail_after(5):  # a receiver that never ends would hang here: fail instead
        async with anyio.create_task_group() as tg:
            for scope in scopes:
                tg.start_soon(receiver, scope)
            await anyio.wait_all_tasks_blocked()
            live = list(range(receivers))
            for _ in range(30):
                op = rng.random()
                if op < 0.3 and live:
                    scopes[live.pop(rng.randrange(len(live)))].cancel()  # it runs only later
                elif op < 0.8:
                    topic.publish(published)
                    published += 1
                elif op < 0.9:
                    await anyio.lowlevel.checkpoint()
                else:
                    await anyio.wait_all_tasks_blocked()
            for k in live[: rng.randrange(len(live) + 1)]:
                scopes[k].cancel()  # cancelled right before the end: no scheduling point between
            if rng.random() < 0.5:
                sub.close()
            else:
                topic.close()
    left = []
    while (item := sub.receive_nowait()) is not None:
        left.append(item)
    assert sorted(got + left) == sorted(set(got + left))  # nobody got an item twice
    assert len(got) + len(left) + sub.dropped == published
    assert not sub._waiters
