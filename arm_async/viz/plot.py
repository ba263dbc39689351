"""Plots of a recording (``arm-async plot FILE.mcap -o FILE.png``), with matplotlib (no pyplot).

``plot_recording`` draws, per joint (columns), the position, velocity, acceleration and jerk
(rows): the commanded reference (what the Safety rules bound: its acceleration and jerk are
exact) and the measured joints (position, velocity, and acceleration by finite differences of
the 50 Hz velocity), against the limits in force (``/arm_mover/limits``: the zone, ±max_velocity,
±max_acceleration, ±max_jerk), with each goal's phases shaded: executing green, canceling orange,
labelled with how it ended; and each stop of Safety rule 8 (``/safety/rule8``) marked on the time
axis of every panel: a stream brake as a solid red vertical line, a rejected goal as a dashed brown
one, labelled on the position row with the pair that stopped it.

``plot_lesson_vs_recording`` puts the lesson's way beside ours for the recording's first goal:
the lesson's arm_mover publishes the target once (a step) to Gazebo's PID position controllers,
simulated as the benchmark's figure 6 does (``arm_async.bench.lesson_servo.lesson_motion``), against our
jerk-limited move as recorded.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._deps import need
from .channels import TOPICS

__all__ = ("Goal", "RecordingData", "Rule8Stop", "plot_lesson_vs_recording", "plot_recording", "read_recording")

Progress = Callable[[int, int], None]
"""``progress(done, total)``: messages read so far, of all the plot reads."""

_ROWS = (("position", "{u}"), ("velocity", "{u}/s"), ("acceleration", "{u}/s²"), ("jerk", "{u}/s³"))
_PHASE_COLOURS = {"EXECUTING": "#2ca02c", "CANCELING": "#ff7f0e"}
#: The safe zone (position) and the limits in force (velocity, acceleration, jerk) look different.
_ZONE = {"color": "#9467bd", "lw": 1.0, "ls": "-."}
_LIMIT = {"color": "#d62728", "lw": 0.9, "ls": ":"}
#: Safety rule 8's stops, by ``kind``: a stream brake, a rejected goal.
_RULE8 = {"stream brake": {"color": "#d62728", "lw": 1.3, "ls": "-"},
          "goal rejected": {"color": "#8c564b", "lw": 1.1, "ls": "--"}}
#: Head room above the highest line [fraction of the data range]: the goal labels sit there, clear
#: of the limit lines.
_HEAD_ROOM = 0.22


@dataclass
class Goal:
    """One goal's life in a recording: when it started, when it began canceling, how it ended."""

    goal_id: int
    start: float
    end: float | None = None
    canceling: float | None = None
    status: str = "EXECUTING"
    target: list[float] | None = None


@dataclass
class Rule8Stop:
    """One stop of Safety rule 8 in a recording (``/safety/rule8``).

    Attributes:
        stamp: When it was decided [s of sim time].
        kind: "stream brake" or "goal rejected".
        goal_id: The rejected goal's id (None: a stream brake).
        pair: The pair that stopped it: its bodies, or ``keep-out box <n>``.
        distance: Their distance where the plan came too close [m] (-inf: no brake could be planned).
    """

    stamp: float
    kind: str
    goal_id: int | None
    pair: tuple[str, str]
    distance: float

    @property
    def label(self) -> str:
        """How the plot labels it."""
        what = "brake" if self.kind == "stream brake" else f"#{self.goal_id} rejected"
        first, second = (p.replace("keep-out box", "box") for p in self.pair)
        return f"rule 8 {what}: {first} / {second}"


@dataclass
class RecordingData:
    """What ``read_recording`` reads: arrays per topic, times in seconds of sim time.

    Attributes:
        joints: Joint names; ``units`` their unit ("rad" or "m").
        states: (n,) stamps [s], and ``position``/``velocity``/``effort`` (n, N) of the measured joints.
        reference: (m,) stamps [s], and ``commanded`` with keys position/velocity/acceleration/jerk (m, N).
        limits: Each change of the limits in force: (stamp [s], record with max_velocity, ... zone_max).
        goals: Every goal, in the order they started.
        rule8: Every stop of Safety rule 8, in time order.
        messages: Messages per topic in the file.
    """

    joints: list[str]
    units: list[str]
    states: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    reference: np.ndarray
    commanded: dict[str, np.ndarray]
    limits: list[tuple[float, dict[str, Any]]]
    goals: list[Goal]
    messages: dict[str, int] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)
    rule8: list[Rule8Stop] = field(default_factory=list)


