"""The codec of the wire: payloads as versioned JSON objects, the checks of their fields, and error replies.

``dump`` makes a payload of an object (compact UTF-8 JSON, ``"v": WIRE_VERSION`` added, NaN and
infinities refused); ``load`` checks a payload's size, encoding, version and field names and returns
its object. The field checks (``number``, ``numbers``, ``text``, ``ident``, ``flag``, ``integer``,
``target``) each check one value and raise ``ProtocolError`` naming it: the payload schemas
(``keys``, ``sensors``, ``action``, ``requests``, ``params``, ``info``) are made of them.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from typing import Any

from trajectories.validate import number as validate_number

from ..errors import ProtocolError

__all__ = (
    "ERRORS",
    "MAX_REQUEST",
    "WIRE_VERSION",
    "decode_empty",
    "decode_error",
    "dump",
    "encode_error",
    "error_name",
    "flag",
    "ident",
    "integer",
    "load",
    "number",
    "numbers",
    "target",
    "text",
)

#: The version of every payload of the wire; a payload of another version is refused (``ProtocolError``).
WIRE_VERSION = 1
#: Largest control payload accepted [bytes] (goals, cancels, commands, parameters, sleeps).
MAX_REQUEST = 64 * 1024

_ID = re.compile(r"[0-9a-f]{32}")


# -- JSON envelope -------------------------------------------------------------------------------


def _refuse_constant(name: str) -> None:
    raise ProtocolError(f"{name} is not a JSON number: every number must be finite")


def dump(obj: Mapping[str, Any]) -> bytes:
    """A payload: ``obj`` with ``"v"`` as compact UTF-8 JSON (NaN and infinities refused)."""
    try:
        return json.dumps({"v": WIRE_VERSION, **obj}, separators=(",", ":"), allow_nan=False).encode()
    except ValueError as exc:
        raise ProtocolError(f"cannot encode a non-finite number: {exc}") from None


def load(payload: bytes, what: str, required: tuple[str, ...] = (), optional: tuple[str, ...] = (),
         limit: int = MAX_REQUEST) -> dict[str, Any]:
    """The JSON object of ``payload`` (a ``what``), after checking size, version and field names."""
    if len(payload) > limit:
        raise ProtocolError(f"{what}: {len(payload)} bytes is more than the {limit}-byte limit")
    try:
        text = payload.decode("utf-8")
    except UnicodeDecodeError:
        raise ProtocolError(f"{what}: the payload is not UTF-8 JSON") from None
    try:
        obj = json.loads(text, parse_constant=_refuse_constant)
    except ProtocolError as exc:
        raise ProtocolError(f"{what}: {exc}") from None
    except (ValueError, RecursionError) as exc:
        raise ProtocolError(f"{what}: not valid JSON ({str(exc)[:80]})") from None
    if not isinstance(obj, dict):
        raise ProtocolError(f"{what}: must be a JSON object, got {type(obj).__name__}")
    version = obj.pop("v", None)
    if type(version) is not int or version != WIRE_VERSION:
        raise ProtocolError(f"{what}: wire version {version!r} is not spoken here (this side speaks v{WIRE_VERSION})")
    missing = [k for k in required if k not in obj]
    if missing:
        raise ProtocolError(f"{what}: missing field(s) {', '.join(missing)}")
    unknown = [k for k in obj if k not in required and k not in optional]
    if unknown:
        fields = ", ".join(("v", *required, *optional))
        raise ProtocolError(f"{what}: unknown field(s) {', '.join(map(repr, unknown))}; the fields are {fields}")
    return obj


def number(what: str, value: object) -> float:
    """A JSON number, finite (an int, a float; not a bool): ``trajectories.validate.number``, the
    one rule that checks every number, unbounded, raising ``ProtocolError``."""
    return validate_number(what, value, error=ProtocolError)


def numbers(what: str, value: object, n: int | None = None, limit: int = 64) -> tuple[float, ...]:
    """A JSON list of at most ``limit`` finite numbers (exactly ``n`` when given)."""
    if not isinstance(value, list):
        raise ProtocolError(f"{what} must be a list of numbers, got {type(value).__name__}")
    if len(value) > limit or (n is not None and len(value) != n):
        expected = f"{n}" if n is not None else f"at most {limit}"
        raise ProtocolError(f"{what} must have {expected} values, got {len(value)}")
    return tuple(number(f"{what}[{i}]", x) for i, x in enumerate(value))


def text(what: str, value: object, limit: int = 4096) -> str:
    """A JSON string of at most ``limit`` characters."""
    if not isinstance(value, str) or len(value) > limit:
        raise ProtocolError(f"{what} must be a string of at most {limit} characters, got {value!r:.60}")
    return value


def ident(what: str, value: object) -> str:
    """A goal or client id: 32 lowercase hex digits (a UUID, as ROS 2's ``unique_identifier_msgs/UUID``)."""
    if not isinstance(value, str) or not _ID.fullmatch(value):
        raise ProtocolError(f"{what} must be 32 lowercase hex digits (a UUID), got {value!r:.60}")
    return value


def flag(what: str, value: object) -> bool:
    """A JSON boolean."""
    if not isinstance(value, bool):
        raise ProtocolError(f"{what} must be true or false, got {value!r}")
    return value


def integer(what: str, value: object, low: int = 0, high: int = 2**63) -> int:
    """A JSON integer in [``low``, ``high``] (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ProtocolError(f"{what} must be an integer in [{low}, {high}], got {value!r:.40}")
    return value


def target(value: object) -> tuple[float, ...] | dict[str, float]:
    """A goal's or command's target: a list (joint order) or an object by joint name."""
    if isinstance(value, dict):
        if len(value) > 64:
            raise ProtocolError(f"target names {len(value)} joints, more than 64")
        return {text("target joint name", k, 256): number(f"target[{k!r}]", x) for k, x in value.items()}
    return numbers("target", value)


def decode_empty(payload: bytes, what: str) -> None:
    """A request without fields (``{"v": 1}``)."""
    load(payload, what)


# -- errors --------------------------------------------------------------------------------------

#: The error names an error reply may carry, and the class each stands for on the client.
ERRORS = (
    "GoalRejected", "InvalidCommand", "ParameterError", "ArmClosed", "SimulationError", "ProtocolError",
    "UnknownGoal", "Busy", "ArmError", "ValueError",
)


def error_name(exc: BaseException) -> str:
    """The name an error reply carries for ``exc`` (its class, or its nearest listed base)."""
    for cls in type(exc).__mro__:
        if cls.__name__ in ERRORS and cls.__module__.startswith(("arm_async", "trajectories", "builtins")):
            return cls.__name__
    return "ArmError"


def encode_error(name: str, message: str) -> bytes:
    return dump({"error": name, "message": message[:4096]})


def decode_error(payload: bytes) -> tuple[str, str]:
    """(name, message) of an error reply; a reply that is not ours is a ``ProtocolError`` by name."""
    try:
        obj = load(payload, "error reply", ("error", "message"))
        return text("error", obj["error"], 64), text("message", obj["message"])
    except ProtocolError:
        shown = payload[:200].decode("utf-8", "replace")
        return "ProtocolError", f"the server replied with an error that is not arm_async's: {shown!r}"
