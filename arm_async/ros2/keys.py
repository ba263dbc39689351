"""rmw_zenoh's names on the Zenoh wire: data key expressions, liveliness tokens, GIDs, attachments.

Everything here follows rmw_zenoh_cpp (github.com/ros2/rmw_zenoh, the Jazzy line, 0.2.x), files of
``rmw_zenoh_cpp/src/detail/``:

* **data key** (``liveliness_utils.cpp``, ``TopicInfo``): ``<domain>/<name>/<type>/<hash>``, the ROS
  name without its leading and trailing ``/``, the type as its DDS name
  (``type_support_common.cpp``: ``sensor_msgs::msg::dds_::JointState_``; a service's is its
  response type's with ``Response_`` dropped, ``rmw_service_data.cpp``: ``simple_arm::srv::dds_::
  GoToPosition_``), the RIHS01 hash of the type (of the service, for a service);
* **liveliness token** (``liveliness_utils.cpp``, ``Entity::Entity``):
  ``@ros2_lv/<domain>/<zid>/<node id>/<entity id>/<NN|MP|MS|SS|SC>/<enclave>/<namespace>/<node>``
  and, for all but a node, ``/<name>/<type>/<hash>/<qos>``; enclave, namespace, node, name, type and
  hash have each ``/`` written ``%`` (``mangle_name``). A node's entity id is its node id
  (``rmw_node_data.cpp``); ids count up from 0 per context (``get_next_entity_id``);
* **QoS field** (``qos_to_keyexpr``): ``<reliability>:<durability>:<history>,<depth>:<deadline s>,
  <ns>:<lifespan s>,<ns>:<liveliness>,<lease s>,<ns>``, each value the ``rmw/types.h`` enum number
  or count, left empty when it equals rmw_zenoh's default (``qos.cpp``: reliable, volatile,
  keep-last, depth 42, infinite deadline / lifespan / lease, automatic liveliness);
* **GID** (``Entity::Entity``): the 16 bytes of ``XXH3_128bits`` of the whole token string, its low
  64 bits then its high 64 bits, each little-endian (``simplified_xxhash3.cpp`` is XXH3-128 with
  seed 0: checked equal to the ``xxhash`` package's on the tests' strings);
* **attachment** (``attachment_helpers.cpp``, ``AttachmentData::serialize_to_zbytes``): zenoh's
  ``ext::Serializer`` of ``int64 sequence_number``, ``int64 source_timestamp`` (ns since the Unix
  epoch, ``system_clock``), ``std::array<uint8_t, 16> source_gid``: 8 + 8 bytes little-endian, the
  array as a sequence (its LEB128 length, 0x10, then the 16 bytes; zenoh-cpp ``serialization.hxx``),
  33 bytes in all. A publisher counts from 1 (``rmw_publisher_data.cpp``); a service's reply echoes
  the request's sequence number and the client's GID.

Actions are made of services and topics as rcl_action names them (``rcl_action/src/rcl_action/
names.c``): ``<action>/_action/send_goal``, ``cancel_goal``, ``get_result`` (services),
``feedback``, ``status`` (topics) — ``ACTION_ENDPOINTS``.
"""

from __future__ import annotations

import re
import struct
import time
from dataclasses import dataclass
from typing import Literal

from .errors import AttachmentError, MissingExtra, TokenError

__all__ = (
    "ACTION_ENDPOINTS",
    "ADMIN_SPACE",
    "ATTACHMENT_SIZE",
    "CLOCK_QOS",
    "DEFAULT_QOS",
    "GID_SIZE",
    "PARAMETERS_QOS",
    "PARAMETER_EVENTS_QOS",
    "SENSOR_DATA_QOS",
    "SERVICES_QOS",
    "STATUS_QOS",
    "Attachment",
    "EntityKind",
    "QoS",
    "Token",
    "data_key",
    "dds_type_name",
    "demangle",
    "gid",
    "mangle",
    "now_ns",
)

