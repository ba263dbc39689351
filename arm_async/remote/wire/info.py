"""``Info``: the reply of ``_info``, what the server tells a client about the arm it serves (and the
one payload read before its version is known: a server of another wire version is named as such).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from ...params import ParamSpec
from ..errors import ProtocolError
from .codec import MAX_REQUEST, WIRE_VERSION, dump, flag, integer, load, number, numbers, text
from .params import decode_specs, encode_specs

__all__ = ("Info", "decode_info", "encode_info")


@dataclass(frozen=True)
class Info:
    """The reply of ``_info``: the served arm, as a client needs to know it."""

    wire: int
    version: str
    prefix: str
    scene: str
    joints: tuple[str, ...]
    home: tuple[float, ...]
    dt: float
    realtime: bool
    camera: dict[str, Any] | None
    specs: dict[str, ParamSpec]
    keys: dict[str, str]
    stamp: float


def encode_info(info: Info) -> bytes:
    body = {"wire": info.wire, "arm_async": info.version, "prefix": info.prefix, "scene": info.scene,
            "joints": list(info.joints), "home": list(info.home), "dt": info.dt, "realtime": info.realtime,
            "camera": info.camera, "params": encode_specs(info.specs), "keys": info.keys, "stamp": info.stamp}
    return dump(body)


def decode_info(payload: bytes) -> Info:
    """The server's info; a server speaking another wire version is refused with both versions named."""
    try:
        raw = json.loads(payload.decode("utf-8")) if len(payload) <= MAX_REQUEST else None
    except (UnicodeDecodeError, ValueError, RecursionError):
        raw = None
    if isinstance(raw, dict) and raw.get("wire") not in (None, WIRE_VERSION):
        raise ProtocolError(f"the server speaks wire v{raw.get('wire')} (arm_async {raw.get('arm_async')}), this "
                            f"client v{WIRE_VERSION}: install the same arm_async version on both sides")
    fields = ("wire", "arm_async", "prefix", "scene", "joints", "home", "dt", "realtime", "camera", "params", "keys",
              "stamp")
    obj = load(payload, "info", fields)
    joints = obj["joints"]
    if not isinstance(joints, list) or not 1 <= len(joints) <= 64:
        raise ProtocolError("joints must be a list of 1 to 64 names")
    camera = obj["camera"]
    if camera is not None and not isinstance(camera, dict):
        raise ProtocolError("camera must be an object or null")
    keys = obj["keys"]
    if not isinstance(keys, dict):
        raise ProtocolError("keys must be an object")
    return Info(
        wire=integer("wire", obj["wire"]), version=text("arm_async", obj["arm_async"], 64),
        prefix=text("prefix", obj["prefix"], 256), scene=text("scene", obj["scene"]),
        joints=tuple(text("joint", j, 256) for j in joints), home=numbers("home", obj["home"], len(joints)),
        dt=number("dt", obj["dt"]), realtime=flag("realtime", obj["realtime"]), camera=camera,
        specs=decode_specs(obj["params"]), keys={text("key", k, 64): text("key", v, 512) for k, v in keys.items()},
        stamp=number("stamp", obj["stamp"]),
    )
