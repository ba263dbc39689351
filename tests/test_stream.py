"""Command streams: velocity from consecutive samples, aim one period ahead, stop detection."""

from __future__ import annotations

import pytest

from arm_async._core.follower import STREAM_GAP, CommandStream

DT = 0.001


def test_first_sample_stops_at_the_target() -> None:
    stream = CommandStream(DT)
    assert stream.sample(0, (0.5, 0.5), (1.0, 1.0)) == ((0.5, 0.5), None)
    assert stream.last == (0.5, 0.5)


def test_next_samples_pass_through_at_the_streams_velocity_aiming_one_period_ahead() -> None:
    stream = CommandStream(DT)
    stream.sample(0, (0.0, 0.0), (1.0, 1.0))
    aim, velocity = stream.sample(100, (0.05, -0.02), (1.0, 1.0))
    assert velocity == pytest.approx((0.5, -0.2))
    assert aim == pytest.approx((0.10, -0.04))
    assert stream.deadline == 250  # 1.5 sample periods later


def test_velocity_is_kept_below_the_limit() -> None:
    stream = CommandStream(DT)
    stream.sample(0, (0.0, 0.0), (1.0, 1.0))
    _, velocity = stream.sample(10, (1.0, -1.0), (1.0, 1.0))
    assert velocity == pytest.approx((0.95, -0.95))


def test_a_long_gap_or_a_restart_begins_a_new_stream() -> None:
    stream = CommandStream(DT)
    stream.sample(0, (0.0, 0.0), (1.0, 1.0))
    gap = int(STREAM_GAP / DT) + 1
    assert stream.sample(gap, (0.1, 0.1), (1.0, 1.0))[1] is None
    stream.restart()
    assert stream.sample(gap + 10, (0.2, 0.2), (1.0, 1.0))[1] is None
