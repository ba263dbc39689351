"""arm_async.params without a simulation: the documented table (docs/safety.md), each parameter's
range with its bounds included, per-joint lists checked entry by entry against their spec, the
atomic update, the snapshot and the TOML loader. Written for the mutants mutmut left alive in
``arm_async/params.py`` (tests/mutation_triage.toml); expected values come from the documented
table, not from the module.
"""

from __future__ import annotations

import copy
import math
import pickle
import re
from types import SimpleNamespace

import pytest

from arm_async import ParameterError, Params
from arm_async.params import PARAMS, ParamSet, ParamSpec, specs_for
from trajectories import JointLimits, SafeZone

TAU = 2 * math.pi
# docs/safety.md: (unit, default, low, high, meaning, per joint), simple_arm's column
LESSON = {
    "min_joint_1_angle": ("rad", 0.0, -1000.0, 1000.0, "lower bound of joint 1's safe zone", False),
    "max_joint_1_angle": ("rad", TAU, -1000.0, 1000.0, "upper bound of joint 1's safe zone", False),
    "min_joint_2_angle": ("rad", 0.0, -1000.0, 1000.0, "lower bound of joint 2's safe zone", False),
    "max_joint_2_angle": ("rad", TAU, -1000.0, 1000.0, "upper bound of joint 2's safe zone", False),
    "max_velocity": ("rad/s", 1.0, 0.01, 1.0, "joint speed limit (the URDF's 1.0 rad/s at most)", True),
    "max_acceleration": ("rad/s^2", 2.0, 0.01, 100.0, "joint acceleration limit", True),
    "max_jerk": ("rad/s^3", 10.0, 0.01, 10000.0, "joint jerk limit", True),
    "goal_tolerance": ("rad", 0.01, 1e-4, 1.0, "success: every joint this close to the target", False),
    "stopped_velocity": ("rad/s", 0.01, 1e-4, 1.0, "success/cancel: every joint slower than this", False),
    "path_tolerance": ("rad", 0.1, 1e-3, 10.0, "abort when tracking error exceeds this", False),
    "goal_time_tolerance": ("s", 1.0, 0.0, 60.0, "abort when not at the goal this long after the plan", False),
    "collision_margin": ("m", 0.005, 0.0, 0.1, "Safety rule 8: closest two collision geoms may come", False),
}


def scene(ranges, velocity_limits, slide, name: str = "other") -> SimpleNamespace:
    """The parts of a ``Scene`` that ``specs_for`` reads."""
    return SimpleNamespace(is_lesson=name == "simple_arm", dofs=len(ranges), ranges=tuple(ranges),
                           velocity_limits=tuple(velocity_limits), slide=tuple(slide))


def as_table(specs) -> dict[str, tuple]:
    return {k: (s.unit, s.default, s.low, s.high, s.doc, s.per_joint) for k, s in specs.items()}


def test_simple_arms_table_is_the_documented_one_in_order() -> None:
    assert list(PARAMS) == list(LESSON)
    assert as_table(PARAMS) == LESSON
    assert ParamSpec(1.0, "s", 0.0, 1.0, "x").per_joint is False  # per_joint defaults to False


def test_the_lesson_scene_keeps_the_lessons_table() -> None:
    assert specs_for(scene([(0.0, 1.0)] * 2, [None, None], [False, False], name="simple_arm")) is PARAMS
    # simple_arm's name with another number of joints: the general table
    assert len(specs_for(scene([(0.0, 1.0)] * 3, [None] * 3, [False] * 3, name="simple_arm"))) == 3 * 2 + 8


