"""``DeadlineScope``: a cancel scope cancelled at a sim-time deadline, whoever watches the clock.

``Arm.move_on_after`` (the stepping task's clock, ``arm_async._core.clock``) and
``RemoteArm.move_on_after`` (the joint states a client hears) differ only in how the deadline is
armed and disarmed; the scope, its cancellation and the ``TimeoutError`` of ``fail_*`` are here.
"""

from __future__ import annotations

from types import TracebackType
from typing import Self

import anyio

__all__ = ("DeadlineScope",)


class DeadlineScope:
    """Use it like anyio's ``move_on_after``/``fail_after``; with ``fail=True`` leaving the scope
    because of the deadline raises ``TimeoutError``. Subclasses arm the deadline in ``_arm`` and
    say in ``_disarm`` whether it fired."""

    __slots__ = ("_fail", "_scope")

    def __init__(self, *, fail: bool) -> None:
        self._fail = fail
        self._scope = anyio.CancelScope()

    def _deadline(self) -> float:
        raise NotImplementedError

    def _arm(self) -> None:
        raise NotImplementedError

    def _disarm(self) -> bool:
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<{type(self).__name__} deadline={self._deadline():.3f}s cancel_called={self.cancel_called}>"

    @property
    def cancel_called(self) -> bool:
        """Whether the scope was cancelled (by its deadline or by ``cancel()``)."""
        return self._scope.cancel_called

    @property
    def cancelled_caught(self) -> bool:
        """Whether the scope swallowed the cancellation it caused."""
        return self._scope.cancelled_caught

    def cancel(self) -> None:
        """Cancel the scope now."""
        self._scope.cancel()

    def __enter__(self) -> Self:
        self._scope.__enter__()
        self._arm()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> bool:
        fired = self._disarm()
        swallowed = bool(self._scope.__exit__(exc_type, exc, tb))
        if self._fail and fired and self._scope.cancelled_caught:
            raise TimeoutError(f"the sim-time deadline t={self._deadline():.3f} s passed")
        return swallowed
