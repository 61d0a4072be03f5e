"""Remote control over real Zenoh on loopback: the client API and CLI drive the engine."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time

import pytest

from puppet.animation.engine import AnimationEngine
from puppet.animation.library import ClipLibrary
from puppet.input.mapping import load_mapping
from puppet.model import load_model
from puppet.show.cues import CueDriver
from puppet.show.format import ClipCue, WalkCue
from puppet.show.remote import Remote, RemoteSource
from puppet.transport import KeySpace, SessionConfig, open_session
from support import free_port, wait_for

SECRET = "remote-test-secret-0123456789"

# This process sends and ticks in real time (see conftest.no_gc_pauses).
pytestmark = pytest.mark.usefixtures("no_gc_pauses")

ROBOT = "remote-test"






@pytest.fixture
def engine_side():
    """An engine host listening like the onboard process, fed by a RemoteSource."""
    port = free_port()
    session = open_session(SessionConfig.onboard(f"tcp/127.0.0.1:{port}"))
    source = RemoteSource(session, KeySpace(ROBOT), SECRET.encode())
    engine = AnimationEngine(load_mapping("steamdeck"), ClipLibrary.load(), model=load_model())
    yield port, source, CueDriver(engine)
    source.close()
    session.close()


class Ticker:
    """Ticks the engine at 50 Hz on a thread, with cues and frames from the RemoteSource."""

    def __init__(self, source: RemoteSource, driver: CueDriver) -> None:
        self.source, self.driver, self.outputs = source, driver, []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._t0 = time.monotonic()
        self._thread.start()

    def _run(self) -> None:
        k = 0
        while not self._stop.is_set():
            t = k * 0.02
            for cue in self.source.cues():
                self.driver.submit(cue, t)
            out = self.driver.tick(self.source.poll(t), t, "stand").output
            self.outputs.append(out)
            k += 1
            self._stop.wait(max(0.0, self._t0 + k * 0.02 - time.monotonic()))

    def seen(self, pred) -> bool:
        return any(pred(o) for o in list(self.outputs))

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5)


def test_remote_api_drives_the_engine(engine_side):
    port, source, driver = engine_side
    ticker = Ticker(source, driver)
    try:
        with Remote(ROBOT, f"tcp/127.0.0.1:{port}", SECRET.encode()) as remote:
            # Wait until the link carries messages (the cue below would otherwise be lost).
            assert wait_for(lambda: (remote.stand(), source.receiver.stats.snapshot(
                time.time()).received > 0)[1])
            remote.clip("scan")
            assert wait_for(lambda: ticker.seen(
                lambda o: "scan" in {c.name for c in o.diagnostics.clips}))
            remote.press("R4")  # mapped button: short press -> the "yes" clip
            assert wait_for(lambda: ticker.seen(
                lambda o: "yes" in {c.name for c in o.diagnostics.clips}))
            remote.axis("right_stick_x", -1.0, hold_s=0.6)  # stick left: look left
            assert ticker.seen(lambda o: o.stand.head_yaw > 0.3)
            remote.walk(vx=0.3, yaw_rate=0.4, duration=0.5)
            assert wait_for(lambda: ticker.seen(lambda o: "walk_start" in o.requests))
            assert wait_for(lambda: ticker.seen(lambda o: o.walk.vx == 0.3))
            remote.episodic("wave")
            assert wait_for(lambda: ticker.seen(lambda o: "episodic:wave" in o.requests))
    finally:
        ticker.stop()
    # After the remote's last frame the input goes stale: no device, nothing held.
    assert wait_for(lambda: not source.poll(0.0).connected, timeout=2.0)


def test_remote_source_refuses_unpaired_senders(engine_side):
    port, source, _ = engine_side
    with Remote(ROBOT, f"tcp/127.0.0.1:{port}", b"some-other-secret-abcdef") as remote:
        assert wait_for(lambda: (remote.clip("scan"), source.receiver.stats.snapshot(
            time.time()).drops.get("unauthenticated", 0) > 0)[1])
    assert source.cues() == []


def test_cli_in_another_process(engine_side):
    port, source, _ = engine_side
    env = {**os.environ, "PUPPET_SECRET": SECRET}
    env.pop("PUPPET_SECRET_FILE", None)
    base = [sys.executable, "-m", "puppet.cli", "remote", "--robot", ROBOT,
            "--connect", f"tcp/127.0.0.1:{port}", "--wait", "0.5"]
    for args in (["clip", "yes"], ["walk", "--vx", "0.2", "--for", "1.5"]):
        proc = subprocess.run(base + args, env=env, capture_output=True, text=True, timeout=30)
        assert proc.returncode == 0, proc.stderr
    assert wait_for(lambda: len(source._cues) >= 2)
    assert source.cues() == [ClipCue("yes"), WalkCue(0.2, 0.0, 0.0, 1.5)]


def test_cli_reads_telemetry_from_an_onboard_endpoint():
    port = free_port()
    env = {**os.environ, "PUPPET_SECRET": SECRET}
    env.pop("PUPPET_SECRET_FILE", None)
    echo = subprocess.Popen([sys.executable, "-m", "puppet.transport.echo", "--robot", ROBOT,
                             "--listen", f"tcp/127.0.0.1:{port}", "--duration", "30"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert json.loads(echo.stdout.readline()) == {"ready": True}
        proc = subprocess.run([sys.executable, "-m", "puppet.cli", "remote", "--robot", ROBOT,
                               "--connect", f"tcp/127.0.0.1:{port}", "state", "--count", "2"],
                              env=env, capture_output=True, text=True, timeout=30)
        assert proc.returncode == 0, proc.stderr
        lines = [json.loads(x) for x in proc.stdout.splitlines()]
        assert len(lines) == 2 and all(m["type"] == "state" for m in lines)
    finally:
        echo.terminate()
        echo.communicate(timeout=10)
