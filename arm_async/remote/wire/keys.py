"""The key expressions of a served arm (``Keys``) and the ROS 2 interface each stands for (``ROS_TYPES``)."""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

__all__ = ("ROS_TYPES", "Keys")

_CHUNK = re.compile(r"[A-Za-z0-9_.\-]+")


@dataclass(frozen=True)
class Keys:
    """Every key expression of the arm served under ``prefix`` (chunks of letters, digits, ``_.-``
    separated by ``/``, e.g. ``simple_arm`` or ``lab/ur5e``)."""

    prefix: str

    def __post_init__(self) -> None:
        p = self.prefix
        if not isinstance(p, str) or not p or not all(_CHUNK.fullmatch(c) for c in p.split("/")):
            raise ValueError(
                f"prefix must be chunks of letters, digits, '_', '.' or '-' separated by '/', e.g. 'simple_arm' "
                f"or 'lab/arm_1', got {p!r}"
            )

    def _k(self, rest: str) -> str:
        return f"{self.prefix}/{rest}"

    info = property(lambda self: self._k("_info"), doc="queryable: what the server offers")
    server_token = property(lambda self: self._k("_alive/server"), doc="liveliness token of the server")
    client_tokens = property(lambda self: self._k("_alive/clients/*"), doc="liveliness tokens of the clients")
    joint_states = property(lambda self: self._k("joint_states"), doc="publisher: sensor_msgs/JointState")
    image = property(lambda self: self._k("rgb_camera/image_raw"), doc="publisher: sensor_msgs/Image")
    send_goal = property(lambda self: self._k("safe_move/_action/send_goal"), doc="queryable")
    cancel_goal = property(lambda self: self._k("safe_move/_action/cancel_goal"), doc="queryable")
    get_result = property(lambda self: self._k("safe_move/_action/get_result"), doc="queryable")
    feedback = property(lambda self: self._k("safe_move/_action/feedback"), doc="publisher")
    status = property(lambda self: self._k("safe_move/_action/status"), doc="publisher")
    command = property(lambda self: self._k("command"), doc="queryable: std_msgs/Float64MultiArray")
    get_parameters = property(lambda self: self._k("arm_mover/get_parameters"), doc="queryable")
    set_parameters = property(lambda self: self._k("arm_mover/set_parameters_atomically"), doc="queryable")
    parameter_events = property(lambda self: self._k("parameter_events"), doc="publisher")
    sleep = property(lambda self: self._k("_sim/sleep"), doc="queryable: wait for sim time")

    def client_token(self, client: str) -> str:
        """The liveliness token of the client ``client`` (32 hex digits)."""
        return self._k(f"_alive/clients/{client}")

    def table(self) -> dict[str, str]:
        """Every key expression by name (what ``arm-async list`` shows)."""
        names = ("info", "server_token", "client_tokens", "joint_states", "image", "send_goal", "cancel_goal",
                 "get_result", "feedback", "status", "command", "get_parameters", "set_parameters",
                 "parameter_events", "sleep")
        return {name: getattr(self, name) for name in names}


#: The ROS 2 interface each key of ``Keys.table()`` corresponds to (what a rmw_zenoh adapter would map).
ROS_TYPES: Mapping[str, str] = {
    "info": "(arm_async: the server's description)",
    "server_token": "(liveliness: the server is alive)",
    "client_tokens": "(liveliness: a client is alive)",
    "joint_states": "topic sensor_msgs/msg/JointState",
    "image": "topic sensor_msgs/msg/Image (rgb8)",
    "send_goal": "action control_msgs/action/FollowJointTrajectory: send_goal",
    "cancel_goal": "action: cancel_goal (action_msgs/srv/CancelGoal)",
    "get_result": "action: get_result",
    "feedback": "action: feedback",
    "status": "action: status (action_msgs/msg/GoalStatusArray)",
    "command": "topic std_msgs/msg/Float64MultiArray (forward_command_controller)",
    "get_parameters": "service rcl_interfaces/srv/GetParameters",
    "set_parameters": "service rcl_interfaces/srv/SetParametersAtomically",
    "parameter_events": "topic rcl_interfaces/msg/ParameterEvent",
    "sleep": "(arm_async: wait for sim time; ROS: /clock, rosgraph_msgs/msg/Clock)",
}
