"""The payloads of the two requests beside the action: ``command`` (a streamed position target) and
``_sim/sleep`` (a wait for the served arm's sim time), and the **Stamp** each is answered with.
"""

from __future__ import annotations

from collections.abc import Mapping

from ..errors import ProtocolError
from .codec import dump, load, number, target

__all__ = ("decode_command", "decode_sleep", "decode_stamp", "encode_command", "encode_sleep", "encode_stamp")


def encode_command(target: tuple[float, ...] | Mapping[str, float]) -> bytes:
    return dump({"target": dict(target) if isinstance(target, Mapping) else list(target)})


def decode_command(payload: bytes) -> tuple[float, ...] | dict[str, float]:
    return target(load(payload, "command", ("target",))["target"])


def encode_sleep(seconds: float | None = None, until: float | None = None) -> bytes:
    return dump({"seconds": seconds} if until is None else {"until": until})


def decode_sleep(payload: bytes) -> tuple[str, float]:
    """("seconds" or "until", value [s])."""
    obj = load(payload, "sleep", (), ("seconds", "until"))
    if len(obj) != 1:
        raise ProtocolError("sleep needs exactly one of seconds, until")
    (kind, value), = obj.items()
    return kind, number(kind, value)


def encode_stamp(stamp: float) -> bytes:
    return dump({"stamp": stamp})


def decode_stamp(payload: bytes, what: str) -> float:
    return number("stamp", load(payload, what, ("stamp",))["stamp"])
