"""Mutation check: every named, deliberately broken version of arm_async must fail its tests.

Not part of the default run (pytest does not collect it). Run it from the repository root:

    python tests/mutants.py            # every mutant
    python tests/mutants.py clamp-off  # some, by name

For each mutant the tree is copied to a temporary folder, one piece of source is replaced by its
broken version (the script checks that the original text occurs exactly once, so a mutant can
never silently apply nothing), and the tests that guard that piece run against the copy. A mutant
is *killed* when those tests fail. The script prints a table and exits 1 if any mutant survives.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parent.parent
TIMEOUT = 600  # [s] per mutant; a hang counts as killed, and is reported as such


class Mutant(NamedTuple):
    name: str
    what: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


MUTANTS = [
    # -- the viz extra (arm_async/viz/): each named behaviour broken once --------------------
    Mutant(
        "viz-drop-queued-states",
        "the recorder's close does not log the joint states still queued",
        "arm_async/viz/channels.py",
        "            while (state := states.receive_nowait()) is not None:\n                self._on_state(state)\n",
        "",
        ("tests/test_viz_record.py::test_a_recording_keeps_the_states_published_while_its_block_ends",
         "tests/test_viz_record.py"),
    ),
    Mutant(
        "viz-frame-log-time",
        "camera frames are logged at the latest joint state's time, not at their own stamp",
        "arm_async/viz/channels.py",
        '        self._log("image", image, t)',
        '        self._log("image", image, ns(self.last_stamp))',
        ("tests/test_viz_record.py",),
    ),
    Mutant(
        "viz-stale-kinematics",
        "forward kinematics does not run after the joint positions are written",
        "arm_async/viz/geometry.py",
        "        self.data.qpos[self._qpos] = position\n        mujoco.mj_kinematics(self.model, self.data)",
        "        self.data.qpos[self._qpos] = position",
        ("tests/test_viz_record.py",),
    ),
    Mutant(
        "viz-no-meshes",
        "the scene update leaves mesh geoms out",
        "arm_async/viz/geometry.py",
        "def scene_entities(model: mujoco.MjModel, meshes: bool = True)",
        "def scene_entities(model: mujoco.MjModel, meshes: bool = False)",
        ("tests/test_viz_record.py",),
    ),
    Mutant(
        "viz-limits-no-rule-2",
        "the recorded limits in force ignore the Safety rules' rule 2 (lowered under a moving arm)",
        "arm_async/viz/channels.py",
        "        if self._limits is not None and not new.admits(state):",
        "        if False:",
        ("tests/test_viz_files.py",),
    ),
    Mutant(
        "viz-no-canceling-phase",
        "the plot's reader forgets when a goal began canceling",
        "arm_async/viz/plot.py",
        '                    if record["status"] == "CANCELING":\n                        g.canceling = record["stamp"]\n',
        "",
        ("tests/test_viz_files.py",),
    ),
    Mutant(
        "viz-set-never-applied",
        "a valid parameter set from the app is answered but never reaches the arm",
        "arm_async/viz/live.py",
        "                self.portal.call(self._apply, changes)",
        "                pass",
        ("tests/test_viz_live.py",),
    ),
    Mutant(
        "viz-cancel-noop",
        "the cancel service answers without cancelling",
        "arm_async/viz/live.py",
        "        canceled = handle.cancel()",
        "        canceled = handle.status.name in ('ACCEPTED', 'EXECUTING')",
        ("tests/test_viz_live.py",),
    ),
    Mutant(
        "viz-safe-move-answers-early",
        "safe_move answers at acceptance even when asked to wait",
        "arm_async/viz/live.py",
        '        if not request.get("wait", True):',
        "        if True:",
        ("tests/test_viz_live.py",),
    ),
    Mutant(
        "viz-time-flood",
        "the live view broadcasts the time at every joint state (a fast arm floods the clients)",
        "arm_async/viz/live.py",
        '                if now - clock["sent"] >= 1.0 / TIME_RATE:',
        "                if True:",
        ("tests/test_viz_live.py",),
    ),
    Mutant(
        "viz-always-render",
        "the live view subscribes to the camera whether or not a client watches it",
        "arm_async/viz/channels.py",
        "        wanted = image.has_sinks()",
        "        wanted = True",
        ("tests/test_viz_live.py",),
    ),
    Mutant(
        "viz-video-skips-queued",
        "the video writer drops the frames still queued when the block ends",
        "arm_async/viz/video_writer.py",
        "            writer.submit(frame, wait=True)",
        "            pass",
        ("tests/test_viz_record.py::test_a_video_keeps_the_frames_published_while_its_block_ends",
         "tests/test_viz_record.py", "tests/test_viz_files.py"),
    ),
    Mutant(
        "viz-imported-by-the-cli",
        "every command imports the viz glue, viz flags or not",
        "arm_async/cli.py",
        "    if not (args.foxglove or args.record or args.video):\n        return nullcontext()\n",
        "",
        ("tests/test_viz_files.py",),
    ),

    Mutant(
        "brake-with-goal-limits",
        "a motion obeys its own limits even from a state they do not admit, so brakes use them",
        "arm_async/_core/envelope.py",
        "return limits if limits.admits(state) else limits.widest(self.limits)",
        "return limits",
        ("tests/test_safety.py",),
    ),
    Mutant(
        "clamp-off",
        "safe_move does not clamp its target into the safe zone",
        "arm_async/arm.py",
        "goal, clamped = zone.clamp(requested)",
        "goal, clamped = requested, (False,) * len(requested)",
        ("tests/test_action.py::test_the_lessons_story",),
    ),
    Mutant(
        "cancel-ignored",
        "GoalHandle.cancel() does nothing",
        "arm_async/goals.py",
        "        if self._status in (GoalStatus.ACCEPTED, GoalStatus.EXECUTING):\n"
        "            self._transition(GoalStatus.CANCELING)\n            return True",
        "        if False:\n            return True",
        ("tests/test_lifecycle.py", "tests/test_action.py"),
    ),
    Mutant(
        "extrema-check-skipped",
        "plan_move never checks the direct plan's position extrema against the zone",
        "trajectories/plan.py",
        "    lo, hi = plan.position_extrema()\n    tol = ZONE_TOLERANCE",
        "    return True\n    lo, hi = plan.position_extrema()\n    tol = ZONE_TOLERANCE",
        ("tests/test_trajectories_plan.py", "tests/test_trajectories_stepper.py"),
    ),
    Mutant(
        "look-away-still-always",
        "look_away's 'moving' test always says still",
        "arm_async/nodes.py",
        '    """Whether the arm moves: a joint moved more than ``STILL_THRESHOLD`` since ``last_moving``',
        '    return False\n    """Whether the arm moves: a joint moved more than ``STILL_THRESHOLD`` since ``last_moving``',
        ("tests/test_nodes.py",),
    ),
    Mutant(
        "look-away-lesson-rule-only",
        "look_away's 'moving' test without the velocity rule (misses jerk-limited starts)",
        "arm_async/nodes.py",
        ") or any(\n        abs(v) > STILL_VELOCITY for v in state.velocity\n    )",
        ")",
        ("tests/test_nodes.py",),
    ),
    Mutant(
        "uniform-always",
        "Frame.is_uniform always says uniform",
        "arm_async/messages.py",
        "        data = self.image.reshape(-1)",
        "        return True\n        data = self.image.reshape(-1)",
        ("tests/test_nodes.py",),
    ),
    Mutant(
        "uniform-by-pixel",
        "Frame.is_uniform compares pixels, not bytes (a uniform red counts as uniform)",
        "arm_async/messages.py",
        "        data = self.image.reshape(-1)",
        "        data = self.image.reshape(-1, 3)",
        ("tests/test_nodes.py",),
    ),
    Mutant(
        "preempt-unmarked",
        "a new goal takes over without ending the old one",
        "arm_async/_core/supervisor.py",
        '            self.preempt(f"preempted by goal #{request.id}")',
        "            pass",
        ("tests/test_action.py::test_preemption_is_continuous_and_ends_the_old_goal_when_the_new_starts",),
    ),
    Mutant(
        "feedback-never",
        "goal feedback is never published",
        "arm_async/_core/supervisor.py",
        "            handle._feedback.publish(\n",
        "            (lambda *a: None)(\n",
        ("tests/test_action.py::test_feedback_runs_until_the_goal_ends",),
    ),
    Mutant(
        "no-settle",
        "fast mode steps after one checkpoint instead of waiting for every other task to block",
        "arm_async/_core/settle.py",
        '    """``settle()`` for one member: returns once every task but the parked members is blocked."""',
        '    """``settle()`` for one member."""\n        await anyio.lowlevel.checkpoint()\n        return True',
        ("tests/test_determinism.py",),
    ),
    Mutant(
        "one-waiter",
        "a subscription remembers only its newest waiting receiver",
        "arm_async/topics.py",
        "        self._waiters.append(waiter)\n        try:",
        "        self._waiters.clear()\n        self._waiters.append(waiter)\n        try:",
        ("tests/test_topics.py",),
    ),
    Mutant(
        "sleeper-left-behind",
        "a cancelled sim-time sleep leaves its entry in the clock",
        "arm_async/_core/clock.py",
        "            if not entry.event.is_set():  # cancelled: leave the heap now\n                self._remove(entry)",
        "            pass",
        ("tests/test_lifecycle.py",),
    ),
    Mutant(
        "brake-uncovered",
        "plan_brake brakes within limits that do not cover the state",
        "trajectories/plan.py",
        "    lim = limits if limits.admits(start) else limits.covering(start)",
        "    lim = limits",
        ("tests/test_trajectories_plan.py",),
    ),
    Mutant(
        "same-tick-new-stream",
        "two commands in one tick start a new stream",
        "arm_async/_core/follower.py",
        "        if self._last is not None and self._last[0] == tick:",
        "        if False:",
        ("tests/test_safety.py", "tests/test_stream.py"),
    ),
    Mutant(
        "canceled-then-preempted",
        "a canceled goal that is then preempted ends PREEMPTED",
        "arm_async/_core/supervisor.py",
        "        if active.handle.status is GoalStatus.CANCELING:\n            self._end(GoalStatus.CANCELED,",
        "        if False:\n            self._end(GoalStatus.CANCELED,",
        ("tests/test_lifecycle.py",),
    ),
    Mutant(
        "progress-one-while-canceling",
        "feedback progress reads 1.0 while CANCELING",
        "arm_async/_core/supervisor.py",
        "                else:\n                    progress = active.progress",
        "                else:\n                    progress = 1.0",
        ("tests/test_lifecycle.py",),
    ),
    Mutant(
        "command-unchecked",
        "arm.command accepts a target it cannot reach within the longest plan",
        "arm_async/arm.py",
        "            if least > 0.99 * MAX_DURATION:",
        "            if False:",
        ("tests/test_safety.py",),
    ),
    Mutant(
        "command-failure-kills",
        "a planning failure on the command path propagates out of the stepping task",
        "arm_async/_core/follower.py",
        "        except TrajectoryError as exc:\n            self.errors += 1",
        "        except ZeroDivisionError as exc:\n            self.errors += 1",
        ("tests/test_safety.py",),
    ),
    Mutant(
        "unplannable-goal-accepted",
        "a goal whose plan fails is accepted (and never ends) instead of rejected",
        "arm_async/_core/supervisor.py",
        "        if request.error is not None:\n            log.warning",
        "        if False:\n            log.warning",
        ("tests/test_lifecycle.py", "tests/test_action.py"),
    ),
    Mutant(
        "cancel-not-immediate",
        "cancel() leaves the status EXECUTING until the stepping task gets to it",
        "arm_async/goals.py",
        "            self._transition(GoalStatus.CANCELING)\n            return True",
        "            self.__dict__['_pending_cancel'] = True\n            return True",
        ("tests/test_lifecycle.py",),
    ),
    Mutant(
        "remote-orphans-kept",
        "the server keeps running the goals of a client whose liveliness token lapsed",
        "arm_async/remote/server.py",
        "            if goal.client == client and not goal.handle.done:\n                self._orphan(goal)",
        "            if goal.client == client and not goal.handle.done:\n                pass",
        ("tests/test_remote_faults.py::test_a_client_killed_mid_goal_has_its_goal_canceled_and_the_arm_brakes",),
    ),
    Mutant(
        "remote-server-loss-ignored",
        "a client ignores the lapse of the server's liveliness token",
        "arm_async/remote/client.py",
        "        if sample.kind == zenoh.SampleKind.DELETE:\n            self._lose(",
        "        if False:\n            self._lose(",
        ("tests/test_remote_faults.py::test_a_server_that_disappears_gives_every_client_connection_lost_within_2_s",),
    ),
    Mutant(
        "remote-nonfinite-accepted",
        "the wire lets non-finite numbers through",
        "arm_async/remote/wire.py",
        "    if not math.isfinite(x):\n        raise ProtocolError(f\"{what} must be finite, got {x!r}\")",
        "    if False:\n        raise ProtocolError(f\"{what} must be finite, got {x!r}\")",
        ("tests/test_remote_wire.py",),
    ),
    Mutant(
        "remote-unknown-fields-accepted",
        "the wire accepts fields it does not know",
        "arm_async/remote/wire.py",
        "    unknown = [k for k in obj if k not in required and k not in optional]",
        "    unknown = []",
        ("tests/test_remote_wire.py",),
    ),
    Mutant(
        "remote-cancel-local-only",
        "RemoteGoalHandle.cancel() turns CANCELING locally but never tells the server",
        "arm_async/remote/client.py",
        "        if requested:\n            self._arm._send_cancel(self.goal_id)",
        "        if False:\n            self._arm._send_cancel(self.goal_id)",
        ("tests/test_remote_api.py::test_cancel_turns_canceling_at_once_and_the_arm_brakes",),
    ),
    Mutant(
        "remote-params-not-sent",
        "RemoteParams validates and updates its mirror but never sends the change",
        "arm_async/remote/client.py",
        "        self._arm._send(self._arm._keys.set_parameters, payload, self._applied)",
        "        self._in_flight -= 1\n        self._idle.set()",
        ("tests/test_remote_api.py::test_safe_move_reaches_the_clamped_target",),
    ),
    Mutant(
        "remote-clamp-dropped",
        "the server ignores a goal's clamp=False",
        "arm_async/remote/server.py",
        "handle = await self.arm.start_move(*target, clamp=req.clamp, speed=req.speed)",
        "handle = await self.arm.start_move(*target, clamp=True, speed=req.speed)",
        ("tests/test_remote_api.py::test_the_served_arms_own_refusals_arrive_typed",),
    ),
    Mutant(
        "remote-errors-untyped",
        "the client raises every server error as a plain ArmError",
        "arm_async/remote/client.py",
        "        return _ERRORS.get(name, ArmError)(message)",
        "        return ArmError(message)",
        ("tests/test_remote_api.py::test_the_served_arms_own_refusals_arrive_typed",),
    ),
    Mutant(
        "remote-feedback-dropped",
        "the client never hands feedback to the goal's handle",
        "arm_async/remote/client.py",
        "            handle._update(fb.status)\n            handle._feedback.publish(fb)",
        "            handle._update(fb.status)",
        ("tests/test_remote_api.py::test_feedback_runs_until_the_goal_ends",),
    ),
    Mutant(
        "remote-frame-header-stamp",
        "a frame's header carries its seq where its stamp belongs",
        "arm_async/remote/wire.py",
        "h, w, w * 3, frame.seq, frame.stamp)",
        "h, w, w * 3, frame.seq, float(frame.seq))",
        ("tests/test_remote_wire.py",),
    ),
    Mutant(
        "remote-everything-loopback",
        "every endpoint counts as loopback: serving 0.0.0.0 gives no warning",
        "arm_async/remote/_zenoh.py",
        '    return host == "localhost" or host == "::1" or host.startswith("127.")',
        "    return True",
        ("tests/test_remote_security.py",),
    ),
    Mutant(
        "remote-goals-in-parallel",
        "the server's dispatcher starts each goal in its own task: a later parameter change can overtake it",
        "arm_async/remote/server.py",
        "                keep = bool(await handlers[kind](q, payload))",
        "                if kind == 'send_goal':\n"
        "                    async def detached(q=q, payload=payload):\n"
        "                        try:\n"
        "                            await handlers['send_goal'](q, payload)\n"
        "                        except Exception as exc:\n"
        "                            self._reply_error(q, wire.error_name(exc), str(exc))\n"
        "                        finally:\n"
        "                            q.drop()\n"
        "                    keep = True\n"
        "                    self._tg.start_soon(detached)\n"
        "                    continue\n"
        "                keep = bool(await handlers[kind](q, payload))",
        ("tests/test_remote_wire.py::test_requests_apply_in_the_order_they_were_sent",),
    ),
    Mutant(
        "remote-outlives-its-arm",
        "the server keeps its liveliness token after the served arm closed: clients never learn",
        "arm_async/remote/server.py",
        "        self._stop()  # the arm closed (or failed): clients see the server go",
        "        pass",
        ("tests/test_remote_faults.py::test_when_the_served_arm_closes_its_clients_lose_the_server",),
    ),
    Mutant(
        "remote-withdraw-forgotten",
        "a start_move cancelled while waiting for acceptance leaves its goal running on the server",
        "arm_async/remote/client.py",
        "                self._send_cancel(goal_id)  # it may have been accepted meanwhile",
        "                pass",
        ("tests/test_remote_api.py::test_a_start_move_cancelled_before_acceptance_never_moves_the_arm",),
    ),
    Mutant(
        "remote-cancel-all-noop",
        "cancel_goal with no id cancels nothing",
        "arm_async/remote/server.py",
        "            goals = [g for g in self._goals.values() if not g.handle.done]",
        "            goals = []",
        ("tests/test_remote_cli.py::test_serve_then_call_echo_param_list_cancel",),
    ),
    Mutant(
        "paramset-writable",
        "a parameter snapshot hands out its dict: writing through it skips validation",
        "arm_async/params.py",
        '        object.__setattr__(self, "values", _Frozen({k:',
        '        object.__setattr__(self, "values", dict({k:',
        ("tests/test_action.py::test_a_goals_parameter_snapshot_cannot_be_written_through",),
    ),
    Mutant(
        "partial-velocity-servos-accepted",
        "a scene with velocity servos on some arm joints only loads (those servos then drag the arm)",
        "arm_async/scene.py",
        "    if 0 < len(vel_ids) < len(jids):",
        "    if False:",
        ("tests/test_any_arm.py::test_velocity_servos_on_some_joints_only_are_refused_by_name",),
    ),
    Mutant(
        "handed-back-evicts-newest",
        "an item handed back by a cancelled receiver goes to the front of a full queue, evicting the newest",
        "arm_async/topics.py",
        "                elif len(self._queue) == self._queue.maxlen:",
        "                elif False:",
        ("tests/test_topics.py::test_an_item_handed_back_by_a_cancelled_receiver_is_the_oldest_and_a_full_queue_drops_it",),
    ),
    Mutant(
        "arrival-snapped",
        "a plan that ruckig ends a hair off its target snaps to the target in one tick (a jerk spike)",
        "trajectories/plan.py",
        "            arrival = [g if abs(p - g) <= ARRIVAL_ROUNDING * max(1.0, abs(g)) else p for p, g in zip(reached, target)]",
        "            arrival = list(target)",
        ("tests/test_trajectories_plan.py::test_a_plan_ruckig_ends_short_of_its_target_holds_where_it_arrives_without_a_jerk",
         "tests/test_safety.py::test_a_command_stream_that_ends_a_hair_off_its_target_keeps_the_jerk_limit"),
    ),
    Mutant(
        "monitor-rounding-too-tight",
        "the monitor allows the finite differences only 16 ulps of rounding (the soak's false alarm)",
        "arm_async/testing/monitor.py",
        "ROUNDING_ULPS = 64",
        "ROUNDING_ULPS = 16",
        ("tests/test_fuzz.py::test_soak_example_ur5e_trio_jerk_rounding",),
    ),
    Mutant(
        "fail-after-never-times-out",
        "a sim-time fail_after scope (local or remote) swallows its deadline instead of raising TimeoutError",
        "arm_async/_scopes.py",
        "        if self._fail and fired and self._scope.cancelled_caught:",
        "        if False:",
        ("tests/test_lifecycle.py::test_fail_after_raises_timeout_error_and_move_on_at_past_deadline_cancels_at_once",
         "tests/test_remote_api.py"),
    ),
    # -- the camera off the control path (issue 11) ----------------------------------------------
    Mutant(
        "realtime-hang-unnoticed",
        "realtime mode never notices a render worker that stopped answering (its frames just stop)",
        "arm_async/_core/publishers.py",
        "        if realtime and due and self._overdue(due[0][0]):",
        "        if False:",
        ("tests/test_camera.py::test_a_render_process_that_stops_answering_breaks_only_the_frames_stream",),
    ),
    Mutant(
        "fast-skips-when-slots-full",
        "fast mode skips a camera period when the worker's slots are full, as realtime does",
        "arm_async/_core/loop.py",
        "                if not realtime and camera.blocked(self.clock.tick):",
        "                if False:",
        ("tests/test_camera.py::test_fast_mode_renders_every_period_whatever_the_latency",),
    ),
    Mutant(
        "render-wait-unbounded",
        "the stepping task waits for a hung render worker without a time limit",
        "arm_async/_core/publishers.py",
        "        with anyio.move_on_after(RENDER_TIMEOUT) as scope:",
        "        with anyio.CancelScope() as scope:",
        ("tests/test_camera.py::test_a_render_process_that_stops_answering_breaks_only_the_frames_stream",),
    ),
    Mutant(
        "closing-waits-for-frames",
        "closing the arm still waits for a hung render worker's frame",
        "arm_async/_core/loop.py",
        "        self.camera.stop()  # the frames end with the block",
        "        pass  # the frames end with the block",
        ("tests/test_camera.py::test_a_render_process_that_stops_answering_does_not_keep_open_arm_from_closing",),
    ),
    Mutant(
        "remote-render-error-tears-down",
        "a render failure escapes the server's frames task and withdraws the whole server",
        "arm_async/remote/server.py",
        "        except RenderError as exc:\n            # Only the frames end",
        "        except ZeroDivisionError as exc:\n            # Only the frames end",
        ("tests/test_remote_faults.py::test_a_render_process_that_dies_ends_only_the_frames_of_every_client",),
    ),
    Mutant(
        "remote-render-error-unheard",
        "a client ignores the server's camera-failure sample: its frames stream waits for ever",
        "arm_async/remote/client.py",
        "                self._frames.close(RenderError(",
        "                (RenderError(",
        ("tests/test_remote_faults.py::test_a_render_process_that_dies_ends_only_the_frames_of_every_client",),
    ),
    Mutant(
        "viz-render-error-tears-down",
        "a render failure escapes the bridge's frames task and ends the live view and the recording",
        "arm_async/viz/channels.py",
        "        except RenderError as exc:  # only the images end",
        "        except ZeroDivisionError as exc:  # only the images end",
        ("tests/test_viz_live.py::test_a_render_process_that_dies_ends_only_the_images_of_the_view",
         "tests/test_viz_files.py::test_a_render_process_that_dies_ends_only_the_images_of_a_recording_and_a_video"),
    ),
    Mutant(
        "video-render-error-interrupts",
        "a render failure cancels the body of the video block",
        "arm_async/viz/video_writer.py",
        "                except RenderError as exc:  # only the video ends",
        "                except ZeroDivisionError as exc:  # only the video ends",
        ("tests/test_viz_files.py::test_a_render_process_that_dies_ends_only_the_images_of_a_recording_and_a_video",),
    ),
    Mutant(
        "video-render-error-silent",
        "a video cut short by a render failure is not reported",
        "arm_async/viz/video_writer.py",
        "    if info.error is not None:\n        raise RenderError(",
        "    if False:\n        raise RenderError(",
        ("tests/test_viz_files.py::test_a_render_process_that_dies_ends_only_the_images_of_a_recording_and_a_video",),
    ),
    Mutant(
        "frame-of-a-later-tick",
        "the render worker gets the state at delivery time instead of the frame's stamp",
        "arm_async/_core/loop.py",
        "                camera.snapshot(self.clock.tick, dt, self.data)\n",
        "",
        ("tests/test_camera.py::test_each_frame_shows_the_state_at_its_stamp_and_arrives_one_period_later",),
    ),
    Mutant(
        "frame-delivered-when-ready",
        "fast mode publishes a frame as soon as it is ready, not at its stamp plus the latency",
        "arm_async/_core/publishers.py",
        "            if seq not in ready or (not realtime and due_tick > tick):",
        "            if seq not in ready:",
        ("tests/test_camera.py", "tests/test_determinism.py"),
    ),
    Mutant(
        "latency-in-rounded-ticks",
        "the default latency is one period rounded to ticks, not the next camera period's tick",
        "arm_async/_core/publishers.py",
        "self.next_tick if self.latency is None else tick + self.latency",
        "tick + round(1 / (rate * dt)) if self.latency is None else tick + self.latency",
        ("tests/test_camera.py::test_each_frame_shows_the_state_at_its_stamp_and_arrives_one_period_later",),
    ),
    Mutant(
        "frame-rows-unflipped",
        "the arm copies the render process's image out of its slot without flipping its rows",
        "arm_async/_core/render.py",
        "np.flipud(raw.reshape(self._config.height, self._config.width, 3)).copy()",
        "raw.reshape(self._config.height, self._config.width, 3).copy()",
        ("tests/test_camera.py::test_each_frame_shows_the_state_at_its_stamp_and_arrives_one_period_later",),
    ),
    Mutant(
        "worker-skips-kinematics",
        "the render process draws the snapshot's positions without computing where the bodies are",
        "arm_async/_render_worker.py",
        "            mujoco.mj_fwdKinematics(rmodel, data)",
        "            pass",
        ("tests/test_camera.py::test_each_frame_shows_the_state_at_its_stamp_and_arrives_one_period_later",),
    ),
    Mutant(
        "joint-state-latest-stale",
        "arm.joint_state keeps the first joint state when nobody subscribes to joint_states",
        "arm_async/_core/publishers.py",
        "        raw = self._raw\n        if raw is not None:",
        "        raw = self._raw\n        if raw is not None and self.topic.subscribed:",
        ("tests/test_accessors.py", "tests/test_action.py"),
    ),
    Mutant(
        "feedback-only-unheard",
        "goal feedback is made only while nobody subscribes to it",
        "arm_async/_core/supervisor.py",
        "            if handle._feedback.subscribed:",
        "            if not handle._feedback.subscribed:",
        ("tests/test_action.py",),
    ),
    Mutant(
        "finite-check-blind",
        "the stepping task's finiteness check of qpos and qvel always passes",
        "arm_async/_core/loop.py",
        "        return math.isfinite(sum(self._qpos.tolist()) + sum(self._qvel.tolist()))",
        "        return True",
        ("tests/test_reliability.py", "tests/test_lifecycle.py"),
    ),
    Mutant(
        "pool-never-grows",
        "a fast-mode camera that streams never starts its second render process",
        "arm_async/_core/render.py",
        "        if len(self._workers) < self._size and self._drawn >= POOL_AFTER:",
        "        if False:",
        ("tests/test_camera.py::test_a_streaming_camera_draws_with_two_processes_and_every_frame_stays_exact",),
    ),
    Mutant(
        "pool-first-worker-only",
        "the pool gives every frame to its first render process",
        "arm_async/_core/render.py",
        "        worker = min(free, key=lambda w: w.in_hand)",
        "        worker = self._workers[0]\n        if worker.full:\n            return False",
        ("tests/test_camera.py::test_a_streaming_camera_draws_with_two_processes_and_every_frame_stays_exact",),
    ),
    Mutant(
        "pool-deaf-to-the-second",
        "the pool hears only its first render process's failure",
        "arm_async/_core/render.py",
        "            if worker.error is not None and self.error is None:\n                self.error = worker.error",
        "            if worker is self._workers[0] and worker.error is not None and self.error is None:\n                self.error = worker.error",
        ("tests/test_camera.py::test_a_second_render_process_that_dies_breaks_only_the_frames_stream",),
    ),
    Mutant(
        "pool-close-first-only",
        "closing the pool ends only its first render process",
        "arm_async/_core/render.py",
        "        for worker in workers:  # one that is still starting has nothing to finish: kill it\n",
        "        for worker in workers[:1]:\n",
        ("tests/test_camera.py::test_a_streaming_camera_draws_with_two_processes_and_every_frame_stays_exact",),
    ),
    Mutant(
        "topic-cancelled-waiter-kept",
        "a receiver cancelled while it waits (asyncio) stays in the queue of waiters and swallows the next item",
        "arm_async/topics.py",
        "        return future.done() and not future.cancelled()",
        "        return True",
        ("tests/test_topics.py::test_a_cancelled_receiver_leaves_the_queue_of_waiters",),
    ),
    Mutant(
        "topic-wake-lost",
        "a waiting receiver (asyncio) is handed an item but never woken",
        "arm_async/topics.py",
        "        if not self._future.done():  # (a cancelled wait cancelled it)\n            self._future.set_result(None)",
        "        pass",
        ("tests/test_topics.py::test_a_waiting_receiver_is_woken_by_publish",),
    ),
    Mutant(
        "stream-end-skipped",
        "a boundary never checks whether the command stream stopped (it never comes to rest on its last sample)",
        "arm_async/_core/loop.py",
        "        if follower.active:\n            self._note(follower.check_stopped(",
        "        if False:\n            self._note(follower.check_stopped(",
        ("tests/test_arm.py", "tests/test_action.py", "tests/test_safety.py"),
    ),
    Mutant(
        "camera-never-working",
        "the stepping task believes the camera has no worker, so it never hands over a frame",
        "arm_async/_core/publishers.py",
        "        return self._worker is not None\n\n    @property\n    def wanted",
        "        return False\n\n    @property\n    def wanted",
        ("tests/test_arm.py",),
    ),
    Mutant(
        "joint-states-unheard",
        "joint states are counted but never handed to their subscribers",
        "arm_async/_core/publishers.py",
        "        if self.topic.subscribed:\n            self.topic.publish(self.latest)",
        "        if False:\n            self.topic.publish(self.latest)",
        ("tests/test_arm.py",),
    ),
    Mutant(
        "render-without-subscribers",
        "the camera renders every period, subscribed or not",
        "arm_async/_core/publishers.py",
        "        if self.topic.subscribed and tick == period_tick:",
        "        if tick == period_tick:",
        ("tests/test_arm.py::test_no_rendering_without_a_frame_subscriber",),
    ),
    Mutant(
        "renderer-failure-kills-the-arm",
        "a failed render worker raises into the stepping task",
        "arm_async/_core/publishers.py",
        "        self.error = error\n        self._forget()",
        "        raise error\n        self._forget()",
        ("tests/test_camera.py",),
    ),
    Mutant(
        "skip-without-a-settle",
        "fast mode skips the yield whenever nothing looks runnable, even right after a yield",
        "arm_async/_core/loop.py",
        "        return self._settled and time.perf_counter() - self._yielded < YIELD_EVERY and not self._runnable()",
        "        return time.perf_counter() - self._yielded < YIELD_EVERY and not self._runnable()",
        ("tests/test_determinism.py",),
    ),
    # -- any MuJoCo arm (issue 12) -----------------------------------------------------------------
    Mutant(
        "no-setpoint-feedforward",
        "an arm without velocity servos gets the bare position setpoint (no kv·v + bias feed-forward)",
        "arm_async/_core/loop.py",
        "                ctrl[pos_act] = asarray(p) + (kv * asarray(v) + bias[dof] - gravcomp[dof]) / kp",
        "                ctrl[pos_act] = p",
        ("tests/test_any_arm.py",),
    ),
    Mutant(
        "hot-loop-without-velocity-servos",
        "the hot loop writes the position servos but not the velocity servos (not in one block)",
        "arm_async/_core/loop.py",
        "                ctrl[vel_act] = v\n",
        "                pass\n",
        ("tests/test_any_arm.py",),
    ),
    Mutant(
        "servo-block-zero-velocity",
        "the one-write servo block (simple_arm) sets the velocity servos to zero",
        "arm_async/_core/loop.py",
        "                ctrl[block] = p + v\n",
        "                ctrl[block] = p + [0.0] * len(v)\n",
        ("tests/test_any_arm.py",),
    ),
    Mutant(
        "home-ignored",
        "the arm starts at zeros even when the scene has a home keyframe",
        "arm_async/scene.py",
        "        if self.home_key < 0:\n            return (0.0,) * self.dofs",
        "        if True:\n            return (0.0,) * self.dofs",
        ("tests/test_any_arm.py",),
    ),
    Mutant(
        "mapping-zeroes-the-rest",
        "a target by joint name sends the joints it does not name to 0",
        "arm_async/arm.py",
        "        current = list(self._core.envelope.plan.target)",
        "        current = [0.0] * len(self.joint_names)",
        ("tests/test_any_arm.py",),
    ),
    Mutant(
        "per-joint-limit-first-only",
        "a per-joint limit list applies its first value to every joint",
        "arm_async/params.py",
        "    return value if isinstance(value, tuple) else (float(value),) * n",
        "    return (value[0],) * n if isinstance(value, tuple) else (float(value),) * n",
        ("tests/test_any_arm.py",),
    ),
    Mutant(
        "ball-joint-accepted",
        "a ball joint with a position servo is taken as an arm joint",
        "arm_async/scene.py",
        "        if jtype not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):",
        "        if False:",
        ("tests/test_any_arm.py",),
    ),
    Mutant(
        "velocity-servo-as-position",
        "a velocity servo counts as a position servo",
        "arm_async/scene.py",
        "    if bias[1] == 0 and bias[0] == 0 and math.isclose(bias[2], -kp, rel_tol=_REL):\n        return \"velocity\"",
        "    if bias[1] == 0 and bias[0] == 0 and math.isclose(bias[2], -kp, rel_tol=_REL):\n        return \"position\"",
        ("tests/test_any_arm.py",),
    ),
]