def read_recording(path: str | os.PathLike[str], progress: Progress | None = None) -> RecordingData:
    """Read what the plots need from an arm_async MCAP recording.

    Raises:
        ValueError: the file is not an MCAP recording of an arm (the message says what is missing).
    """
    need("mcap", "reading a recording")
    need("mcap_protobuf", "reading a recording")
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    from .recorder import read_metadata

    wanted = [TOPICS[k] for k in ("joint_states", "reference", "limits", "status", "rule8")]
    with open(path, "rb") as f:
        try:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            summary = reader.get_summary()
            meta = read_metadata(reader)
        except (McapError, ValueError, EOFError) as exc:
            raise ValueError(f"{os.fspath(path)!r} is not a readable MCAP file ({exc})") from None
        counts: dict[str, int] = {}
        if summary is not None and summary.statistics is not None:
            counts = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
        total = sum(counts.get(t, 0) for t in wanted)
        if counts and not counts.get(TOPICS["joint_states"]):
            raise ValueError(f"{os.fspath(path)!r} has no {TOPICS['joint_states']} messages: it is not a recording "
                             "of an arm (arm-async ... --record FILE.mcap makes one)")
        times: list[float] = []
        pos: list[list[float]] = []
        vel: list[list[float]] = []
        eff: list[list[float]] = []
        ref_t: list[float] = []
        ref: dict[str, list[list[float]]] = {k: [] for k in ("position", "velocity", "acceleration", "jerk")}
        limits: list[tuple[float, dict[str, Any]]] = []
        goals: dict[int, Goal] = {}
        rule8: list[Rule8Stop] = []
        names: list[str] | None = meta.get("joints")
        done = 0
        for _schema, channel, message in reader.iter_messages(topics=wanted):
            topic = channel.topic
            if topic == TOPICS["joint_states"]:
                decoded = _decode(channel, _schema, message.data)
                if names is None:
                    names = [j.name for j in decoded.joints]
                times.append(message.log_time / 1e9)
                pos.append([j.position for j in decoded.joints])
                vel.append([j.velocity for j in decoded.joints])
                eff.append([j.effort for j in decoded.joints])
            else:
                record = json.loads(message.data)
                if topic == TOPICS["reference"]:
                    ref_t.append(record["stamp"])
                    for k, rows in ref.items():
                        rows.append(record[k])
                elif topic == TOPICS["limits"]:
                    limits.append((record["stamp"], record))
                elif topic == TOPICS["status"]:
                    g = goals.setdefault(record["goal_id"], Goal(record["goal_id"], record["stamp"]))
                    g.status = record["status"]
                    g.target = record.get("target", g.target)
                    if record["status"] == "CANCELING":
                        g.canceling = record["stamp"]
                    if record.get("terminal"):
                        g.end = record["stamp"]
                elif topic == TOPICS["rule8"]:
                    box = f"keep-out box {record['box']}"
                    first, second = (b if b is not None else box for b in record["bodies"])
                    distance = record["distance"]
                    rule8.append(Rule8Stop(record["stamp"], record["kind"], record["goal_id"], (first, second),
                                           float("-inf") if distance is None else distance))
            done += 1
            if progress is not None and done % 2000 == 0:
                progress(done, total)
        if progress is not None:
            progress(done, total)
    if not times:
        raise ValueError(f"{os.fspath(path)!r} has no joint states: it is not a recording of an arm")
    n = len(names or [])

    def arr(rows: list[list[float]], width: int) -> np.ndarray:
        return np.array(rows, dtype=float).reshape(-1, width)

    return RecordingData(
        joints=list(names or []), units=list(meta.get("units") or ["rad"] * n), states=np.array(times),
        position=arr(pos, n), velocity=arr(vel, n), effort=arr(eff, n), reference=np.array(ref_t),
        commanded={k: arr(v, n) for k, v in ref.items()}, limits=limits,
        goals=sorted(goals.values(), key=lambda g: g.start), messages=counts, metadata=meta,
        rule8=sorted(rule8, key=lambda stop: stop.stamp),
    )


