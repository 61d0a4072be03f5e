"""``puppet operator``: the operator's desktop app (pygame window, 50 Hz loop, Zenoh link).

Per tick (``OperatorApp.step``, 50 Hz on the injected clock; ``run`` paces it
on a RealClock):

1. input: the gamepad (pygame SDL GameController, hot-plug) or, while none is
   attached, the keyboard, each with its button map; gamepad events keep
   arriving while the window is not focused;
2. window events: clicks and touches on the ROBOT ON / OFF buttons, close;
3. telemetry: every ``state`` message received since the last tick;
4. the animation engine ticks with the frame and the onboard side's active mode;
5. the outbox turns its output (and the buttons) into policy, show and audio
   messages, sent over Zenoh; a heartbeat at 10 Hz; the recorder, when asked,
   gets the tick;
6. the screen: a StatusModel built from telemetry + engine diagnostics, drawn
   with the twin's outlines.

With ``--with-twin``, or by default when the endpoint is on this machine and no
onboard process answers, the app starts ``puppet onboard`` as a child and
stops it on exit (puppet/operator/onboard_child.py).
"""

from __future__ import annotations

import argparse
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from puppet.animation.engine import AnimationEngine, EngineOutput
from puppet.animation.library import ClipLibrary
from puppet.clock import Clock, RealClock
from puppet.input.frame import InputFrame
from puppet.input.mapping import load_mapping
from puppet.input.sdl import init_pygame_input
from puppet.model import load_model
from puppet.operator.layout import DEFAULT_SIZE, Layout
from puppet.operator.onboard_child import OnboardChild, is_loopback
from puppet.operator.outbox import Outbox, Sent
from puppet.operator.status import StatusModel, TelemetryMonitor, build_status, link_status, \
    reported_mode
from puppet.operator.twin_view import TwinView
from puppet.realtime import freeze_startup_heap
from puppet.robot import POLICY_DT
from puppet.transport import Inbox, KeySpace, Link, SessionConfig, StateMsg, open_session
from puppet.transport.pairing import PairingError, load_secret, new_secret
from puppet.transport.session import ONBOARD_ENDPOINT
from puppet.transport.keys import DEFAULT_ROBOT

log = logging.getLogger(__name__)

DT = POLICY_DT
HEARTBEAT_PERIOD_S = 0.1
PROBE_S = 1.5  # how long to wait for an onboard process to answer before starting one
PRESSED_SHOW_S = 0.3  # how long a pressed screen button stays highlighted
QUIT_KEY = "key_escape"


@dataclass
class OperatorConfig:
    """Settings of one operator session (the CLI fills it; tests build it directly).

    ``with_twin``: True starts ``puppet onboard`` as a child, False never does, None
    (default) does when ``endpoint`` is on this machine and nothing answers within
    ``probe_s``. ``exit_after_s``: stop after this many seconds (None: run until closed).
    ``screenshot``: save the window there on exit.
    """

    robot: str = DEFAULT_ROBOT
    endpoint: str = ONBOARD_ENDPOINT
    with_twin: bool | None = None
    gamepad_map: str = "steamdeck"
    keyboard_map: str = "keyboard"
    record: Path | None = None
    size: tuple[int, int] = DEFAULT_SIZE
    fullscreen: bool = False
    exit_after_s: float | None = None
    screenshot: Path | None = None
    probe_s: float = PROBE_S
    onboard_args: tuple[str, ...] = ()
    notes: list[str] = field(default_factory=list)