def test_another_arm_gets_its_models_ranges_and_velocity_limits_and_wider_bounds() -> None:
    specs = specs_for(scene([(-1.0, 2.0), None, (0.0, 0.3)], [None, 3.0, None], [False, False, False]))
    table = as_table(specs)
    assert list(specs) == [f"{m}_joint_{j}_angle" for j in (1, 2, 3) for m in ("min", "max")] + [
        "max_velocity", "max_acceleration", "max_jerk",
        "goal_tolerance", "stopped_velocity", "path_tolerance", "goal_time_tolerance", "collision_margin"]
    assert table["min_joint_1_angle"] == ("rad", -1.0, -1000.0, 1000.0, "lower bound of joint 1's safe zone", False)
    assert table["max_joint_1_angle"] == ("rad", 2.0, -1000.0, 1000.0, "upper bound of joint 1's safe zone", False)
    assert table["min_joint_2_angle"][1] == -TAU and table["max_joint_2_angle"][1] == TAU  # unlimited: ±2π
    assert table["max_joint_3_angle"] == ("rad", 0.3, -1000.0, 1000.0, "upper bound of joint 3's safe zone", False)
    # joint 2's servo ctrlrange gives its default and bound; joints 1 and 3 state none: 1, up to 1000
    assert table["max_velocity"] == ("rad/s", (1.0, 3.0, 1.0), 0.001, 1000.0,
                                     "joint speed limit (the velocity servos' ctrlrange at most)", True)
    assert specs["max_velocity"].highs == (1000.0, 3.0, 1000.0)
    assert specs["max_velocity"].source.startswith("the model: ")
    assert "joint 1, 3 states none" in specs["max_velocity"].source
    assert table["max_acceleration"] == ("rad/s^2", 2.0, 0.001, 1e5, "joint acceleration limit", True)
    assert table["max_jerk"] == ("rad/s^3", 10.0, 0.001, 1e6, "joint jerk limit", True)
    for name in ("goal_tolerance", "stopped_velocity", "path_tolerance", "goal_time_tolerance", "collision_margin"):
        assert table[name] == LESSON[name]


def test_one_velocity_limit_for_every_joint_is_one_number_and_the_unit_follows_the_joints() -> None:
    same = specs_for(scene([None, None], [2.5, 2.5], [True, True]))
    assert same["max_velocity"].default == 2.5
    assert [same[k].unit for k in ("min_joint_1_angle", "max_velocity", "max_acceleration", "max_jerk",
                                   "goal_tolerance", "stopped_velocity", "goal_time_tolerance")] == [
        "m", "m/s", "m/s^2", "m/s^3", "m", "m/s", "s"]
    mixed = specs_for(scene([None, None], [None, None], [True, False]))
    assert mixed["max_velocity"].default == 1.0 and mixed["path_tolerance"].unit == "rad or m"
    assert specs_for(scene([None], [None], [False]))["goal_tolerance"].unit == "rad"


@pytest.mark.parametrize("name", list(LESSON))
def test_each_range_includes_its_bounds_and_refuses_just_outside_them(name: str) -> None:
    unit, _, low, high, _, per_joint = LESSON[name]
    p = Params()
    for ok in (low, high):
        if name.startswith("min_joint"):
            p.update({name: ok, name.replace("min", "max"): high})
        elif name.startswith("max_joint"):
            p.update({name: ok, name.replace("max", "min"): low})
        else:
            p[name] = ok
        assert p[name] == ok
    before = dict(p)
    lo_txt, hi_txt = f"{low:g}", f"{high:g}"
    for bad in (low - max(abs(low), 1.0) * 1e-6, high + max(abs(high), 1.0) * 1e-6):
        with pytest.raises(ParameterError, match=rf"^{name} must be finite and in \[{lo_txt}, {hi_txt}\] "
                                                 rf"{re.escape(unit)}, got "):
            p[name] = bad
    assert dict(p) == before
    if per_joint:
        assert p[name] == high


