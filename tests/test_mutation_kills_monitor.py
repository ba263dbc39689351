"""The safety monitor's own thresholds (arm_async/testing/monitor.py's docstring): for each rule, a
reference (or measured joint) just past the threshold is caught with the message that names it, and
one just inside is not. The monitor is fed by hand, as the arm feeds it (``on_attach``,
``on_request`` at a goal's ``start_move`` call, ``on_event``, ``on_tick``), so each threshold is
computed here from the documented rule and public inputs: the parameters (docs/safety.md), a goal's
speed, the 1e-9 relative and absolute slack on the limits, the zone's 1e-10 rad, and 64 ulps of
rounding room on the finite differences. Written for the mutants mutmut left alive in
``arm_async/testing/monitor.py`` (tests/mutation_triage.toml).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from arm_async import GoalStatus, Params
from arm_async.events import Cause, GoalChanged, GoalRequested, PlanStarted
from arm_async.testing.monitor import SafetyMonitor, SafetyViolation, admits, limits_of, zone_of
from trajectories import JointLimits, PlanKind, SafeZone, State

DT = 0.001
JOINTS = ("j1", "j2")
TAU = 2 * math.pi
SLACK = 1e-9  # relative, on every kinematic limit
ABS = 1e-9  # absolute, on the reference's velocity and acceleration
ZONE_SLACK = 1e-10  # absolute, on the reference's position in the zone (docs/safety.md: trajectories.ZONE_TOLERANCE)
ULPS = 64 * 2.2e-16  # rounding room of the finite differences, times max(1, |x|)


def snap(**values: object):
    return Params(values).snapshot()


def at(p: tuple[float, ...], v: tuple[float, ...] = (0.0, 0.0), a: tuple[float, ...] = (0.0, 0.0)) -> State:
    return State(p, v, a)


REST = State((0.0, 0.0), (0.0, 0.0), (0.0, 0.0))


def monitor(start: State = REST, params=None, record: bool = True) -> SafetyMonitor:
    m = SafetyMonitor(DT, JOINTS, record)
    m.on_attach(0, start, params or snap())
    return m


#: What the stepping task tells in a plan's event (its limits and zone in force, a goal's snapshot
#: and speed): deliberately wrong, as tests/test_harness.py's TOLD, since the monitor must ignore it.
TOLD = (JointLimits.uniform(2, 99.0, 99.0, 99.0), SafeZone.widest(2))
TOLD_GOAL = snap(max_velocity=0.75, max_acceleration=9.0, max_jerk=90.0, path_tolerance=0.9)


def plan(m: SafetyMonitor, cause: Cause, params=None, speed: float = 1.0) -> PlanStarted:
    """A plan starting now. A goal's parameters and speed reach the monitor at its ``start_move``
    call (``on_request``), its event claiming others (``TOLD_GOAL`` at full speed); a command or a
    stream end takes the snapshot in its event (a monitor fed by hand), a brake none."""
    params = params or snap()
    if cause is Cause.GOAL:
        m.on_request(GoalRequested(1, (0.0, 0.0), True, speed, params, m.ticks * DT))
        told, told_speed = TOLD_GOAL, 1.0
    else:
        told, told_speed = (None if cause is Cause.BRAKE else params), 1.0
    event = PlanStarted(m.ticks, cause, PlanKind.MOVE, 1, told, told_speed, (0.0, 0.0), *TOLD)
    m.on_event(event)
    return event


def tick(m: SafetyMonitor, p, v=(0.0, 0.0), a=(0.0, 0.0), measured=None) -> None:
    m.on_tick(m.ticks + 1, (list(p), list(v), list(a)), list(measured or p), [0.0, 0.0], [0.0, 0.0])


def caught(message: str):
    return pytest.raises(SafetyViolation, match=message)


# -- the inputs -------------------------------------------------------------------------------------


def test_attach_takes_the_live_limits_and_keeps_the_1000_rad_bound_as_the_zone() -> None:
    m = monitor(params=snap(max_velocity=[0.5, 0.25], max_jerk=20.0))
    assert m.limits == ((0.5, 0.25), (2.0, 2.0), (20.0, 20.0))
    assert m.zone == ((-1000.0, -1000.0), (1000.0, 1000.0))
    assert m.ticks == 0 and m.plans == [] and m.max_tracking_error == 0.0
    assert (m.dt, m.joints, m.record) == (DT, JOINTS, True)


def test_attach_registers_the_monitor_as_an_observer_of_the_arm() -> None:
    seen = []
    live = Params({"max_velocity": [0.5, 0.25]})
    arm = SimpleNamespace(dt=0.002, joint_names=("a", "b"), params=live, add_observer=seen.append)
    m = SafetyMonitor.attach(arm)
    assert seen == [m] and (m.dt, m.joints, m.record) == (0.002, ("a", "b"), True)
    m.on_attach(0, REST, snap())  # told the defaults: it reads arm.params itself
    assert m.limits[0] == (0.5, 0.25)
    assert SafetyMonitor.attach(arm, record=False).record is False


def test_limits_of_scales_by_the_speed_never_below_the_floor() -> None:
    p = snap(max_velocity=[0.5, 1.0], max_acceleration=2.0, max_jerk=10.0).values
    assert limits_of(p, 2) == ((0.5, 1.0), (2.0, 2.0), (10.0, 10.0))
    assert limits_of(p, 2, 0.5) == ((0.25, 0.5), (1.0, 1.0), (5.0, 5.0))
    assert limits_of(p, 2, 1e-4) == ((1e-3, 1e-3), (1e-3, 1e-3), (1e-3, 1e-3))
    assert limits_of(p, 2, 0.0015) == ((1e-3, 0.0015), (0.003, 0.003), (0.015, 0.015))


def test_zone_of_is_the_min_and_max_joint_angles() -> None:
    p = snap(min_joint_1_angle=0.25, max_joint_1_angle=0.5, min_joint_2_angle=-1.0, max_joint_2_angle=3.0).values
    assert zone_of(p, 2) == ((0.25, -1.0), (0.5, 3.0))


def test_a_goal_brings_its_limits_and_its_zone_widened_to_the_start() -> None:
    m = monitor(at((-0.5, 7.0)))
    goal = snap(max_velocity=0.5, path_tolerance=0.2)
    event = plan(m, Cause.GOAL, goal, 0.5)
    assert m.limits == ((0.25, 0.25), (1.0, 1.0), (5.0, 5.0))
    assert m.zone == ((-0.5, 0.0), (TAU, 7.0))
    assert m.plans[-1] is event
    plan(m, Cause.COMMAND, snap(max_acceleration=4.0))
    assert m.limits == ((1.0, 1.0), (4.0, 4.0), (10.0, 10.0)) and m.zone == ((-1000.0,) * 2, (1000.0,) * 2)
    plan(m, Cause.GOAL, goal)
    plan(m, Cause.STREAM_END, snap())
    assert m.zone == ((-1000.0,) * 2, (1000.0,) * 2)


def test_a_brake_keeps_the_limits_and_zone_in_force_and_a_goal_change_is_not_a_plan() -> None:
    m = monitor(at((1.0, 1.0)))
    plan(m, Cause.GOAL, snap(max_velocity=0.5))
    before = (m.limits, m.zone)
    plan(m, Cause.BRAKE)
    m.on_event(GoalChanged(3, 1, GoalStatus.SUCCEEDED, ""))
    assert (m.limits, m.zone) == before and [e.cause for e in m.plans] == [Cause.GOAL, Cause.BRAKE]


def test_limits_lowered_under_a_moving_reference_keep_the_old_ones_where_larger() -> None:
    m = monitor(params=snap(max_velocity=1.0, max_acceleration=2.0))
    tick(m, (0.0009, 0.0), (0.9, 0.0))
    plan(m, Cause.GOAL, snap(max_velocity=0.5, max_acceleration=4.0))  # 0.9 rad/s is not admitted by 0.5
    assert m.limits == ((1.0, 1.0), (4.0, 4.0), (10.0, 10.0))
    m = monitor(params=snap(max_velocity=1.0))
    tick(m, (0.0004, 0.0), (0.4, 0.0))
    plan(m, Cause.GOAL, snap(max_velocity=0.5))  # admitted: the new limits alone
    assert m.limits == ((0.5, 0.5), (2.0, 2.0), (10.0, 10.0))


def test_the_admits_rule_and_its_band() -> None:
    lim = ((1.0,), (2.0,), (10.0,))
    assert admits(State((0.0,), (1.0,), (0.0,)), lim) and not admits(State((0.0,), (1.0 + 1e-12,), (0.0,)), lim)
    assert admits(State((0.0,), (-1.0,), (0.0,)), lim) and not admits(State((0.0,), (-1.0 - 1e-12,), (0.0,)), lim)
    assert admits(State((0.0,), (0.0,), (-2.0,)), lim) and not admits(State((0.0,), (0.0,), (2.0 + 1e-12,)), lim)
    assert not admits(State((0.0,), (0.0,), (-2.0 - 1e-12,)), lim)
    # run-out r = v + a|a|/(2 j): away from zero within v(1 - 1e-6), braking within v
    r_away = 1.0 * (1 - 1e-6)
    a = 1.0
    v_edge = r_away - a * a / 20
    assert admits(State((0.0,), (v_edge - 1e-9,), (a,)), lim) and not admits(State((0.0,), (v_edge + 1e-9,), (a,)), lim)
    assert admits(State((0.0,), (-v_edge + 1e-9,), (-a,)), lim)
    assert not admits(State((0.0,), (-v_edge - 1e-9,), (-a,)), lim)
    # from rest (v = 0, a != 0): the stricter rule; 1 rad/s² run-out at jerk 0.5 is exactly 1 rad/s
    soft = ((1.0,), (2.0,), (0.5,))
    assert not admits(State((0.0,), (0.0,), (1.0,)), soft) and admits(State((0.0,), (0.0,), (0.999,)), soft)
    # braking (a against v): within v itself; r = -0.9 + 1.9 = 1.0... use a small brake
    v_b = 1.0
    assert admits(State((0.0,), (v_b,), (-0.1,)), lim)  # |r| = 1 - 0.0005 <= 1
    assert admits(State((0.0,), (-0.9999999,), (0.1,)), lim)  # |r| = 0.9994999: braking rule (<= 1)
    assert not admits(State((0.0,), (0.9999995,), (1e-4,)), lim)  # pushing: r > 1 - 1e-6
    assert admits(State((0.0,), (-0.9999995,), (1e-4,)), lim)  # braking: r = 0.9999995 <= 1
    # the band makes every test stricter by that relative amount
    assert admits(State((0.0,), (0.999,), (0.0,)), lim, 1e-3)
    assert not admits(State((0.0,), (0.9991,), (0.0,)), lim, 1e-3)
    assert admits(State((0.0,), (0.0,), (1.998,)), lim, 1e-3)
    assert not admits(State((0.0,), (0.0,), (1.9981,)), lim, 1e-3)
    assert not admits(State((0.0,), (0.99,), (0.05,)), lim, 1e-2)  # r = 0.990125 > 0.99 (1 - 1e-6)
    assert admits(State((0.0,), (0.98,), (0.05,)), lim, 1e-2)


# -- the checks on the reference --------------------------------------------------------------------


@pytest.mark.parametrize("k, what, limit", [(1, "velocity", 1.0), (2, "acceleration", 2.0)])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_references_velocity_and_acceleration_threshold(k: int, what: str, limit: float, sign: float) -> None:
    edge = limit * (1 + SLACK) + ABS
    for value, bad in ((edge - 0.5e-9, False), (edge, False), (edge + 0.5e-9, True)):
        m = monitor()
        deriv = [(0.0, 0.0), (0.0, 0.0)]
        deriv[k - 1] = (0.0, sign * value)
        if bad:
            with caught(rf"^t=0\.001 s: j2 {what} {sign * value:.12g} exceeds the limit in force {limit:.12g}$"):
                tick(m, (0.0, 0.0), *deriv)
        else:
            tick(m, (0.0, 0.0), *deriv)


@pytest.mark.parametrize("side", ["upper", "lower"])
def test_the_references_zone_threshold(side: str) -> None:
    edge = TAU if side == "upper" else 0.0
    out = 1.0 if side == "upper" else -1.0
    for margin, bad in ((0.5e-10, False), (ZONE_SLACK, False), (1.5e-10, True)):
        start = at((edge, 1.0))
        m = monitor(start)
        plan(m, Cause.GOAL, snap())
        p = edge + out * margin
        if bad:
            with caught(rf"^t=0\.001 s: commanded j1 = {p:.9f} rad is outside the safe zone in force "
                        rf"\[0\.000000000, 6\.283185307\]$"):
                tick(m, (p, 1.0))
        else:
            tick(m, (p, 1.0))


@pytest.mark.parametrize("side", ["upper", "lower"])
def test_the_measured_joints_threshold_is_the_zone_widened_by_the_goals_path_tolerance(side: str) -> None:
    edge = TAU if side == "upper" else 0.0
    out = 1.0 if side == "upper" else -1.0
    for margin, bad in ((0.2 - 1e-6, False), (0.2, False), (0.2 + 1e-6, True)):
        m = monitor(at((edge, 1.0)))  # attached with path_tolerance 0.1; the goal's is 0.2
        plan(m, Cause.GOAL, snap(path_tolerance=0.2))
        measured = (edge + out * margin, 1.0)
        if bad:
            with caught(rf"^t=0\.001 s: measured j1 = {measured[0]:.6f} rad is outside the safe zone in force "
                        r"\[0\.000000, 6\.283185\] widened by path_tolerance 0\.2 rad$"):
                tick(m, (edge, 1.0), measured=measured)
        else:
            tick(m, (edge, 1.0), measured=measured)
            assert m.max_tracking_error == pytest.approx(margin)


def test_the_attach_path_tolerance_applies_until_the_first_plan() -> None:
    m = monitor(at((0.0, 0.0)), snap(path_tolerance=0.05))
    m._zone = ((0.0, 0.0), (1.0, 1.0))  # the zone is ±1000 until a goal; narrow it to see the tolerance
    tick(m, (0.0, 0.0), measured=(-0.049, 0.0))
    with caught("widened by path_tolerance 0.05 rad"):
        tick(m, (0.0, 0.0), measured=(-0.051, 0.0))


# -- finite differences of the commanded positions --------------------------------------------------


def _edges(order: int, limit: float, x: float = 0.0) -> tuple[float, float]:
    """Just inside and just past the threshold of the ``order``-th mean derivative at positions ~x."""
    rounding = ULPS * max(1.0, abs(x)) / DT**order
    edge = limit * (1 + SLACK) + rounding
    return edge - 0.01 * rounding - 1e-12, edge + 0.01 * rounding + 1e-12


@pytest.mark.parametrize("x", [0.0, 100.0, -300.0])
def test_the_mean_velocity_threshold(x: float) -> None:
    inside, past = _edges(1, 1.0, x)
    for value, bad in ((inside, False), (past, True)):
        m = monitor(at((x, 0.0)))
        p = (x + value * DT, 0.0)
        measured = (x + value * DT, 0.0)
        got = (p[0] - x) / DT
        if bad:
            assert got > 1.0 * (1 + SLACK) + ULPS * max(1.0, abs(x)) / DT
            with caught(r"^t=0\.001 s: j1 mean velocity .* exceeds the limit in force 1$"):
                tick(m, p, measured=measured)
        elif got <= 1.0 * (1 + SLACK) + ULPS * max(1.0, abs(x)) / DT:
            tick(m, p, measured=measured)


def test_the_mean_acceleration_threshold() -> None:
    inside, past = _edges(2, 2.0)
    for value, bad in ((inside, False), (past, True)):
        m = monitor()
        tick(m, (0.0, 0.0))
        if bad:
            with caught(r"^t=0\.002 s: j1 mean acceleration .* exceeds the limit in force 2$"):
                tick(m, (value * DT**2, 0.0))
        else:
            tick(m, (value * DT**2, 0.0))


def test_the_mean_jerk_threshold() -> None:
    inside, past = _edges(3, 10.0)
    for value, bad in ((inside, False), (past, True)):
        m = monitor()
        tick(m, (0.0, 0.0))
        tick(m, (0.0, 0.0))
        if bad:
            with caught(r"^t=0\.003 s: j1 mean jerk .* exceeds the limit in force 10$"):
                tick(m, (value * DT**3, 0.0))
        else:
            tick(m, (value * DT**3, 0.0))


def test_a_window_reaching_back_before_a_new_plan_obeys_the_larger_limits_over_it() -> None:
    """The mean acceleration over ticks k-2..k obeys the larger limit of ticks k-1 and k; the mean
    jerk over k-3..k the largest of k-2..k; once the window is past the change, the new limit."""
    fast, slow = snap(max_acceleration=4.0, max_jerk=40.0), snap(max_acceleration=2.0, max_jerk=10.0)

    def run(accels: list[float], change_after: int) -> None:
        m = monitor(params=fast)
        xs = [0.0, 0.0]
        for i, acc in enumerate(accels):
            if i == change_after:
                plan(m, Cause.COMMAND, slow)
            x = 2 * xs[-1] - xs[-2] + acc * DT**2
            xs.append(x)
            tick(m, (x, 0.0))

    run([0.0, 3.9], change_after=1)  # the tick under the new plan: the old plan's 4 still in the window
    with caught("mean acceleration"):
        run([0.0, 0.0, 3.9], change_after=1)  # two ticks under the new plan: 2 in force
    # jerk: third differences of positions with a jerk of 30 (fast allows 40, slow 10)
    def jerk_run(ticks_after: int) -> None:
        m = monitor(params=fast)
        xs = [0.0, 0.0, 0.0]
        for i in range(2 + ticks_after):
            if i == 2:
                plan(m, Cause.COMMAND, snap(max_acceleration=4.0, max_jerk=10.0))
            x = 3 * xs[-1] - 3 * xs[-2] + xs[-3] + (30.0 * DT**3 if i == 1 + ticks_after else 0.0)
            xs.append(x)
            tick(m, (x, 0.0))

    jerk_run(1)
    jerk_run(2)
    with caught("mean jerk"):
        jerk_run(3)


def test_every_tick_is_counted_recorded_and_the_tracking_error_kept() -> None:
    m = monitor(at((0.0, 0.0)))
    tick(m, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), measured=(0.01, -0.02))
    tick(m, (0.0, 0.0), measured=(0.005, 0.0))
    assert m.ticks == 2 and m.max_tracking_error == pytest.approx(0.02)
    commanded, measured = m.arrays()
    assert commanded.shape == (2, 7) and measured.shape == (2, 7)
    assert commanded[1, 0] == pytest.approx(2 * DT) and measured[0, 1:3].tolist() == [0.01, -0.02]
    quiet = monitor(record=False)
    tick(quiet, (0.0, 0.0), measured=(0.01, 0.0))
    assert quiet.commanded == [] and quiet.measured == [] and quiet.max_tracking_error == pytest.approx(0.01)


def test_a_non_finite_reference_is_caught_and_a_diverged_measurement_left_to_the_arm() -> None:
    m = monitor()
    tick(m, (0.0, 0.0), measured=(math.nan, 0.0))
    m.on_tick(2, ([0.0, 0.0], [0.0, 0.0], [0.0, 0.0]), [0.0, 0.0], [math.inf, 0.0], [0.0, 0.0])
    assert m.ticks == 2 and m.commanded == []
    for bad in ((math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, -math.inf)):
        p, v, a = ([x, 0.0] for x in bad)
        with caught(r"^t=0\.003 s: the reference is not finite: p="):
            m.on_tick(3, (p, v, a), [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])


def test_a_new_monitor_records_by_default_and_checks_nothing_until_attached() -> None:
    m = SafetyMonitor(DT, JOINTS)
    assert m.record is True
    assert m.limits == ((math.inf, math.inf),) * 3 and m.zone == ((-1000.0,) * 2, (1000.0,) * 2)
    for k in range(1, 6):  # any finite motion inside ±1000 rad: no limits, no tolerance yet
        tick(m, (10.0 * k, -10.0 * k), (1e6, 0.0), (1e9, 0.0), measured=(0.0, 0.0))
    assert m.ticks == 5 and len(m.commanded) == 5


def test_a_plan_needs_the_monitor_attached_and_a_snapshot() -> None:
    # A bare AssertionError, not a SafetyViolation (its subclass): the monitor's own precondition.
    with pytest.raises(AssertionError) as raised:
        plan(SafetyMonitor(DT, JOINTS), Cause.GOAL, snap())  # never attached: no reference state
    assert type(raised.value) is AssertionError
    m = monitor()
    with pytest.raises(AssertionError) as raised:  # a command fed by hand without its snapshot
        m.on_event(PlanStarted(0, Cause.COMMAND, PlanKind.MOVE, None, None, 1.0, (0.0, 0.0), *TOLD))
    assert type(raised.value) is AssertionError


def test_a_state_inside_the_admits_band_counts_as_not_admitted() -> None:
    """A start within ADMIT_BAND (2e-6, relative) of the new limits keeps the old ones too."""
    m = monitor(params=snap(max_velocity=1.0))
    v = 0.5 * (1 - 1e-6)
    tick(m, (v * DT, 0.0), (v, 0.0))
    plan(m, Cause.GOAL, snap(max_velocity=0.5))
    assert m.limits[0] == (1.0, 1.0)
    m = monitor(params=snap(max_velocity=1.0))
    v = 0.5 * (1 - 3e-6)
    tick(m, (v * DT, 0.0), (v, 0.0))
    plan(m, Cause.GOAL, snap(max_velocity=0.5))
    assert m.limits[0] == (0.5, 0.5)


def test_admits_a_brake_whose_run_out_lands_on_the_limit_and_refuses_one_past_it() -> None:
    # r = 0.25 - 2.5·2.5/(2·2.5) = -1.0 exactly: braking, within v_max itself
    assert admits(State((0.0,), (0.25,), (-2.5,)), ((1.0,), (3.0,), (2.5,)))
    # r = 0.05 - 2·2/(2·1) = -1.95: past v_max (braking gets no factor above 1)
    assert not admits(State((0.0,), (0.05,), (-2.0,)), ((1.0,), (2.0,), (1.0,)))


def test_a_smooth_motion_away_from_zero_is_never_flagged() -> None:
    """Constant velocity from 0.3 rad: every finite difference but the first is 0 (or the velocity),
    so a slip in a difference's coefficients or indices reads as a huge derivative."""
    x0, v = 0.3, 0.5
    m = monitor(at((x0, -x0), (v, -v)))
    for k in range(1, 21):
        tick(m, (x0 + v * k * DT, -x0 - v * k * DT), (v, -v), measured=(x0 + v * k * DT, -x0 - v * k * DT))
    assert m.ticks == 20


def test_the_mean_velocity_is_the_last_step_after_a_full_window() -> None:
    m = monitor()
    for _ in range(3):
        tick(m, (0.0, 0.0))
    with caught("j1 mean velocity"):  # the velocity rule is checked before the acceleration's
        tick(m, (1.1 * DT, 0.0))


def test_the_rounding_room_follows_the_last_four_positions_only() -> None:
    """Before attach the monitor has no limits: the reference may sit at 999 rad; four ticks later
    that position has left the window, so the rounding room is 64 ulps of 1 rad, not of 999."""
    m = SafetyMonitor(DT, JOINTS)
    tick(m, (999.0, 0.0))
    for _ in range(3):
        tick(m, (0.0, 0.0))
    plan(m, Cause.COMMAND, snap())  # now 1 rad/s
    value = 1.0 * (1 + SLACK) + 2e-9  # past 1 + 1e-9 + 64 ulps/dt, inside 1 + 1e-9 + 999·64 ulps/dt
    with caught("j1 mean velocity"):
        tick(m, (value * DT, 0.0))
