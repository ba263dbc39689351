"""The payloads of the served arm's parameters: their values (``get_parameters``, the atomic
``set_parameters``, the parameter events) and their specs (ranges, units, docs: part of ``Info``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ...params import ParamSpec, Value
from ..errors import ProtocolError
from .codec import dump, flag, integer, load, number, numbers, text

__all__ = (
    "decode_parameters",
    "decode_set_parameters",
    "decode_specs",
    "decode_values",
    "encode_parameters",
    "encode_set_parameters",
    "encode_specs",
    "encode_values",
)


def encode_values(values: Mapping[str, Value]) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}


def decode_values(obj: object) -> dict[str, Value]:
    """Parameter values: numbers, or lists of numbers for per-joint parameters."""
    if not isinstance(obj, dict) or len(obj) > 1024:
        raise ProtocolError("values must be an object of parameters")
    out: dict[str, Value] = {}
    for k, v in obj.items():
        name = text("parameter name", k, 256)
        out[name] = numbers(name, v) if isinstance(v, list) else number(name, v)
    return out


def encode_set_parameters(values: Mapping[str, Value]) -> bytes:
    return dump({"values": encode_values(values)})


def decode_set_parameters(payload: bytes) -> dict[str, Value]:
    return decode_values(load(payload, "set_parameters_atomically", ("values",))["values"])


def encode_parameters(values: Mapping[str, Value], revision: int, stamp: float) -> bytes:
    """The reply of get/set_parameters, and a parameter event."""
    return dump({"values": encode_values(values), "revision": revision, "stamp": stamp})


def decode_parameters(payload: bytes, what: str = "parameters") -> tuple[dict[str, Value], int, float]:
    obj = load(payload, what, ("values", "revision", "stamp"))
    return decode_values(obj["values"]), integer("revision", obj["revision"]), number("stamp", obj["stamp"])


def encode_specs(specs: Mapping[str, ParamSpec]) -> dict[str, Any]:
    return {k: {"default": list(s.default) if isinstance(s.default, tuple) else s.default, "unit": s.unit,
                "low": s.low, "high": s.high, "doc": s.doc, "per_joint": s.per_joint, "source": s.source,
                "highs": None if s.highs is None else list(s.highs)} for k, s in specs.items()}


def decode_specs(obj: object) -> dict[str, ParamSpec]:
    if not isinstance(obj, dict) or not obj or len(obj) > 1024:
        raise ProtocolError("params must be an object of parameter specs")
    out = {}
    for k, s in obj.items():
        required = {"default", "unit", "low", "high", "doc", "per_joint"}
        if not isinstance(s, dict) or not required <= set(s) <= required | {"source", "highs"}:
            raise ProtocolError(f"the spec of {k!r} must have default, unit, low, high, doc, per_joint "
                                "(and may have source, highs)")
        default, highs = s["default"], s.get("highs")
        out[text("parameter name", k, 256)] = ParamSpec(
            numbers("default", default) if isinstance(default, list) else number("default", default),
            text("unit", s["unit"], 64), number("low", s["low"]), number("high", s["high"]), text("doc", s["doc"]),
            flag("per_joint", s["per_joint"]), text("source", s.get("source", ""), 1024),
            None if highs is None else numbers("highs", highs),
        )
    return out
