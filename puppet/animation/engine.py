"""The animation engine: InputFrames in, policy commands, show functions and mode requests out.

``AnimationEngine.tick(frame, t, reported_mode)`` runs at 50 Hz on an injected
clock (``t`` in seconds; nothing here reads the wall clock), so the same
frames at the same times give identical outputs -- recording and replay rely
on it. Per tick:

1. the button map turns the frame into intents (puppet/input/gestures.py);
2. actions become mode requests, clip triggers, audio cues and toggles;
3. layers: defaults (nominal configuration, default show functions), the
   looped background clip, the triggered clips (beta for nu, alpha for c;
   puppet/animation/blend.py), the lamp toggle;
4. the joystick layer (J_perp while standing, J_peri while walking,
   puppet/animation/joystick.py) and the walking speed modulation;
5. command extraction: g_perp (StandCommand) and g_peri (WalkCommand), head
   offsets relative to the nominal configuration, clamped to the declared
   ranges, and the show command nu (ShowCommand).

The engine requests modes; the onboard side decides and reports the active
mode (``reported_mode``, one of ``puppet.control.modes.REPORTED_MODES``).
During an episodic motion there is no user input (motion stop excepted)
until the onboard side reports that it has ended.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import mujoco

from puppet.animation import quat as Q
from puppet.animation.blend import T_ALPHA, T_BETA, Fader, Playback, blend_clip
from puppet.animation.clip import N_SHOW, NECK, POS, QUAT, SHOW_CHANNELS, STATE_SIZE, Clip
from puppet.animation.head import Configuration, HeadChain
from puppet.animation.joystick import JoystickConfig, JoystickLayer, Velocity
from puppet.animation.library import ClipLibrary
from puppet.control.modes import (
    EPISODIC_MOTIONS, EPISODIC_PREFIX, REPORTED_MODES, REQUEST_HOMING, REQUEST_MOTION_STOP,
    REQUEST_STAND, REQUEST_WALK_START, REQUEST_WALK_STOP,
)
from puppet.control.commands import ShowCommand, StandCommand, WalkCommand
from puppet.input.frame import InputFrame
from puppet.input.gestures import ZERO_AXES, Mapper
from puppet.input.mapping import ButtonMap

log = logging.getLogger(__name__)

BACKGROUND_CLIP = "background"
TUCK_CLIP = "tuck"
EPISODIC_ACK_TIMEOUT_S = 0.5  # unlock input if the onboard side never reports "episodic"
AUDIO_LEVELS = ("normal", "low")
_LAMP = SHOW_CHANNELS.index("lamp")
_STILL = Velocity()  # the velocity command when not walking


class AudioCue(NamedTuple):
    """An audio event: ``kind`` "play" (sound ``name``, from ``clip`` or the operator) or
    "level" (``name`` is the new audio level, "normal" or "low")."""

    kind: str
    name: str
    clip: str = ""


class ClipStatus(NamedTuple):
    """A triggered clip on the operator screen: playback time (s) and blend weights."""

    name: str
    time: float
    alpha: float
    beta: float
    released: bool


@dataclass(slots=True)
class Diagnostics:
    """What the engine is doing, for the operator screen and the tests."""

    mode: str
    clips: tuple[ClipStatus, ...]
    background: tuple[float, float]  # (alpha, beta) of the background layer
    joystick: str  # "perp", "peri" or "off" (no user input in this mode)
    lamp: float  # lamp toggle weight, 0..1
    velocity_gain: float
    speed_modulation: float  # 0..1, antennas and eyes near top speed
    audio_level: str
    episodic: str  # the episodic motion in progress, or ""
    ignored: tuple[str, ...]  # "action: reason" for actions not acted on this tick
    axes: dict[str, float] = field(default_factory=dict)


@dataclass(slots=True)
class EngineOutput:
    """One tick's result. ``requests``: mode requests ("stand", "walk_start", "walk_stop",
    "episodic:<name>", "motion_stop", "homing"), usually none. ``stand``/``walk``: g_perp and
    g_peri, clamped. ``show``: nu, clamped. ``config``: c_t of the active mode."""

    t: float
    requests: tuple[str, ...]
    stand: StandCommand
    walk: WalkCommand
    show: ShowCommand
    config: Configuration
    audio: tuple[AudioCue, ...]
    diagnostics: Diagnostics


@dataclass
class _Episodic:
    name: str
    start: float
    playback: Playback
    seen: bool = False


class _Clamp:
    """Clamps values (in the command's field order) to the command type's declared ranges and
    builds the command; a non-finite value becomes the field's default."""

    def __init__(self, cls) -> None:
        self.cls = cls
        names = cls.names()
        self.names = names
        self.bounds = [(cls.RANGES[n].lower, cls.RANGES[n].upper, cls.RANGES[n].default)
                       for n in names]

    def __call__(self, values):
        return self.cls(*[v if lo <= v <= hi else d if not math.isfinite(v) else lo if v < lo else hi
                          for v, (lo, hi, d) in zip(values, self.bounds)])


class AnimationEngine:
    """The layered animation engine (see the module docstring).

    ``mapping``: a loaded button map; ``library``: the clip library, which must hold
    "background", "tuck", every clip the map triggers and a show clip per episodic motion;
    ``model``: the MuJoCo model the head kinematics are read from (loaded if omitted).
    """

    def __init__(self, mapping: ButtonMap, library: ClipLibrary,
                 joystick: JoystickConfig = JoystickConfig(),
                 model: mujoco.MjModel | None = None) -> None:
        library.require({BACKGROUND_CLIP, TUCK_CLIP} | mapping.clip_names() | set(EPISODIC_MOTIONS),
                        f"button map {mapping.path}")
        self.mapping = mapping
        self.library = library
        self.mapper = Mapper(mapping)
        self.chain = HeadChain(model)
        self.joystick = JoystickLayer(self.chain, joystick)
        self._background: Clip = library.get(BACKGROUND_CLIP)
        base = [0.0] * STATE_SIZE
        base[:N_SHOW] = ShowCommand.default().to_array().tolist()
        base[POS:POS + 3] = self.chain.nominal_torso_pos
        base[QUAT:QUAT + 4] = Q.IDENTITY
        base[NECK:NECK + 4] = self.chain.nominal_neck
        self._base = base
        self._stand = _Clamp(StandCommand)
        self._walk = _Clamp(WalkCommand)
        self._show = _Clamp(ShowCommand)
        head = ("head_height", "head_roll", "head_pitch", "head_yaw")
        if (self._stand.names != head + ("torso_height", "torso_roll", "torso_pitch", "torso_yaw")
                or self._walk.names != head + ("vx", "vy", "yaw_rate")
                or self._show.names != SHOW_CHANNELS):
            raise ValueError("the command field order in puppet/control/commands.py changed; "
                             "update the extraction in puppet/animation/engine.py")
        self._nominal_head_inv = Q.conj(self.chain.nominal_head.quat)
        self._nominal_head_height = self.chain.nominal_head.height
        self.reset()

    def reset(self) -> None:
        """Back to the initial state: background on, no clips, lamp off, normal audio level."""
        self.mapper.reset()
        self._t0: float | None = None
        self._bg_alpha = Fader(T_ALPHA, True)
        self._bg_beta = Fader(T_BETA, True)
        self._lamp = Fader(T_BETA, False)
        self._playbacks: list[Playback] = []
        self._tuck: Playback | None = None
        self._episodic: _Episodic | None = None
        self._audio_level = AUDIO_LEVELS[0]
        self._bg_last = float("-inf")
        self._warned_modes: set[str] = set()

    # -- actions ---------------------------------------------------------------------------
    def _start_clip(self, name: str, t: float) -> Playback:
        for pb in self._playbacks:
            pb.release(t)
        pb = Playback(self.library.get(name), t)
        self._playbacks.append(pb)
        return pb

    def _act(self, action: str, mode: str, t: float, requests: list[str], cues: list[AudioCue],
             ignored: list[str]) -> None:
        if action == "motion_stop":
            requests.append(REQUEST_MOTION_STOP)
            return
        if self._episodic is not None:
            ignored.append(f"{action}: episodic motion {self._episodic.name} in progress")
            return
        if action == "homing":
            if mode in ("startup", "motion_stop"):
                requests.append(REQUEST_HOMING)
            else:
                ignored.append(f"{action}: only at startup or in motion stop (mode {mode})")
        elif action == "stand":
            requests.append(REQUEST_STAND)
        elif action == "walk_toggle":
            if mode == "walk":
                requests.append(REQUEST_WALK_STOP)
            elif mode == "stand":
                requests.append(REQUEST_WALK_START)
            else:
                ignored.append(f"{action}: needs stand or walk (mode {mode})")
        elif action.startswith(EPISODIC_PREFIX):
            name = action[len(EPISODIC_PREFIX):]
            if mode not in ("stand", "walk"):
                ignored.append(f"{action}: needs stand or walk (mode {mode})")
                return
            requests.append(action)
            self._episodic = _Episodic(name, t, self._start_clip(name, t))
        elif action.startswith("clip:"):
            self._start_clip(action[5:], t)
        elif action == "tuck":
            if self._tuck is not None and self._tuck.released is None:
                self._tuck.release(t)
                self._tuck = None
            else:
                self._tuck = self._start_clip(TUCK_CLIP, t)
        elif action == "cancel":
            for pb in self._playbacks:
                pb.release(t)
            self._tuck = None
            self._bg_alpha.set(False, t)
            self._bg_beta.set(False, t)
        elif action == "background_on":
            self._bg_alpha.set(True, t)
            self._bg_beta.set(True, t)
        elif action == "audio_level":
            i = AUDIO_LEVELS.index(self._audio_level)
            self._audio_level = AUDIO_LEVELS[(i + 1) % len(AUDIO_LEVELS)]
            cues.append(AudioCue("level", self._audio_level))
        elif action == "lamp_toggle":
            self._lamp.set(not self._lamp.on, t)
        elif action.startswith("audio:"):
            cues.append(AudioCue("play", action[6:]))
        else:  # the map validated its actions; this is a programming error
            raise ValueError(f"engine has no handler for action {action!r}")

    def _update_episodic(self, mode: str, t: float) -> None:
        ep = self._episodic
        if ep is None:
            return
        if mode == "episodic":
            ep.seen = True
        elif ep.seen or mode == "motion_stop" or t - ep.start > EPISODIC_ACK_TIMEOUT_S:
            if not ep.seen:
                log.warning("episodic motion %s was not started by the onboard side", ep.name)
                ep.playback.release(t)
            self._episodic = None

    # -- the tick ----------------------------------------------------------------------------
    def tick(self, frame: InputFrame, t: float, reported_mode: str) -> EngineOutput:
        """One 50 Hz step at time ``t`` (s) with the onboard side's active mode."""
        if self._t0 is None:
            self._t0 = t
        mode = reported_mode
        if mode not in REPORTED_MODES:
            if mode not in self._warned_modes:
                log.warning("unknown reported mode %r (valid: %s); treating it as 'startup'",
                            mode, ", ".join(REPORTED_MODES))
                self._warned_modes.add(mode)
            mode = "startup"
        intents = self.mapper.update(frame, t)
        self._update_episodic(mode, t)
        requests: list[str] = []
        cues: list[AudioCue] = []
        ignored: list[str] = []
        for action in intents.actions:
            self._act(action, mode, t, requests, cues, ignored)

        # Layers 1 and 2: background loop, triggered clips.
        state = self._base.copy()
        tau_bg = t - self._t0
        bg = (self._bg_alpha.value(t), self._bg_beta.value(t))
        blend_clip(state, self._background, tau_bg, *bg)
        if bg[1] > 0.0:
            cues += [AudioCue("play", m.sound, BACKGROUND_CLIP)
                     for m in self._background.markers_between(self._bg_last, tau_bg)]
        self._bg_last = tau_bg
        statuses = []
        alive = []
        for pb in self._playbacks:
            alpha, beta = pb.weights(t)
            tau = t - pb.start
            blend_clip(state, pb.clip, tau, alpha, beta)
            if pb.released is None:
                cues += [AudioCue("play", m.sound, pb.clip.name)
                         for m in pb.clip.markers_between(pb.last_tau, tau)]
            pb.last_tau = tau
            statuses.append(ClipStatus(pb.clip.name, pb.clip.local_time(tau), alpha, beta,
                                       pb.released is not None))
            if not pb.finished(t):
                alive.append(pb)
        self._playbacks = alive
        lamp = self._lamp.value(t)
        state[_LAMP] += lamp * (1.0 - state[_LAMP])

        # Layer 3: joystick.
        locked = self._episodic is not None or mode == "episodic"
        joystick = "off" if locked or mode not in ("stand", "walk") else \
            "peri" if mode == "walk" else "perp"
        axes = intents.axes if joystick != "off" else ZERO_AXES
        gain_full = "velocity_gain_full" in intents.holds
        gain = self.joystick.cfg.gain_high if gain_full else self.joystick.cfg.gain_low
        blended = self.joystick.configuration(state)
        velocity = self.joystick.velocity(axes, gain) if joystick == "peri" else _STILL
        modulation = self.joystick.speed_modulation(velocity)
        show = state[:N_SHOW]
        self.joystick.modulate(show, modulation)
        # Command extraction: standing from the configuration reached, walking from the target.
        if joystick == "peri":
            config, head = self.joystick.peri(blended, axes)
        else:
            config = self.joystick.perp(blended, axes)
            head = self.chain.forward(config.torso_pos, config.torso_quat, config.neck)
        h_roll, h_pitch, h_yaw = Q.to_zyx(Q.mul(self._nominal_head_inv, head.quat))
        t_roll, t_pitch, t_yaw = Q.to_zyx(config.torso_quat)
        # Field order: StandCommand / WalkCommand (head fields first, checked at construction).
        head_cmd = [head.height - self._nominal_head_height, h_roll, h_pitch, h_yaw]
        stand = self._stand(head_cmd + [config.torso_pos[2], t_roll, t_pitch, t_yaw])
        walk = self._walk(head_cmd + [velocity.vx, velocity.vy, velocity.yaw_rate])
        show_cmd = self._show(show)

        diagnostics = Diagnostics(
            mode=mode, clips=tuple(statuses), background=bg, joystick=joystick, lamp=lamp,
            velocity_gain=gain, speed_modulation=modulation, audio_level=self._audio_level,
            episodic=self._episodic.name if self._episodic else "", ignored=tuple(ignored),
            axes=dict(axes))
        return EngineOutput(t, tuple(requests), stand, walk, show_cmd, config, tuple(cues),
                            diagnostics)
