"""CDR as ROS 2 puts it on the wire: XCDR1 plain CDR, little-endian, driven by a definition.

A payload is the 4-byte encapsulation header ``00 01 00 00`` (``CDR_LE``: representation id
0x0001, options 0) and the message body. In the body (offsets counted from its start, after the
header) each primitive of size 2, 4 or 8 is aligned to its size with zero padding; ``bool``,
``byte``, ``char``, ``int8``, ``uint8`` take one byte (a bool is 0 or 1); a string is a ``uint32``
length that counts its terminating NUL, then its UTF-8 bytes and the NUL; a sequence (bounded or
not) is a ``uint32`` element count then its elements (aligned to their size only when there are
some: Fast-CDR writes no padding for an empty ``float64[]``); a fixed array is its elements only; a nested
message is its fields in order, with no alignment of its own. Sources: OMG DDS-XTypes 1.3, 7.4.3
(XCDR version 1, "PLAIN_CDR"), as eProsima Fast-CDR 2.2 writes it for ROS 2 Jazzy
(``rosidl_typesupport_fastrtps``; ``rmw_zenoh_cpp/src/detail/cdr.cpp`` selects
``eprosima::fastcdr::CdrVersion::XCDRv1`` and little-endianness, ``rmw_publisher_data.cpp``
serializes the message with the encapsulation first).

Values are plain Python: a message is a ``dict`` of its field names (``encode`` fills a missing
field with zero, ``""``, an empty sequence or a zeroed message; an unknown name is refused), a
sequence or array is a ``list`` — except those of ``uint8`` / ``byte`` / ``char``, which decode as
``bytes`` (an ``Image``'s pixels: one copy) and encode from any bytes-like object or list of ints.

Decoding refuses what does not follow the definition with a ``CdrError`` naming the field and the
byte offset: ``BadEncapsulation`` (another header: big-endian, XCDR2, too short), ``Truncated``
(the body ends early), ``BadLength`` (a count larger than the bytes left, a sequence or string over
its bound, a string without its NUL, more than 3 bytes left over), ``BadValue`` (a bool byte other
than 0/1, a string that is not UTF-8). Up to 3 trailing bytes are accepted: the padding to a
multiple of 4 that some writers add (XCDR1 lets the options field count it).
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from typing import Any, cast

from .errors import BadEncapsulation, BadLength, BadValue, CdrError, Truncated
from .idl import Field, FieldType, Registry
from .msgs import REGISTRY

__all__ = ("ENCAPSULATION", "MAX_PADDING", "decode", "default", "encode")

#: The encapsulation header of every payload: CDR_LE (XCDR1 plain CDR, little-endian), options 0.
ENCAPSULATION = b"\x00\x01\x00\x00"
#: Trailing bytes accepted after a decoded message (padding to a multiple of 4).
MAX_PADDING = 3

#: struct format of each primitive but string.
_FORMATS = {
    "bool": "?", "byte": "B", "char": "B", "int8": "b", "uint8": "B", "int16": "h", "uint16": "H",
    "int32": "i", "uint32": "I", "int64": "q", "uint64": "Q", "float32": "f", "float64": "d",
}
_SIZES = {name: struct.calcsize("<" + f) for name, f in _FORMATS.items()}
_OCTETS = frozenset({"byte", "char", "uint8"})
_INTEGERS = {
    name: (-(1 << (8 * _SIZES[name] - 1)), (1 << (8 * _SIZES[name] - 1)) - 1) if name.startswith("int")
    else (0, (1 << (8 * _SIZES[name])) - 1)
    for name in ("int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "byte", "char")
}
_U32 = struct.Struct("<I")


# -- encoding ------------------------------------------------------------------------------------


class _Writer:
    def __init__(self) -> None:
        self.buf = bytearray(ENCAPSULATION)

    def align(self, n: int) -> None:
        pad = -(len(self.buf) - 4) % n
        if pad:
            self.buf += bytes(pad)

    def u32(self, value: int) -> None:
        self.align(4)
        self.buf += _U32.pack(value)


def _check_scalar(base: str, value: object, path: str) -> None:
    if base == "bool":
        if not isinstance(value, bool) and not (type(value) is int and value in (0, 1)):
            raise BadValue(f"{path}: a bool must be True or False, got {value!r:.60}")
    elif base in _INTEGERS:
        lo, hi = _INTEGERS[base]
        if type(value) is not int or not lo <= value <= hi:
            raise BadValue(f"{path}: a {base} must be an int in [{lo}, {hi}], got {value!r:.60}")
    elif isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadValue(f"{path}: a {base} must be a number, got {value!r:.60}")


def _write_string(w: _Writer, value: object, bound: int, path: str) -> None:
    if not isinstance(value, str):
        raise BadValue(f"{path}: a string must be a str, got {type(value).__name__}")
    data = _utf8(value, path)
    if b"\x00" in data:
        raise BadValue(f"{path}: a CDR string cannot hold a NUL character")
    if bound and len(data) > bound:
        raise BadLength(f"{path}: {len(data)} bytes is over the bound of {bound} (string<={bound})")
    w.u32(len(data) + 1)
    w.buf += data
    w.buf.append(0)


def _utf8(value: str, path: str) -> bytes:
    try:
        return value.encode("utf-8")
    except UnicodeEncodeError:
        raise BadValue(f"{path}: the string cannot be encoded as UTF-8 (a lone surrogate?)") from None


def _write_primitives(w: _Writer, base: str, values: object, n: int, path: str) -> None:
    """``n`` primitives of ``base`` (not string) from ``values``, aligned once."""
    if base in _OCTETS and isinstance(values, (bytes, bytearray, memoryview)):
        w.buf += values
        return
    items = list(values)  # type: ignore[call-overload]
    for i, v in enumerate(items):
        _check_scalar(base, v, f"{path}[{i}]")
    if not items:  # Fast-CDR aligns an array's elements only when there are some
        return
    w.align(_SIZES[base])
    try:
        w.buf += struct.pack(f"<{n}{_FORMATS[base]}", *items)
    except (struct.error, OverflowError) as exc:
        raise BadValue(f"{path}: {exc}") from None


def _length(values: object, path: str) -> int:
    if isinstance(values, (str, Mapping)) or not isinstance(values, (Sequence, bytes, bytearray, memoryview)):
        raise BadValue(f"{path}: an array or sequence must be a list (or bytes), got {type(values).__name__}")
    return len(values)


def _write_field(w: _Writer, registry: Registry, t: FieldType, value: object, path: str) -> None:
    if t.kind == "single":
        _write_one(w, registry, t, value, path)
        return
    n = _length(value, path)
    if t.kind == "array" and n != t.size:
        raise BadLength(f"{path}: the array has {t.size} elements, got {n}")
    if t.kind == "bounded" and n > t.size:
        raise BadLength(f"{path}: {n} elements is over the bound of {t.size}")
    if t.kind != "array":
        w.u32(n)
    if not t.nested and t.base != "string":
        _write_primitives(w, t.base, value, n, path)
        return
    one = FieldType(t.base, string_bound=t.string_bound)
    for i, item in enumerate(cast(Sequence[Any], value)):  # a list: _length checked it
        _write_one(w, registry, one, item, f"{path}[{i}]")


def _write_one(w: _Writer, registry: Registry, t: FieldType, value: object, path: str) -> None:
    if t.nested:
        _write_struct(w, registry, t.base, value, path)
    elif t.base == "string":
        _write_string(w, value, t.string_bound, path)
    else:
        _check_scalar(t.base, value, path)
        w.align(_SIZES[t.base])
        try:
            w.buf += struct.pack("<" + _FORMATS[t.base], value)
        except (struct.error, OverflowError) as exc:
            raise BadValue(f"{path}: {exc}") from None


def _write_struct(w: _Writer, registry: Registry, name: str, value: object, path: str) -> None:
    s = registry[name]
    if s.role != "message":
        raise CdrError(f"{name} is the description of a {s.role}, not a message: encode its parts "
                       f"({name}_Request, {name}_Goal, ...)")
    if not isinstance(value, Mapping):
        raise BadValue(f"{path or name}: a message must be a mapping of its fields, got {type(value).__name__}")
    names = {f.name for f in s.fields}
    unknown = [k for k in value if k not in names]
    if unknown:
        raise BadValue(f"{path or name}: unknown field(s) {unknown}; {name} has {[f.name for f in s.fields]}")
    for f in s.fields:
        v = value[f.name] if f.name in value else _default_field(registry, f)
        _write_field(w, registry, f.type, v, f"{path}.{f.name}" if path else f.name)


def encode(type_name: str, value: Mapping[str, Any], registry: Registry = REGISTRY) -> bytes:
    """The CDR payload (header included) of ``value``, a message of the type ``type_name``
    (e.g. ``"sensor_msgs/msg/JointState"``). Raises ``CdrError`` naming the field that does not fit."""
    w = _Writer()
    _write_struct(w, registry, type_name, value, "")
    return bytes(w.buf)


# -- defaults ------------------------------------------------------------------------------------


def _default_one(registry: Registry, t: FieldType) -> Any:
    if t.nested:
        return default(t.base, registry)
    if t.base == "string":
        return ""
    if t.base == "bool":
        return False
    if t.base in ("float32", "float64"):
        return 0.0
    return 0


def _default_field(registry: Registry, f: Field) -> Any:
    t = f.type
    if t.kind == "single":
        return _default_one(registry, t)
    if t.kind != "array":
        return b"" if t.base in _OCTETS else []
    if t.base in _OCTETS:
        return bytes(t.size)
    return [_default_one(registry, FieldType(t.base, string_bound=t.string_bound)) for _ in range(t.size)]


def default(type_name: str, registry: Registry = REGISTRY) -> dict[str, Any]:
    """A message of ``type_name`` with every field zero, empty or zeroed (what ``decode`` of an
    all-zero message gives); definition defaults (``bool read_only false``) are not applied."""
    return {f.name: _default_field(registry, f) for f in registry[type_name].fields}


# -- decoding ------------------------------------------------------------------------------------


class _Reader:
    def __init__(self, body: memoryview) -> None:
        self.body = body
        self.pos = 0

    def need(self, n: int, path: str, what: str) -> None:
        if self.pos + n > len(self.body):
            raise Truncated(f"{path}: the payload ends at byte {len(self.body) + 4} inside {what} "
                            f"(needs {n} more bytes at byte {self.pos + 4})")

    def align(self, n: int, path: str) -> None:
        pad = -self.pos % n
        if pad:
            self.need(pad, path, "padding")
            self.pos += pad

    def u32(self, path: str, what: str) -> int:
        self.align(4, path)
        self.need(4, path, what)
        (n,) = _U32.unpack_from(self.body, self.pos)
        self.pos += 4
        return int(n)


def _read_string(r: _Reader, bound: int, path: str) -> str:
    n = r.u32(path, "a string length")
    if n == 0:  # Fast-CDR reads a zero length as the empty string
        return ""
    if n > len(r.body) - r.pos:
        raise BadLength(f"{path}: a string of {n} bytes at byte {r.pos + 4}, only {len(r.body) - r.pos} left")
    raw = r.body[r.pos:r.pos + n]
    if raw[-1] != 0:
        raise BadLength(f"{path}: the string at byte {r.pos + 4} does not end with its NUL")
    r.pos += n
    try:
        text = bytes(raw[:-1]).decode("utf-8")
    except UnicodeDecodeError:
        raise BadValue(f"{path}: the string is not UTF-8") from None
    if bound and n - 1 > bound:
        raise BadLength(f"{path}: {n - 1} bytes is over the bound of {bound} (string<={bound})")
    return text


def _read_primitives(r: _Reader, base: str, n: int, path: str) -> Any:
    size = _SIZES[base]
    if n:  # Fast-CDR aligns an array's elements only when there are some
        r.align(size, path)
    r.need(n * size, path, f"{n} {base} values")
    out: Any
    if base in _OCTETS:
        out = bytes(r.body[r.pos:r.pos + n])
    elif base == "bool":
        raw = bytes(r.body[r.pos:r.pos + n])
        bad = next((i for i, b in enumerate(raw) if b > 1), None)
        if bad is not None:
            raise BadValue(f"{path}[{bad}]: a bool byte must be 0 or 1, got {raw[bad]} at byte {r.pos + bad + 4}")
        out = [b == 1 for b in raw]
    else:
        out = list(struct.unpack_from(f"<{n}{_FORMATS[base]}", r.body, r.pos))
    r.pos += n * size
    return out


def _min_size(t: FieldType) -> int:
    """The fewest bytes one element of ``t`` can take (to refuse a count before allocating)."""
    if t.nested:
        return 1
    return 4 if t.base == "string" else _SIZES[t.base]


def _read_field(r: _Reader, registry: Registry, t: FieldType, path: str) -> Any:
    if t.kind == "single":
        return _read_one(r, registry, t, path)
    if t.kind == "array":
        n = t.size
    else:
        n = r.u32(path, "a sequence length")
        if t.kind == "bounded" and n > t.size:
            raise BadLength(f"{path}: {n} elements is over the bound of {t.size}")
        if n * _min_size(t) > len(r.body) - r.pos:
            raise BadLength(f"{path}: {n} elements at byte {r.pos + 4} cannot fit in the "
                            f"{len(r.body) - r.pos} bytes left")
    if not t.nested and t.base != "string":
        return _read_primitives(r, t.base, n, path)
    one = FieldType(t.base, string_bound=t.string_bound)
    return [_read_one(r, registry, one, f"{path}[{i}]") for i in range(n)]


def _read_one(r: _Reader, registry: Registry, t: FieldType, path: str) -> Any:
    if t.nested:
        return _read_struct(r, registry, t.base, path)
    if t.base == "string":
        return _read_string(r, t.string_bound, path)
    size = _SIZES[t.base]
    r.align(size, path)
    r.need(size, path, f"a {t.base}")
    (v,) = struct.unpack_from("<B" if t.base == "bool" else "<" + _FORMATS[t.base], r.body, r.pos)
    if t.base == "bool":
        if v > 1:
            raise BadValue(f"{path}: a bool byte must be 0 or 1, got {v} at byte {r.pos + 4}")
        v = v == 1
    r.pos += size
    return v


def _read_struct(r: _Reader, registry: Registry, name: str, path: str) -> dict[str, Any]:
    s = registry[name]
    if s.role != "message":
        raise CdrError(f"{name} is the description of a {s.role}, not a message: decode its parts")
    return {f.name: _read_field(r, registry, f.type, f"{path}.{f.name}" if path else f.name) for f in s.fields}


def decode(type_name: str, payload: bytes | bytearray | memoryview, registry: Registry = REGISTRY, *,
           exact: bool = True) -> dict[str, Any]:
    """The message of the type ``type_name`` in the CDR ``payload`` (header included), as ``encode``
    takes it. Raises a ``CdrError`` subclass naming the field and byte offset of what is wrong.
    ``exact=False`` ignores whatever follows the message: ``rmw_serialize`` (rclpy's
    ``serialize_message``) sizes its buffer by Fast-CDR's estimate, which pads every array, and
    leaves the slack at the end (rmw_zenoh sends only the serialized bytes)."""
    view = memoryview(payload).cast("B")
    if len(view) < 4:
        raise BadEncapsulation(f"a CDR payload starts with its 4-byte encapsulation header; got {len(view)} bytes")
    header = bytes(view[:4])
    if header[:2] != ENCAPSULATION[:2]:
        kinds = {b"\x00\x00": "big-endian CDR", b"\x00\x07": "XCDR2 (PLAIN_CDR2_LE)", b"\x00\x06": "XCDR2 BE"}
        kind = kinds.get(header[:2], "an unknown representation")
        raise BadEncapsulation(f"encapsulation {header.hex(' ')} is {kind}; only 00 01 (CDR little-endian, "
                               f"as ROS 2 sends it) is read")
    if header[2] != 0 or header[3] > MAX_PADDING:
        raise BadEncapsulation(f"encapsulation options {header[2:].hex(' ')} are not 00 0n (n: padding, 0..3)")
    r = _Reader(view[4:])
    out = _read_struct(r, registry, type_name, "")
    left = len(r.body) - r.pos
    if exact and left > MAX_PADDING:
        raise BadLength(f"{type_name}: {left} bytes left over after the message (at byte {r.pos + 4}); "
                        f"at most {MAX_PADDING} bytes of padding may follow")
    return out