#: The prefix of every rmw_zenoh liveliness token.
ADMIN_SPACE = "@ros2_lv"
#: Bytes of a GID (``RMW_GID_STORAGE_SIZE`` in Jazzy's rmw 7).
GID_SIZE = 16
#: Bytes of an attachment: two int64, the GID's length byte, the GID.
ATTACHMENT_SIZE = 8 + 8 + 1 + GID_SIZE

#: An entity's kind in its token: node, publisher, subscription, service server, service client.
EntityKind = Literal["NN", "MP", "MS", "SS", "SC"]
_KINDS = ("NN", "MP", "MS", "SS", "SC")

#: rcl_action's endpoints of an action: (suffix of the action's name, service or topic, type
#: template: ``{}`` is the action's type, e.g. ``control_msgs/action/FollowJointTrajectory``).
ACTION_ENDPOINTS: tuple[tuple[str, Literal["service", "topic"], str], ...] = (
    ("/_action/send_goal", "service", "{}_SendGoal"),
    ("/_action/cancel_goal", "service", "action_msgs/srv/CancelGoal"),
    ("/_action/get_result", "service", "{}_GetResult"),
    ("/_action/feedback", "topic", "{}_FeedbackMessage"),
    ("/_action/status", "topic", "action_msgs/msg/GoalStatusArray"),
)

_NAME_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_HASH = re.compile(r"RIHS01_[0-9a-f]{64}")
_ZID = re.compile(r"[0-9a-f]{1,32}")
_FULL = re.compile(r"([A-Za-z][A-Za-z0-9_]*)/(msg|srv|action)/([A-Za-z][A-Za-z0-9_]*)")


# -- names ---------------------------------------------------------------------------------------


def mangle(text: str) -> str:
    """A token field: ``text`` with each ``/`` written ``%`` (rmw_zenoh's ``mangle_name``)."""
    return text.replace("/", "%")


def demangle(text: str) -> str:
    """The inverse of ``mangle``."""
    return text.replace("%", "/")


def _ros_name(name: str, what: str, namespace: bool = False) -> str:
    if namespace and name == "/":
        return name
    chunks = name.split("/")
    if not name.startswith("/") or name.endswith("/") or not all(_NAME_TOKEN.fullmatch(c) for c in chunks[1:]):
        raise TokenError(f"{what} must be an absolute ROS name ('/' then tokens of letters, digits and '_' "
                         f"separated by '/', e.g. '/simple_arm/joint_states'), got {name!r}")
    return name


def dds_type_name(type_name: str) -> str:
    """The DDS name rmw_zenoh gives a type: ``sensor_msgs/msg/JointState`` ->
    ``sensor_msgs::msg::dds_::JointState_``; a service (``pkg/srv/X``, or an action's
    ``pkg/action/X_SendGoal``) -> ``pkg::srv::dds_::X_``, its response's name less ``Response_``."""
    m = _FULL.fullmatch(type_name)
    if m is None:
        raise TokenError(f"a type name is 'pkg/msg/Name' (or srv, action), got {type_name!r}")
    package, kind, name = m.groups()
    return f"{package}::{kind}::dds_::{name}_"


def data_key(domain: int, name: str, type_name: str, type_hash: str) -> str:
    """The key expression of a topic's samples or a service's queries:
    ``0/simple_arm/joint_states/sensor_msgs::msg::dds_::JointState_/RIHS01_...``."""
    _ros_name(name, "a topic or service name")
    _check_hash(type_hash)
    return f"{_domain(domain)}/{name.strip('/')}/{dds_type_name(type_name)}/{type_hash}"


def _domain(domain: int) -> int:
    if type(domain) is not int or not 0 <= domain <= 232:
        raise TokenError(f"a ROS domain id is an int in [0, 232], got {domain!r}")
    return domain


def _check_hash(type_hash: str) -> None:
    if not isinstance(type_hash, str) or not _HASH.fullmatch(type_hash):
        raise TokenError(f"a type hash is 'RIHS01_' and 64 lowercase hex digits, got {type_hash!r:.80}")


# -- QoS -----------------------------------------------------------------------------------------

