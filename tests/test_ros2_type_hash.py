"""arm_async.ros2.type_hash: every RIHS01 hash equals the official one recorded in
tests/data/ros2_type_hashes.json (with where each comes from), the canonical JSON is rosidl's, and
the definitions parse as rosidl_adapter reads them. The ``ros2_peer`` test re-reads the official
JSON files where the ros-jazzy wheels are installed."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from arm_async.ros2 import REGISTRY, idl, type_hash
from arm_async.ros2.errors import DefinitionError

DATA = json.loads((Path(__file__).parent / "data" / "ros2_type_hashes.json").read_text())["hashes"]


@pytest.mark.parametrize("name", sorted(DATA))
def test_each_hash_is_the_official_one(name: str) -> None:
    assert type_hash.type_hash(name) == DATA[name]["hash"], DATA[name]["source"]


def test_every_defined_type_has_a_recorded_hash() -> None:
    assert sorted(DATA) == REGISTRY.names()
    assert len(DATA) == 78


def test_the_canonical_json_is_rosidls() -> None:
    # rosidl_generator_type_description.calculate_type_hash: json.dumps, ", " and ": ", no defaults
    text = json.dumps(type_hash.description("builtin_interfaces/msg/Time"), separators=(", ", ": "))
    assert text == (
        '{"type_description": {"type_name": "builtin_interfaces/msg/Time", "fields": ['
        '{"name": "sec", "type": {"type_id": 6, "capacity": 0, "string_capacity": 0, "nested_type_name": ""}}, '
        '{"name": "nanosec", "type": {"type_id": 7, "capacity": 0, "string_capacity": 0, "nested_type_name": ""}}'
        ']}, "referenced_type_descriptions": []}'
    )
    assert type_hash.rihs01(json.loads(text)) == DATA["builtin_interfaces/msg/Time"]["hash"]


def test_referenced_types_are_transitive_and_sorted() -> None:
    refs = [d["type_name"] for d in type_hash.description("sensor_msgs/msg/JointState")["referenced_type_descriptions"]]
    assert refs == ["builtin_interfaces/msg/Time", "std_msgs/msg/Header"]
    service = type_hash.description("simple_arm/srv/GoToPosition")
    assert [f["name"] for f in service["type_description"]["fields"]] == [
        "request_message", "response_message", "event_message"]
    assert [d["type_name"] for d in service["referenced_type_descriptions"]] == [
        "builtin_interfaces/msg/Duration", "builtin_interfaces/msg/Time", "service_msgs/msg/ServiceEventInfo",
        "simple_arm/srv/GoToPosition_Event", "simple_arm/srv/GoToPosition_Request",
        "simple_arm/srv/GoToPosition_Response"]


def test_a_msg_char_is_rosidls_uint8_and_byte_its_octet() -> None:
    # ServiceEventInfo's char[16] client_gid: rosidl_adapter makes it uint8[16] (type id 3 + 48 = 51);
    # a FIELD_TYPE_CHAR (13) here is what makes every service hash differ from rosidl's.
    def types(name: str) -> dict[str, dict[str, object]]:
        return {f["name"]: f["type"] for f in type_hash.individual(REGISTRY[name])["fields"]}

    fields = types("service_msgs/msg/ServiceEventInfo")
    assert fields["client_gid"] == {"type_id": 51, "capacity": 16, "string_capacity": 0, "nested_type_name": ""}
    value = types("rcl_interfaces/msg/ParameterValue")
    assert value["byte_array_value"]["type_id"] == 16 + 144
    event = types("simple_arm/srv/GoToPosition_Event")
    assert event["request"] == {"type_id": 97, "capacity": 1, "string_capacity": 0,
                                "nested_type_name": "simple_arm/srv/GoToPosition_Request"}


def test_bounded_strings_and_arrays_have_their_capacities() -> None:
    s = idl.parse_msg("p/msg/M", "string<=8 a\nstring<=4[3] b\nint32[<=2] c\nbool[] d\n")
    fields = [f["type"] for f in type_hash.individual(s)["fields"]]
    assert [(t["type_id"], t["capacity"], t["string_capacity"]) for t in fields] == [
        (21, 0, 8), (21 + 48, 3, 4), (6 + 96, 2, 0), (15 + 144, 0, 0)]


@pytest.mark.parametrize(("text", "match"), [
    ("floaty64 x", "not defined"),
    ("int32[<=] x", "bound"),
    ("int32[0] x", "length 0"),
    ("int32<=3 x", "only string"),
    ("int32 x\nint32 x", "twice"),
    ("int32 2x", "not a field name"),
    ("int32 X=abc", "not a int32 constant"),
    ("a/b/c/d x", "cannot read the type"),
])
def test_a_bad_definition_is_refused_with_its_line(text: str, match: str) -> None:
    with pytest.raises(DefinitionError, match=match):
        r = idl.Registry()
        r.add(idl.parse_msg("p/msg/M", text))


def test_constants_are_read_not_sent() -> None:
    status = REGISTRY["action_msgs/msg/GoalStatus"]
    assert status.constant("STATUS_SUCCEEDED") == 4 and [f.name for f in status.fields] == ["goal_info", "status"]
    result = REGISTRY["control_msgs/action/FollowJointTrajectory_Result"]
    assert result.constant("GOAL_TOLERANCE_VIOLATED") == -5
    assert REGISTRY["rcl_interfaces/msg/ParameterDescriptor"].fields[4].default == "false"
    with pytest.raises(DefinitionError, match="no constant"):
        status.constant("STATUS_LOST")


def test_an_action_has_the_parts_rcl_action_names() -> None:
    a = "control_msgs/action/FollowJointTrajectory"
    send_goal = REGISTRY[f"{a}_SendGoal_Request"]
    assert [(f.name, f.type.base) for f in send_goal.fields] == [
        ("goal_id", "unique_identifier_msgs/msg/UUID"), ("goal", f"{a}_Goal")]
    assert [f.name for f in REGISTRY[f"{a}_SendGoal_Response"].fields] == ["accepted", "stamp"]
    assert [f.name for f in REGISTRY[f"{a}_GetResult_Response"].fields] == ["status", "result"]
    assert [f.name for f in REGISTRY[f"{a}_FeedbackMessage"].fields] == ["goal_id", "feedback"]
    assert [f.name for f in REGISTRY[f"{a}_Goal"].fields] == [
        "trajectory", "multi_dof_trajectory", "path_tolerance", "component_path_tolerance", "goal_tolerance",
        "component_goal_tolerance", "goal_time_tolerance"]


@pytest.mark.ros2_peer
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_the_recorded_hashes_are_those_of_the_installed_wheels() -> None:
    """Where the ros-jazzy wheels are installed, their share/*.json files agree with the data file
    and with type_hash (control_msgs and simple_arm have no wheel: rosidl's generator made theirs)."""
    share = Path(sys.prefix) / "share"
    if not (share / "sensor_msgs" / "msg" / "JointState.json").exists():
        pytest.skip("the ros-jazzy wheels are not installed here")
    checked = 0
    for name, entry in DATA.items():
        path = entry["source"].split("share/")[-1]
        if not (share / path).exists():
            continue
        hashes = {h["type_name"]: h["hash_string"] for h in json.loads((share / path).read_text())["type_hashes"]}
        assert hashes[name] == entry["hash"] == type_hash.type_hash(name), name
        checked += 1
    assert checked == 59
