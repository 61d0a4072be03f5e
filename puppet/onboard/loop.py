"""The onboard loop: 50 Hz policy tick, 600 Hz low-level path, safety, show, audio, telemetry.

One ``tick()`` is one policy period (DT = 20 ms), ordered like the training
environment's step:

1. poll the port: operator messages -> safety events, switcher requests and
   commands (clamped to the policies' trained ranges), show, audio;
2. safety check (falls, link loss, timed transitions);
3. policies running: the switcher applies its rules and the active policy acts
   (a failed or non-finite action never reaches the drives: the last target
   is held and the fault handled); then SUBSTEPS x (setpoint from the measured
   q through the shared low-level controller, write, step the backend) and one
   state estimate;
   frozen: the safety's setpoints (homing, if asked) with its gain scale;
4. path frame and phase advance (shared code) after the low-level steps;
5. show functions, gear sound and audio up to now, temperature and battery
   models, state telemetry (every tick) and a heartbeat (10 Hz).

The clock is injected: ``RealClock`` paces live runs, ``SimClock`` runs as
fast as possible. Times used for safety are the loop clock's.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

from puppet.clock import Clock
from puppet.control.commands import ShowCommand, WalkCommand
from puppet.control.feet import FeetKinematics
from puppet.control.lowlevel import action_to_target
from puppet.onboard.backend import RobotBackend, RobotState
from puppet.onboard.fastpath import SingleLowLevel
from puppet.onboard.ports import Port
from puppet.onboard.safety import Safety, SafetyConfig, SafetyState
from puppet.onboard.switcher import DT, Switcher, UnavailableMode
from puppet.onboard.telemetry import Telemetry
from puppet.policy.library import PolicyLibrary
from puppet.policy.policy import NonFiniteAction, NonFiniteObservation
from puppet.robot import LOWLEVEL_RATE_HZ, SUBSTEPS
from puppet.transport.messages import (AudioMsg, CueMsg, HeartbeatMsg, InputMsg, Message,
                                       PolicyMsg, ShowMsg)
from puppet.control.modes import episodic_mode

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class OnboardConfig:
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    heartbeat_every: int = 5  # ticks (10 Hz)


class OnboardLoop:
    """The robot side of the system around one backend (the twin by default)."""

    def __init__(self, backend: RobotBackend, library: PolicyLibrary, port: Port, clock: Clock,
                 *, audio=None, config: OnboardConfig | None = None,
                 feet: FeetKinematics | None = None, telemetry: Telemetry | None = None):
        self.backend, self.library, self.port, self.clock = backend, library, port, clock
        self.audio = audio
        self.config = config or OnboardConfig()
        model = getattr(backend, "model", None)
        self.switcher = Switcher(library, feet or FeetKinematics(model))
        self.lowlevel = SingleLowLevel()
        self.telemetry = telemetry or Telemetry()
        self.state: RobotState = backend.read_state()
        self.setpoints = self.state.q.copy()
        self.safety = Safety(self.config.safety, self.setpoints, has_stand="stand" in library)
        self._library_faults()
        self.switcher.reset(self.state, self.setpoints)
        self.lowlevel.reset(self.setpoints[None])
        self.show = ShowCommand.default()
        self.ticks = 0
        self.start = clock.now()
        self.last_state_msg = None
        self._resume_prev = False
        self._home_prev = False
        self._walk_until: float | None = None  # a timed walk cue ends here

    def _library_faults(self) -> None:
        """Faults of the policy files, in telemetry from the first tick: ``policy_refused:<file
        name>`` for each file the library refused, ``no_policy:<mode>`` for stand and walk
        without a usable policy (a walk request would be refused)."""
        library, faults = self.library, self.safety.faults
        for path in sorted(library.refused):
            faults.add(f"policy_refused:{Path(path).name}")
        if "stand" not in library:
            log.error("%s: the robot stays frozen (motion stop) until one is installed",
                      library.missing("stand"))
            faults.add("no_policy:stand")
        if "walk" not in library:
            log.warning("%s: walk requests are refused", library.missing("walk"))
            faults.add("no_policy:walk")

    # -- the tick ---------------------------------------------------------------------------
    def tick(self) -> None:
        now = self.clock.now()
        for msg in self.port.poll():
            try:
                self._handle(msg, now)
            except Exception:  # one message must never end the onboard process
                log.exception("handling %s failed; message ignored", type(msg).__name__)
                self.safety.faults.add("message_error")
        if self._walk_until is not None and now >= self._walk_until:
            self._walk_until = None
            self._request("stand")
        was = self.safety.state
        self.safety.check(now, self.state, self.setpoints, self.switcher.mode == "stand")
        self._on_safety_change(was)
        if self.safety.runs_policy:
            self._policy_period()
        else:
            self._frozen_period()
        self._outputs(now)
        self.ticks += 1
        self.clock.sleep_until(self.start + self.ticks * DT)

    def run(self, seconds: float | None = None) -> None:
        """Tick until ``seconds`` of loop time have passed (forever when None)."""
        end = None if seconds is None else self.ticks + int(round(seconds / DT))
        while end is None or self.ticks < end:
            self.tick()

    # -- message handling -------------------------------------------------------------------
    def _handle(self, msg: Message, now: float) -> None:
        self.safety.message(now)
        if isinstance(msg, PolicyMsg):
            self._policy_msg(msg, now)
        elif isinstance(msg, ShowMsg):
            self.show = msg.show.clamped()
        elif isinstance(msg, AudioMsg):
            if self.audio is not None:
                self.audio.handle(msg)
        elif isinstance(msg, CueMsg):
            self._cue(msg, now)
        elif not isinstance(msg, (HeartbeatMsg, InputMsg)):
            log.debug("ignored a %s message", msg.TYPE)

    def _policy_msg(self, msg: PolicyMsg, now: float) -> None:
        resume = msg.resume and not self._resume_prev
        home = msg.home and not self._home_prev
        self._resume_prev, self._home_prev = msg.resume, msg.home
        if msg.motion_stop:  # wins over everything else in the message
            self._motion_stop(now, "motion_stop")
            return
        if home:
            self.safety.home(now)
        if resume:
            self._resume(now)
        if not self.safety.obeys_operator:
            return
        self.switcher.set_commands(msg.stand, msg.walk)
        self._walk_until = None
        mode = msg.mode if msg.mode != "episodic" else episodic_mode(msg.motion)
        self._request(mode)

    def _cue(self, msg: CueMsg, now: float) -> None:
        if msg.cue == "motion_stop":
            self._motion_stop(now, "motion_stop")
            return
        if msg.cue == "audio":
            if self.audio is not None:
                self.audio.handle(msg)
            return
        if not self.safety.obeys_operator:
            return
        if msg.cue == "stand":
            self._walk_until = None
            self._request("stand")
        elif msg.cue == "walk":
            self.switcher.set_commands(walk=WalkCommand(vx=msg.vx, vy=msg.vy, yaw_rate=msg.yaw_rate))
            self._walk_until = None if msg.duration is None else now + msg.duration
            self._request("walk")
        elif msg.cue == "episodic":
            self._request(episodic_mode(msg.name), event=True)
        else:  # "clip": animation clips play in the animation engine, not onboard
            log.info("cue %r (%s) is for the animation engine; ignored onboard", msg.cue, msg.name)

    def _request(self, mode: str, event: bool = False) -> None:
        try:
            self.switcher.request(mode, event=event)
        except UnavailableMode as e:
            fault = f"no_policy:{mode}"
            if fault not in self.safety.faults:
                log.error("%s", e)
            self.safety.faults.add(fault)

    # -- safety transitions -----------------------------------------------------------------
    def _motion_stop(self, now: float, reason: str) -> None:
        was = self.safety.state
        self.safety.motion_stop(now, self.setpoints, reason, self.state.q)
        self._on_safety_change(was)

    def _resume(self, now: float) -> None:
        was = self.safety.state
        if self.safety.resume(now, self.state):
            # Policies take over with the drive torque of the frozen setpoints, continuously.
            held = self.safety.handover_target(self.state.q)
            self.lowlevel.reset(held[None])
            self.switcher.reset(self.state, held)
        self._on_safety_change(was)

    def _on_safety_change(self, was: SafetyState) -> None:
        now_state = self.safety.state
        if now_state == was:
            return
        if now_state == SafetyState.LINK_LOSS:
            # Hold: stand in the pose of the moment (the walk ends at its next double support).
            self.switcher.set_commands(walk=WalkCommand.default())
            self._walk_until = None
            self._request("stand")
        elif now_state == SafetyState.STOPPING:
            # Standing in the pose of the moment, so the robot is still when the setpoints
            # freeze 0.5 s later (a step to the neutral pose was still moving then).
            self.switcher.set_commands(walk=WalkCommand.default())
            self._walk_until = None
            self.switcher.force_stand(self.state)

    # -- actuation --------------------------------------------------------------------------
    def _policy_period(self) -> None:
        sw = self.switcher
        sw.update(self.state)
        try:
            target = action_to_target(sw.act(self.state))
        except NonFiniteObservation as e:  # a bad state estimate: hold this tick, keep the policy
            log.warning("%s; holding the last target", e)
            self.safety.faults.add("non_finite_observation")
            target = self.lowlevel.current[0].copy()
        except Exception as e:  # NonFiniteAction, onnxruntime or observation failures: never actuate
            if not isinstance(e, NonFiniteAction):
                log.exception("policy %s raised", sw.mode)
            target = self.lowlevel.current[0].copy()
            self._policy_failed(sw.mode, e)
        self.lowlevel.set_target(target[None])
        backend, q = self.backend, self.state.q
        for _ in range(SUBSTEPS):
            sp = self.lowlevel.setpoint(q)[0]
            backend.write_setpoints(sp, 1.0)
            backend.step()
            q = backend.read_joint_positions()
        # The state estimate runs at the policy rate, as the training environment observes it.
        state = backend.read_state()
        self.setpoints, self.state = sp, state
        if self.safety.runs_policy and sw.mode in self.library:
            sw.advance(state)

    def _policy_failed(self, mode: str, error: Exception) -> None:
        log.error("policy %s failed, its action is not used: %s", mode, error)
        self.safety.faults.add("policy_error")
        self.library.disable(mode, f"failed at runtime: {error}")
        if mode != "stand" and "stand" in self.library:
            self.switcher.force_stand(self.state)
        else:
            self.safety.has_stand = "stand" in self.library
            self._motion_stop(self.clock.now(), "policy_error")

    def _frozen_period(self) -> None:
        backend = self.backend
        dt = 1.0 / LOWLEVEL_RATE_HZ
        for _ in range(SUBSTEPS):
            sp, gain = self.safety.frozen_output(dt)
            backend.write_setpoints(sp, gain)
            backend.step()
        self.setpoints = sp.copy()
        self.state = backend.read_state()

    # -- outputs ----------------------------------------------------------------------------
    @property
    def policy_name(self) -> str:
        """What telemetry reports as active: the policy mode, or the frozen safety state."""
        return self.switcher.mode if self.safety.runs_policy else self.safety.state.value

    def _outputs(self, now: float) -> None:
        self.backend.apply_show(self.show)
        if self.audio is not None:
            self.audio.set_speeds(self.state.qdot)
            self.audio.run_until(now + DT)
        self.telemetry.update(self.state, DT)
        running = self.safety.runs_policy
        self.last_state_msg = self.port.put(self.telemetry.message(
            policy=self.policy_name, phase=self.switcher.display_phase if running else None,
            path_frame=self.switcher.path_frame, state=self.state, setpoints=self.setpoints,
            link=self.port.link(), faults=self.safety.faults))
        if self.ticks % self.config.heartbeat_every == 0:
            self.port.put(HeartbeatMsg(role="onboard"))

    def close(self) -> None:
        if self.audio is not None:
            self.audio.close()