# rmw/types.h (Jazzy, rmw 7): the enum values written in a token's QoS field.
_RELIABLE, _BEST_EFFORT = 1, 2
_TRANSIENT_LOCAL, _VOLATILE = 1, 2
_KEEP_LAST, _KEEP_ALL = 1, 2
_ZENOH_DEFAULT_DEPTH = 42  # rmw_zenoh qos.cpp: RMW_ZENOH_DEFAULT_HISTORY_DEPTH


@dataclass(frozen=True)
class QoS:
    """The QoS of an endpoint as its token tells it: reliable or best effort, volatile or
    transient-local, keep-last ``depth`` samples (or keep-all). Deadline, lifespan and liveliness
    are rmw_zenoh's defaults (infinite, automatic): the only ones this side speaks."""

    reliable: bool = True
    transient_local: bool = False
    depth: int = 10
    keep_all: bool = False

    def __post_init__(self) -> None:
        if type(self.depth) is not int or not 0 < self.depth < 2**31:
            raise TokenError(f"a QoS depth is an int in [1, 2**31), got {self.depth!r}")

    def keyexpr(self) -> str:
        """The compact QoS field of a token (rmw_zenoh ``qos_to_keyexpr``), e.g. ``::,10:,:,:,,``
        for reliable, volatile, keep-last 10."""
        reliability = "" if self.reliable else str(_BEST_EFFORT)
        durability = str(_TRANSIENT_LOCAL) if self.transient_local else ""
        history = str(_KEEP_ALL) if self.keep_all else ""
        depth = "" if self.depth == _ZENOH_DEFAULT_DEPTH else str(self.depth)
        return f"{reliability}:{durability}:{history},{depth}:,:,:,,"

    @classmethod
    def parse(cls, text: str) -> QoS:
        """The ``QoS`` of a token's QoS field (``keyexpr_to_qos``); one that sets a deadline, a
        lifespan or a liveliness other than rmw_zenoh's default is refused (``TokenError``)."""
        parts = text.split(":")
        if len(parts) != 6 or [len(p.split(",")) for p in parts] != [1, 1, 2, 2, 2, 3]:
            raise TokenError(f"a QoS field is 'R:D:H,depth:s,ns:s,ns:L,s,ns', got {text!r:.80}")
        reliability, durability = parts[0], parts[1]
        history, depth = parts[2].split(",")
        if any(parts[3:]) and parts[3:] != [",", ",", ",,"]:
            raise TokenError(f"QoS {text!r}: a deadline, lifespan or liveliness other than the default "
                             f"is not spoken here")
        try:
            return cls(
                reliable={"": True, str(_RELIABLE): True, str(_BEST_EFFORT): False}[reliability],
                transient_local={"": False, str(_VOLATILE): False, str(_TRANSIENT_LOCAL): True}[durability],
                keep_all={"": False, str(_KEEP_LAST): False, str(_KEEP_ALL): True}[history],
                depth=int(depth) if depth else _ZENOH_DEFAULT_DEPTH,
            )
        except (KeyError, ValueError):
            raise TokenError(f"QoS {text!r}: an unknown reliability, durability, history or depth") from None


#: ``rmw_qos_profile_default`` (rmw/qos_profiles.h): topics (joint states, commands, feedback).
DEFAULT_QOS = QoS(reliable=True, transient_local=False, depth=10)
#: ``rmw_qos_profile_sensor_data``: camera images and their camera_info.
SENSOR_DATA_QOS = QoS(reliable=False, transient_local=False, depth=5)
#: ``rmw_qos_profile_services_default``: every service, an action's three included.
SERVICES_QOS = QoS(reliable=True, transient_local=False, depth=10)
#: ``rmw_qos_profile_parameters``: the parameter services of a node.
PARAMETERS_QOS = QoS(reliable=True, transient_local=False, depth=1000)
#: ``rmw_qos_profile_parameter_events``: ``/parameter_events``.
PARAMETER_EVENTS_QOS = QoS(reliable=True, transient_local=False, depth=1000)
#: ``rcl_action_qos_profile_status_default`` (rcl_action/default_qos.h): an action's status topic.
STATUS_QOS = QoS(reliable=True, transient_local=True, depth=1)
#: ``rclcpp::ClockQoS`` (best effort, keep-last 1): ``/clock``.
CLOCK_QOS = QoS(reliable=False, transient_local=False, depth=1)


