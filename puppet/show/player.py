"""``puppet play shows/NAME.yaml``: a show on the twin, headless, faster than real time.

Everything runs in one process on one ``SimClock``: per 50 Hz tick the show
timeline gives the operator's controls and due cues, the animation engine
(through ``CueDriver``) turns them into commands, the operator's ``Outbox``
turns those into protocol messages, and the onboard loop -- policies,
safety, low-level control, show functions, audio -- receives them through a
``LocalPort`` and steps the MuJoCo twin for one policy period. The engine
sees the mode the onboard side reports, exactly as it would live.

Outputs: a JSON report (``puppet.show.report`` plus duration, speed,
policies present and missing, engine actions that were ignored), a
telemetry log (JSON lines, one per tick), and on request an MP4 of the twin
(``--video``) and a WAV of the onboard audio mix (``--audio``). ``--live``
plays the same show in real time against a running ``puppet onboard`` over
Zenoh instead (``puppet.show.live``).

Without trained policies the onboard loop stays in its safe frozen state;
the show still plays end to end and the report lists the missing policies.

The show is read and validated once, before playback; a show file changed
(or deleted) while it plays is never re-read (nothing is half applied):
``ShowFileWatch`` looks at the file every ``SHOW_CHECK_EVERY_S`` simulated
seconds and at the end, logs one warning the first time it differs, and the
report gives when (``show_file_changed_s``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import mujoco
import numpy as np

from puppet.animation.engine import AnimationEngine
from puppet.animation.library import ClipLibrary
from puppet.control.modes import EPISODIC_MOTIONS, episodic_mode
from puppet.clock import SimClock
from puppet.input.frame import InputFrame
from puppet.operator.outbox import ROBOT_ON, Outbox, Sent
from puppet.operator.status import reported_mode
from puppet.robot import POLICY_DT, POLICY_RATE_HZ
from puppet.show.cues import CueDriver, DriverTick
from puppet.show.model import Scheduled, Show, ShowError
from puppet.show.parse import load_show
from puppet.show.report import ReportBuilder
from puppet.show.timeline import EPS, ShowTimeline
from puppet.transport.messages import Message, StateMsg
from puppet.transport.keys import DEFAULT_ROBOT

log = logging.getLogger(__name__)

DT = POLICY_DT
PROGRESS_EVERY_S = 5.0  # simulated seconds between progress lines
SHOW_CHECK_EVERY_S = 1.0  # simulated seconds between looks at the show file
ALL_MODES = ("stand", "walk", *(episodic_mode(m) for m in EPISODIC_MOTIONS))


@dataclass(frozen=True)
class OperatorTick:
    """The operator side of one tick: controls, cues that fell due, engine result, messages."""

    t: float
    frame: InputFrame
    due: tuple[Scheduled, ...]
    driver: DriverTick
    sent: Sent
    notes: tuple[Scheduled, ...] = ()  # every cue (operator actions too) that starts this tick

    def messages(self) -> tuple[Message, ...]:
        """Everything to send this tick: policy, show, audio (engine cues, then show cues)."""
        return (*self.sent.all(), *self.driver.audio)


class ShowFileWatch:
    """Notices, once, that the show file on disk is no longer the one that plays.

    ``path``: the show's file; its content digest is taken now (at playback start). A path
    that is not a readable file (a show built in memory) is not watched. Playback never
    re-reads the file: the version validated at start plays to the end, and this only warns.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._digest = self._read()
        self.changed_at: float | None = None  # show time (s) of the first difference seen

    def _read(self) -> str | None:
        try:
            return hashlib.sha256(self.path.read_bytes()).hexdigest()
        except OSError:
            return None

    def check(self, t: float) -> bool:
        """At show time ``t`` (s): True (and one warning) the first time the file differs."""
        if self._digest is None or self.changed_at is not None:
            return False
        now = self._read()
        if now == self._digest:
            return False
        self.changed_at = t
        log.warning("show file %s changed while playing (%s, seen at t=%.2f s); playback goes on "
                    "with the version validated at start; the next playback reads the new one",
                    self.path, "gone or unreadable" if now is None else "new content", t)
        return True


