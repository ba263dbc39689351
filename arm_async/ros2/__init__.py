"""ROS 2's own wire, as rmw_zenoh_cpp speaks it (Jazzy): the protocol layer, no serving yet.

Pure functions and data, no Zenoh session: ``idl`` (definitions as data) and ``msgs`` (the Jazzy
interfaces the arm speaks, ``REGISTRY``), ``cdr`` (XCDR1 little-endian payloads), ``type_hash``
(RIHS01, REP 2016), ``keys`` (data key expressions, liveliness tokens and their QoS field, GIDs,
the 33-byte attachment). Importing ``arm_async`` does not import this package; ``keys.gid`` needs
``xxhash`` (``pip install 'arm_async[ros2]'``), everything else only the standard library.
"""

from __future__ import annotations

from . import cdr, idl, keys, msgs, type_hash
from .cdr import ENCAPSULATION, decode, default, encode
from .errors import (
    AttachmentError,
    BadEncapsulation,
    BadLength,
    BadValue,
    CdrError,
    DefinitionError,
    MissingExtra,
    Ros2Error,
    TokenError,
    Truncated,
)
from .idl import Constant, Field, FieldType, Registry, Struct, parse_action, parse_msg, parse_srv
from .keys import (
    ACTION_ENDPOINTS,
    CLOCK_QOS,
    DEFAULT_QOS,
    PARAMETER_EVENTS_QOS,
    PARAMETERS_QOS,
    SENSOR_DATA_QOS,
    SERVICES_QOS,
    STATUS_QOS,
    Attachment,
    QoS,
    Token,
    data_key,
    dds_type_name,
    gid,
    now_ns,
)
from .msgs import REGISTRY, GoalStatusCode, ParameterType

__all__ = (
    "ACTION_ENDPOINTS",
    "CLOCK_QOS",
    "DEFAULT_QOS",
    "ENCAPSULATION",
    "PARAMETERS_QOS",
    "PARAMETER_EVENTS_QOS",
    "REGISTRY",
    "SENSOR_DATA_QOS",
    "SERVICES_QOS",
    "STATUS_QOS",
    "Attachment",
    "AttachmentError",
    "BadEncapsulation",
    "BadLength",
    "BadValue",
    "CdrError",
    "Constant",
    "DefinitionError",
    "Field",
    "FieldType",
    "GoalStatusCode",
    "MissingExtra",
    "ParameterType",
    "QoS",
    "Registry",
    "Ros2Error",
    "Struct",
    "Token",
    "TokenError",
    "Truncated",
    "cdr",
    "data_key",
    "dds_type_name",
    "decode",
    "default",
    "encode",
    "gid",
    "idl",
    "keys",
    "msgs",
    "now_ns",
    "parse_action",
    "parse_msg",
    "parse_srv",
    "type_hash",
)
