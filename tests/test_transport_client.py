"""A client written from docs/protocol.md alone (raw zenoh + json + hmac, no puppet imports
in the client half) talking to the project's onboard link. Ports 173xx."""

from __future__ import annotations

import hashlib
import hmac
import json
import threading
import time

import zenoh

# --- the hand-written client: nothing below this line until "the robot side" uses puppet ---

SECRET_TEXT = "  docs-client-secret-abcdef0123  \n"  # stripped before use, per the doc
ROBOT = "docbot"


class DocClient:
    """An operator client following docs/protocol.md."""

    def __init__(self, endpoint: str, secret_text: str) -> None:
        self.key = secret_text.strip().encode("utf-8")
        cfg = zenoh.Config()
        cfg.insert_json5("mode", '"peer"')
        cfg.insert_json5("scouting/multicast/enabled", "false")
        cfg.insert_json5("listen/endpoints", "[]")
        cfg.insert_json5("connect/endpoints", json.dumps([endpoint]))
        self.session = zenoh.open(cfg)
        self.prefix = f"puppet/@v1/{ROBOT}"
        self.seq: dict[str, int] = {}
        self.states: list[dict] = []
        self.bad: list[bytes] = []
        self.onboard_alive = threading.Event()
        self.session.declare_subscriber(f"{self.prefix}/state", self._on_state)
        self.session.liveliness().declare_subscriber(f"{self.prefix}/alive/*", self._on_alive,
                                                     history=True)
        self.token = self.session.liveliness().declare_token(f"{self.prefix}/alive/operator")

    def _on_alive(self, sample: zenoh.Sample) -> None:
        if str(sample.key_expr).endswith("/onboard") and sample.kind == zenoh.SampleKind.PUT:
            self.onboard_alive.set()

    def _on_state(self, sample: zenoh.Sample) -> None:
        envelope = json.loads(sample.payload.to_bytes().decode("utf-8"))
        text = envelope["msg"]
        expected = hmac.new(self.key, text.encode("utf-8"), hashlib.sha256).hexdigest()
        if not hmac.compare_digest(expected, envelope["mac"]):
            self.bad.append(sample.payload.to_bytes())
            return
        self.states.append(json.loads(text))

    def signed(self, msg: dict) -> bytes:
        text = json.dumps(msg)
        tag = hmac.new(self.key, text.encode("utf-8"), hashlib.sha256).hexdigest()
        return json.dumps({"msg": text, "mac": tag}).encode("utf-8")

    def send(self, key: str, msg_type: str, body: dict, seq: int | None = None) -> dict:
        if seq is None:
            seq = self.seq.get(msg_type, 0)
            self.seq[msg_type] = seq + 1
        msg = {"type": msg_type, "version": 1, "robot": ROBOT, "sender": "doc-client-1",
               "seq": seq, "t": time.time(), **body}
        self.session.put(f"{self.prefix}/{key}", self.signed(msg))
        return msg


STAND = {"head_height": 0.0, "head_roll": 0.1, "head_pitch": -0.2, "head_yaw": 0.3,
         "torso_height": 0.3, "torso_roll": 0.0, "torso_pitch": 0.1, "torso_yaw": -0.2}
WALK = {"head_height": 0.0, "head_roll": 0.0, "head_pitch": 0.0, "head_yaw": 0.0,
        "vx": 0.5, "vy": -0.1, "yaw_rate": 0.9}
SHOW = {"left_antenna": -1.0, "right_antenna": 0.5, "left_eye_r": 1.0, "left_eye_g": 0.0,
        "left_eye_b": 0.0, "right_eye_r": 1.0, "right_eye_g": 0.0, "right_eye_b": 0.0,
        "left_eye_radius": 0.5, "right_eye_radius": 0.5, "lamp": 1.0}

# --- the robot side: the project's own classes ---