class ShowOperator:
    """The operator's half of a playback: show timeline -> cue driver + engine -> outbox.

    ``step(t, policy)`` runs one tick at show time ``t`` (s) with the policy the onboard
    side last reported (``StateMsg.policy``; None before any telemetry). The first tick
    presses the screen's "robot on" (homing, resume, stand), as an operator would.
    """

    def __init__(self, show: Show, library: ClipLibrary | None = None,
                 model: mujoco.MjModel | None = None) -> None:
        self.show = show
        self.timeline = ShowTimeline(show)
        self.engine = AnimationEngine(show.mapping, library or ClipLibrary.load(), model=model)
        self.driver = CueDriver(self.engine)
        self.outbox = Outbox()
        self._first = True
        self._next_event = 0

    def _starting(self, t: float) -> tuple[Scheduled, ...]:
        events, i = self.show.events, self._next_event
        while i < len(events) and events[i].t <= t + EPS:
            i += 1
        out, self._next_event = events[self._next_event:i], i
        return tuple(out)

    def step(self, t: float, policy: str | None) -> OperatorTick:
        notes = self._starting(t)
        due = tuple(self.timeline.due(t))
        for e in due:
            self.driver.submit(e.cue, e.t)
        frame = self.timeline.poll(t)
        tick = self.driver.tick(frame, t, reported_mode(policy))
        buttons = (ROBOT_ON,) if self._first else ()
        self._first = False
        return OperatorTick(t, frame, due, tick, self.outbox.step(tick.output, buttons), notes)


def _r(values, nd: int = 5) -> list[float]:
    return np.round(np.asarray(values, dtype=float), nd).tolist()


def telemetry_record(op: OperatorTick, state: StateMsg | None) -> dict:
    """One line of the telemetry log: the commands sent and the state received this tick.

    Units as in docs/protocol.md (``cmd``: the policy and show messages' commands in field
    order; ``state``: the state message's fields), rounded to 1e-5.
    """
    p = op.sent.policy
    rec: dict = {"t": round(op.t, 4), "requests": list(op.driver.output.requests),
                 "cmd": {"mode": p.mode, "motion": p.motion, "stand": _r(p.stand.to_array()),
                         "walk": _r(p.walk.to_array()), "show": _r(op.sent.show.show.to_array())}}
    if state is not None:
        rec["state"] = {"policy": state.policy,
                        "phase": None if state.phase is None else round(state.phase, 5),
                        "path_frame": _r(state.path_frame), "q": _r(state.q),
                        "q_des": _r(state.q_des), "tau": _r(state.tau, 3),
                        "motor_temp": _r(state.motor_temp, 2),
                        "battery_v": round(state.battery_v, 3), "faults": list(state.faults)}
    return rec


class IgnoredActions:
    """Counts the engine's ignored actions by reason, with the first time each was seen."""

    def __init__(self) -> None:
        self.counts: dict[str, list] = {}

    def add(self, t: float, reasons: tuple[str, ...]) -> None:
        for r in reasons:
            entry = self.counts.setdefault(r, [0, round(t, 3)])
            entry[0] += 1

    def result(self) -> list[dict]:
        return [{"reason": r, "count": n, "first_s": t} for r, (n, t) in self.counts.items()]


