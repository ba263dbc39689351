"""arm_async.ros2.keys against examples worked out from rmw_zenoh_cpp's source
(``rmw_zenoh_cpp/src/detail/liveliness_utils.cpp``: ``Entity::Entity``, ``qos_to_keyexpr``,
``mangle_name``; ``qos.cpp``; ``attachment_helpers.cpp``), and GIDs against the output of
rmw_zenoh's own ``simplified_xxhash3.cpp`` (ros2/rmw_zenoh @ bfc065f), compiled and run once on the
strings below: its ``low64`` then ``high64`` bytes, as ``Entity::Entity`` copies them."""

from __future__ import annotations

import subprocess
import sys

import pytest

from arm_async.ros2 import keys, type_hash
from arm_async.ros2.errors import AttachmentError, TokenError
from arm_async.ros2.keys import DEFAULT_QOS, SENSOR_DATA_QOS, SERVICES_QOS, STATUS_QOS, Attachment, QoS, Token

ZID = "aabbccdd"
JOINT_STATE = "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e"
GO_TO = "RIHS01_60fef544c7360d999d9bcf5e2ac5f10eaa9218a8a4717015cb93197b5a106a27"
PUBLISHER = ("@ros2_lv/0/aabbccdd/0/10/MP/%/%/arm_mover/%simple_arm%joint_states/sensor_msgs::msg::dds_::JointState_/"
             f"{JOINT_STATE}/::,10:,:,:,,")
#: token string -> GID, from rmw_zenoh's simplified_XXH3_128bits (the 300-byte string takes XXH3's long path)
GIDS = {
    PUBLISHER: "23948c1fa78755a614d8dab21c0b62a6",
    "x": "11cdb280646cf0eaeeee22ecc001745c",
    "": "7f498d4624c30160d8984701d306aa99",
    "a" * 300: "217eebd88175d1c105208db22c3f565e",
}


def test_dds_type_names_and_data_keys() -> None:
    assert keys.dds_type_name("sensor_msgs/msg/JointState") == "sensor_msgs::msg::dds_::JointState_"
    assert keys.dds_type_name("simple_arm/srv/GoToPosition") == "simple_arm::srv::dds_::GoToPosition_"
    assert keys.dds_type_name("control_msgs/action/FollowJointTrajectory_SendGoal") == \
        "control_msgs::action::dds_::FollowJointTrajectory_SendGoal_"
    assert keys.data_key(0, "/simple_arm/joint_states", "sensor_msgs/msg/JointState", JOINT_STATE) == \
        f"0/simple_arm/joint_states/sensor_msgs::msg::dds_::JointState_/{JOINT_STATE}"
    assert keys.data_key(7, "/arm_mover/safe_move", "simple_arm/srv/GoToPosition", GO_TO) == \
        f"7/arm_mover/safe_move/simple_arm::srv::dds_::GoToPosition_/{GO_TO}"
    assert type_hash.type_hash("sensor_msgs/msg/JointState") == JOINT_STATE
    assert type_hash.type_hash("simple_arm/srv/GoToPosition") == GO_TO


@pytest.mark.parametrize(("bad", "match"), [
    (("simple_arm/joint_states", "sensor_msgs/msg/JointState", JOINT_STATE), "absolute ROS name"),
    (("/a//b", "sensor_msgs/msg/JointState", JOINT_STATE), "absolute ROS name"),
    (("/a/*", "sensor_msgs/msg/JointState", JOINT_STATE), "absolute ROS name"),
    (("/a", "sensor_msgs/JointState", JOINT_STATE), "pkg/msg/Name"),
    (("/a", "sensor_msgs/msg/JointState", "RIHS01_00"), "64 lowercase hex"),
])
def test_bad_names_are_refused(bad: tuple[str, str, str], match: str) -> None:
    with pytest.raises(TokenError, match=match):
        keys.data_key(0, *bad)


def test_the_qos_field_leaves_rmw_zenohs_defaults_empty() -> None:
    assert DEFAULT_QOS.keyexpr() == "::,10:,:,:,,"          # reliable, volatile, keep-last 10
    assert SENSOR_DATA_QOS.keyexpr() == "2::,5:,:,:,,"      # best effort (2), keep-last 5
    assert STATUS_QOS.keyexpr() == ":1:,1:,:,:,,"           # transient-local (1), keep-last 1
    assert QoS(depth=42).keyexpr() == "::,:,:,:,,"          # rmw_zenoh's default depth is left out too
    assert QoS(keep_all=True, depth=1).keyexpr() == "::2,1:,:,:,,"
    for q in (DEFAULT_QOS, SENSOR_DATA_QOS, STATUS_QOS, SERVICES_QOS, QoS(depth=42), QoS(keep_all=True)):
        assert QoS.parse(q.keyexpr()) == q
    assert QoS.parse("1:2:1,10:,:,:,,") == DEFAULT_QOS      # explicit values that equal the defaults
    for bad in ("::,10:,:,:", "3::,10:,:,:,,", "::,x:,:,:,,", "::,10:1,0:,:,,", "::,10:,:,:2,,"):
        with pytest.raises(TokenError):
            QoS.parse(bad)
    with pytest.raises(TokenError, match="depth"):
        QoS(depth=0)