from puppet.transport import Inbox, KeySpace, Link, SessionConfig, open_session  # noqa: E402
from puppet.transport.echo import state_message  # noqa: E402
from support import wait_for




def test_a_client_written_from_the_protocol_page():
    endpoint = "tcp/127.0.0.1:17301"
    inbox = Inbox()
    onboard = Link(open_session(SessionConfig.onboard(endpoint)), KeySpace(ROBOT), "onboard",
                   SECRET_TEXT.strip().encode(), inbox)
    client = DocClient(endpoint, SECRET_TEXT)
    try:
        assert client.onboard_alive.wait(5.0)
        assert wait_for(lambda: onboard.presence.is_present("operator"))
        client.send("cmd/policy", "policy", {"mode": "walk", "motion": None, "stand": STAND,
                                              "walk": WALK})
        client.send("cmd/policy", "policy", {"mode": "episodic", "motion": "jump",
                                              "stand": STAND, "walk": WALK, "motion_stop": True})
        client.send("cmd/show", "show", {"show": SHOW})
        client.send("cmd/audio", "audio", {"action": "play", "clip": "happy", "gain": 0.7})
        client.send("cmd/audio", "audio", {"action": "level", "level": "toggle"})
        client.send("input", "input", {"frame": {"t": 12.5, "axes": {"leftx": 0.25},
                                                 "buttons": ["rightstick"], "paddles": [],
                                                 "touches": [[0, 0, 0.25, 0.75, 1.0]]}})
        client.send("cue", "cue", {"cue": "walk", "vx": 0.3, "duration": 2.0})
        client.send("cue", "cue", {"cue": "audio", "name": "chirp"})
        client.send("heartbeat/operator", "heartbeat", {"role": "operator"})
        # Rule checks from the page: a replayed seq and an out-of-range value.
        client.send("cue", "cue", {"cue": "stand"}, seq=0)
        client.send("cmd/policy", "policy", {"mode": "walk", "motion": None, "stand": STAND,
                                              "walk": {**WALK, "vx": 9.0}})
        assert wait_for(lambda: onboard.stats.snapshot(time.time()).received == 10)
        assert wait_for(lambda: onboard.stats.snapshot(time.time()).drops == {"stale_seq": 1})
        # A message is counted before its handler runs: wait until the last one is in the inbox.
        assert wait_for(lambda: getattr(inbox.latest("policy"), "flags", None) == ("walk.vx",))
        got = inbox.drain()
        assert [m.TYPE for m in got].count("policy") == 3
        policies = [m for m in got if m.TYPE == "policy"]
        assert policies[0].walk.yaw_rate == 0.9 and policies[0].stand.torso_height == 0.3
        assert policies[1].motion == "jump" and policies[1].motion_stop
        assert policies[2].flags == ("walk.vx",)
        show = inbox.latest("show").show
        assert show.lamp == 1.0 and show.left_antenna == -1.0
        cues = [m for m in got if m.TYPE == "cue"]
        assert [(c.cue, c.name) for c in cues] == [("walk", None), ("audio", "chirp")]
        assert cues[0].duration == 2.0
        assert inbox.latest("input").to_frame().pressed("rightstick")
        assert inbox.latest("audio").level == "toggle"

        # Telemetry, read and verified the way the page says.
        onboard.put(state_message("walk", onboard.stats.snapshot(time.time()).to_dict()))
        assert wait_for(lambda: len(client.states) == 1)
        state = client.states[0]
        assert state["type"] == "state" and state["version"] == 1 and state["robot"] == ROBOT
        assert state["policy"] == "walk" and len(state["q"]) == 14 and len(state["tau_limit"]) == 14
        assert state["link"]["received"] == 10 and state["link"]["drops"] == {"stale_seq": 1}
        assert state["link"]["flags"] == {"walk.vx": 1}
        assert client.bad == []
    finally:
        client.token.undeclare()
        client.session.close()
        onboard.close(session=True)