def play(show: Show, *, policies=None, seed: int = 0, video: Path | None = None,
         audio: Path | None = None, telemetry: Path | None = None, fps: float = 25.0,
         size: tuple[int, int] = (640, 480),
         progress: Callable[[str], None] | None = None,
         on_tick: Callable[[OperatorTick, StateMsg | None], None] | None = None) -> dict:
    """Play ``show`` in-process on the twin; returns the report (see the module docstring).

    ``policies``: a ``PolicyLibrary`` (default: policies/). ``progress`` receives one line
    per cue note and every few simulated seconds; ``on_tick`` gets each tick's operator
    side and the telemetry that followed it (for recorders and tests).
    """
    from puppet.model import load_model
    from puppet.onboard.loop import OnboardLoop
    from puppet.onboard.ports import LocalPort
    from puppet.onboard.twin import MujocoTwin
    from puppet.policy.library import PolicyLibrary

    say = progress or (lambda line: None)
    library = policies if policies is not None else PolicyLibrary.load()
    clock = SimClock()
    model = load_model()
    twin = MujocoTwin(model, seed=seed)
    port = LocalPort(clock, keep=2)
    audio_engine = None
    if audio is not None:
        from puppet.onboard.audio import AudioEngine, ClipLibrary as SoundLibrary, WavSink

        sounds = SoundLibrary()
        audio_engine = AudioEngine(sounds, WavSink(audio, sounds.rate), start_time=clock.now())
    loop = OnboardLoop(twin, library, port, clock, audio=audio_engine)
    operator = ShowOperator(show, model=model)
    builder, ignored = ReportBuilder(), IgnoredActions()
    renderer = writer = None
    every = max(1, int(round(POLICY_RATE_HZ / fps)))
    if video is not None:
        from puppet.render import Renderer, VideoWriter

        renderer = Renderer(model, *size)
        writer = VideoWriter(video, POLICY_RATE_HZ / every)
    log_file = open(telemetry, "w") if telemetry is not None else None
    ticks = int(round(show.duration / DT)) + 1
    watch = ShowFileWatch(show.path)
    check_every = max(1, int(round(SHOW_CHECK_EVERY_S / DT)))
    wall0 = time.perf_counter()
    next_progress = PROGRESS_EVERY_S
    try:
        for k in range(ticks):
            t = k * DT
            state = loop.last_state_msg
            op = operator.step(t, state.policy if state is not None else None)
            for e in op.notes:
                if e.note:
                    say(f"{e.t:7.2f} s  {e.note}")
            ignored.add(t, op.driver.output.diagnostics.ignored)
            for msg in op.messages():
                port.send(msg)
            loop.tick()
            state = loop.last_state_msg
            builder.observe(t, state, op.driver.output.requests)
            if on_tick is not None:
                on_tick(op, state)
            if log_file is not None:
                log_file.write(json.dumps(telemetry_record(op, state)) + "\n")
            if writer is not None and k % every == 0:
                writer.append(renderer.frame(twin.data))
            if k % check_every == check_every - 1:
                watch.check(t)
            if t >= next_progress:
                next_progress += PROGRESS_EVERY_S
                wall = time.perf_counter() - wall0
                say(f"{t:7.2f} s / {show.duration:.1f} s  policy {state.policy if state else '-'}  "
                    f"{t / max(wall, 1e-9):.1f}x real time")
    finally:
        if log_file is not None:
            log_file.close()
        if writer is not None:
            writer.close()
            renderer.close()
        loop.close()
    watch.check((ticks - 1) * DT)
    wall = time.perf_counter() - wall0
    sim = ticks * DT
    report = {
        "show": show.name, "file": show.path, "mapping": show.mapping.name, "seed": seed,
        "duration_s": round(sim, 3), "wall_s": round(wall, 3),
        "speed_sim_per_wall": round(sim / max(wall, 1e-9), 2), "ticks": ticks,
        "policies": policy_summary(library),
        "show_file_changed_s": watch.changed_at,
        **builder.result(),
        "ignored_actions": ignored.result(),
        "in_process_transport": "LocalPort: command latencies are in simulated time; "
                                "message transport adds none",
        "outputs": {"telemetry": str(telemetry) if telemetry else None,
                    "video": str(video) if video else None,
                    "video_frames": writer.frames if writer else 0,
                    "audio": str(audio) if audio else None},
    }
    if audio_engine is not None:
        report["audio_unknown_clips"] = audio_engine.unknown_clips
    return report


