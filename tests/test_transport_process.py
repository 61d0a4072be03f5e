"""Two processes over loopback: an operator (this test) and the echo onboard endpoint
(``python -m puppet.transport.echo``, a separate interpreter). Ports 172xx."""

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
from support import wait_for

SECRET = "process-test-secret-000111"




class EchoProcess:
    """The echo endpoint in its own process; ``stop()`` returns its exit summary."""

    def __init__(self, robot: str, port: int, secret: str = SECRET) -> None:
        env = {**os.environ, "PUPPET_SECRET": secret}
        env.pop("PUPPET_SECRET_FILE", None)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "puppet.transport.echo", "--robot", robot,
             "--listen", f"tcp/127.0.0.1:{port}", "--duration", "60"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        line = self.proc.stdout.readline()
        assert json.loads(line) == {"ready": True}, self.proc.stderr.read()

    def stop(self) -> dict:
        self.proc.terminate()
        out, err = self.proc.communicate(timeout=10)
        assert self.proc.returncode == 0, err
        return json.loads(out.strip().splitlines()[-1])


@pytest.fixture
def operator_link():
    links = []

    def make(robot: str, port: int, secret: str = SECRET) -> tuple[Link, Inbox]:
        inbox = Inbox()
        link = Link(open_session(SessionConfig.operator(f"tcp/127.0.0.1:{port}")),
                    KeySpace(robot), "operator", secret.encode(), inbox)
        links.append(link)
        assert wait_for(lambda: link.presence.is_present("onboard"))
        return link, inbox

    yield make
    for link in links:
        link.close(session=True)


def test_commands_in_telemetry_out_between_two_processes(operator_link):
    echo = EchoProcess("proc", 17201)
    try:
        link, inbox = operator_link("proc", 17201)
        assert wait_for(lambda: inbox.latest("state") is not None)
        assert inbox.latest("state").policy == "stand"
        for _ in range(10):
            link.put(PolicyMsg(mode="walk", walk=WalkCommand(vx=0.2)))
            time.sleep(0.01)
        # The onboard process acted on the command and says so in its telemetry.
        assert wait_for(lambda: inbox.latest("state").policy == "walk")
        assert wait_for(lambda: inbox.latest("state").link["received"] >= 10)
        # Malformed traffic from this process is counted over there, and reported back.
        key = link.keys.key("policy")
        link.session.put(key, b"\xde\xad\xbe\xef")
        link.session.put(key, encode(PolicyMsg(seq=0, t=time.time(), sender="z", robot="proc"),
                                     b"unpaired-secret-98765"))
        assert wait_for(lambda: inbox.latest("state").link["drops"]
                        == {"not_json": 1, "unauthenticated": 1})
        assert wait_for(lambda: inbox.latest("heartbeat") is not None)
        state = inbox.latest("state")
        assert isinstance(state, StateMsg) and len(state.q) == 14
        # About 50 Hz of telemetry plus 10 Hz of heartbeats, once a full window has passed.
        assert wait_for(lambda: link.stats.snapshot(time.time()).rate_hz > 30)
    finally:
        summary = echo.stop()
    assert summary["counts"]["policy"] == 10 and summary["mode"] == "walk"
    assert summary["latency_ms"]["n"] == 10


def test_unpaired_operator_process_is_ignored(operator_link):
    echo = EchoProcess("lonely", 17202)
    try:
        link, inbox = operator_link("lonely", 17202, secret="the-wrong-secret-123456")
        for _ in range(5):
            link.put(PolicyMsg(mode="walk"))
        time.sleep(0.5)
        assert inbox.latest("state") is None  # cannot verify the robot's telemetry either
        assert link.stats.snapshot(time.time()).drops.get("unauthenticated", 0) > 5
    finally:
        summary = echo.stop()
    assert summary["mode"] == "stand" and "policy" not in summary["counts"]
    assert summary["drops"] == {"unauthenticated": 5}


def test_two_robot_processes_without_cross_talk(operator_link):
    alpha, beta = EchoProcess("alpha", 17203, "alpha-secret-0000000"), \
        EchoProcess("beta", 17204, "beta-secret-00000000")
    try:
        la, ia = operator_link("alpha", 17203, "alpha-secret-0000000")
        lb, ib = operator_link("beta", 17204, "beta-secret-00000000")
        for _ in range(5):
            la.put(PolicyMsg(mode="walk"))
            lb.put(PolicyMsg(mode="episodic", motion="jump"))
        assert wait_for(lambda: ia.latest("state") is not None and ib.latest("state") is not None)
        assert wait_for(lambda: ia.latest("state").policy == "walk")
        assert wait_for(lambda: ib.latest("state").policy == "episodic")
    finally:
        sa, sb = alpha.stop(), beta.stop()
    assert sa["counts"]["policy"] == 5 and sb["counts"]["policy"] == 5
    assert sa["drops"] == {} and sb["drops"] == {}
