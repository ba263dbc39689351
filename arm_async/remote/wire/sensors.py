"""What the served arm publishes from its sensors: joint states (JSON) and camera frames (a 36-byte
binary header, then the raw RGB8 rows).
"""

from __future__ import annotations

import math
import struct

import numpy as np

from ...messages import Frame, JointState
from ..errors import ProtocolError
from .codec import WIRE_VERSION, dump, load, number, numbers, text

__all__ = (
    "FRAME_HEADER",
    "FRAME_MAGIC",
    "MAX_FRAME",
    "RGB8",
    "decode_frame",
    "decode_joint_state",
    "encode_frame",
    "encode_joint_state",
)

#: Largest camera frame accepted [bytes] (a 4096x4096 RGB8 image and its header).
MAX_FRAME = 36 + 4096 * 4096 * 3
#: Camera frame header: magic ``b"AAFR"``, version u8, encoding u8 (1 = rgb8), reserved u16, height
#: u32, width u32, step u32 (bytes per row), seq u64, stamp f64 [s]; little-endian, 36 bytes.
FRAME_HEADER = struct.Struct("<4sBBHIIIQd")
FRAME_MAGIC = b"AAFR"
RGB8 = 1


def encode_joint_state(s: JointState) -> bytes:
    return dump({"stamp": s.stamp, "name": list(s.name), "position": list(s.position),
                 "velocity": list(s.velocity), "effort": list(s.effort)})


def decode_joint_state(payload: bytes) -> JointState:
    obj = load(payload, "joint state", ("stamp", "name", "position", "velocity", "effort"))
    names = obj["name"]
    if not isinstance(names, list) or not names or len(names) > 64:
        raise ProtocolError("joint state name must be a list of 1 to 64 joint names")
    n = len(names)
    return JointState(
        stamp=number("stamp", obj["stamp"]),
        name=tuple(text("name", x, 256) for x in names),
        position=numbers("position", obj["position"], n),
        velocity=numbers("velocity", obj["velocity"], n),
        effort=numbers("effort", obj["effort"], n),
    )


def encode_frame(frame: Frame, buffer: bytearray | None = None) -> bytearray:
    """``frame`` as header + raw rows, written into ``buffer`` (reused when its size fits: one memcpy
    of the image, no per-pixel work in Python)."""
    image = frame.image
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ProtocolError(f"a frame must be an RGB8 array (h, w, 3) of uint8, got {image.dtype} {image.shape}")
    h, w = int(image.shape[0]), int(image.shape[1])
    size = FRAME_HEADER.size + h * w * 3
    if buffer is None or len(buffer) != size:
        buffer = bytearray(size)
    FRAME_HEADER.pack_into(buffer, 0, FRAME_MAGIC, WIRE_VERSION, RGB8, 0, h, w, w * 3, frame.seq, frame.stamp)
    memoryview(buffer)[FRAME_HEADER.size:] = np.ascontiguousarray(image).reshape(-1).data
    return buffer


def decode_frame(payload: bytes) -> Frame:
    """The ``Frame`` of ``payload``; its image is a read-only view of ``payload`` (no copy)."""
    if len(payload) < FRAME_HEADER.size or len(payload) > MAX_FRAME:
        raise ProtocolError(f"frame: {len(payload)} bytes is not a frame (header {FRAME_HEADER.size} bytes, "
                            f"at most {MAX_FRAME})")
    magic, version, encoding, _, h, w, step, seq, stamp = FRAME_HEADER.unpack_from(payload)
    if magic != FRAME_MAGIC:
        raise ProtocolError(f"frame: bad magic {magic!r} (expected {FRAME_MAGIC!r})")
    if version != WIRE_VERSION:
        raise ProtocolError(f"frame: wire version {version} is not spoken here (this side speaks v{WIRE_VERSION})")
    if encoding != RGB8 or step != w * 3 or not (1 <= h <= 4096 and 1 <= w <= 4096):
        raise ProtocolError(f"frame: encoding {encoding}, {w}x{h}, step {step} is not an RGB8 image")
    if len(payload) != FRAME_HEADER.size + h * step:
        raise ProtocolError(f"frame: {len(payload)} bytes for a {w}x{h} RGB8 image (expected "
                            f"{FRAME_HEADER.size + h * step})")
    if not math.isfinite(stamp):
        raise ProtocolError("frame: the stamp is not finite")
    image = np.frombuffer(payload, np.uint8, count=h * step, offset=FRAME_HEADER.size).reshape(h, w, 3)
    if image.flags.writeable:
        image.setflags(write=False)
    return Frame(stamp=stamp, seq=seq, image=image)

