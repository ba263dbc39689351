"""Mutants of the viz extra (arm_async/viz/): the recorder, the plot's reader, the video writer, the
live view and its consent gate."""

from __future__ import annotations

from .mutant import Mutant

#: The recorder, the plot's reader, the video writer and the live view.
EXTRA = [
    # -- the viz extra (arm_async/viz/): each named behaviour broken once --------------------
    Mutant(
        "viz-drop-queued-states",
        "the recorder's close does not log the joint states still queued",
        "arm_async/viz/feed.py",
        "            while (state := states.receive_nowait()) is not None:\n                self._on_state(state)\n",
        "",
        ("tests/test_viz_record.py::test_a_recording_keeps_the_states_published_while_its_block_ends",
         "tests/test_viz_record.py"),
    ),
    Mutant(
        "viz-frame-log-time",
        "camera frames are logged at the latest joint state's time, not at their own stamp",
        "arm_async/viz/feed.py",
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
        "viz-limits-not-in-force",
        "a goal's PlanStarted tells its own (speed-scaled) limits, not the limits in force (rule 2: lowered "
        "under a moving arm); the recording shows what the event tells",
        "arm_async/_core/supervisor.py",
        "plan.target,\n                               self._envelope.limits, self._envelope.allowed))",
        "plan.target,\n                               ps.limits.scaled(request.speed), self._envelope.allowed))",
        ("tests/test_viz_files.py::test_a_recording_holds_the_limits_in_force_and_each_goals_phases",
         "tests/test_viz_files.py"),
    ),
    Mutant(
        "viz-no-canceling-phase",
        "the plot's reader forgets when a goal began canceling",
        "arm_async/viz/plot.py",
        '                    if record["status"] == "CANCELING":\n'
        '                        g.canceling = record["stamp"]\n',
        "",
        ("tests/test_viz_files.py",),
    ),
    Mutant(
        "viz-set-never-applied",
        "a valid parameter set from the app is answered but never reaches the arm",
        "arm_async/viz/_parameters.py",
        "                self.portal.call(self._apply, changes)",
        "                pass",
        ("tests/test_viz_live.py",),
    ),
    Mutant(
        "viz-cancel-noop",
        "the cancel service answers without cancelling",
        "arm_async/viz/_services.py",
        "        canceled = handle.cancel()",
        "        canceled = handle.status.name in ('ACCEPTED', 'EXECUTING')",
        ("tests/test_viz_live.py",),
    ),
    Mutant(
        "viz-safe-move-answers-early",
        "safe_move answers at acceptance even when asked to wait",
        "arm_async/viz/_services.py",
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
        "arm_async/viz/feed.py",
        "        wanted = image.has_sinks()",
        "        wanted = True",
        ("tests/test_viz_live.py",),
    ),
    Mutant(
        "viz-video-skips-queued",
        "the video writer drops the frames still queued when the block ends",
        "arm_async/viz/video_writer.py",
        "        while (frame := frames.receive_nowait()) is not None:\n            rest.append(frame)\n",
        "        while (frame := frames.receive_nowait()) is not None:\n            pass\n",
        ("tests/test_viz_record.py::test_a_video_keeps_the_frames_published_while_its_block_ends",
         "tests/test_viz_record.py", "tests/test_viz_files.py"),
    ),
    Mutant(
        "viz-imported-by-the-cli",
        "every command imports the viz glue, viz flags or not",
        "arm_async/cli/views.py",
        "    if not (args.foxglove or args.record or args.video):\n        return nullcontext()\n",
        "",
        ("tests/test_viz_files.py",),
    ),
]

#: Who may move the arm from the live view.
CONSENT = [
    # -- the live view's consent (issue 25) ------------------------------------------------------
    Mutant(
        "viz-gate-any-origin",
        "the gate vouches for every web page, not only the allowed origins",
        "arm_async/viz/gate.py",
        "            return normalize_origin(origins[0]) in self.origins\n",
        "            return True\n",
        ("tests/test_viz_control.py",),
    ),
    Mutant(
        "viz-control-without-token",
        "with control on, every client may move the arm, whether or not the gate vouched for it",
        "arm_async/viz/_access.py",
        "        return self.control and client_id in self.controllers\n",
        "        return self.control\n",
        ("tests/test_viz_control.py",),
    ),
    Mutant(
        "viz-control-by-default",
        "the live view lets clients move the arm unless told otherwise",
        "arm_async/viz/live.py",
        "    name: str = \"arm_async\",\n    control: bool = False,\n    origins",
        "    name: str = \"arm_async\",\n    control: bool = True,\n    origins",
        ("tests/test_viz_control.py",),
    ),
]