class OperatorApp:
    """The operator app: call ``step()`` per tick, or ``run()``; ``close()`` at the end.

    ``clock``: the tick clock (RealClock for live use, SimClock in tests). ``secret``: the
    pairing secret (looked up for the robot when omitted). ``wall``: the wall clock the
    link's latency statistics share with the onboard side.
    """

    def __init__(self, cfg: OperatorConfig, *, clock: Clock | None = None,
                 secret: bytes | None = None, wall: Callable[[], float] = time.time) -> None:
        self.cfg = cfg
        self.clock = clock or RealClock()
        self._wall = wall
        self.child: OnboardChild | None = None
        self.notes: list[str] = list(cfg.notes)
        secret = self._secret(secret)
        init_pygame_input()  # before the window: background gamepad events
        import pygame

        from puppet.input.gamepad import GamepadSource
        from puppet.input.keyboard import KeyboardSource
        from puppet.operator.draw import ScreenRenderer

        self._pg = pygame
        flags = pygame.FULLSCREEN if cfg.fullscreen else pygame.RESIZABLE
        self.screen = pygame.display.set_mode(cfg.size, flags)
        pygame.display.set_caption(f"puppet operator - {cfg.robot}")
        self.layout = Layout.for_size(self.screen.get_size())
        self.renderer = ScreenRenderer()
        self.gamepad = GamepadSource()
        self.keyboard = KeyboardSource()
        self.library = ClipLibrary.load()
        self.model = load_model()
        self.view = TwinView(self.model)
        self._engines: dict[str, AnimationEngine] = {}
        self.device = ""
        self._record_device = ""
        self._lock_warned = False
        self.outbox = Outbox()
        self.monitor = TelemetryMonitor()
        self.inbox = Inbox()
        self.keys = KeySpace(cfg.robot)
        self.link = Link(open_session(SessionConfig.operator(cfg.endpoint).with_env()), self.keys,
                         "operator", secret, self.inbox, clock=wall)
        self.state: StateMsg | None = None
        self.last_output: EngineOutput | None = None
        self.last_sent: Sent | None = None
        self.status: StatusModel | None = None
        self._buttons: list[str] = []
        self._pressed: tuple[str, float] | None = None
        self._last_heartbeat = float("-inf")
        self._start = self.clock.now()
        self.running = True
        self.last_reported = "startup"  # the mode the engine was last told
        self._secret_bytes = secret
        self.recorder = self._recorder(cfg.record)
        if cfg.with_twin:
            self.start_twin()

    # -- setup -------------------------------------------------------------------------------
    def _secret(self, secret: bytes | None) -> bytes:
        if secret is not None:
            return secret
        try:
            return load_secret(self.cfg.robot)
        except PairingError:
            if self.cfg.with_twin is False or not is_loopback(self.cfg.endpoint):
                raise
            # Our own twin only: pair with it through a secret made for this session.
            log.info("no pairing secret for %s; using a session secret with our own twin",
                     self.cfg.robot)
            self.cfg.with_twin = True
            return new_secret().encode()

    def _recorder(self, path: Path | None):
        """The session recorder (puppet/show/recorder.py) for ``--record``, or None.

        A show file has one button map, so a recorded session stays on the device it
        started with (a gamepad plugged in later is ignored until the app restarts)."""
        if path is None:
            return None
        from puppet.show.recorder import Recorder

        device = self._record_device = "gamepad" if self.gamepad.connected else "keyboard"
        self.notes.append(f"recording to {path} ({device})")
        return Recorder(self.engine(device).mapping, name=Path(path).stem,
                        description=f"recorded with puppet operator ({device})")

    def engine(self, device: str) -> AnimationEngine:
        """The engine for ``device`` ("gamepad" or "keyboard"), built on first use."""
        if device not in self._engines:
            name = self.cfg.gamepad_map if device == "gamepad" else self.cfg.keyboard_map
            self._engines[device] = AnimationEngine(load_mapping(name), self.library,
                                                    model=self.model)
        return self._engines[device]

    def start_twin(self) -> None:
        """Start ``puppet onboard`` (with the twin) as a child, listening where we connect."""
        if self.child is not None and self.child.alive():
            return
        self.child = OnboardChild(self.cfg.robot, self.cfg.endpoint, self._secret_bytes,
                                  self.cfg.onboard_args)
        self.notes.append(f"twin: puppet onboard child, pid {self.child.pid}")

    def onboard_answers(self) -> bool:
        return self.link.presence.is_present("onboard") or self.monitor.received > 0

    def probe_onboard(self) -> bool:
        """Wait up to ``probe_s`` for an onboard process; start the twin if none answers and the
        configuration allows it. Returns whether one answered."""
        deadline = time.monotonic() + self.cfg.probe_s
        while time.monotonic() < deadline and not self.onboard_answers():
            self._pg.event.pump()
            self._take_telemetry(self.clock.now())
            time.sleep(0.05)
        if self.onboard_answers():
            return True
        if self.cfg.with_twin is None and is_loopback(self.cfg.endpoint):
            log.info("no onboard process answers on %s; starting one with the twin",
                     self.cfg.endpoint)
            self.start_twin()
        else:
            log.warning("no onboard process answers on %s yet", self.cfg.endpoint)
        return False

    # -- one tick ------------------------------------------------------------------------------
    def _input(self, now: float) -> InputFrame:
        pad = self.gamepad.poll(now)
        keys = self.keyboard.poll(now)
        if QUIT_KEY in keys.buttons:
            self.running = False
        device = "gamepad" if pad.connected else "keyboard"
        if self.recorder is not None:
            if device != self._record_device and not self._lock_warned:
                log.warning("recording with the %s: the %s is ignored until the app restarts",
                            self._record_device, device)
                self._lock_warned = True
            device = self._record_device
        if device != self.device:
            label = f"gamepad {self.gamepad.name}" if device == "gamepad" else "keyboard"
            log.info("input: %s (map %s)", label,
                     self.cfg.gamepad_map if device == "gamepad" else self.cfg.keyboard_map)
            self.device = device
        return pad if device == "gamepad" else keys

    def _events(self, now: float) -> None:
        pg = self._pg
        for event in pg.event.get():
            if event.type == pg.QUIT:
                self.running = False
            elif event.type == pg.VIDEORESIZE:
                self.layout = Layout.for_size((event.w, event.h))
            elif event.type == pg.MOUSEBUTTONDOWN and event.button == 1 \
                    and not getattr(event, "touch", False):
                self._press(self.layout.hit(event.pos), now)
            elif event.type == pg.FINGERDOWN:
                self._press(self.layout.hit_normalised(event.x, event.y), now)

    def _press(self, button: str | None, now: float) -> None:
        if button is not None:
            log.info("screen button %s", button)
            self._buttons.append(button)
            self._pressed = (button, now)

    def _take_telemetry(self, now: float) -> None:
        for msg in self.inbox.drain():
            if isinstance(msg, StateMsg):
                self.monitor.observe(now)
                self.state = msg

    def step(self, t: float | None = None) -> bool:
        """One tick at ``t`` (default ``clock.now()``); returns False once the app should stop."""
        now = self.clock.now() if t is None else t
        frame = self._input(now)
        self._events(now)
        self._take_telemetry(now)
        snap = self.link.stats.snapshot(self._wall())
        link = link_status(self.monitor, now, latency_ms=snap.latency_ms_mean,
                           dropped=snap.dropped, state=self.state)
        live = self.state if link.state in ("good", "poor") else None
        engine = self.engine(self.device)
        self.last_reported = reported_mode(live.policy if live else None)
        out = engine.tick(frame, now, self.last_reported)
        buttons, self._buttons = tuple(self._buttons), []
        sent = self.outbox.step(out, buttons, now=now, policy=live.policy if live else None,
                                q=live.q if live else None)
        for msg in sent.all():
            self.link.put(msg)
        if now - self._last_heartbeat >= HEARTBEAT_PERIOD_S:
            self.link.heartbeat()
            self._last_heartbeat = now
        if self.recorder is not None:
            self.recorder.record(frame, now)
        self.last_output, self.last_sent = out, sent
        self._draw(now, link, out)
        if self.child is not None and not self.child.alive() and self.running:
            self.notes.append(f"twin child exited with code {self.child.returncode}")
            log.error("the onboard child process exited with code %s", self.child.returncode)
            self.child = None
        if self.cfg.exit_after_s is not None and now - self._start >= self.cfg.exit_after_s:
            self.running = False
        return self.running

    def _draw(self, now: float, link, out: EngineOutput) -> None:
        source = f"gamepad ({self.gamepad.name}, map {self.cfg.gamepad_map})" \
            if self.device == "gamepad" else f"keyboard (map {self.cfg.keyboard_map})"
        ignored = tuple(f"ignored {i}" for i in out.diagnostics.ignored)
        self.status = build_status(self.state, link, out.diagnostics,
                                   requested_mode=self.outbox.mode,
                                   onboard_present=self.link.presence.is_present("onboard"),
                                   input_source=source, notes=(*self.notes[-3:], *ignored))
        shapes = None
        if self.state is not None:
            shapes = self.view.shapes(self.state.q, self.state.path_frame, out.show)
        pressed = None
        if self._pressed is not None and now - self._pressed[1] < PRESSED_SHOW_S:
            pressed = self._pressed[0]
        self.renderer.draw(self.screen, self.layout, self.status, shapes,
                           self.state.path_frame if self.state else (0.0, 0.0, 0.0),
                           self.cfg.robot, pressed)
        self._pg.display.flip()

    # -- the loop ------------------------------------------------------------------------------
    def run(self) -> None:
        """Tick at 50 Hz until the window closes, Escape, ``exit_after_s`` or Ctrl-C."""
        if self.cfg.with_twin is not True:
            self.probe_onboard()
        freeze_startup_heap()
        # Ticks are stamped with their scheduled times, on the 50 Hz grid from the start, so
        # a recorded session replays tick for tick; a late tick skips whole periods.
        start = self.clock.now()
        k = 0
        overruns = 0
        try:
            while self.step(start + k * DT):
                k += 1
                now = self.clock.now()
                if now > start + (k + 5) * DT:  # fell behind (window dragged, slow machine)
                    overruns += 1
                    log.debug("tick overrun by %.0f ms (%d so far)",
                              1e3 * (now - start - k * DT), overruns)
                    k = int((now - start) / DT) + 1
                self.clock.sleep_until(start + k * DT)
        except KeyboardInterrupt:
            log.info("interrupted")

    def save_screenshot(self, path: Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self._pg.image.save(self.screen, str(path))
        log.info("saved a screenshot to %s", path)
        return path

    def close(self) -> None:
        """Save the screenshot if asked, stop the recorder, the link and the twin child."""
        if self.cfg.screenshot is not None:
            self.save_screenshot(self.cfg.screenshot)
        if self.recorder is not None:
            log.info("recorded the session to %s", self.recorder.save(self.cfg.record))
        self.link.close(session=True)
        self.gamepad.close()
        if self.child is not None:
            self.child.stop()
            self.child = None
        self._pg.display.quit()


# -- command line ------------------------------------------------------------------------------
def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default=DEFAULT_ROBOT,
                   help="robot name (Zenoh namespace and pairing; default %(default)s)")
    p.add_argument("--connect", default=ONBOARD_ENDPOINT, metavar="ENDPOINT",
                   help="the onboard process's Zenoh endpoint (default %(default)s)")
    twin = p.add_mutually_exclusive_group()
    twin.add_argument("--with-twin", dest="with_twin", action="store_true", default=None,
                      help="start `puppet onboard` with the twin as a child process")
    twin.add_argument("--no-twin", dest="with_twin", action="store_false",
                      help="never start one (default: start one when the endpoint is on this "
                           "machine and no onboard process answers)")
    p.add_argument("--mapping", "--map", dest="map", default="steamdeck", help="gamepad button map (mappings/NAME.yaml)")
    p.add_argument("--keyboard-map", default="keyboard",
                   help="keyboard map, used while no gamepad is attached")
    p.add_argument("--record", type=Path, metavar="FILE.yaml",
                   help="write the session as a show file that `puppet play` replays")
    p.add_argument("--policies", type=Path, metavar="FOLDER",
                   help="policy folder of the twin this app starts (default policies/)")
    p.add_argument("--size", default=f"{DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}", help="window WxH")
    p.add_argument("--fullscreen", action="store_true")
    p.add_argument("--exit-after", type=float, metavar="S", help="quit after S seconds")
    p.add_argument("--screenshot", type=Path, metavar="FILE.png", help="save the window on exit")


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise SystemExit(f"--size: expected WxH such as 1280x800, got {text!r}") from None
    return w, h


def _twin_args(policies: Path | None) -> tuple[str, ...]:
    if policies is None:
        return ()
    if not policies.is_dir():
        raise SystemExit(f"--policies: {policies} is not a folder")
    return ("--policies", str(policies))


def run(args: argparse.Namespace) -> int:
    cfg = OperatorConfig(robot=args.robot, endpoint=args.connect, with_twin=args.with_twin,
                         gamepad_map=args.map, keyboard_map=args.keyboard_map, record=args.record,
                         size=_size(args.size), fullscreen=args.fullscreen,
                         exit_after_s=args.exit_after, screenshot=args.screenshot,
                         onboard_args=_twin_args(args.policies))
    try:
        app = OperatorApp(cfg)
    except PairingError as e:
        log.error("%s", e)
        return 1
    try:
        app.run()
    finally:
        app.close()
    return 0