# -- tokens --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Token:
    """One entity of the ROS graph as rmw_zenoh announces it. ``zid`` is the Zenoh session id
    (lowercase hex, as ``str(session.info.zid())`` writes it); ``node_id`` / ``entity_id`` the
    context's counters (equal for a node); ``namespace`` ``/`` or absolute; ``enclave`` ``/`` by
    default. ``name`` / ``type_name`` / ``type_hash`` / ``qos`` are given for every kind but
    ``NN``; ``type_name`` is the full ROS name (``sensor_msgs/msg/JointState``)."""

    domain: int
    zid: str
    node_id: int
    entity_id: int
    kind: EntityKind
    namespace: str
    node: str
    name: str | None = None
    type_name: str | None = None
    type_hash: str | None = None
    qos: QoS | None = None
    enclave: str = "/"

    def __post_init__(self) -> None:
        _domain(self.domain)
        if not isinstance(self.zid, str) or not _ZID.fullmatch(self.zid):
            raise TokenError(f"a zid is 1 to 32 lowercase hex digits, got {self.zid!r}")
        for what, n in (("node id", self.node_id), ("entity id", self.entity_id)):
            if type(n) is not int or n < 0:
                raise TokenError(f"a {what} is an int >= 0, got {n!r}")
        if self.kind not in _KINDS:
            raise TokenError(f"an entity kind is one of {_KINDS}, got {self.kind!r}")
        _ros_name(self.namespace, "a node namespace", namespace=True)
        _ros_name(self.enclave, "an enclave", namespace=True)
        if not isinstance(self.node, str) or not _NAME_TOKEN.fullmatch(self.node):
            raise TokenError(f"a node name is letters, digits and '_', not starting with a digit, got {self.node!r}")
        endpoint = (self.name, self.type_name, self.type_hash, self.qos)
        if self.kind == "NN":
            if self.entity_id != self.node_id or any(v is not None for v in endpoint):
                raise TokenError("a node's token has its node id as entity id and no name, type, hash or QoS")
            return
        if any(v is None for v in endpoint):
            raise TokenError(f"a {self.kind} token needs name, type_name, type_hash and qos")
        _ros_name(self.name or "", "a topic or service name")
        dds_type_name(self.type_name or "")
        _check_hash(self.type_hash or "")

    @property
    def dds_type(self) -> str | None:
        """The type as the token writes it (``sensor_msgs::msg::dds_::JointState_``)."""
        return None if self.type_name is None else dds_type_name(self.type_name)

    def key(self) -> str:
        """The token's key expression."""
        parts = [ADMIN_SPACE, str(self.domain), self.zid, str(self.node_id), str(self.entity_id), self.kind,
                 mangle(self.enclave), mangle(self.namespace), mangle(self.node)]
        if self.kind != "NN":
            assert self.name is not None and self.type_hash is not None and self.qos is not None
            parts += [mangle(self.name), mangle(self.dds_type or ""), mangle(self.type_hash), self.qos.keyexpr()]
        return "/".join(parts)

    def gid(self) -> bytes:
        """The entity's GID: ``gid(self.key())``."""
        return gid(self.key())

    def data_key(self) -> str:
        """The key expression of this endpoint's data (``data_key``); a node has none."""
        if self.kind == "NN" or self.name is None or self.type_name is None or self.type_hash is None:
            raise TokenError("a node has no data key expression")
        return data_key(self.domain, self.name, self.type_name, self.type_hash)

    @classmethod
    def parse(cls, key: str) -> Token:
        """The ``Token`` of a liveliness key expression (``Entity::make(keyexpr)``); the type comes
        back as its full ROS name (``sensor_msgs::msg::dds_::JointState_`` ->
        ``sensor_msgs/msg/JointState``; a service's ``pkg::srv::dds_::X_`` -> ``pkg/srv/X``)."""
        parts = key.split("/")
        if len(parts) not in (9, 13) or parts[0] != ADMIN_SPACE or not all(parts):
            raise TokenError(f"a liveliness token is '{ADMIN_SPACE}/domain/zid/nid/id/kind/enclave/namespace/node"
                             f"[/name/type/hash/qos]' with no empty part, got {key!r:.200}")
        try:
            domain, node_id, entity_id = int(parts[1]), int(parts[3]), int(parts[4])
        except ValueError:
            raise TokenError(f"token {key!r:.200}: domain, node id and entity id are numbers") from None
        kind = parts[5]
        if kind not in _KINDS:
            raise TokenError(f"token {key!r:.200}: unknown entity kind {kind!r}")
        extra: dict[str, object] = {}
        if len(parts) == 13:
            m = re.fullmatch(r"([A-Za-z][A-Za-z0-9_]*)::(msg|srv|action)::dds_::([A-Za-z][A-Za-z0-9_]*)_", parts[10])
            if m is None:
                raise TokenError(f"token {key!r:.200}: type {parts[10]!r} is not 'pkg::msg::dds_::Name_'")
            extra = {"name": demangle(parts[9]), "type_name": "/".join(m.groups()),
                     "type_hash": demangle(parts[11]), "qos": QoS.parse(parts[12])}
        return cls(domain, parts[2], node_id, entity_id, kind, demangle(parts[7]), demangle(parts[8]),  # type: ignore[arg-type]
                   enclave=demangle(parts[6]), **extra)  # type: ignore[arg-type]


