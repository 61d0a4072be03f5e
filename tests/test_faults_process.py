"""Process faults over real Zenoh on loopback: `puppet onboard` (twin, fixed base, real time)
in a child process; operators as child processes (`puppet play --live`, which presses "robot
on" at its start) and as the real operator app in this process (pygame, dummy video driver).
An observer link here reads the telemetry and sends nothing. Ports 178xx.

Defined outcomes:
* operator frozen or killed: onboard link loss -> stand -> motion stop; the operator's messages
  coming back (thawed, or a restarted app) do not move the robot; only "robot on" does;
* onboard restarted: the operator app shows the link lost, then back, and the robot in its
  startup state (it does not resume by itself);
* a lossy link (PUPPET_LINK_FAULTS on both sides): the robot keeps working, the screen says the
  link is poor and counts the drops; an outage of the operator's commands is a link loss;
* no audio device: `puppet onboard --audio auto` warns and runs.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from puppet.operator.app import OperatorApp, OperatorConfig
from puppet.operator.outbox import ROBOT_ON
from puppet.transport.faults import FAULTS_ENV, FaultModel, FaultSpec, LossySession
from puppet.transport import Inbox, KeySpace, Link, SessionConfig, StateMsg, open_session
import support
from test_policy import make_policy

SECRET = "fault-process-secret-000777"

# This process sends in real time (see conftest.no_gc_pauses).
pytestmark = pytest.mark.usefixtures("no_gc_pauses")

SHOW = """format: puppet-show/1
name: hold
mapping: steamdeck
cues:
  - {at: 0.0, press: A, note: stand}
  - {at: 60.0, press: A}
"""


def wait_for(cond, timeout=10.0, step=None):
    """support.wait_for at the operator's 50 Hz: ``step`` is an app tick."""
    return support.wait_for(cond, timeout, step=step, interval=0.02)


def child_env(**extra) -> dict:
    env = {**os.environ, "PUPPET_SECRET": SECRET, **extra}
    for k in ("PUPPET_SECRET_FILE", "PUPPET_ZENOH_LISTEN", "PUPPET_ZENOH_CONNECT"):
        env.pop(k, None)
    if FAULTS_ENV not in extra:
        env.pop(FAULTS_ENV, None)
    return env


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    d = tmp_path_factory.mktemp("fault_process_policies")
    make_policy(d, "perpetual", seed=1)
    make_policy(d, "periodic", seed=2)
    return d


class Onboard:
    """`puppet onboard` in a child process; ``err`` collects its log once stopped."""

    def __init__(self, robot: str, port: int, policies, audio: str = "none", **env) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "puppet.cli", "onboard", "--robot", robot, "--listen",
             f"tcp/127.0.0.1:{port}", "--policies", str(policies), "--fixed-base", "--audio",
             audio, "--seconds", "90", "--ready"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=child_env(**env))
        line = self.proc.stdout.readline()
        assert line and json.loads(line) == {"ready": True}, self.proc.stderr.read()
        self.err = ""

    def kill(self) -> None:
        self.proc.kill()
        self.proc.communicate(timeout=20)

    def stop(self) -> str:
        if self.proc.poll() is None:
            self.proc.terminate()
            _, self.err = self.proc.communicate(timeout=20)
        return self.err


class Observer:
    """Telemetry from the robot, read by a link that sends nothing."""

    def __init__(self, robot: str, port: int) -> None:
        self.inbox = Inbox(maxlen=10000)
        self.link = Link(open_session(SessionConfig.operator(f"tcp/127.0.0.1:{port}")),
                         KeySpace(robot), "operator", SECRET.encode(), self.inbox)

    def state(self) -> StateMsg | None:
        return self.inbox.latest("state")  # type: ignore[return-value]

    def policy(self) -> str | None:
        s = self.state()
        return s.policy if s is not None else None

    def close(self) -> None:
        self.link.close(session=True)


def live_operator(robot: str, port: int, show_path, out) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "puppet.cli", "play", str(show_path), "--live", "--robot", robot,
         "--connect", f"tcp/127.0.0.1:{port}", "--out", str(out), "--wait", "20"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=child_env())


def make_app(robot: str, port: int) -> OperatorApp:
    cfg = OperatorConfig(robot=robot, endpoint=f"tcp/127.0.0.1:{port}", with_twin=False,
                         size=(1280, 800))
    return OperatorApp(cfg, secret=SECRET.encode())


