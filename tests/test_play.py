"""``puppet play``: headless playback on the twin (report, telemetry, video, audio) and ``--live``
against ``puppet onboard`` in another process over Zenoh."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import wave

import pytest

from puppet.cli import main
from puppet.show.format import load_show
from puppet.show.player import ALL_MODES, play
from support import free_port

SHORT = """\
format: puppet-show/1
name: short
mapping: steamdeck
duration: 3.0
cues:
  - {at: 0.0, press: A, note: stand}
  - {at: 0.2, audio: chirp}
  - {at: 0.3, clip: scan}
  - {at: 0.5, axis: right_stick_x, interp: linear, keys: [[0, 0], [1, -0.8], [2, 0]]}
  - {at: 1.0, walk: {vx: 0.2}, for: 1.0}
"""


@pytest.fixture
def short_show(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text(SHORT)
    return path


def test_headless_play_writes_report_telemetry_video_and_audio(tmp_path, short_show):
    out = tmp_path / "out"
    rc = main(["play", str(short_show), "--out", str(out), "--video", str(out / "twin.mp4"),
               "--audio", str(out / "mix.wav"), "--size", "160x120", "--fps", "10"])
    assert rc == 0
    report = json.loads((out / "report.json").read_text())
    assert report["show"] == "short" and report["duration_s"] == pytest.approx(3.02)
    assert report["ticks"] == 151 and report["speed_sim_per_wall"] > 0
    assert report["policy_timeline"][0]["from_s"] == 0.0
    assert sum(e["ticks"] for e in report["tracking_error_rad"].values()) == 151
    available = set(report["policies"]["available"])
    assert set(report["policies"]["missing"]) == set(ALL_MODES) - available
    assert isinstance(report["falls"], list) and "command_latency_s" in report
    # The stand request is either honoured (a stand policy is installed) or reported as not.
    honoured = "stand" in report["command_latency_s"]
    unhonoured = [r["request"] for r in report["unhonoured_requests"]]
    assert honoured or "stand" in unhonoured
    lines = (out / "telemetry.jsonl").read_text().splitlines()
    assert len(lines) == 151
    rec = json.loads(lines[60])
    assert rec["cmd"]["mode"] in ("stand", "walk") and len(rec["state"]["q"]) == 14
    assert (out / "twin.mp4").stat().st_size > 1000
    assert report["outputs"]["video_frames"] == 31  # every 5th of 151 ticks
    with wave.open(str(out / "mix.wav")) as w:
        assert w.getnchannels() == 2
        assert w.getnframes() / w.getframerate() == pytest.approx(3.0, abs=0.1)


def test_play_is_deterministic(short_show):
    def commands(seed):
        seen = []
        play(load_show(short_show), seed=seed,
             on_tick=lambda op, state: seen.append((op.sent.policy, state.q)))
        return seen

    assert commands(0) == commands(0)


def test_a_broken_show_is_refused_with_its_problems(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(textwrap.dedent("""\
        format: puppet-show/1
        cues:
          - {press: nosuchbutton}
        """))
    assert main(["play", str(bad), "--out", str(tmp_path)]) == 1
    assert f"{bad}:3: cues[0].press: unknown input" in capsys.readouterr().out


@pytest.mark.slow
def test_the_demo_show_plays_end_to_end(tmp_path):
    report = play(load_show("demo"), telemetry=tmp_path / "t.jsonl")
    assert report["ticks"] == int(round(load_show("demo").duration * 50)) + 1




def test_live_play_against_the_onboard_process_over_zenoh(tmp_path, short_show):
    secret = "live-play-test-secret-0123456789"
    robot, port = "live-test", free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    env = {**os.environ, "PUPPET_SECRET": secret}
    env.pop("PUPPET_SECRET_FILE", None)
    onboard = subprocess.Popen(
        [sys.executable, "-m", "puppet.cli", "onboard", "--robot", robot, "--listen", endpoint,
         "--audio", "none", "--ready", "--seconds", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = onboard.stdout.readline()
        assert json.loads(line) == {"ready": True}, onboard.stderr.read()
        os.environ["PUPPET_SECRET"] = secret
        try:
            rc = main(["play", str(short_show), "--live", "--robot", robot, "--connect", endpoint,
                       "--out", str(tmp_path / "live")])
        finally:
            del os.environ["PUPPET_SECRET"]
        assert rc == 0
    finally:
        onboard.terminate()
        onboard.communicate(timeout=20)
    report = json.loads((tmp_path / "live" / "report.json").read_text())
    assert report["live"] is True and report["ticks"] == 151
    assert report["policy_timeline"], "telemetry from the onboard process"
    # The onboard process received this player's messages: policy + show at 50 Hz, heartbeats.
    assert report["onboard_link"]["received"] > 100
    assert report["onboard_link"]["drops"] == {}
    lat = report["transport_latency_ms"]["operator_to_onboard_window_mean"]
    assert lat["n"] > 50 and 0 <= lat["mean"] < 100
    lines = (tmp_path / "live" / "telemetry.jsonl").read_text().splitlines()
    assert len(lines) == 151 and "state" in json.loads(lines[-1])
