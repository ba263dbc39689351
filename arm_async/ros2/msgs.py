"""The ROS 2 Jazzy interfaces the arm speaks, as data (``REGISTRY``), with their constants.

Each text below is the interface file of ROS 2 Jazzy with its comments dropped, nothing else changed
(field order, types, bounds, constants and defaults as they are there):

* ``builtin_interfaces`` (Time, Duration), ``rosgraph_msgs`` (Clock), ``rcl_interfaces`` (the
  parameter messages and services), ``unique_identifier_msgs`` (UUID), ``action_msgs`` (GoalInfo,
  GoalStatus, GoalStatusArray, CancelGoal), ``service_msgs`` (ServiceEventInfo, in every service's
  ``_Event``): ``share/<pkg>/{msg,srv}/`` of the PyPI wheels ``ros-builtin-interfaces``,
  ``ros-rosgraph-msgs``, ``ros-rcl-interfaces``, ``ros-action-msgs``, ``ros-service-msgs`` 2.0.3 and
  ``ros-unique-identifier-msgs`` 2.5.0 (rcl_interfaces / unique_identifier_msgs, Jazzy);
* ``std_msgs`` (Header, Float64), ``sensor_msgs`` (JointState, Image, CameraInfo, RegionOfInterest),
  ``geometry_msgs`` (Vector3, Quaternion, Transform, Twist), ``trajectory_msgs`` (JointTrajectory,
  JointTrajectoryPoint and the MultiDOF pair that FollowJointTrajectory names): ``share/`` of the
  wheels ``ros-std-msgs``, ``ros-sensor-msgs``, ``ros-geometry-msgs``, ``ros-trajectory-msgs`` 5.3.6
  (common_interfaces, Jazzy);
* ``control_msgs`` (JointTolerance, JointComponentTolerance, FollowJointTrajectory): the ``jazzy``
  branch of github.com/ros-controls/control_msgs at f901df2 (5.8.0; these three files unchanged
  since 2021), ``control_msgs/{msg,action}/``;
* ``simple_arm/srv/GoToPosition``: the simple_arm lesson's service, ``duration`` written as ROS 2's
  ``builtin_interfaces/Duration``.

``REGISTRY`` holds every type by full name, the parts rosidl derives for services and actions
included (``rcl_interfaces/srv/GetParameters_Request``, ``control_msgs/action/
FollowJointTrajectory_SendGoal_Response``, ...; see ``idl``). The constants the serving layer needs
are also plain names here (``PARAMETER_DOUBLE``, ``STATUS_SUCCEEDED``, ``ERROR_NONE``, ...), read
from the definitions, not written twice.
"""

from __future__ import annotations

from .idl import Registry, parse_action, parse_msg, parse_srv

__all__ = (
    "ACTIONS",
    "MESSAGES",
    "REGISTRY",
    "SERVICES",
    "GoalStatusCode",
    "ParameterType",
)

