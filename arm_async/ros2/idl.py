"""Message definitions as data: the ``.msg`` / ``.srv`` / ``.action`` text of ROS 2, parsed.

A definition is a ``Struct``: a full type name (``sensor_msgs/msg/JointState``), its ``Field``\\ s in
order and its ``Constant``\\ s. ``parse_msg`` reads a ``.msg`` text; ``parse_srv`` and
``parse_action`` read a ``.srv`` / ``.action`` text and make every type rosidl derives from it, as
``rosidl_parser.definition.Service`` and ``.Action`` (Jazzy, rosidl 4.6) define them:

* a service ``pkg/srv/X`` has ``X_Request``, ``X_Response`` and ``X_Event`` (``info:
  service_msgs/msg/ServiceEventInfo``, ``request: X_Request[<=1]``, ``response: X_Response[<=1]``),
  and is itself described by three fields ``request_message``, ``response_message``,
  ``event_message`` (``rosidl_generator_type_description.add_srv``);
* an action ``pkg/action/X`` has ``X_Goal``, ``X_Result``, ``X_Feedback``, the services
  ``X_SendGoal`` (request ``goal_id: unique_identifier_msgs/msg/UUID``, ``goal: X_Goal``; response
  ``accepted: bool``, ``stamp: builtin_interfaces/msg/Time``) and ``X_GetResult`` (request
  ``goal_id``; response ``status: int8``, ``result: X_Result``), and ``X_FeedbackMessage``
  (``goal_id``, ``feedback: X_Feedback``); it is described by the fields ``goal``, ``result``,
  ``feedback``, ``send_goal_service``, ``get_result_service``, ``feedback_message`` (``add_action``).

The ``.msg`` grammar is rosidl_adapter's: ``type name [default]`` or ``type NAME=value``, ``#``
starts a comment; ``type`` is a primitive, ``string<=N``, ``Name`` (same package), ``pkg/Name`` or
``pkg/msg/Name``, followed by ``[N]`` (array), ``[<=N]`` (bounded sequence) or ``[]`` (sequence).
A struct with no field gets rosidl_adapter's ``uint8 structure_needs_at_least_one_member``, on the
wire and in its type hash alike. Default values are read and kept only as text (they are not hashed
and encoding fills absent fields with zeros, not defaults).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Literal

from .errors import DefinitionError

__all__ = (
    "EMPTY_MEMBER",
    "PRIMITIVES",
    "Constant",
    "Field",
    "FieldType",
    "Kind",
    "Registry",
    "Role",
    "Struct",
    "parse_action",
    "parse_msg",
    "parse_srv",
)

#: The primitive types of a ``.msg`` file (``char`` is rosidl's ``uint8``, ``byte`` its ``octet``).
PRIMITIVES = frozenset({
    "bool", "byte", "char", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64",
    "float32", "float64", "string",
})
#: The member rosidl_adapter gives a struct that has none (``rosidl_parser.definition``).
EMPTY_MEMBER = "structure_needs_at_least_one_member"

Kind = Literal["single", "array", "bounded", "sequence"]
Role = Literal["message", "service", "action"]

_TYPE = re.compile(
    r"(?P<base>[A-Za-z][A-Za-z0-9_]*(?:/[A-Za-z][A-Za-z0-9_]*){0,2})"
    r"(?:<=(?P<sbound>[0-9]+))?"
    r"(?:\[(?P<le><=)?(?P<size>[0-9]*)\])?"
)
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_FULL = re.compile(r"[A-Za-z][A-Za-z0-9_]*/(msg|srv|action)/[A-Za-z][A-Za-z0-9_]*")


@dataclass(frozen=True)
class FieldType:
    """A field's type: ``base`` (a primitive name or a full nested type name such as
    ``builtin_interfaces/msg/Time``), ``kind`` with its ``size`` (array length or sequence bound;
    0 for a single value or an unbounded sequence) and ``string_bound`` (``string<=N``, 0: none)."""

    base: str
    kind: Kind = "single"
    size: int = 0
    string_bound: int = 0

    @property
    def nested(self) -> bool:
        """Whether ``base`` is a message type rather than a primitive."""
        return self.base not in PRIMITIVES


@dataclass(frozen=True)
class Field:
    """One member of a struct: its ``name``, ``type`` and default value text (``""``: none)."""

    name: str
    type: FieldType
    default: str = ""


@dataclass(frozen=True)
class Constant:
    """A constant of a definition (``uint8 PARAMETER_BOOL=1``): its primitive type and value."""

    name: str
    base: str
    value: bool | int | float | str


@dataclass(frozen=True)
class Struct:
    """A definition: ``name`` (``pkg/msg/Name``), ``fields`` in wire order, ``constants``; ``role``
    is ``"message"`` for what goes on the wire, ``"service"`` / ``"action"`` for the descriptions
    rosidl hashes for a service or an action (their fields name the types they are made of)."""

    name: str
    fields: tuple[Field, ...]
    constants: tuple[Constant, ...] = ()
    role: Role = "message"

    def constant(self, name: str) -> bool | int | float | str:
        """The value of the constant ``name``."""
        for c in self.constants:
            if c.name == name:
                return c.value
        raise DefinitionError(f"{self.name} has no constant {name!r}; it has {[c.name for c in self.constants]}")


@dataclass
class Registry:
    """Definitions by full type name; ``add`` checks that every nested type it names is known."""

    structs: dict[str, Struct] = field(default_factory=dict)

    def add(self, *structs: Struct | Iterable[Struct]) -> None:
        """Add definitions (or iterables of them), each after the types it uses."""
        for item in structs:
            for s in (item,) if isinstance(item, Struct) else item:
                for f in s.fields:
                    if f.type.nested and f.type.base not in self.structs and f.type.base != s.name:
                        raise DefinitionError(f"{s.name}.{f.name}: type {f.type.base} is not defined; add it first")
                self.structs[s.name] = s

    def __getitem__(self, name: str) -> Struct:
        try:
            return self.structs[name]
        except KeyError:
            raise DefinitionError(f"unknown type {name!r}: names are full, like 'sensor_msgs/msg/JointState'") from None

    def __contains__(self, name: object) -> bool:
        return name in self.structs

    def names(self) -> list[str]:
        """Every type name, sorted."""
        return sorted(self.structs)


def _resolve(base: str, package: str, where: str) -> str:
    if base in PRIMITIVES:
        return base
    parts = base.split("/")
    if len(parts) == 1:
        return f"{package}/msg/{base}"
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    if _FULL.fullmatch(base):
        return base
    raise DefinitionError(f"{where}: type {base!r} is not 'Name', 'pkg/Name' or 'pkg/msg/Name'")


def _constant_value(base: str, text: str, where: str) -> bool | int | float | str:
    try:
        if base == "bool":
            if text.lower() not in ("true", "false", "1", "0"):
                raise ValueError(text)
            return text.lower() in ("true", "1")
        if base in ("float32", "float64"):
            return float(text)
        if base == "string":
            return text.strip("\"'")
        return int(text, 0)
    except ValueError:
        raise DefinitionError(f"{where}: {text!r} is not a {base} constant") from None


def _parse_type(token: str, package: str, where: str) -> FieldType:
    m = _TYPE.fullmatch(token)
    if m is None:
        raise DefinitionError(f"{where}: cannot read the type {token!r}")
    base = _resolve(m["base"], package, where)
    sbound = int(m["sbound"]) if m["sbound"] else 0
    if sbound and base != "string":
        raise DefinitionError(f"{where}: only string takes a bound (<=N), not {base}")
    kind: Kind = "single"
    size = 0
    if token.endswith("]"):
        if m["le"]:
            kind, size = "bounded", int(m["size"] or "0")
            if size == 0:
                raise DefinitionError(f"{where}: a bounded sequence needs its bound, e.g. [<=3]")
        elif m["size"]:
            kind, size = "array", int(m["size"])
            if size == 0:
                raise DefinitionError(f"{where}: an array of length 0")
        else:
            kind = "sequence"
    return FieldType(base, kind, size, sbound)


def parse_msg(name: str, text: str) -> Struct:
    """The ``Struct`` of the ``.msg`` text ``text`` for the type ``name`` (``pkg/msg/Name``)."""
    if not _FULL.fullmatch(name):
        raise DefinitionError(f"a type name is 'pkg/msg/Name', got {name!r}")
    package = name.split("/")[0]
    fields: list[Field] = []
    constants: list[Constant] = []
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        where = f"{name} line {number}"
        type_token, _, rest = line.partition(" ")
        rest = rest.strip()
        ftype = _parse_type(type_token, package, where)
        if re.match(r"[A-Za-z0-9_]+\s*=", rest):
            cname, _, value = rest.partition("=")
            cname = cname.strip()
            if ftype.nested or ftype.kind != "single" or not _NAME.fullmatch(cname):
                raise DefinitionError(f"{where}: a constant is 'primitive NAME=value', got {line!r}")
            constants.append(Constant(cname, ftype.base, _constant_value(ftype.base, value.strip(), where)))
            continue
        fname, _, default = rest.partition(" ")
        if not _NAME.fullmatch(fname):
            raise DefinitionError(f"{where}: {fname!r} is not a field name")
        if any(f.name == fname for f in fields):
            raise DefinitionError(f"{where}: field {fname!r} twice")
        fields.append(Field(fname, ftype, default.strip()))
    if not fields:
        fields.append(Field(EMPTY_MEMBER, FieldType("uint8")))
    return Struct(name, tuple(fields), tuple(constants))


def _split(text: str, parts: int, what: str) -> list[str]:
    chunks = re.split(r"^---\s*$", text, flags=re.MULTILINE)
    if len(chunks) != parts:
        raise DefinitionError(f"{what}: expected {parts} parts separated by '---', got {len(chunks)}")
    return chunks


def _service(name: str, request: Struct, response: Struct) -> tuple[Struct, ...]:
    event = Struct(f"{name}_Event", (
        Field("info", FieldType("service_msgs/msg/ServiceEventInfo")),
        Field("request", FieldType(request.name, "bounded", 1)),
        Field("response", FieldType(response.name, "bounded", 1)),
    ))
    service = Struct(name, (
        Field("request_message", FieldType(request.name)),
        Field("response_message", FieldType(response.name)),
        Field("event_message", FieldType(event.name)),
    ), role="service")
    return request, response, event, service


def parse_srv(name: str, text: str) -> tuple[Struct, ...]:
    """The types of the ``.srv`` text for ``name`` (``pkg/srv/X``): ``X_Request``, ``X_Response``,
    ``X_Event`` and the service's own description ``X`` (last), in the order to register them."""
    if name.split("/")[1:2] != ["srv"] or not _FULL.fullmatch(name):
        raise DefinitionError(f"a service name is 'pkg/srv/Name', got {name!r}")
    req, resp = _split(text, 2, name)
    return _service(name, _msg_in(f"{name}_Request", req), _msg_in(f"{name}_Response", resp))


