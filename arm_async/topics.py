"""Publish/subscribe with bounded, drop-oldest queues: the lesson's ``queue_size``.

The publisher (the stepping task) never waits: ``Topic.publish`` is synchronous and, when a
subscriber's queue is full, drops that subscriber's oldest item. A stalled subscriber therefore
never slows the physics, and holds at most ``queue_size`` items.

A ``Subscription`` may be shared by several receiving tasks, like an anyio memory object stream:
each item goes to one receiver (handed straight to the one waiting longest, if any), and every
receiver ends when the topic (or the subscription) closes. Nothing here is global: two arms never
share state.
"""

from __future__ import annotations

import asyncio
import sys
import weakref
from collections import deque
from collections.abc import Callable
from typing import Generic, Protocol, TypeVar

import anyio

__all__ = ("Subscription", "Topic")

T = TypeVar("T")


class Topic(Generic[T]):
    """A named stream of items with any number of subscribers."""

    __slots__ = ("_closed", "_error", "_subs", "name", "published")

    def __init__(self, name: str) -> None:
        self.name = name
        # Weak references, in subscription order (delivery order is part of determinism): a
        # subscription nobody holds any more stops receiving, and stops the camera rendering.
        self._subs: list[weakref.ref[Subscription[T]]] = []
        self._closed = False
        self._error: BaseException | None = None
        self.published = 0
        """Items published so far."""

    @property
    def subscribed(self) -> bool:
        """Whether anybody listens (the camera renders only then)."""
        return bool(self._subs)

    @property
    def subscribers(self) -> int:
        """How many subscriptions are open."""
        return len(self._subs)

    @property
    def closed(self) -> bool:
        """Whether the topic has ended."""
        return self._closed

    def subscribe(self, queue_size: int) -> Subscription[T]:
        """A new subscription that keeps at most ``queue_size`` (>= 1) unread items."""
        if isinstance(queue_size, bool) or not isinstance(queue_size, int) or queue_size < 1:
            raise ValueError(f"queue_size must be an int >= 1, got {queue_size!r}")
        sub = self._new_subscription(queue_size)
        if self._closed:
            sub._closed = True
            sub._error = self._error
        else:
            self._subs.append(weakref.ref(sub, self._forget))
        return sub

    def _new_subscription(self, queue_size: int) -> Subscription[T]:
        """The subscription ``subscribe`` registers (a hook for topics with another kind)."""
        return Subscription(self, queue_size)

    def _forget(self, ref: weakref.ref[Subscription[T]]) -> None:
        try:
            self._subs.remove(ref)
        except ValueError:
            pass

    def publish(self, item: T) -> None:
        """Hand ``item`` to every subscriber without waiting (drops a full queue's oldest item)."""
        self.published += 1
        for ref in self._subs:
            sub = ref()
            if sub is not None:
                sub._push(item)

    def close(self, error: BaseException | None = None) -> None:
        """End the topic: every receiver's iteration stops once its queue is drained, or, with
        ``error``, raises ``error`` then (a stream that broke rather than ended)."""
        self._closed = True
        self._error = error
        subs, self._subs = self._subs, []
        for ref in subs:
            sub = ref()
            if sub is not None:
                sub._end(error)

    def _drop(self, sub: Subscription[T]) -> None:
        self._subs = [ref for ref in self._subs if ref() is not sub and ref() is not None]


class _Event(Protocol):
    def set(self) -> object: ...
    async def wait(self) -> object: ...


class _FutureEvent:
    """A one-shot event on asyncio: a bare future. Every reader of every item waits on one, and
    ``anyio.Event``'s backend look-up and wrapping cost a few µs more each time (measured: 100
    readers of a topic, 4.6 → 3 µs per item delivered)."""

    __slots__ = ("_future",)

    def __init__(self, loop: asyncio.AbstractEventLoop) -> None:
        self._future: asyncio.Future[None] = loop.create_future()

    def set(self) -> None:
        if not self._future.done():  # (a cancelled wait cancelled it)
            self._future.set_result(None)

    async def wait(self) -> None:
        await self._future


def _events() -> Callable[[], _Event]:
    """What makes a waiter's event in the event loop running now."""
    trio = sys.modules.get("trio")
    if trio is not None and trio.lowlevel.in_trio_run():
        event: Callable[[], _Event] = trio.Event
        return event
    loop = asyncio.get_running_loop()  # (any asyncio loop makes futures: create_future)
    return lambda: _FutureEvent(loop)


