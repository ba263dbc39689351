"""The stepping task, split by concern (one owner per rule):

* ``loop``: the task itself, the order of its work at each tick boundary (``Core``);
* ``requests``: the queue of goals, commands and calls other tasks fill, applied at a boundary;
* ``pacing``: when a batch may be stepped and how long it is; lateness and ``Statistics``;
* ``settle``: fast mode's clock rule (sim time advances only while every other task is blocked);
* ``wake``: waking the realtime stepping task when a request arrives;
* ``servo``: the servo setpoints (the feed-forward) and the batch of ticks stepped with them;
* ``observers``: the observers' fan-out;
* ``clock``: sim time, sleepers and sim-time deadlines;
* ``envelope``: the limits and zone in force, and the only planner;
* ``supervisor``: the goal state machine;
* ``follower``: streamed joint commands;
* ``joint_states``: the joint-states topic;
* ``camera_feed``: the camera's frames (their schedule, latency and hang detection);
* ``render``: the render processes.
"""

from .loop import Core
from .pacing import Statistics
from .supervisor import GoalRequest

__all__ = ("Core", "GoalRequest", "Statistics")
