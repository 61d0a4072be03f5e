"""End to end over real Zenoh on loopback, two processes: `puppet onboard` (the twin, fixed
base, real-time clock) in a child process, this test as the operator. Commands in, telemetry
out, malformed and unpaired messages dropped and counted, link loss. Ports 173xx."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest

from puppet.control.commands import WalkCommand
from puppet.transport import Inbox, KeySpace, Link, PolicyMsg, SessionConfig, StateMsg, open_session
from puppet.transport.codec import encode
from test_policy import make_policy
from support import wait_for

SECRET = "onboard-process-secret-0042"

# This process sends in real time (see conftest.no_gc_pauses).
pytestmark = pytest.mark.usefixtures("no_gc_pauses")


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    d = tmp_path_factory.mktemp("process_policies")
    make_policy(d, "perpetual", seed=1)
    make_policy(d, "periodic", seed=2)
    return d


class Onboard:
    def __init__(self, robot: str, port: int, policies, seconds: float = 20.0):
        env = {**os.environ, "PUPPET_SECRET": SECRET}
        env.pop("PUPPET_SECRET_FILE", None)
        env.pop("PUPPET_ZENOH_LISTEN", None)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "puppet.cli", "onboard", "--robot", robot, "--listen",
             f"tcp/127.0.0.1:{port}", "--policies", str(policies), "--fixed-base", "--audio",
             "none", "--seconds", str(seconds), "--ready"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        line = self.proc.stdout.readline()
        assert line and json.loads(line) == {"ready": True}, self.proc.stderr.read()

    def stop(self) -> str:
        self.proc.terminate()
        _, err = self.proc.communicate(timeout=20)
        print(err)  # pytest shows the onboard process's log beside a failure
        return err


def test_commands_in_telemetry_out_and_safety(policies):
    robot, port = "proc-a", 17311
    onboard = Onboard(robot, port, policies)
    try:
        states = Inbox()
        session = open_session(SessionConfig.operator(f"tcp/127.0.0.1:{port}"))
        op = Link(session, KeySpace(robot), "operator", SECRET.encode(), states)
        assert wait_for(lambda: op.presence.is_present("onboard"))
        assert wait_for(lambda: states.latest("state") is not None)
        s = states.latest("state")
        assert isinstance(s, StateMsg) and s.policy == "startup"

        # Resume, then walk: commands in, the active policy out.
        walk = WalkCommand(vx=0.3, yaw_rate=0.4)
        op.put(PolicyMsg(mode="stand", resume=True))
        for _ in range(50):
            op.put(PolicyMsg(mode="walk", walk=walk))
            time.sleep(0.02)
        s = states.latest("state")
        assert s.policy == "walk" and s.phase is not None and "startup" not in s.faults
        assert s.link["received"] >= 40

        # Malformed payloads and an unpaired sender: dropped and counted, never obeyed.
        raw = session.declare_publisher(KeySpace(robot).key("policy"))
        raw.put(b"\x00\xffnot json")
        raw.put(encode(PolicyMsg(mode="stand", motion_stop=True, robot=robot, sender="intruder"),
                       b"some-other-secret-123456"))
        for _ in range(25):
            op.put(PolicyMsg(mode="walk", walk=walk))
            time.sleep(0.02)
        s = states.latest("state")
        assert s.link["drops"].get("not_json", 0) >= 1
        assert s.link["drops"].get("unauthenticated", 0) >= 1
        assert s.policy == "walk" and "motion_stop" not in s.faults

        # Link loss: silence -> stand -> motion stop.
        assert wait_for(lambda: "link_loss" in states.latest("state").faults, 2.0)
        assert wait_for(lambda: states.latest("state").policy == "motion_stop", 3.0)
        op.close(session=True)
    finally:
        err = onboard.stop()
    assert "active -> link_loss" in err
