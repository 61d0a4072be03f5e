"""Fault: a policy file missing, corrupt or made for another robot. Defined outcome: the file
is refused with file, field and reason; the robot stays safe (frozen at startup, resume refused,
without a stand policy; standing, when only another mode's file is bad); telemetry carries the
fault; the operator's status model shows it. In-process onboard loop on the real twin."""

from __future__ import annotations

import numpy as np
import pytest

from puppet.clock import SimClock
from puppet.control.commands import WalkCommand
from puppet.control.feet import FeetKinematics
from puppet.model import load_model
from puppet.onboard.loop import OnboardLoop
from puppet.onboard.ports import LocalPort
from puppet.onboard.safety import SafetyState
from puppet.onboard.twin import MujocoTwin
from puppet.operator.status import TelemetryMonitor, build_status, link_status
from puppet.policy import PolicyLibrary
from puppet.transport.codec import decode, encode
from puppet.transport.messages import PolicyMsg, StateMsg
from test_policy import make_policy, rewrite_props

SECRET = b"policy-fault-secret-00042"
_FEET = None


def start(folder):
    global _FEET
    _FEET = _FEET or FeetKinematics()
    clock = SimClock()
    port = LocalPort(clock)
    twin = MujocoTwin(load_model(fixed_base=True), seed=0)
    return OnboardLoop(twin, PolicyLibrary.load(folder), port, clock, feet=_FEET), port, clock


def screen(state: StateMsg, now: float):
    """The operator's status model for ``state`` as it arrives over the wire (encode/decode)."""
    wire = decode(encode(StateMsg(**{**state.__dict__, "robot": "tiny", "sender": "onboard-1"}),
                         SECRET), SECRET)
    monitor = TelemetryMonitor()
    monitor.observe(now)
    return build_status(wire, link_status(monitor, now, state=wire), None)


def bad_stand(kind: str, folder, good):
    """A stand policy file in ``folder`` that is missing, corrupt or for another robot."""
    path = folder / "standing.onnx"
    if kind == "corrupt":
        path.write_bytes(b"\x08\x01 this is not an onnx model \xff" * 20)
    elif kind == "other_robot":
        rewrite_props(good, path, robot={"name": "other", "hash": "0123456789abcdef"})
    return path


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    d = tmp_path_factory.mktemp("good_policies")
    return make_policy(d, "perpetual", seed=1), make_policy(d, "periodic", seed=2)


@pytest.mark.parametrize("kind,field,reason", [
    ("missing", None, None),
    ("corrupt", "file", "onnxruntime cannot load it"),
    ("other_robot", "puppet.robot", "robot hash"),
])
def test_bad_stand_policy_is_refused_and_the_robot_stays_frozen(good, tmp_path, kind, field,
                                                                reason):
    path = bad_stand(kind, tmp_path, good[0])
    loop, port, clock = start(tmp_path)
    if kind == "missing":
        assert not loop.library.refused
    else:
        why = loop.library.refused[str(path)]
        assert str(path) in why and f"field {field!r}" in why and reason in why
    frozen = loop.safety.frozen.copy()
    for _ in range(30):  # the operator insists: robot on, walk
        port.send(PolicyMsg(mode="walk", walk=WalkCommand(vx=0.3), resume=True, home=False))
        loop.tick()
        port.send(PolicyMsg(mode="walk", walk=WalkCommand(vx=0.3)))
        loop.tick()
    assert loop.safety.state == SafetyState.STARTUP
    np.testing.assert_array_equal(loop.safety.frozen, frozen)
    state = port.states()[-1]
    assert state.policy == "startup" and "no_policy:stand" in state.faults
    status = screen(state, clock.now())
    assert status.policy == "startup" and "no_policy:stand" in status.faults
    assert status.link.state != "lost"


@pytest.mark.parametrize("kind", ["corrupt", "other_robot"])
def test_bad_walk_policy_leaves_the_robot_standing_with_the_fault_shown(good, tmp_path, kind):
    (tmp_path / "standing.onnx").write_bytes(good[0].read_bytes())
    walk = tmp_path / "walking.onnx"
    if kind == "corrupt":
        walk.write_bytes(good[1].read_bytes()[:2000])  # cut short, as by a failed copy
    else:
        rewrite_props(good[1], walk, joints=["a"] * 14)
    loop, port, clock = start(tmp_path)
    assert str(walk) in loop.library.refused and "walk" not in loop.library
    port.send(PolicyMsg(resume=True))
    loop.tick()
    for _ in range(25):
        port.send(PolicyMsg(mode="walk", walk=WalkCommand(vx=0.3)))
        loop.tick()
    assert loop.safety.state == SafetyState.ACTIVE and loop.switcher.mode == "stand"
    state = port.states()[-1]
    assert state.policy == "stand" and "no_policy:walk" in state.faults
    status = screen(state, clock.now())
    assert status.policy == "stand" and "no_policy:walk" in status.faults


def test_a_refused_file_shows_in_telemetry_from_the_start(good, tmp_path):
    (tmp_path / "standing.onnx").write_bytes(good[0].read_bytes())
    (tmp_path / "walking.onnx").write_bytes(b"garbage")
    loop, port, _ = start(tmp_path)
    loop.tick()
    faults = port.states()[-1].faults
    assert any(f.startswith("policy_refused") for f in faults)
    assert "policy_refused:walking.onnx" in faults and "no_policy:walk" in faults
