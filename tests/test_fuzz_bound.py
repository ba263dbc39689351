"""The fuzzer at the ±1000 rad bound: starts, targets and command streams within 10 rad of +1000
or -1000, every limit varied, waits that land on the last ticks of a plan (where ruckig's samples
round an ulp past the bound), and parameter sets inside the start_move window (after the call,
before the tick that plans it); and the reviewer's plan one ulp from the bound, on both backends.
``pytest -m soak`` (or ``HYPOTHESIS_PROFILE=soak``) runs 2,000 examples instead of 30.
"""

from __future__ import annotations

import anyio
import pytest
from fuzz_helpers import SOAK, Bounded, limits
from hypothesis import example, given, settings
from hypothesis import strategies as st
from window_helpers import params_inside_the_window

from arm_async import GoalRejected, GoalStatus, InvalidCommand, open_arm
from arm_async.testing import SafetyMonitor
from trajectories import MAX_POSITION

BOUND_EXAMPLES = 2000 if SOAK else 30
#: How far inside the bound [rad]: on it, a hair inside, or anywhere within 10 rad.
near = st.one_of(st.just(0.0), st.floats(0.0, 1e-6), st.floats(0.0, 1e-2), st.floats(0.0, 10.0))
bound_ops = st.one_of(
    st.tuples(st.just("goal"), near, st.sampled_from([1.0, 0.5, 0.1]), st.one_of(st.none(), limits)),
    st.tuples(st.just("stream"), near, st.integers(1, 8), st.sampled_from([0.001, 0.01, 0.05, 0.1, 0.3])),
    st.tuples(st.just("params"), limits),
    st.tuples(st.just("cancel")),
    st.tuples(st.just("run"), st.floats(0.001, 2.0)),
    st.tuples(st.just("plan_end"), st.integers(-3, 3)),  # a tick near the active goal's planned end
)


async def run_at_the_bound(side: float, start: float, zone_width: float, first: dict, ops: list) -> None:
    b = side * MAX_POSITION

    def at(inside: float) -> float:
        return b - side * inside

    lo, hi = sorted((b, b - side * zone_width))
    params = {**first, "min_joint_1_angle": lo, "max_joint_1_angle": hi}
    handles = []
    async with open_arm(camera=False, start=(at(start), 0.0), params=params) as arm:
        SafetyMonitor.attach(arm, record=False)
        bounded = Bounded()
        arm.add_observer(bounded)
        for op in ops:
            kind = op[0]
            if kind == "goal":
                _, inside, speed, window = op
                with params_inside_the_window(arm, window or {}):
                    try:
                        handles.append(await arm.start_move(at(inside), 0.0, speed=speed))
                    except GoalRejected as exc:
                        assert "cannot be planned" in str(exc) or "too fast toward a bound" in str(exc)
            elif kind == "stream":
                _, inside, samples, period = op
                p1 = min(max(arm.joint_state.position[0], -MAX_POSITION), MAX_POSITION)  # (measured)
                for k in range(samples):
                    try:
                        arm.command(p1 + (at(inside) - p1) * (k + 1) / samples, 0.0)
                    except InvalidCommand as exc:
                        assert "longer than the longest plan" in str(exc), exc
                        break
                    await arm.sleep(period)
            elif kind == "params":
                arm.params.update(op[1])
            elif kind == "cancel":
                if arm.active_goal is not None:
                    arm.active_goal.cancel()
            elif kind == "run":
                await arm.sleep(op[1])
            elif kind == "plan_end":
                goal = arm.active_goal
                if goal is not None:
                    end = goal.accepted_at + goal.planned_duration + op[1] * arm.dt
                    if arm.time < end < arm.time + 30.0:
                        await arm.wait_until(end)
            assert arm.fault is None
            assert arm.statistics().command_errors == 0
        await arm.sleep(0.2)
    for handle in handles:  # no goal ended by a stepping task that failed
        assert handle.done and "stepping task" not in handle.result.message, handle.result


@pytest.mark.parametrize("backend", ["asyncio", "trio"])
@settings(max_examples=BOUND_EXAMPLES, deadline=None)
@given(
    side=st.sampled_from([1.0, -1.0]), start=near, zone_width=st.floats(10.0, 30.0), first=limits,
    ops=st.lists(bound_ops, min_size=1, max_size=6),
)
@example(  # found by it before the fix: a sample of the plan at 1000.0000000000001 rad
    side=1.0, start=8.05183921631314e-08, zone_width=10.0,
    first={"max_velocity": 1.0, "max_acceleration": 1.0, "max_jerk": 0.015625}, ops=[("goal", 0.0, 0.5, None)],
)
def test_fuzz_at_the_bound(backend: str, side: float, start: float, zone_width: float, first: dict,
                           ops: list) -> None:
    anyio.run(run_at_the_bound, side, start, zone_width, first, ops, backend=backend)


@pytest.mark.parametrize("backend", ["asyncio", "trio"])
def test_the_reviewers_cancel_one_ulp_from_the_bound_ends_canceled(backend: str) -> None:
    """Issue 21, defect 1, as the reviewer wrote it: ruckig's sample at tick 3587 of a rest-to-1000
    plan is 1000.0000000000001; the cancel there killed the stepping task (ABORTED, and open_arm
    raised). It must brake, end CANCELED, and the block must exit cleanly."""

    async def main() -> None:
        async with open_arm(camera=False, start=(997.0454279243312, 0.0),
                            params={"max_joint_1_angle": 1000.0, "max_acceleration": 50.0, "max_jerk": 10.0}) as arm:
            h = await arm.start_move(1000.0, 0.0)
            await arm.wait_until(3587 * arm.dt)
            h.cancel()
            result = await h.wait()
            assert result.status is GoalStatus.CANCELED, result
            assert arm.fault is None

    anyio.run(main, backend=backend)


@pytest.mark.parametrize("backend", ["asyncio", "trio"])
def test_the_bound_is_never_passed_by_an_ulp(backend: str) -> None:
    """The same plan, watched on every tick: no commanded position past ±1000 rad, not by an ulp
    (the monitor checks the bound exactly too), mirrored onto the lower side."""

    async def main(side: float) -> None:
        async with open_arm(camera=False, start=(side * 997.0454279243312, 0.0),
                            params={"min_joint_1_angle": -1000.0, "max_joint_1_angle": 1000.0,
                                    "max_acceleration": 50.0, "max_jerk": 10.0}) as arm:
            SafetyMonitor.attach(arm, record=False)
            bounded = Bounded()
            arm.add_observer(bounded)
            assert (await arm.safe_move(side * 1000.0, 0.0)).succeeded
            arm.command(side * 1000.0, 0.0)  # a command from there plans from that state
            await arm.sleep(0.1)
        assert bounded.peak == 1000.0

    for side in (1.0, -1.0):
        anyio.run(main, side, backend=backend)