@pytest.mark.parametrize("name", ["max_velocity", "max_acceleration", "max_jerk"])
def test_a_per_joint_list_is_checked_entry_by_entry_against_the_spec(name: str) -> None:
    unit, _, low, high, _, _ = LESSON[name]
    p = Params()
    p[name] = [low, high]
    assert p[name] == (low, high)
    p[name] = (high, low)
    assert p[name] == (high, low) and p.snapshot().limits == JointLimits(
        *((high, low) if k == name else (LESSON[k][1],) * 2 for k in ("max_velocity", "max_acceleration", "max_jerk")))
    for i in (0, 1):
        for bad in (high * (1 + 1e-6), low * (1 - 1e-6), math.nan, "1"):
            values = [low, low]
            values[i] = bad  # type: ignore[call-overload]
            with pytest.raises(ParameterError, match=rf"^{name}\[{i}\] must be "):
                p[name] = values
            assert p[name] == (high, low)  # nothing changed
    with pytest.raises(ParameterError, match=rf"^{name} must be finite and in \[{low:g}, {high:g}\] "
                                             rf"{re.escape(unit)}, got {high * 2!r}$"):
        p[name] = high * 2
    with pytest.raises(ParameterError, match=rf"^{name}\[1\] must be finite and in \[{low:g}, {high:g}\] "
                                             rf"{re.escape(unit)}, got "):
        p[name] = [low, high * 2]
    for n in (1, 3):
        with pytest.raises(ParameterError, match=rf"^{name} must be one number or a list of 2 \(one per joint\), "
                                                 rf"got {n} values$"):
            p[name] = [low] * n


def test_a_single_value_parameter_refuses_a_list_and_a_string_is_never_a_list() -> None:
    p = Params()
    with pytest.raises(ParameterError,
                       match=r"^goal_tolerance must be a number in \[0.0001, 1\] rad, got \[0.1, 0.1\]"):
        p["goal_tolerance"] = [0.1, 0.1]
    with pytest.raises(ParameterError, match=r"^max_velocity must be a number in \[0.01, 1\] rad/s, got '11' \(str\)$"):
        p["max_velocity"] = "11"
    with pytest.raises(ParameterError, match=r"^max_velocity must be a number in \[0.01, 1\] rad/s, got b'11' "):
        p["max_velocity"] = b"11"


def test_a_per_joint_list_expands_one_number_to_every_joint() -> None:
    p = Params({"max_velocity": 0.5})
    assert p.snapshot().limits.max_velocity == (0.5, 0.5)
    specs = specs_for(scene([None] * 3, [None] * 3, [False] * 3))
    p3 = Params({"max_acceleration": [1.0, 2.0, 3.0]}, specs)
    limits = p3.snapshot().limits
    assert limits == JointLimits((1.0, 1.0, 1.0), (1.0, 2.0, 3.0), (10.0, 10.0, 10.0))
    assert p3.snapshot().dofs == 3


def test_the_zone_and_its_order_check() -> None:
    p = Params()
    p.update(min_joint_1_angle=-1.0, max_joint_1_angle=-1.0, min_joint_2_angle=0.5, max_joint_2_angle=0.75)
    assert p.snapshot().zone == SafeZone((-1.0, 0.5), (-1.0, 0.75))  # an empty-width zone is allowed
    with pytest.raises(ParameterError, match=r"^min_joint_2_angle \(0.8\) must be <= max_joint_2_angle \(0.75\) "
                                             r"\(max_joint_2_angle keeps its value: change both together\)$"):
        p["min_joint_2_angle"] = 0.8
    assert p["min_joint_2_angle"] == 0.5


def test_the_mapping_reads_and_refuses_as_documented() -> None:
    p = Params()
    assert len(p) == len(LESSON) and list(p) == list(LESSON)
    assert "max_jerk" in p and "max_joint_3_angle" not in p and 3 not in p
    assert p.get("max_jerk") == 10.0 and p.get("nope") is None and p.get("nope", 7) == 7
    with pytest.raises(ParameterError, match=r"^unknown parameter 'nope'; valid names: min_joint_1_angle, "
                                             r"max_joint_1_angle, min_joint_2_angle"):
        p["nope"]
    with pytest.raises(ParameterError, match=r"^unknown parameter 'nope'; valid names: min_joint_1_angle, max_joint_1"):
        p.update(nope=1.0)
    with pytest.raises(ParameterError, match=r"^parameters cannot be deleted; reset 'max_jerk' with "
                                             r"params.reset\('max_jerk'\)$"):
        del p["max_jerk"]
    p["max_velocity"] = [0.5, 0.25]
    assert repr(p) == ("Params(min_joint_1_angle=0, max_joint_1_angle=6.28319, min_joint_2_angle=0, "
                       "max_joint_2_angle=6.28319, max_velocity=[0.5, 0.25], max_acceleration=2, max_jerk=10, "
                       "goal_tolerance=0.01, stopped_velocity=0.01, path_tolerance=0.1, goal_time_tolerance=1, "
                       "collision_margin=0.005)")


