"""The stepping task, split by concern (one owner per rule):

* ``loop``: the task itself, with pacing and batching (``Core``);
* ``settle``: fast mode's clock rule (sim time advances only while every other task is blocked);
* ``clock``: sim time, sleepers and sim-time deadlines;
* ``envelope``: the limits and zone in force, and the only planner;
* ``supervisor``: the goal state machine;
* ``follower``: streamed joint commands;
* ``joint_states``: the joint-states topic;
* ``camera_feed``: the camera's frames (their schedule, latency and hang detection).
"""

from .loop import Core, Statistics
from .supervisor import GoalRequest

__all__ = ("Core", "GoalRequest", "Statistics")