def policy_summary(library) -> dict:
    """Policies present, missing (of stand, walk and every episodic motion) and refused."""
    return {"available": sorted(library.modes),
            "missing": [m for m in ALL_MODES if m not in library],
            "refused": dict(library.refused)}


# -- CLI ------------------------------------------------------------------------------------
def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("show", help="show file (shows/NAME.yaml, or just NAME)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder for the report and telemetry (default out/play/NAME)")
    p.add_argument("--report", type=Path, help="JSON report path (default OUT/report.json)")
    p.add_argument("--telemetry", type=Path,
                   help="telemetry log, JSON lines (default OUT/telemetry.jsonl)")
    p.add_argument("--video", type=Path, metavar="OUT.mp4", help="render the twin to this MP4")
    p.add_argument("--audio", type=Path, metavar="OUT.wav",
                   help="write the onboard audio mix to this WAV")
    p.add_argument("--fps", type=float, default=25.0, help="video frame rate (default 25)")
    p.add_argument("--size", default="640x480", help="video size WxH (default 640x480)")
    p.add_argument("--seed", type=int, default=0, help="twin seed (actuator terms, noise)")
    p.add_argument("--policies", type=Path, help="policy folder (default policies/)")
    p.add_argument("--mapping", help="button map to use instead of the show's own")
    p.add_argument("--live", action="store_true",
                   help="play in real time against a running 'puppet onboard' over Zenoh")
    p.add_argument("--robot", default=DEFAULT_ROBOT, help=f"robot name for --live (default {DEFAULT_ROBOT})")
    p.add_argument("--connect", help="onboard endpoint for --live (default tcp/127.0.0.1:7447)")
    p.add_argument("--wait", type=float, default=10.0,
                   help="--live: seconds to wait for the onboard's telemetry (default 10)")


def run(args: argparse.Namespace) -> int:
    try:
        show = load_show(args.show, **({"mapping": args.mapping} if args.mapping else {}))
    except ShowError as e:
        for issue in e.issues:
            print(issue)
        return 1
    out = args.out or Path("out") / "play" / show.name
    out.mkdir(parents=True, exist_ok=True)
    report_path = args.report or out / "report.json"
    telemetry = args.telemetry or out / "telemetry.jsonl"
    say = lambda line: print(line, flush=True)  # noqa: E731 - progress goes to stdout
    say(f"playing {show.path} ({show.duration:.1f} s, map {show.mapping.name})"
        f"{' live over zenoh' if args.live else ''}")
    if args.live:
        if args.video:
            log.error("--video needs the twin in this process; it is not available with --live")
            return 2
        from puppet.show.live import play_live
        from puppet.transport.pairing import PairingError

        try:
            report = play_live(show, robot=args.robot, endpoint=args.connect, telemetry=telemetry,
                               wait_s=args.wait, progress=say)
        except (RuntimeError, PairingError) as e:
            log.error("%s", e)
            return 1
    else:
        from puppet.policy.library import PolicyLibrary

        library = PolicyLibrary.load(args.policies) if args.policies else None
        w, _, h = args.size.partition("x")
        report = play(show, policies=library, seed=args.seed, video=args.video, audio=args.audio,
                      telemetry=telemetry, fps=args.fps, size=(int(w), int(h)), progress=say)
    report_path.parent.mkdir(parents=True, exist_ok=True)
    report_path.write_text(json.dumps(report, indent=2) + "\n")
    missing = report.get("policies", {}).get("missing", [])
    say(f"done: {report['duration_s']} s simulated in {report['wall_s']} s wall "
        f"({report['speed_sim_per_wall']}x), falls {len(report['falls'])}, report {report_path}")
    if missing:
        say(f"missing policies: {', '.join(missing)}")
    return 0