def test_tokens_of_a_node_a_publisher_and_a_service() -> None:
    node = Token(0, ZID, 0, 0, "NN", "/", "arm_mover")
    assert node.key() == "@ros2_lv/0/aabbccdd/0/0/NN/%/%/arm_mover"
    pub = Token(0, ZID, 0, 10, "MP", "/", "arm_mover", "/simple_arm/joint_states", "sensor_msgs/msg/JointState",
                JOINT_STATE, DEFAULT_QOS)
    assert pub.key() == PUBLISHER
    assert pub.data_key() == f"0/simple_arm/joint_states/sensor_msgs::msg::dds_::JointState_/{JOINT_STATE}"
    srv = Token(3, ZID, 1, 4, "SS", "/lab", "arm_mover", "/lab/arm_mover/safe_move", "simple_arm/srv/GoToPosition",
                GO_TO, SERVICES_QOS, enclave="/secure")
    assert srv.key() == (f"@ros2_lv/3/aabbccdd/1/4/SS/%secure/%lab/arm_mover/%lab%arm_mover%safe_move/"
                         f"simple_arm::srv::dds_::GoToPosition_/{GO_TO}/::,10:,:,:,,")
    for token in (node, pub, srv):
        assert Token.parse(token.key()) == token


@pytest.mark.parametrize(("key", "match"), [
    ("@ros2_lv/0/aabbccdd/0/0/NN/%/%", "no empty part"),
    ("@other/0/aabbccdd/0/0/NN/%/%/n", "no empty part"),
    ("@ros2_lv/0/aabbccdd/0/0/XX/%/%/n", "unknown entity kind"),
    ("@ros2_lv/x/aabbccdd/0/0/NN/%/%/n", "are numbers"),
    ("@ros2_lv/0/aabbccdd/0/1/NN/%/%/n", "node id as entity id"),
    ("@ros2_lv/0/AABB/0/0/NN/%/%/n", "zid"),
    (PUBLISHER.replace("sensor_msgs::msg::dds_::JointState_", "JointState"), "dds_"),
    (PUBLISHER.replace("/::,10:,:,:,,", "/::,10"), "QoS field"),
    (PUBLISHER.replace("/0/10/MP/", "/0/10/MP/%/%/x/"), "no empty part"),
])
def test_malformed_tokens_are_refused(key: str, match: str) -> None:
    with pytest.raises(TokenError, match=match):
        Token.parse(key)


def test_a_token_checks_its_fields() -> None:
    with pytest.raises(TokenError, match="needs name"):
        Token(0, ZID, 0, 1, "MP", "/", "n")
    with pytest.raises(TokenError, match="node name"):
        Token(0, ZID, 0, 0, "NN", "/", "arm/mover")
    with pytest.raises(TokenError, match="domain"):
        Token(300, ZID, 0, 0, "NN", "/", "n")


@pytest.mark.parametrize("text", sorted(GIDS))
def test_gids_are_rmw_zenohs_xxh3_128_low_then_high_little_endian(text: str) -> None:
    pytest.importorskip("xxhash")
    assert keys.gid(text).hex() == GIDS[text]


def test_a_tokens_gid_is_its_keys() -> None:
    pytest.importorskip("xxhash")
    pub = Token.parse(PUBLISHER)
    assert pub.gid() == bytes.fromhex(GIDS[PUBLISHER]) and len(pub.gid()) == keys.GID_SIZE


def test_the_attachment_is_two_int64_the_gid_length_and_the_gid() -> None:
    gid = bytes(range(16))
    a = Attachment(1, 0x0102030405060708, gid)
    expected = (b"\x01" + b"\x00" * 7) + bytes([8, 7, 6, 5, 4, 3, 2, 1]) + b"\x10" + gid
    assert a.encode() == expected and len(expected) == keys.ATTACHMENT_SIZE == 33
    assert Attachment.decode(expected) == a
    assert Attachment.decode(Attachment(-1, 0, gid).encode()).sequence_number == -1
    for bad, match in [(expected[:-1], "33 bytes"), (expected + b"\x00", "33 bytes"),
                       (expected[:16] + b"\x0f" + gid, "length byte is 15")]:
        with pytest.raises(AttachmentError, match=match):
            Attachment.decode(bad)
    for args in ((1.0, 0, gid), (1, 2**63, gid), (1, 0, gid[:15]), (1, 0, bytearray(gid))):
        with pytest.raises(AttachmentError):
            Attachment(*args)  # type: ignore[arg-type]


def test_the_attachment_is_what_zenohs_own_serializer_makes() -> None:
    """zenoh's ext serializer of (int64, int64, 16 x uint8), as zenoh-cpp's of rmw_zenoh's
    ``std::array<uint8_t, 16>`` (a sequence: its length, then the elements)."""
    ext = pytest.importorskip("zenoh.ext")
    gid = bytes(range(16, 32))
    ours = Attachment(42, 1_700_000_000_123_456_789, gid).encode()
    theirs = ext.z_serialize((ext.Int64(42), ext.Int64(1_700_000_000_123_456_789), [ext.UInt8(b) for b in gid]))
    assert theirs.to_bytes() == ours


def test_action_endpoints_are_rcl_actions() -> None:
    names = [(suffix, kind, t.format("control_msgs/action/FollowJointTrajectory"))
             for suffix, kind, t in keys.ACTION_ENDPOINTS]
    assert names == [
        ("/_action/send_goal", "service", "control_msgs/action/FollowJointTrajectory_SendGoal"),
        ("/_action/cancel_goal", "service", "action_msgs/srv/CancelGoal"),
        ("/_action/get_result", "service", "control_msgs/action/FollowJointTrajectory_GetResult"),
        ("/_action/feedback", "topic", "control_msgs/action/FollowJointTrajectory_FeedbackMessage"),
        ("/_action/status", "topic", "action_msgs/msg/GoalStatusArray"),
    ]
    for _, _, t in names:
        assert type_hash.type_hash(t).startswith("RIHS01_")


def test_importing_arm_async_does_not_import_the_ros2_layer() -> None:
    code = "import sys, arm_async; print('arm_async.ros2' in sys.modules, 'xxhash' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert out.stdout.split() == ["False", "False"]