def test_initial_values_are_checked_like_an_update_and_the_specs_are_kept() -> None:
    specs = specs_for(scene([None] * 3, [None] * 3, [False] * 3))
    p = Params({"max_joint_3_angle": 1.5}, specs)
    assert p.specs is specs and p["max_joint_3_angle"] == 1.5 and p["min_joint_3_angle"] == -TAU
    with pytest.raises(ParameterError, match="max_jerk"):
        Params({"max_jerk": 0.0})
    assert Params({}) == Params(None) == {k: v[1] for k, v in LESSON.items()}


def test_update_takes_a_mapping_and_keywords_at_once_all_or_nothing() -> None:
    p = Params()
    p.update({"max_jerk": 20.0}, goal_tolerance=0.02)
    assert (p["max_jerk"], p["goal_tolerance"]) == (20.0, 0.02)
    p.update()
    assert p["max_jerk"] == 20.0
    with pytest.raises(ParameterError):
        p.update({"max_jerk": 30.0}, goal_tolerance=5.0)
    assert (p["max_jerk"], p["goal_tolerance"]) == (20.0, 0.02)


def test_reset_restores_the_named_or_every_default_and_refuses_an_unknown_name() -> None:
    p = Params({"max_jerk": 20.0, "goal_tolerance": 0.02})
    p.reset("max_jerk")
    assert (p["max_jerk"], p["goal_tolerance"]) == (10.0, 0.02)
    with pytest.raises(ParameterError, match="unknown parameter 'nope'"):
        p.reset("nope")
    assert p["goal_tolerance"] == 0.02
    p.reset()
    assert p["goal_tolerance"] == 0.01


def test_a_snapshot_is_the_same_until_a_change_and_never_changes() -> None:
    p = Params()
    first = p.snapshot()
    assert p.snapshot() is first
    p["max_jerk"] = 20.0
    second = p.snapshot()
    assert second is not first and first.max_jerk == 10.0 and second.max_jerk == 20.0
    p.reset()
    assert p.snapshot() is not second and second.max_jerk == 20.0
    with pytest.raises(AttributeError, match="^nope$"):
        first.nope  # noqa: B018
    with pytest.raises(TypeError, match=r"^a parameter snapshot is read-only: set arm.params\[name\] \(validated\) "
                                        r"instead$"):
        first.values["max_jerk"] = 1.0  # type: ignore[index]
    for write in ("clear", "popitem", "__delitem__", "pop", "setdefault", "update", "__ior__"):
        with pytest.raises(TypeError):
            getattr(first.values, write)(*(("max_jerk",) if write in ("__delitem__", "pop", "setdefault") else
                                           ({},) if write in ("update", "__ior__") else ()))
    assert first.values["max_jerk"] == 10.0
    for kept in (pickle.loads(pickle.dumps(first)), copy.deepcopy(first), copy.copy(first)):
        assert kept == first and type(kept.values) is type(first.values)
        with pytest.raises(TypeError):
            kept.values["max_jerk"] = 1.0  # type: ignore[index]
    assert copy.copy(first.values) is first.values and copy.deepcopy(first.values) is first.values
    assert pickle.loads(pickle.dumps(first.values)) == dict(first.values)
    assert type(pickle.loads(pickle.dumps(first.values))) is dict


