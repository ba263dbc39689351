"""The render process (``python -m arm_async._render_worker SETTINGS``), started by
``ProcessRenderer``: one camera of one arm, drawn off the control loop's core and GIL.

SETTINGS is JSON: the compiled model's path (``.mjb``, deleted once loaded), the shared memory's
name and slot count, the socket's file descriptor, the state's ``mjtState`` bits and size, and the
camera settings. Each job on the socket is ``seq: int32, slot: uint32`` plus the state
(``mj_getState`` of those bits); each reply is ``b"d", seq, slot`` once the image is in its slot,
as OpenGL reads it (bottom row first: the arm's copy out of the slot flips it).
On any failure it sends ``b"e"`` and a message, and exits; when the socket closes (the arm closed,
or died) it exits too.
"""

from __future__ import annotations

import json
import os
import socket
import struct
import sys
from multiprocessing import shared_memory

_JOB = struct.Struct("<iI")
_DONE = struct.Struct("<ciI")


def _recv_exactly(sock: socket.socket, n: int) -> bytes | None:
    chunks, got = [], 0
    while got < n:
        chunk = sock.recv(n - got)
        if not chunk:
            return None
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def main(argv: list[str]) -> int:
    settings = json.loads(argv[0])
    if settings.get("pin") is not None:
        os.sched_setaffinity(0, {settings["pin"]})  # realtime: stay off the control loop's CPU
    sock = socket.socket(fileno=settings["fd"])
    sock.setblocking(True)
    try:
        import numpy as np

        from arm_async._mujoco import mujoco
        from arm_async.camera import CameraConfig, Renderer

        model = mujoco.MjModel.from_binary_path(settings["model"])
        os.unlink(settings["model"])
        config = CameraConfig(**settings["camera"])
        renderer = Renderer(model, config, settings["scene"])
        rmodel = model
        data = mujoco.MjData(model)
        shm = shared_memory.SharedMemory(name=settings["shm"])
        if sys.version_info < (3, 13):  # attaching registered it for removal at our exit: it is the arm's
            from multiprocessing import resource_tracker

            resource_tracker.unregister(shm._name, "shared_memory")  # type: ignore[attr-defined]
        frame = config.width * config.height * 3
        assert shm.buf is not None  # None only once closed
        slots = [np.frombuffer(shm.buf, np.uint8, frame, k * frame).reshape(config.height, config.width, 3)
                 for k in range(settings["slots"])]
        state_bytes = settings["state_size"] * 8
        sock.sendall(_DONE.pack(b"r", 0, 0))
        while (header := _recv_exactly(sock, _JOB.size)) is not None:
            seq, slot = _JOB.unpack(header)
            raw = _recv_exactly(sock, state_bytes)
            if raw is None:
                break
            mujoco.mj_setState(rmodel, data, np.frombuffer(raw, np.float64), settings["state"])
            mujoco.mj_fwdKinematics(rmodel, data)  # what a picture needs: no dynamics, no contacts
            renderer.render_raw_into(data, slots[slot])  # bottom row first: the arm flips as it copies
            sock.sendall(_DONE.pack(b"d", seq, slot))
    except BaseException as exc:  # noqa: BLE001 - reported to the arm, then exit
        message = (str(exc) if type(exc).__name__ == "RenderError"
                   else f"the camera renderer stopped: {type(exc).__name__}: {exc}")
        try:
            sock.sendall(_DONE.pack(b"e", 0, 0) + message.encode())
        except OSError:
            pass
        return 1
    return 0


if __name__ == "__main__":
    code = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    # Exit without tearing down the GL context and the interpreter (about 0.1 s): the process has
    # nothing left to save, the shared memory is the arm's, and the OS frees everything else.
    os._exit(code)