_DECODERS: dict[int, Callable[[bytes], Any]] = {}


def _decode(channel: Any, schema: Any, data: bytes) -> Any:
    decoder = _DECODERS.get(id(schema))
    if decoder is None:
        from mcap_protobuf.decoder import DecoderFactory

        decoder = DecoderFactory().decoder_for(channel.message_encoding, schema)
        if decoder is None:
            raise ValueError(f"channel {channel.topic!r} is not protobuf ({channel.message_encoding!r}): it is not "
                             "a recording of an arm")
        _DECODERS[id(schema)] = decoder
    return decoder(data)


def _figure(width: float, height: float) -> Any:
    need("matplotlib", "the plots")
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=100, layout="constrained")


def _steps(limits: list[tuple[float, dict[str, Any]]], key: str, joint: int,
           end: float) -> tuple[np.ndarray, np.ndarray]:
    """The limit ``key`` of ``joint`` as a step function until ``end`` [s]."""
    t = [s for s, _ in limits] + [end]
    v = [rec[key][joint] for _, rec in limits]
    return np.array(t), np.array(v + v[-1:])


def _shade(ax: Any, goals: list[Goal], end: float, label: bool) -> None:
    for g in goals:
        stop = g.end if g.end is not None else end
        cancel = g.canceling if g.canceling is not None else stop
        ax.axvspan(g.start, cancel, color=_PHASE_COLOURS["EXECUTING"], alpha=0.10, lw=0)
        if cancel < stop:
            ax.axvspan(cancel, stop, color=_PHASE_COLOURS["CANCELING"], alpha=0.18, lw=0)
        if label:
            ax.annotate(f"#{g.goal_id} {g.status.lower()}", (g.start, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(2, -2), textcoords="offset points", va="top", fontsize=7, color="#333")


def _mark_rule8(ax: Any, stops: list[Rule8Stop], label: bool) -> None:
    """Each stop of rule 8 as a vertical line at its time; ``label``: with the pair beside it."""
    for stop in stops:
        ax.axvline(stop.stamp, **_RULE8.get(stop.kind, _RULE8["stream brake"]), gid="rule8",
                   label=f"rule 8: {stop.kind}")
        if label:
            ax.annotate(stop.label, (stop.stamp, 0.0), xycoords=("data", "axes fraction"), xytext=(2, 3),
                        textcoords="offset points", rotation=90, va="bottom", ha="left", fontsize=6,
                        color=_RULE8.get(stop.kind, _RULE8["stream brake"])["color"], gid="rule8")


def plot_recording(
    source: str | os.PathLike[str] | RecordingData,
    out: str | os.PathLike[str],
    *,
    joints: list[str] | None = None,
    progress: Progress | None = None,
    title: str | None = None,
) -> Path:
    """Draw a recording's joints against the limits in force (see the module docstring) to ``out``
    (PNG, or any format matplotlib writes by the suffix). Returns the path written.

    Args:
        source: The ``.mcap`` file, or what ``read_recording`` read from it.
        out: The image file.
        joints: Only these joints (default: every joint).
        progress: Called while reading, ``progress(done, total)`` messages.
        title: The figure's title (default: the file's name and what it holds).
    """
    data = source if isinstance(source, RecordingData) else read_recording(source, progress)
    names = data.joints
    pick = list(range(len(names))) if joints is None else [_index(names, j) for j in joints]
    t_end = float(max(data.states[-1], data.reference[-1] if data.reference.size else 0.0))
    cols = len(pick)
    fig = _figure(3.3 * cols + 0.8, 9.0)
    axes = fig.subplots(4, cols, sharex=True, squeeze=False)
    acc_measured = np.gradient(data.velocity, data.states, axis=0) if len(data.states) > 2 else None
    keys = {"velocity": "max_velocity", "acceleration": "max_acceleration", "jerk": "max_jerk"}
    for c, j in enumerate(pick):
        unit = data.units[j] if j < len(data.units) else "rad"
        for r, (quantity, fmt) in enumerate(_ROWS):
            ax = axes[r][c]
            _shade(ax, data.goals, t_end, label=(r == 0))
            _mark_rule8(ax, data.rule8, label=(r == 0))
            if data.reference.size:
                ax.plot(data.reference, data.commanded[quantity][:, j], color="#1f77b4", lw=1.2,
                        drawstyle="steps-post" if quantity == "jerk" else "default", label="commanded")
            measured = {"position": data.position, "velocity": data.velocity}.get(quantity)
            if measured is not None:
                ax.plot(data.states, measured[:, j], color="#111", lw=0.8, ls="--", label="measured")
            elif quantity == "acceleration" and acc_measured is not None:
                ax.plot(data.states, acc_measured[:, j], color="#888", lw=0.7, label="measured (finite diff.)")
            if data.limits:
                if quantity == "position":
                    for key in ("zone_min", "zone_max"):
                        tt, vv = _steps(data.limits, key, j, t_end)
                        vv = np.where(np.abs(vv) >= 999.0, np.nan, vv)  # commands: only the ±1000 bound
                        ax.step(tt, vv, where="post", **_ZONE, label="safe zone" if key == "zone_min" else None)
                else:
                    tt, vv = _steps(data.limits, keys[quantity], j, t_end)
                    ax.step(tt, vv, where="post", **_LIMIT, label="limit in force")
                    ax.step(tt, -vv, where="post", **_LIMIT)
            if r == 0:
                low, high = ax.get_ylim()
                ax.set_ylim(low, high + _HEAD_ROOM * (high - low))  # the goal labels' row, above every line
            ax.grid(True, alpha=0.3)
            if r == 0:
                ax.set_title(names[j], fontsize=10)
            if c == 0:
                ax.set_ylabel(f"{quantity} [{fmt.format(u=unit)}]")
            if r == 3:
                ax.set_xlabel("sim time [s]")
    handles, labels = axes[0][0].get_legend_handles_labels()
    h2, l2 = axes[1][0].get_legend_handles_labels()
    seen = dict(zip(labels + l2, handles + h2, strict=True))
    from matplotlib.patches import Patch

    seen["goal executing"] = Patch(color=_PHASE_COLOURS["EXECUTING"], alpha=0.25)
    seen["goal canceling"] = Patch(color=_PHASE_COLOURS["CANCELING"], alpha=0.35)
    for key in [k for k in seen if k.startswith("rule 8")]:  # last: the legend's columns keep their widths
        seen[key] = seen.pop(key)
    fig.legend(list(seen.values()), list(seen.keys()), loc="outside lower center", fontsize=8,
               ncol=min(len(seen), 3 * cols))  # three entries per joint column fit its width
    name = Path(os.fspath(source)).name if not isinstance(source, RecordingData) else "recording"
    stops = f", {len(data.rule8)} rule-8 stop(s)" if data.rule8 else ""
    fig.suptitle(title or f"{name}: {len(data.states)} joint states over {t_end:.2f} s, {len(data.goals)} goal(s)"
                 f"{stops}", fontsize=11)
    return _save(fig, out)


def _index(names: list[str], joint: str) -> int:
    if joint not in names:
        raise ValueError(f"no joint {joint!r} in the recording; its joints: {', '.join(names)}")
    return names.index(joint)


def _save(fig: Any, out: str | os.PathLike[str]) -> Path:
    path = Path(out)
    if path.parent and not path.parent.exists():
        raise FileNotFoundError(f"cannot write {str(path)!r}: the folder {str(path.parent)!r} does not exist")
    fig.savefig(path)
    return path


def plot_lesson_vs_recording(
    source: str | os.PathLike[str] | RecordingData,
    out: str | os.PathLike[str],
    *,
    progress: Progress | None = None,
) -> Path:
    """The lesson's step command beside our recorded move, for the recording's first goal (see the
    module docstring). The recording must be of the lesson's two-joint arm, the goal from rest at
    (0, 0) as in the lesson.

    Raises:
        ValueError: no goal, another arm, or a start away from (0, 0).
    """
    from ..bench.lesson_servo import lesson_motion

    data = source if isinstance(source, RecordingData) else read_recording(source, progress)
    if data.joints != ["joint_1", "joint_2"]:
        raise ValueError(f"the lesson comparison needs a recording of the lesson's arm (joint_1, joint_2); "
                         f"this one has {', '.join(data.joints)}")
    goal = next((g for g in data.goals if g.target is not None), None)
    if goal is None:
        raise ValueError("the recording has no goal to compare (record a safe_move, e.g. arm-async demo --record)")
    k = int(np.searchsorted(data.states, goal.start))
    start = data.position[max(k - 1, 0)]
    if np.abs(start).max() > 1e-3:
        raise ValueError(f"the lesson's arm starts at (0, 0); this recording's goal #{goal.goal_id} starts at "
                         f"({start[0]:.3f}, {start[1]:.3f})")
    target = (float(goal.target[0]), float(goal.target[1]))  # type: ignore[index]
    end = (goal.end if goal.end is not None else float(data.states[-1])) - goal.start
    horizon = max(4.0, end + 1.0)
    dt, qs, _ = lesson_motion(target, horizon)
    lt = np.arange(len(qs)) * dt
    lv = np.diff(qs, axis=0) / dt
    la = np.diff(lv, axis=0) / dt
    lj = np.diff(la, axis=0) / dt
    lesson = {"position": (lt, qs), "velocity": (lt[1:], lv), "acceleration": (lt[2:], la), "jerk": (lt[3:], lj)}
    ours_t = data.reference - goal.start
    keep = (ours_t >= -0.05) & (ours_t <= horizon)
    ms = (data.states - goal.start >= -0.05) & (data.states - goal.start <= horizon)
    fig = _figure(11.0, 9.5)
    axes = fig.subplots(4, 2, sharex=True, squeeze=False)
    colours = ("#1f77b4", "#ff7f0e")
    limit = data.limits[0][1] if data.limits else None
    for r, (quantity, fmt) in enumerate(_ROWS):
        unit = fmt.format(u="rad")
        left, right = axes[r]
        lt_q, lq = lesson[quantity]
        for j in range(2):
            left.plot(lt_q, lq[:, j], color=colours[j], lw=1.0, label=f"joint_{j + 1}")
            right.plot(ours_t[keep], data.commanded[quantity][keep, j], color=colours[j], lw=1.2,
                       label=f"joint_{j + 1}")
            if quantity in ("position", "velocity"):
                measured = data.position if quantity == "position" else data.velocity
                right.plot(data.states[ms] - goal.start, measured[ms, j], color="#111", lw=0.6, ls="--")
        if quantity == "position":
            for j in range(2):
                left.step([0, 0, horizon], [0.0, target[j], target[j]], where="post", color=colours[j], lw=0.8, ls=":",
                          label="the lesson's command (a step)" if j == 0 else None)
        peak_l, peak_r = float(np.abs(lq).max()), float(np.abs(data.commanded[quantity][keep]).max())
        for ax, peak in ((left, peak_l), (right, peak_r)):
            ax.text(0.99, 0.95, f"peak |{quantity}| {peak:,.3g} {unit}", transform=ax.transAxes, ha="right", va="top",
                    fontsize=8, bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8})
        if limit is not None and quantity != "position":
            key = {"velocity": "max_velocity", "acceleration": "max_acceleration", "jerk": "max_jerk"}[quantity]
            for ax in (left, right):
                for sign in (1, -1):
                    ax.axhline(sign * limit[key][0], color="#d62728", lw=0.8, ls=":")
        left.set_ylabel(f"{quantity} [{unit}]")
        for ax in (left, right):
            ax.grid(True, alpha=0.3)
    axes[0][0].set_title("the lesson: one step setpoint to Gazebo's PID (p 100, d 10), soft-limits handle\n"
                         "measured motion, derivatives by finite differences at 1 kHz", fontsize=9, loc="left")
    axes[0][1].set_title("arm_async: a ruckig jerk-limited safe_move (recorded)\ncommanded reference; measured dashed",
                         fontsize=9, loc="left")
    axes[0][0].legend(fontsize=7, loc="center right")
    axes[3][0].set_xlabel("time since the goal [s]")
    axes[3][1].set_xlabel("time since the goal [s]")
    fig.suptitle(f"safe_move(0, 0) -> ({target[0]:g}, {target[1]:g}): the lesson's step command vs our jerk-limited "
                 "move (red dotted: our limits)", fontsize=11)
    return _save(fig, out)