def _msg_in(name: str, text: str) -> Struct:
    """``parse_msg`` for a part of a service or an action: nested names resolve in ``pkg/msg``."""
    package, _, base = name.split("/")
    s = parse_msg(f"{package}/msg/{base}", text)
    return Struct(name, s.fields, s.constants)


def parse_action(name: str, text: str) -> tuple[Struct, ...]:
    """The types of the ``.action`` text for ``name`` (``pkg/action/X``), in the order to register
    them: goal, result, feedback, the two services' parts, the feedback message, then ``X``."""
    if name.split("/")[1:2] != ["action"] or not _FULL.fullmatch(name):
        raise DefinitionError(f"an action name is 'pkg/action/Name', got {name!r}")
    goal_t, result_t, feedback_t = _split(text, 3, name)
    goal, result, feedback = (_msg_in(f"{name}_{part}", t) for part, t in
                              (("Goal", goal_t), ("Result", result_t), ("Feedback", feedback_t)))
    uuid = FieldType("unique_identifier_msgs/msg/UUID")
    send_goal = _service(
        f"{name}_SendGoal",
        Struct(f"{name}_SendGoal_Request", (Field("goal_id", uuid), Field("goal", FieldType(goal.name)))),
        Struct(f"{name}_SendGoal_Response", (Field("accepted", FieldType("bool")),
                                             Field("stamp", FieldType("builtin_interfaces/msg/Time")))),
    )
    get_result = _service(
        f"{name}_GetResult",
        Struct(f"{name}_GetResult_Request", (Field("goal_id", uuid),)),
        Struct(f"{name}_GetResult_Response", (Field("status", FieldType("int8")),
                                              Field("result", FieldType(result.name)))),
    )
    feedback_message = Struct(f"{name}_FeedbackMessage", (Field("goal_id", uuid),
                                                          Field("feedback", FieldType(feedback.name))))
    action = Struct(name, (
        Field("goal", FieldType(goal.name)),
        Field("result", FieldType(result.name)),
        Field("feedback", FieldType(feedback.name)),
        Field("send_goal_service", FieldType(send_goal[-1].name)),
        Field("get_result_service", FieldType(get_result[-1].name)),
        Field("feedback_message", FieldType(feedback_message.name)),
    ), role="action")
    return (goal, result, feedback, *send_goal, *get_result, feedback_message, action)