def run_app(app: OperatorApp, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        app.step()
        time.sleep(0.015)


def press_robot_on(app: OperatorApp) -> None:
    app._press(ROBOT_ON, app.clock.now())  # the screen button, as a click delivers it


def test_operator_frozen_then_thawed_then_killed_then_restarted(policies, tmp_path):
    robot, port = "fault-a", 17811
    show = tmp_path / "hold.yaml"
    show.write_text(SHOW)
    onboard = Onboard(robot, port, policies)
    obs = Observer(robot, port)
    app = None
    op = live_operator(robot, port, show, tmp_path / "play")
    try:
        assert wait_for(lambda: obs.policy() == "stand", 30), obs.policy()
        # Frozen (SIGSTOP): link loss, stand, then motion stop.
        op.send_signal(signal.SIGSTOP)
        assert wait_for(lambda: obs.state() and "link_loss" in obs.state().faults, 3)
        assert wait_for(lambda: obs.policy() == "motion_stop", 3), obs.policy()
        # Thawed: its messages arrive again, but nothing moves without an explicit resume.
        received = obs.state().link["received"]
        op.send_signal(signal.SIGCONT)
        assert wait_for(lambda: obs.state().link["received"] > received + 25, 5)
        time.sleep(1.0)
        assert obs.policy() == "motion_stop" and "link_loss" in obs.state().faults
        # Killed (SIGKILL), then a fresh operator app: the robot stays stopped, and the screen
        # says so, until the operator presses "robot on".
        op.kill()
        op.wait(timeout=10)
        app = make_app(robot, port)
        assert wait_for(lambda: app.status is not None and app.status.link.state == "good", 15,
                        step=app.step)
        run_app(app, 1.5)
        assert obs.policy() == "motion_stop"
        assert app.status.policy == "motion_stop" and "link_loss" in app.status.faults
        press_robot_on(app)
        assert wait_for(lambda: obs.policy() == "stand", 20, step=app.step), obs.policy()
        run_app(app, 0.3)
        assert app.status.policy == "stand" and "link_loss" not in app.status.faults
        # The app killed in its turn (closing without a word is the same for the robot).
        app.close()
        app = None
        assert wait_for(lambda: obs.policy() == "motion_stop", 4), obs.policy()
    finally:
        if op.poll() is None:
            op.kill()
        if app is not None:
            app.close()
        obs.close()
        err = onboard.stop()
    assert err.count("active -> link_loss") == 2


def test_onboard_restarted_while_the_operator_runs(policies):
    robot, port = "fault-b", 17812
    onboard = Onboard(robot, port, policies)
    app = make_app(robot, port)
    try:
        assert wait_for(lambda: app.status is not None and app.status.link.state == "good", 15,
                        step=app.step)
        press_robot_on(app)
        assert wait_for(lambda: app.status.policy == "stand", 20, step=app.step)
        onboard.kill()
        assert wait_for(lambda: app.status.link.state == "lost", 3, step=app.step)
        assert "telemetry_lost" in app.status.faults
        onboard = Onboard(robot, port, policies)
        assert wait_for(lambda: app.status.link.state == "good", 20, step=app.step), \
            app.status.link
        run_app(app, 1.0)
        # The new onboard process starts in its startup state and stays there.
        assert app.status.policy == "startup" and "startup" in app.status.faults
        assert "telemetry_lost" not in app.status.faults
        press_robot_on(app)
        assert wait_for(lambda: app.status.policy == "stand", 20, step=app.step)
    finally:
        app.close()
        onboard.stop()


def test_lossy_link_both_ways_and_an_outage(policies, monkeypatch):
    robot, port = "fault-c", 17813
    onboard = Onboard(robot, port, policies, **{FAULTS_ENV: "drop=0.5,dup=0.05,types=state,seed=4"})
    monkeypatch.setenv(FAULTS_ENV, "drop=0.2,delay=0.02,jitter=0.02,dup=0.05,reorder=0.05,seed=5")
    app = make_app(robot, port)
    try:
        assert isinstance(app.link.session, LossySession)
        assert wait_for(lambda: app.status is not None and app.status.link.state != "waiting", 15,
                        step=app.step)
        # "robot on" sends one-shot home and resume flags, each in a single message: on a
        # lossy link either may be lost, and the operator presses again (see
        # docs/reliability.md, Faults). Within a few presses the robot stands.
        for presses in range(1, 9):
            press_robot_on(app)
            if wait_for(lambda: app.status.policy == "stand", 4, step=app.step):
                break
        assert app.status.policy == "stand", presses
        run_app(app, 3.0)
        s = app.status
        # Working, through the losses: standing, no link loss; the screen says "poor" (about
        # half the telemetry arrives, far below the 80 % "good" line whatever one-second window
        # is counted) and shows what the onboard side dropped (copies and overtaken messages,
        # as stale).
        assert s.policy == "stand" and "link_loss" not in s.faults
        assert s.link.state == "poor" and 0.25 < s.link.stability < 0.75, s.link
        assert s.link.onboard_dropped > 0
        # An outage of everything the operator sends: a link loss, on the screen as well.
        app.link.session.model = FaultModel(FaultSpec(drop=1.0))
        assert wait_for(lambda: app.status.policy == "motion_stop", 5, step=app.step)
        assert "link_loss" in app.status.faults
        app.link.session.model = FaultModel(FaultSpec())
        run_app(app, 1.0)
        assert app.status.policy == "motion_stop"  # back, but only "robot on" resumes
    finally:
        app.close()
        onboard.stop()


def _has_output_device() -> bool:
    try:
        import sounddevice as sd

        return any(d["max_output_channels"] > 0 for d in sd.query_devices())
    except Exception:
        return False


@pytest.mark.skipif(_has_output_device(), reason="this machine has a sound output device")
def test_no_audio_device_is_a_warning_and_the_robot_runs(policies):
    robot, port = "fault-d", 17814
    onboard = Onboard(robot, port, policies, audio="auto")
    obs = Observer(robot, port)
    try:
        assert wait_for(lambda: obs.policy() == "startup", 15)
        time.sleep(0.5)
        assert onboard.proc.poll() is None
    finally:
        obs.close()
        err = onboard.stop()
    assert "no audio output" in err and "WARNING" in err and "Traceback" not in err
