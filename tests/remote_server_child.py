"""A served arm in its own process, for the cross-process tests: ``python remote_server_child.py ENDPOINT``.

Opens the lesson's arm in realtime with a small 10 Hz camera, serves it at ENDPOINT (prefix
``simple_arm``) and prints ``ready``. Then, for each line on stdin, prints one JSON line: the arm's
time [s], ``frames_rendered`` (the arm's own count of camera images) and the server's publication
counts (``joint_states``, ``frames``, ``feedback``). It exits when stdin closes.
"""

from __future__ import annotations

import json
import sys

import anyio

from arm_async import CameraConfig, open_arm
from arm_async.remote import serve

CAMERA = CameraConfig(width=64, height=48, rate=10.0)


async def main(endpoint: str) -> None:
    async with open_arm(camera=CAMERA, realtime=True) as arm, serve(arm, listen=endpoint) as server:
        print("ready", flush=True)
        while await anyio.to_thread.run_sync(sys.stdin.readline):  # one line per question, not per tick
            s = server.statistics()
            print(json.dumps({"time": arm.time, "frames_rendered": arm.statistics().frames_rendered,
                              "joint_states": s.joint_states, "frames": s.frames, "feedback": s.feedback}),
                  flush=True)


if __name__ == "__main__":
    anyio.run(main, sys.argv[1])