def copy_tree(dest: Path) -> None:
    for name in ("arm_async", "trajectories", "tests", "pyproject.toml"):
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns("__pycache__", ".hypothesis"))
        else:
            shutil.copy2(src, dest / name)


def run(mutant: Mutant) -> tuple[str, float]:
    with tempfile.TemporaryDirectory(prefix=f"mutant-{mutant.name}-") as tmp:
        work = Path(tmp)
        copy_tree(work)
        target = work / mutant.path
        text = target.read_text()
        count = text.count(mutant.old)
        if count != 1:
            return f"BROKEN (the original text occurs {count} times)", 0.0
        target.write_text(text.replace(mutant.old, mutant.new))
        env = dict(os.environ, PYTHONPATH=str(work), HYPOTHESIS_PROFILE="default")
        check = subprocess.run([sys.executable, "-c", "import arm_async; print(arm_async.__file__)"],
                               cwd=work, env=env, capture_output=True, text=True, check=True)
        assert check.stdout.startswith(str(work)), check.stdout  # the copy, not the installed tree
        start = time.perf_counter()
        try:
            out = subprocess.run(
                [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *mutant.tests],
                cwd=work, env=env, capture_output=True, text=True, timeout=TIMEOUT, check=False,
            )
        except subprocess.TimeoutExpired:
            return "killed (hang)", time.perf_counter() - start
        took = time.perf_counter() - start
        if out.returncode == 0:
            return "SURVIVED", took
        if out.returncode in (1,):
            failed = next((ln for ln in out.stdout.splitlines() if ln.startswith(("FAILED ", "ERROR tests"))), "")
            return f"killed: {failed.split(' - ')[0].removeprefix('FAILED ').removeprefix('ERROR ')}", took
        return f"killed (pytest exit {out.returncode})", took


def main(names: list[str]) -> int:
    chosen = [m for m in MUTANTS if not names or m.name in names]
    rows, survived = [], 0
    for mutant in chosen:
        verdict, took = run(mutant)
        survived += not verdict.startswith("killed")
        rows.append((mutant.name, mutant.what, verdict, took))
        print(f"{mutant.name:<30} {verdict} ({took:.1f} s)", flush=True)
    print()
    print("| mutant | what is broken | verdict | s |")
    print("|---|---|---|---|")
    for name, what, verdict, took in rows:
        print(f"| {name} | {what} | {verdict} | {took:.0f} |")
    print(f"\n{len(rows) - survived} of {len(rows)} mutants killed")
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
