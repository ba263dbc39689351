"""Parameter sets inside the start_move window: after the call took its parameters, before the
tick that plans the goal. Shared by the safety tests and the fuzzer."""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator, Mapping


@contextlib.contextmanager
def params_inside_the_window(arm, values: Mapping[str, object]) -> Iterator[None]:
    """Set ``values`` on ``arm.params`` inside the next ``start_move``'s window: after it took its
    parameters (it logs the request then: "GoToPositionRequest Received"), before the tick that
    plans the goal (the call has not yet returned). The goal must obey the parameters of the
    call, never these."""
    logger = logging.getLogger("arm_async.arm_mover")

    class Setter(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            if record.getMessage().startswith("GoToPositionRequest"):
                logger.removeHandler(self)
                arm.params.update(values)

    setter, level = Setter(), logger.level
    logger.setLevel(logging.INFO)
    logger.addHandler(setter)
    try:
        yield
    finally:
        logger.removeHandler(setter)
        logger.setLevel(level)