def test_a_snapshot_made_from_lists_holds_tuples() -> None:
    s = ParamSet({**{k: v[1] for k, v in LESSON.items()}, "max_velocity": [0.5, 0.25]})
    assert s.values["max_velocity"] == (0.5, 0.25) and s.limits.max_velocity == (0.5, 0.25)
    assert s.values["max_jerk"] == 10.0


def test_load_reads_a_flat_table_or_the_arm_mover_table_and_names_the_file(tmp_path) -> None:
    f = tmp_path / "flat.toml"
    f.write_text("max_jerk = 20.0\n")
    p = Params()
    p.load(f)
    assert p["max_jerk"] == 20.0
    g = tmp_path / "bad.toml"
    g.write_text("arm_mover = 3\n")
    with pytest.raises(ParameterError, match=rf"^{re.escape(str(g))}: \[arm_mover\] must be a table of parameters$"):
        p.load(g)
    h = tmp_path / "range.toml"
    h.write_text("[arm_mover]\nmax_jerk = 0.0\n")
    with pytest.raises(ParameterError, match=rf"^{re.escape(str(h))}: max_jerk must be finite") as caught:
        p.load(h)
    assert caught.value.__cause__ is None and caught.value.__suppress_context__
    assert p["max_jerk"] == 20.0


def test_load_reports_a_missing_or_malformed_file_as_a_parameter_error(tmp_path) -> None:
    p = Params()
    with pytest.raises(ParameterError, match=r"nope.toml: no such file$"):
        p.load(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("max_jerk = = 3\n")
    with pytest.raises(ParameterError, match=r"bad.toml: not valid TOML"):
        p.load(bad)
    assert p["max_jerk"] == 10.0


def test_an_inverted_zone_says_which_bound_kept_its_value() -> None:
    """A change that puts a joint's min above its max names the bound the change left alone, so the
    caller knows to change both together; a change of both names neither."""
    p = Params()  # simple_arm: each joint's zone [0, 2π]
    with pytest.raises(ParameterError) as raised:
        p.update(min_joint_1_angle=7.0 - 1.0, max_joint_1_angle=5.0)  # both changed: no hint
    assert str(raised.value) == "min_joint_1_angle (6) must be <= max_joint_1_angle (5)"
    p.update(max_joint_1_angle=3.0)
    with pytest.raises(ParameterError) as raised:
        p.update(min_joint_1_angle=4.0)  # the max kept its value
    assert str(raised.value) == ("min_joint_1_angle (4) must be <= max_joint_1_angle (3) "
                                 "(max_joint_1_angle keeps its value: change both together)")
    with pytest.raises(ParameterError) as raised:
        p.update(max_joint_2_angle=-0.0 - 1.0 + 0.5)  # the min (0) kept its value
    assert str(raised.value) == ("min_joint_2_angle (0) must be <= max_joint_2_angle (-0.5) "
                                 "(min_joint_2_angle keeps its value: change both together)")
    assert p["min_joint_1_angle"] == 0.0 and p["max_joint_1_angle"] == 3.0  # nothing refused was kept


def test_an_unknown_parameter_lists_every_valid_name() -> None:
    with pytest.raises(ParameterError) as raised:
        Params().spec("max_speed")
    assert str(raised.value) == f"unknown parameter 'max_speed'; valid names: {', '.join(PARAMS)}"


def test_a_per_joint_range_is_written_per_joint_only_when_the_joints_differ() -> None:
    same = ParamSpec(1.0, "rad/s", 0.001, 2.0, "joint speed limit", True, highs=(2.0, 2.0, 2.0))
    assert same.range_text() == "[0.001, 2]"
    differ = same._replace(highs=(2.0, 3.14, 6.28), high=6.28)
    assert differ.range_text() == "[0.001, 2 / 3.14 / 6.28]"
    assert ParamSpec(0.1, "rad", 0.001, 10.0, "abort").range_text() == "[0.001, 10]"