#: (full name, .msg text), each after the types it uses.
MESSAGES: tuple[tuple[str, str], ...] = (
    ("builtin_interfaces/msg/Time", """
int32 sec
uint32 nanosec
"""),
    ("builtin_interfaces/msg/Duration", """
int32 sec
uint32 nanosec
"""),
    ("std_msgs/msg/Header", """
builtin_interfaces/Time stamp
string frame_id
"""),
    ("std_msgs/msg/Float64", """
float64 data
"""),
    ("rosgraph_msgs/msg/Clock", """
builtin_interfaces/Time clock
"""),
    ("sensor_msgs/msg/JointState", """
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
"""),
    ("sensor_msgs/msg/Image", """
std_msgs/Header header
uint32 height
uint32 width
string encoding
uint8 is_bigendian
uint32 step
uint8[] data
"""),
    ("sensor_msgs/msg/RegionOfInterest", """
uint32 x_offset
uint32 y_offset
uint32 height
uint32 width
bool do_rectify
"""),
    ("sensor_msgs/msg/CameraInfo", """
std_msgs/Header header
uint32 height
uint32 width
string distortion_model
float64[] d
float64[9]  k
float64[9]  r
float64[12] p
uint32 binning_x
uint32 binning_y
RegionOfInterest roi
"""),
    ("geometry_msgs/msg/Vector3", """
float64 x
float64 y
float64 z
"""),
    ("geometry_msgs/msg/Quaternion", """
float64 x 0
float64 y 0
float64 z 0
float64 w 1
"""),
    ("geometry_msgs/msg/Transform", """
Vector3 translation
Quaternion rotation
"""),
    ("geometry_msgs/msg/Twist", """
Vector3  linear
Vector3  angular
"""),
    ("trajectory_msgs/msg/JointTrajectoryPoint", """
float64[] positions
float64[] velocities
float64[] accelerations
float64[] effort
builtin_interfaces/Duration time_from_start
"""),
    ("trajectory_msgs/msg/JointTrajectory", """
std_msgs/Header header
string[] joint_names
JointTrajectoryPoint[] points
"""),
    ("trajectory_msgs/msg/MultiDOFJointTrajectoryPoint", """
geometry_msgs/Transform[] transforms
geometry_msgs/Twist[] velocities
geometry_msgs/Twist[] accelerations
builtin_interfaces/Duration time_from_start
"""),
    ("trajectory_msgs/msg/MultiDOFJointTrajectory", """
std_msgs/Header header
string[] joint_names
MultiDOFJointTrajectoryPoint[] points
"""),
    ("rcl_interfaces/msg/ParameterType", """
uint8 PARAMETER_NOT_SET=0
uint8 PARAMETER_BOOL=1
uint8 PARAMETER_INTEGER=2
uint8 PARAMETER_DOUBLE=3
uint8 PARAMETER_STRING=4
uint8 PARAMETER_BYTE_ARRAY=5
uint8 PARAMETER_BOOL_ARRAY=6
uint8 PARAMETER_INTEGER_ARRAY=7
uint8 PARAMETER_DOUBLE_ARRAY=8
uint8 PARAMETER_STRING_ARRAY=9
"""),
    ("rcl_interfaces/msg/ParameterValue", """
uint8 type
bool bool_value
int64 integer_value
float64 double_value
string string_value
byte[] byte_array_value
bool[] bool_array_value
int64[] integer_array_value
float64[] double_array_value
string[] string_array_value
"""),
    ("rcl_interfaces/msg/Parameter", """
string name
ParameterValue value
"""),
    ("rcl_interfaces/msg/FloatingPointRange", """
float64 from_value
float64 to_value
float64 step
"""),
    ("rcl_interfaces/msg/IntegerRange", """
int64 from_value
int64 to_value
uint64 step
"""),
    ("rcl_interfaces/msg/ParameterDescriptor", """
string name
uint8 type
string description
string additional_constraints
bool read_only false
bool dynamic_typing false
FloatingPointRange[<=1] floating_point_range
IntegerRange[<=1] integer_range
"""),
    ("rcl_interfaces/msg/SetParametersResult", """
bool successful
string reason
"""),
    ("rcl_interfaces/msg/ListParametersResult", """
string[] names
string[] prefixes
"""),
    ("rcl_interfaces/msg/ParameterEvent", """
builtin_interfaces/Time stamp
string node
Parameter[] new_parameters
Parameter[] changed_parameters
Parameter[] deleted_parameters
"""),
    ("unique_identifier_msgs/msg/UUID", """
uint8[16] uuid
"""),
    ("action_msgs/msg/GoalInfo", """
unique_identifier_msgs/UUID goal_id
builtin_interfaces/Time stamp
"""),
    ("action_msgs/msg/GoalStatus", """
int8 STATUS_UNKNOWN   = 0
int8 STATUS_ACCEPTED  = 1
int8 STATUS_EXECUTING = 2
int8 STATUS_CANCELING = 3
int8 STATUS_SUCCEEDED = 4
int8 STATUS_CANCELED  = 5
int8 STATUS_ABORTED   = 6
GoalInfo goal_info
int8 status
"""),
    ("action_msgs/msg/GoalStatusArray", """
GoalStatus[] status_list
"""),
    ("service_msgs/msg/ServiceEventInfo", """
uint8 REQUEST_SENT = 0
uint8 REQUEST_RECEIVED = 1
uint8 RESPONSE_SENT = 2
uint8 RESPONSE_RECEIVED = 3
uint8 event_type
builtin_interfaces/Time stamp
char[16] client_gid
int64 sequence_number
"""),
    ("control_msgs/msg/JointTolerance", """
string name
float64 position
float64 velocity
float64 acceleration
"""),
    ("control_msgs/msg/JointComponentTolerance", """
uint16 X_AXIS=1
uint16 Y_AXIS=2
uint16 Z_AXIS=3
uint16 TRANSLATION=4
uint16 ROTATION=5
string joint_name
uint16 component
float64 position
float64 velocity
float64 acceleration
"""),
)