def gid(token_key: str) -> bytes:
    """The 16-byte GID rmw_zenoh gives the entity of the liveliness token ``token_key``:
    XXH3-128 of its UTF-8 bytes, low 64 bits then high 64 bits, little-endian (the reverse of
    xxhash's canonical big-endian digest). Needs ``xxhash`` (the ``ros2`` extra)."""
    try:
        import xxhash
    except ImportError as exc:
        raise MissingExtra("the GID of an rmw_zenoh entity needs xxhash: pip install 'arm_async[ros2]' "
                           "(from a clone: pip install '.[ros2]')") from exc
    return bytes(xxhash.xxh3_128_digest(token_key.encode("utf-8"))[::-1])


# -- attachments ---------------------------------------------------------------------------------

_ATTACHMENT = struct.Struct("<qqB16s")


@dataclass(frozen=True)
class Attachment:
    """What rmw_zenoh attaches to every sample, query and reply: the ``sequence_number`` (a
    publisher's from 1; a reply's is its request's), the ``source_timestamp`` [ns since the Unix
    epoch] and the ``gid`` of the sender (a reply: of the requesting client)."""

    sequence_number: int
    source_timestamp: int
    gid: bytes

    def __post_init__(self) -> None:
        for what, n in (("sequence number", self.sequence_number), ("source timestamp", self.source_timestamp)):
            if type(n) is not int or not -(2**63) <= n < 2**63:
                raise AttachmentError(f"a {what} is an int64, got {n!r}")
        if not isinstance(self.gid, bytes) or len(self.gid) != GID_SIZE:
            raise AttachmentError(f"a GID is {GID_SIZE} bytes, got {self.gid!r:.60}")

    def encode(self) -> bytes:
        """The 33 bytes of the attachment."""
        return _ATTACHMENT.pack(self.sequence_number, self.source_timestamp, GID_SIZE, self.gid)

    @classmethod
    def decode(cls, data: bytes | bytearray | memoryview) -> Attachment:
        """The attachment of ``data``: exactly 33 bytes whose GID length byte is 16."""
        raw = bytes(data)
        if len(raw) != ATTACHMENT_SIZE:
            raise AttachmentError(f"an rmw_zenoh attachment is {ATTACHMENT_SIZE} bytes (int64 sequence number, "
                                  f"int64 timestamp, 0x10, 16-byte GID), got {len(raw)}")
        seq, stamp, n, g = _ATTACHMENT.unpack(raw)
        if n != GID_SIZE:
            raise AttachmentError(f"the attachment's GID length byte is {n}, not {GID_SIZE}")
        return cls(seq, stamp, g)


def now_ns() -> int:
    """The source timestamp of a sample sent now [ns since the Unix epoch] (rmw_zenoh's
    ``get_system_time_in_ns``: ``std::chrono::system_clock``)."""
    return time.time_ns()
