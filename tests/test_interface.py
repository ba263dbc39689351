"""The arm interface (``arm_async.ArmLike``, ``arm_async.LocalArmLike``): ``Arm`` and ``RemoteArm``
offer each member with the protocol's signature.

mypy proves the types (``arm_async/interface.py`` assigns both arms to the protocols under
``TYPE_CHECKING``); mypy does not compare parameter names, so this compares every member's
signature (names, kinds, defaults, annotations) against the protocol's, read by ``inspect``.
"""

from __future__ import annotations

import inspect

import arm_async
from arm_async import Arm, ArmLike, LocalArmLike, RemoteArm

#: Return annotations a class may narrow (a subclass of the protocol's), by (class, member).
NARROWED = {
    (Arm, "move_on_at"): "SimCancelScope", (Arm, "move_on_after"): "SimCancelScope",
    (Arm, "fail_at"): "SimCancelScope", (Arm, "fail_after"): "SimCancelScope",
    (RemoteArm, "move_on_at"): "RemoteCancelScope", (RemoteArm, "move_on_after"): "RemoteCancelScope",
    (RemoteArm, "fail_at"): "RemoteCancelScope", (RemoteArm, "fail_after"): "RemoteCancelScope",
    (RemoteArm, "start_move"): "RemoteGoalHandle", (RemoteArm, "params"): "RemoteParams",
}


def members(protocol: type) -> set[str]:
    """The members a protocol declares (its own and its bases')."""
    names: set[str] = set()
    for klass in protocol.__mro__:
        if klass is object or not getattr(klass, "_is_protocol", False) or klass.__module__ == "typing":
            continue
        names |= {n for n in vars(klass) if not n.startswith("_")}
    return names


def public(cls: type) -> set[str]:
    return {n for n in dir(cls) if not n.startswith("_")}


def differences(protocol: type, cls: type) -> list[str]:
    """How ``cls``'s members differ from ``protocol``'s (empty: it matches)."""
    found = []
    for name in sorted(members(protocol)):
        want, got = inspect.getattr_static(protocol, name), inspect.getattr_static(cls, name, None)
        if got is None:
            found.append(f"{cls.__name__}.{name} is missing")
            continue
        if isinstance(want, property) or isinstance(got, property):
            if not (isinstance(want, property) and isinstance(got, property)):
                found.append(f"{cls.__name__}.{name}: property in one, not in the other")
                continue
            want, got = want.fget, got.fget
        if inspect.iscoroutinefunction(want) != inspect.iscoroutinefunction(got):
            found.append(f"{cls.__name__}.{name}: async in one, not in the other")
        ws, gs = inspect.signature(want), inspect.signature(got)
        wp = [(p.name, p.kind, p.default, p.annotation) for p in ws.parameters.values()]
        gp = [(p.name, p.kind, p.default, p.annotation) for p in gs.parameters.values()]
        if wp != gp:
            found.append(f"{cls.__name__}.{name}: parameters {gp} differ from the protocol's {wp}")
        returns = NARROWED.get((cls, name), ws.return_annotation)
        if gs.return_annotation != returns:
            found.append(f"{cls.__name__}.{name}: returns {gs.return_annotation}, the protocol {returns}")
    return found


def test_both_arms_offer_the_arm_interface_with_its_signatures() -> None:
    assert differences(ArmLike, RemoteArm) == []
    assert differences(ArmLike, Arm) == []
    assert differences(LocalArmLike, Arm) == []


def test_the_interface_is_what_both_arms_share() -> None:
    # A member both arms gain belongs in ArmLike; the remote arm lacks the in-process ones.
    assert members(ArmLike) == public(Arm) & public(RemoteArm)
    assert members(LocalArmLike) - members(ArmLike) == {
        "active_goal", "add_observer", "call_in_sim", "fault", "keep_out", "lateness", "lateness_mark", "model",
        "paced", "statistics"}
    assert members(LocalArmLike) <= public(Arm)
    assert {"ArmLike", "LocalArmLike"} <= set(arm_async.__all__)


def test_the_comparison_sees_a_member_that_drifted() -> None:
    class Drifted:
        @property
        def time(self) -> float:
            return 0.0

        def dt(self) -> float:  # a method, not a property
            return 0.001

        def sleep(self, seconds: float) -> None:  # not async
            pass

        async def wait_until(self, time: float) -> None:  # renamed parameter
            pass

        def joint_states(self, queue_size: int = 5) -> object:  # another default
            return None

    found = "\n".join(differences(ArmLike, Drifted))
    for what in ("Drifted.dt: property in one", "Drifted.sleep: async in one", "Drifted.wait_until: parameters",
                 "Drifted.joint_states: parameters", "Drifted.command is missing"):
        assert what in found
    assert "Drifted.time" not in found