class _Waiter(Generic[T]):
    __slots__ = ("event", "has_item", "item", "queued")

    def __init__(self, event: _Event) -> None:
        self.event = event
        self.has_item = False
        self.item: T | None = None
        self.queued = True
        """Whether it is still in its subscription's queue of waiters (nobody has woken it). The
        event cannot tell: on asyncio a cancelled wait cancels the future, so a waiter woken
        after that (handed an item, or ended) has an event that never reads as set."""


class Subscription(Generic[T]):
    """An async iterator over a topic's items; ``async with`` (or ``aclose``) unsubscribes.

    Iteration ends when the topic closes. ``dropped`` counts items lost to a full queue.
    """

    __slots__ = ("__weakref__", "_closed", "_error", "_events", "_queue", "_topic", "_waiters", "dropped")

    def __init__(self, topic: Topic[T], queue_size: int) -> None:
        self._topic = topic
        self._events: Callable[[], _Event] | None = None  # (looked up at the first wait)
        self._queue: deque[T] = deque(maxlen=queue_size)
        self._waiters: deque[_Waiter[T]] = deque()
        self._closed = False
        self._error: BaseException | None = None
        self.dropped = 0

    def __repr__(self) -> str:
        state = "closed" if self._closed else "open"
        return f"<Subscription {self._topic.name!r} {state} queued={len(self._queue)} dropped={self.dropped}>"

    @property
    def closed(self) -> bool:
        """Whether no more items will arrive (the queue may still hold some)."""
        return self._closed

    def _push(self, item: T) -> None:
        if self._waiters:
            self._hand(item)
            return
        q = self._queue
        if len(q) == q.maxlen:
            self.dropped += 1
        q.append(item)

    def _hand(self, item: T) -> None:
        waiter = self._waiters.popleft()
        waiter.item, waiter.has_item, waiter.queued = item, True, False
        waiter.event.set()

    def _end(self, error: BaseException | None = None) -> None:
        self._closed = True
        if error is not None:
            self._error = error
        waiters, self._waiters = self._waiters, deque()
        for waiter in waiters:
            waiter.queued = False
            waiter.event.set()

    def receive_nowait(self) -> T | None:
        """The oldest unread item, or None when there is none."""
        return self._queue.popleft() if self._queue else None

    async def receive(self) -> T:
        """Wait for the next item; raises ``anyio.EndOfStream`` once the topic has closed (or the
        error it closed with, e.g. ``RenderError`` when the camera's renderer failed)."""
        if self._queue:
            return self._queue.popleft()
        if self._closed:
            raise self._error or anyio.EndOfStream
        events = self._events
        if events is None:
            events = self._events = _events()
        waiter: _Waiter[T] = _Waiter(events())
        self._waiters.append(waiter)
        try:
            await waiter.event.wait()
        except BaseException:
            if waiter.has_item:  # handed an item, then cancelled before taking it: pass it on
                if self._waiters:
                    self._hand(waiter.item)  # type: ignore[arg-type]
                elif len(self._queue) == self._queue.maxlen:
                    self.dropped += 1  # newer items filled the queue meanwhile: this is the oldest
                else:
                    self._queue.appendleft(waiter.item)  # type: ignore[arg-type]
            elif waiter.queued:  # (not when the subscription ended meanwhile: it let go of it)
                self._waiters.remove(waiter)
            raise
        if waiter.has_item:
            return waiter.item  # type: ignore[return-value]
        raise self._error or anyio.EndOfStream  # woken by the end of the subscription

    def __aiter__(self) -> Subscription[T]:
        return self

    async def __anext__(self) -> T:
        try:
            return await self.receive()
        except anyio.EndOfStream:
            raise StopAsyncIteration from None

    def close(self) -> None:
        """Unsubscribe (synchronous, idempotent); every waiting receiver ends."""
        self._topic._drop(self)
        self._end()

    async def aclose(self) -> None:
        """Unsubscribe."""
        self.close()

    async def __aenter__(self) -> Subscription[T]:
        return self

    async def __aexit__(self, *exc: object) -> None:
        self.close()