#: (full name, .srv text)
SERVICES: tuple[tuple[str, str], ...] = (
    ("simple_arm/srv/GoToPosition", """
float64 joint_1
float64 joint_2
---
builtin_interfaces/Duration time_elapsed
"""),
    ("rcl_interfaces/srv/ListParameters", """
uint64 DEPTH_RECURSIVE=0
string[] prefixes
uint64 depth
---
ListParametersResult result
"""),
    ("rcl_interfaces/srv/GetParameters", """
string[] names
---
ParameterValue[] values
"""),
    ("rcl_interfaces/srv/SetParameters", """
Parameter[] parameters
---
SetParametersResult[] results
"""),
    ("rcl_interfaces/srv/SetParametersAtomically", """
Parameter[] parameters
---
SetParametersResult result
"""),
    ("rcl_interfaces/srv/DescribeParameters", """
string[] names
---
ParameterDescriptor[] descriptors
"""),
    ("rcl_interfaces/srv/GetParameterTypes", """
string[] names
---
uint8[] types
"""),
    ("action_msgs/srv/CancelGoal", """
GoalInfo goal_info
---
int8 ERROR_NONE=0
int8 ERROR_REJECTED=1
int8 ERROR_UNKNOWN_GOAL_ID=2
int8 ERROR_GOAL_TERMINATED=3
int8 return_code
GoalInfo[] goals_canceling
"""),
)

#: (full name, .action text)
ACTIONS: tuple[tuple[str, str], ...] = (
    ("control_msgs/action/FollowJointTrajectory", """
trajectory_msgs/JointTrajectory trajectory
trajectory_msgs/MultiDOFJointTrajectory multi_dof_trajectory
JointTolerance[] path_tolerance
JointComponentTolerance[] component_path_tolerance
JointTolerance[] goal_tolerance
JointComponentTolerance[] component_goal_tolerance
builtin_interfaces/Duration goal_time_tolerance
---
int32 error_code
int32 SUCCESSFUL = 0
int32 INVALID_GOAL = -1
int32 INVALID_JOINTS = -2
int32 OLD_HEADER_TIMESTAMP = -3
int32 PATH_TOLERANCE_VIOLATED = -4
int32 GOAL_TOLERANCE_VIOLATED = -5
string error_string
---
std_msgs/Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint desired
trajectory_msgs/JointTrajectoryPoint actual
trajectory_msgs/JointTrajectoryPoint error
string[] multi_dof_joint_names
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_desired
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_actual
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error
"""),
)


def _build() -> Registry:
    registry = Registry()
    for name, text in MESSAGES:
        registry.add(parse_msg(name, text))
    for name, text in SERVICES:
        registry.add(parse_srv(name, text))
    for name, text in ACTIONS:
        registry.add(parse_action(name, text))
    return registry


#: Every type of this module by full name (messages, service and action parts, their descriptions).
REGISTRY: Registry = _build()


def _constant(type_name: str, name: str) -> int:
    """The integer constant ``name`` of the type ``type_name`` (as its definition gives it)."""
    return int(REGISTRY[type_name].constant(name))


class ParameterType:
    """``rcl_interfaces/msg/ParameterType``'s constants: the ``type`` of a ``ParameterValue``."""

    NOT_SET = _constant("rcl_interfaces/msg/ParameterType", "PARAMETER_NOT_SET")
    BOOL = _constant("rcl_interfaces/msg/ParameterType", "PARAMETER_BOOL")
    INTEGER = _constant("rcl_interfaces/msg/ParameterType", "PARAMETER_INTEGER")
    DOUBLE = _constant("rcl_interfaces/msg/ParameterType", "PARAMETER_DOUBLE")
    STRING = _constant("rcl_interfaces/msg/ParameterType", "PARAMETER_STRING")
    BYTE_ARRAY = _constant("rcl_interfaces/msg/ParameterType", "PARAMETER_BYTE_ARRAY")
    BOOL_ARRAY = _constant("rcl_interfaces/msg/ParameterType", "PARAMETER_BOOL_ARRAY")
    INTEGER_ARRAY = _constant("rcl_interfaces/msg/ParameterType", "PARAMETER_INTEGER_ARRAY")
    DOUBLE_ARRAY = _constant("rcl_interfaces/msg/ParameterType", "PARAMETER_DOUBLE_ARRAY")
    STRING_ARRAY = _constant("rcl_interfaces/msg/ParameterType", "PARAMETER_STRING_ARRAY")


class GoalStatusCode:
    """``action_msgs/msg/GoalStatus``'s constants: the ``status`` of a goal."""

    UNKNOWN = _constant("action_msgs/msg/GoalStatus", "STATUS_UNKNOWN")
    ACCEPTED = _constant("action_msgs/msg/GoalStatus", "STATUS_ACCEPTED")
    EXECUTING = _constant("action_msgs/msg/GoalStatus", "STATUS_EXECUTING")
    CANCELING = _constant("action_msgs/msg/GoalStatus", "STATUS_CANCELING")
    SUCCEEDED = _constant("action_msgs/msg/GoalStatus", "STATUS_SUCCEEDED")
    CANCELED = _constant("action_msgs/msg/GoalStatus", "STATUS_CANCELED")
    ABORTED = _constant("action_msgs/msg/GoalStatus", "STATUS_ABORTED")
