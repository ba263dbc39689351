"""How to hand Zenoh's samples to the event loop beside the physics: the measurement behind
``arm_async.remote._zenoh.Bridge`` (docs/wire.md, "Bridging").

A realtime arm is served in this process and ten subscribers in this same process take its joint
states (50 Hz each) in one of four ways; we record the stepping task's realtime lateness, the delivery
latency (the publisher's Zenoh timestamp to the sample's handling on the event loop) and the CPU time:

* ``none``: no subscriber (the baseline);
* ``bridge``: ``Callback(indirect=False)``: Zenoh's thread appends to a deque and wakes the loop
  (coalesced) — what arm_async ships;
* ``thread``: a plain Python callable: Zenoh runs it on one Python thread per subscriber, which
  calls ``call_soon_threadsafe``;
* ``poll``: ``FifoChannel``s drained by a loop task every 5 ms (no Python on Zenoh's threads at all).

Run: ``python docs/bridge_experiment.py [seconds]`` (default 10 s per variant).
"""

from __future__ import annotations

import json
import sys
import time

import anyio
import numpy as np
import zenoh

from arm_async import open_arm, serve
from arm_async.remote import wire
from arm_async.remote._zenoh import Bridge, make_call_soon, session_config

SUBSCRIBERS = 10


async def variant(kind: str, seconds: float, port: int) -> dict[str, float]:
    ep = f"tcp/127.0.0.1:{port}"
    latencies: list[float] = []

    def handle(sample) -> None:
        wire.decode_joint_state(sample.payload.to_bytes())
        latencies.append(time.time() - sample.timestamp.get_time().timestamp())

    async with open_arm(realtime=True, camera=False) as arm, serve(arm, listen=ep) as server:
        sessions = [zenoh.open(session_config("client", connect=[ep])) for _ in range(SUBSCRIBERS if kind != "none"
                                                                                    else 0)]
        subs = []
        bridge = Bridge()
        call_soon = make_call_soon()
        for s in sessions:
            if kind == "bridge":
                subs.append(s.declare_subscriber(server.keys.joint_states, bridge.handler(handle)))
            elif kind == "thread":
                subs.append(s.declare_subscriber(server.keys.joint_states, lambda x: call_soon(handle, x)))
            else:
                subs.append(s.declare_subscriber(server.keys.joint_states, zenoh.handlers.FifoChannel(256)))

        async def poll() -> None:
            while True:
                await anyio.sleep(0.005)
                for sub in subs:
                    while (x := sub.try_recv()) is not None:
                        handle(x)

        cpu0, wall0 = time.process_time(), time.perf_counter()
        async with anyio.create_task_group() as tg:
            if kind == "poll":
                tg.start_soon(poll)
            await arm.sleep(1.0)  # warm up: connections, first samples
            latencies.clear()
            lateness0 = arm.lateness_mark()
            await arm.sleep(seconds)
            tg.cancel_scope.cancel()
        cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
        late = arm.lateness(lateness0) * 1e3
        for sub in subs:
            sub.undeclare()
        for s in sessions:
            s.close()
        bridge.close()
    lat = np.array(latencies) * 1e6 if latencies else np.zeros(1)
    return {"lateness_p50_ms": float(np.percentile(late, 50)), "lateness_p99_ms": float(np.percentile(late, 99)),
            "lateness_max_ms": float(late.max()), "latency_p50_us": float(np.percentile(lat, 50)),
            "latency_p99_us": float(np.percentile(lat, 99)), "samples": len(latencies),
            "cpu_share": cpu / wall,
            "hops_per_sample": bridge.hops / max(bridge.items, 1) if kind == "bridge" else None}


def main() -> None:
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    out = {}
    for i, kind in enumerate(("none", "bridge", "thread", "poll", "bridge")):
        label = kind if kind not in out else f"{kind} (again)"
        out[label] = anyio.run(variant, kind, seconds, 17600 + i)
        print(label, json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in out[label].items()}),
              flush=True)


if __name__ == "__main__":
    main()
