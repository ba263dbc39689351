"""RIHS01 type hashes (REP 2016): what rmw_zenoh puts in every key expression and liveliness token.

A type's hash is ``RIHS01_`` + the lowercase hex SHA-256 of the canonical JSON of its type
description: the type's own individual description and those of every type it refers to,
transitively, sorted by name (``referenced_type_descriptions``). An individual description is
``{"type_name": ..., "fields": [{"name": ..., "type": {"type_id": ..., "capacity": ...,
"string_capacity": ..., "nested_type_name": ...}}, ...]}``, the field ``default_value`` removed
before hashing. The JSON is Python's ``json.dumps`` with ``separators=(", ", ": ")``,
``ensure_ascii=True``, keys in that order. Source: ``rosidl_generator_type_description/__init__.py``
(rosidl 4.6.6, Jazzy: ``calculate_type_hash``, ``extract_full_type_description``,
``serialize_field_type``) and the field type ids of ``type_description_interfaces/msg/FieldType``.

Services and actions are hashed from the descriptions rosidl makes for them (``idl.parse_srv``,
``idl.parse_action``): a service ``X`` has the fields ``request_message``, ``response_message``,
``event_message``; an action has ``goal`` ... ``feedback_message``. A ``.msg`` ``char`` is rosidl's
``uint8`` (type id 3) and ``byte`` its ``octet`` (``FIELD_TYPE_BYTE``, 16): rosidl_adapter's
``MSG_TYPE_TO_IDL``.
"""

from __future__ import annotations

import functools
import hashlib
import json
from typing import Any

from .idl import FieldType, Registry, Struct
from .msgs import REGISTRY

__all__ = ("FIELD_TYPE_IDS", "description", "field_type_id", "individual", "rihs01", "type_hash")

#: ``type_description_interfaces/msg/FieldType``: the id of each single value type. An array adds
#: 48, a bounded sequence 96, an unbounded sequence 144.
FIELD_TYPE_IDS = {
    "nested": 1,
    "int8": 2, "uint8": 3, "int16": 4, "uint16": 5, "int32": 6, "uint32": 7, "int64": 8, "uint64": 9,
    "float32": 10, "float64": 11,
    "char": 3,  # rosidl_adapter: a .msg char is an IDL uint8 (FIELD_TYPE_CHAR, 13, is never made from a .msg)
    "bool": 15,
    "byte": 16,
    "string": 17,
    "bounded_string": 21,
}
_SUFFIX = {"single": 0, "array": 48, "bounded": 96, "sequence": 144}


def field_type_id(t: FieldType) -> int:
    """The ``FieldType`` id of a field type (e.g. 161 for ``string[]``, 49 for ``Time[2]``)."""
    if t.nested:
        base = FIELD_TYPE_IDS["nested"]
    elif t.base == "string" and t.string_bound:
        base = FIELD_TYPE_IDS["bounded_string"]
    else:
        base = FIELD_TYPE_IDS[t.base]
    return base + _SUFFIX[t.kind]


def individual(struct: Struct) -> dict[str, Any]:
    """The individual type description of ``struct``, as hashed (no ``default_value``)."""
    return {
        "type_name": struct.name,
        "fields": [
            {
                "name": f.name,
                "type": {
                    "type_id": field_type_id(f.type),
                    "capacity": f.type.size if f.type.kind in ("array", "bounded") else 0,
                    "string_capacity": f.type.string_bound,
                    "nested_type_name": f.type.base if f.type.nested else "",
                },
            }
            for f in struct.fields
        ],
    }


def description(name: str, registry: Registry = REGISTRY) -> dict[str, Any]:
    """The full type description of ``name``: its own and every referenced one, sorted by name."""
    top = registry[name]
    seen: set[str] = set()
    queue = [f.type.base for f in top.fields if f.type.nested]
    while queue:
        ref = queue.pop()
        if ref not in seen:
            seen.add(ref)
            queue.extend(f.type.base for f in registry[ref].fields if f.type.nested)
    return {
        "type_description": individual(top),
        "referenced_type_descriptions": [individual(registry[ref]) for ref in sorted(seen)],
    }


def rihs01(full_description: dict[str, Any]) -> str:
    """``RIHS01_<sha256 hex>`` of a full type description (as ``description`` makes it)."""
    text = json.dumps(full_description, ensure_ascii=True, allow_nan=False, indent=None, separators=(", ", ": "),
                      sort_keys=False)
    return "RIHS01_" + hashlib.sha256(text.encode("utf-8")).hexdigest()


@functools.cache
def _hash(name: str) -> str:
    return rihs01(description(name))


def type_hash(name: str, registry: Registry = REGISTRY) -> str:
    """The RIHS01 hash of the type ``name`` (a message, a service or an action, by full name:
    ``sensor_msgs/msg/JointState``, ``simple_arm/srv/GoToPosition``, ...)."""
    if registry is REGISTRY:
        return _hash(name)
    return rihs01(description(name, registry))
