"""A remote client in its own process, for the fault tests: ``python remote_child.py ENDPOINT Q1 Q2``.

Connects, prints ``ready``, waits for a line on stdin (the start signal), sends ``start_move(Q1, Q2)``,
prints ``accepted <id>``, then the result as JSON (or ``lost <error>``) and exits.
"""

from __future__ import annotations

import json
import sys

import anyio

from arm_async import ConnectionLost, connect


async def main(endpoint: str, target: tuple[float, float]) -> None:
    async with connect(endpoint) as arm:
        print("ready", flush=True)
        await anyio.to_thread.run_sync(sys.stdin.readline)  # once: the start signal
        handle = await arm.start_move(*target)
        print(f"accepted {handle.id}", flush=True)
        try:
            result = await handle.wait()
        except ConnectionLost as exc:
            print(f"lost {exc}", flush=True)
            return
        print(json.dumps({"id": result.goal_id, "status": result.status.name, "message": result.message,
                          "target": list(result.target)}), flush=True)


if __name__ == "__main__":
    anyio.run(main, sys.argv[1], (float(sys.argv[2]), float(sys.argv[3])))
