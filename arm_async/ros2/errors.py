"""Errors of the ROS 2 protocol layer: a bad definition, a CDR payload or an rmw_zenoh attachment or
liveliness token that breaks its format, and the missing ``ros2`` extra.

Every one is an ``ArmError`` and (but ``MissingExtra``) a ``ValueError``; each message says what was
wrong and where (the field path, the byte offset) so the sender can be fixed.
"""

from __future__ import annotations

from ..errors import ArmError

__all__ = (
    "AttachmentError",
    "BadEncapsulation",
    "BadLength",
    "BadValue",
    "CdrError",
    "DefinitionError",
    "MissingExtra",
    "Ros2Error",
    "TokenError",
    "Truncated",
)


class Ros2Error(ArmError):
    """Root of the errors of ``arm_async.ros2``."""


class DefinitionError(Ros2Error, ValueError):
    """A message definition cannot be parsed, or names a type that is not defined."""


class CdrError(Ros2Error, ValueError):
    """A CDR payload cannot be decoded, or a value cannot be encoded, as its definition says."""


class Truncated(CdrError):
    """The payload ends before its definition does (a field, a length or a string is cut short)."""


class BadLength(CdrError):
    """A length in the payload is impossible: more elements than bytes left, over a declared bound,
    a string without its NUL, or bytes left over after the message."""


class BadEncapsulation(CdrError):
    """The 4-byte encapsulation header is not ``00 01 00 00`` (XCDR1 plain CDR, little-endian)."""


class BadValue(CdrError):
    """A value is not of its field's type or range (a bool byte other than 0/1, a string that is
    not UTF-8, an integer out of range, an unknown field name)."""


class AttachmentError(Ros2Error, ValueError):
    """An rmw_zenoh attachment is not the 33 bytes of (sequence number, source timestamp, GID)."""


class TokenError(Ros2Error, ValueError):
    """A liveliness token or key-expression part is not of rmw_zenoh's form."""


class MissingExtra(Ros2Error, ImportError):
    """A package of the ``ros2`` extra is not installed: ``pip install 'arm_async[ros2]'``."""
