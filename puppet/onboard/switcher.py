"""The policy switcher (paper, Runtime section): which policy acts, with what phase and path frame.

Modes: ``stand`` (perpetual), ``walk`` (periodic), ``episodic:<name>``.

* Walking starts with the phase at the step on the side of the commanded turn
  (turning left: a left step), falling back to the side of the lateral
  command, then to a left step.
* A request to leave walking waits for the next double-support window of the
  phase, so the swing finishes and the next policy starts with both feet down.
  Before that it lets the walk settle: the velocity commands go to zero (at the
  trained rate), and the switch waits for a window with the torso below
  ``settled_speed`` and the feet side by side (``settled_feet_offset``), for at
  most ``settle_timeout``. Standing does not step, and it takes over badly from a
  stride: in handover trials it fell within 3 s of none of 127 switches made
  below 0.2 m/s and of 30 of 296 made faster. Settling raised the survival of
  100 handover trials from 32 % to 57 % (docs/reliability.md).
  ``settle_timeout=0`` is the paper's rule alone.
* An episodic motion runs to its end (phase 1) and then forces standing; other
  requests meanwhile are ignored. An episodic request starts a motion once
  per request (a held request does not replay it).
* Actions stay continuous: every policy sees the same a_{t-1}, a_{t-2}.
* Commands are clamped to the active policy's trained ranges and reach it at most
  at the trained rate (``puppet.control.commands.sweep``: a field's full range per
  second). A policy takes over with the command of the moment, as a training
  episode starts, except that between standing and walking the head command
  carries over and sweeps from there; after that a jump in what arrives (the
  engine's head kinematics at a joint limit, a remote client's step) becomes a
  sweep, and a command that already moves no faster passes unchanged.
* Leaving a walk or an episodic motion, the path frame restarts on the feet,
  where standing and the episodic motions start in training. A walk's frame runs
  ahead of a robot that lags its command, as far as the projection allows
  (0.25 m, 0.6 rad), and from there standing fell within 1.5 s of most
  handovers. A motion's frame is where the motion should have ended: after
  spins that ended short of their heading, standing turning back to it fell in
  4 of 200 trials (1.2-1.5 s after the end), from the feet in none
  (docs/reliability.md). Otherwise the frame carries over: standing converges
  from where it was; an episodic motion keeps the frame it started in.

Per 50 Hz tick the loop calls ``update(state)`` (apply switching rules), ``act(state)``
(observation -> action of the active policy) and, after the low-level steps,
``advance(state)`` (path frame and phase), exactly as the training environment
orders them. Path frame and phase use the shared code in puppet.control.
"""

from __future__ import annotations

import functools
import logging

import numpy as np

from puppet.control import path_frame as pf
from puppet.control.commands import MODE_COMMANDS, StandCommand, WalkCommand, sweep, sweep_step, with_head_of
from puppet.control.feet import FeetKinematics
from puppet.control.lowlevel import target_to_action
from puppet.control.observation import build_observation
from puppet.control.phase import walk_start_phase
from puppet.control.rotations import rotate, yaw_of
from puppet.onboard.backend import RobotState
from puppet.policy.library import PolicyLibrary
from puppet.policy.policy import Policy
from puppet.robot import POLICY_DT, ROBOT
from puppet.control.modes import is_episodic

log = logging.getLogger(__name__)

DT = POLICY_DT
_WALK = WalkCommand.names()
_VEL = [_WALK.index("vx"), _WALK.index("vy"), _WALK.index("yaw_rate")]
SETTLED_FEET_OFFSET = 0.04  # m, the feet's fore-and-aft distance that counts as side by side
SETTLED_SPEED = 0.2  # m/s, the torso's horizontal speed that counts as stopped
SETTLE_TIMEOUT = 2.0  # s from the request: enough to stop from full speed and close a stride


@functools.cache
def _walk_indices(names: tuple[str, ...]) -> list[int]:
    """Positions of the named fields in a WalkCommand array (the phase-rate table's axes)."""
    return [_WALK.index(n) for n in names]


class UnavailableMode(LookupError):
    """A mode was requested that has no usable policy."""


def clamp_command(policy: Policy, command: np.ndarray) -> np.ndarray:
    """Clamp to the ranges the policy was trained on; a non-finite value becomes the default."""
    lo, hi, default = policy.metadata.command_bounds()
    command = np.asarray(command, dtype=float)
    # minimum/maximum: np.clip's wrapper costs more than the maths on one command row.
    return np.where(np.isfinite(command), np.minimum(np.maximum(command, lo), hi), default)


class Switcher:
    """Active policy, pending request, phase, path frame and action history of one robot."""

    def __init__(self, library: PolicyLibrary, feet: FeetKinematics | None = None, *,
                 settle_timeout: float = SETTLE_TIMEOUT, settled_feet_offset: float = SETTLED_FEET_OFFSET,
                 settled_speed: float = SETTLED_SPEED):
        self.library = library
        self.feet = feet or FeetKinematics()
        self.settle_timeout = settle_timeout
        self.settled_feet_offset = settled_feet_offset
        self.settled_speed = settled_speed
        self._leaving_ticks = 0  # ticks since a request to leave the walk arrived
        self.mode = "stand"
        self.requested = "stand"
        self._last_request = "stand"
        self.phase = 0.0
        self.path_frame = np.zeros(3)
        self.action_prev1 = np.zeros(ROBOT.num_joints)
        self.action_prev2 = np.zeros(ROBOT.num_joints)
        self.stand_command = StandCommand.default().to_array()
        self.walk_command = WalkCommand.default().to_array()
        self._command: np.ndarray | None = None  # what the active policy saw last tick
        self.switches: list[tuple[str, str, float]] = []  # (from, to, phase at the switch)

    # -- setup ------------------------------------------------------------------------------
    def reset(self, state: RobotState, held_target: np.ndarray) -> None:
        """Start standing: path frame on the feet, history = the held target as actions."""
        self.mode = self.requested = self._last_request = "stand"
        self.phase = 0.0
        self.path_frame = self.feet_frame(state)
        self._command = None
        self.hold(held_target)

    def feet_frame(self, state: RobotState) -> np.ndarray:
        """(3,) the frame at the mean position and heading of the feet, from the state estimate."""
        return self.feet.frame(state.torso_pos, state.torso_quat, state.q)

    def hold(self, target: np.ndarray) -> None:
        """Set the action history to ``target`` (J,) rad, as if it had been held (the training
        reset does the same), so a policy taking over from frozen setpoints starts continuous."""
        held = target_to_action(np.asarray(target, dtype=float))
        self.action_prev1 = held.copy()
        self.action_prev2 = held.copy()

    # -- inputs -----------------------------------------------------------------------------
    def set_commands(self, stand: StandCommand | None = None, walk: WalkCommand | None = None) -> None:
        """Latest commands; each is clamped to its policy's trained ranges when used."""
        if stand is not None:
            self.stand_command = stand.to_array()
        if walk is not None:
            self.walk_command = walk.to_array()

    def request(self, mode: str, event: bool = False) -> None:
        """Ask for ``stand``, ``walk`` or ``episodic:<name>``. Raises UnavailableMode when the
        library has no policy for it (the request is then ignored). Requests are levels (sent
        every tick); an episodic one starts its motion once, unless ``event`` (a cue) says
        to start it again."""
        if mode not in self.library:
            raise UnavailableMode(self.library.missing(mode))
        if is_episodic(mode) and mode == self._last_request and not event:
            return  # held: the motion has been started for this request already
        self._last_request = mode
        self.requested = mode

    def force_stand(self, state: RobotState) -> None:
        """Switch to standing now, whatever the phase (motion stop, a failed policy)."""
        self.requested = "stand"
        if self.mode != "stand":
            self._switch("stand", state)

    # -- per tick ---------------------------------------------------------------------------
    @property
    def policy(self) -> Policy:
        policy = self.library.get(self.mode)
        if policy is None:
            raise UnavailableMode(self.library.missing(self.mode))
        return policy

    def in_double_support(self) -> bool:
        walk = self.library.get("walk")
        return bool(walk is not None and walk.metadata.walk.in_double_support(self.phase))

    def feet_offset(self, state: RobotState) -> float:
        """How far apart the feet are fore-and-aft (m), along their mean heading."""
        xy, yaw = self.feet.feet(state.torso_pos, state.torso_quat, state.q)
        heading = pf.feet_frame(xy[None], yaw[None])[0, 2]
        dx, dy = xy[0] - xy[1]
        return abs(float(np.cos(heading) * dx + np.sin(heading) * dy))

    @property
    def leaving_walk(self) -> bool:
        """Walking, with a request to leave that waits for the walk to settle."""
        return self.settle_timeout > 0.0 and self.mode == "walk" and self.requested != "walk"

    def _walk_settled(self, state: RobotState) -> bool:
        if self._leaving_ticks * DT >= self.settle_timeout:
            return True
        speed = np.hypot(*rotate(state.torso_quat, state.torso_linvel)[:2])
        return speed <= self.settled_speed and self.feet_offset(state) <= self.settled_feet_offset

    def update(self, state: RobotState) -> None:
        """Apply the switching rules to the pending request (start of a tick, ``state`` its
        state estimate), then move the active policy's command on by one tick."""
        self._apply_request(state)
        self._command = self._rate_limited()

    def _apply_request(self, state: RobotState) -> None:
        want, mode = self.requested, self.mode
        if is_episodic(mode):
            if self.phase >= 1.0:
                self._switch("stand", state)
                self.requested = "stand"
            return
        if want == mode:
            self._leaving_ticks = 0
            return
        if want not in self.library:  # disabled since it was requested
            self.requested = mode
            return
        if mode == "walk":
            self._leaving_ticks += 1
            if not self.in_double_support():
                return  # wait for both feet to be down
            if not self._walk_settled(state):
                return  # and for them to be side by side, or the time allowed
        self._switch(want, state)
        if is_episodic(want):
            self.requested = "stand"  # after the motion, stand unless asked otherwise

    def _switch(self, mode: str, state: RobotState) -> None:
        log.info("policy %s -> %s at phase %.3f", self.mode, mode, self.phase)
        self.switches.append((self.mode, mode, self.phase))
        if self.mode == "walk" or is_episodic(self.mode):
            self.path_frame = self.feet_frame(state)
        self.phase = self.walk_start_phase() if mode == "walk" else 0.0
        first = self._takeover_command(mode)
        self.mode = mode
        self._leaving_ticks = 0
        self._command = first

    def _takeover_command(self, mode: str) -> np.ndarray | None:
        """The first command of the policy taking over in ``mode``, or None for the command of the
        moment (as a training episode starts). Between standing and walking the head fields
        start where the outgoing policy's were, and the rate limit sweeps them on to the
        request: a head command that jumps at the switch swings the head as the first step
        begins. In 200 walk starts from standing with unrelated head commands, walking fell
        after 9 with the jump and after 2 with the head carried over (docs/onboard.md)."""
        policy, previous = self.library.get(mode), self._command
        if previous is None or policy is None or {self.mode, mode} != {"stand", "walk"}:
            return None
        first = with_head_of(self._clamped(policy), MODE_COMMANDS[mode], previous, MODE_COMMANDS[self.mode])
        return clamp_command(policy, first)

    def walk_start_phase(self) -> float:
        """The phase a walk starts at: the step on the side of the turn (then of the lateral
        command; left when neither)."""
        walk = self.library.get("walk")
        _, vy, yaw_rate = clamp_command(walk, self.walk_command)[_VEL]
        timing = walk.metadata.walk
        return float(walk_start_phase(vy, yaw_rate, timing.left_step_phase, timing.right_step_phase))

    def _clamped(self, policy: Policy) -> np.ndarray:
        if policy.kind == "perpetual":
            return clamp_command(policy, self.stand_command)
        if policy.kind == "periodic":
            command = self.walk_command
            if self.leaving_walk:  # settle: come to a stop where the walk is
                command = command.copy()
                command[_VEL] = 0.0
            return clamp_command(policy, command)
        return np.zeros(0)

    def _rate_limited(self) -> np.ndarray | None:
        """This tick's command for the active policy: the latest one clamped, reached from last
        tick's at no more than the trained rate (None without a policy for the mode)."""
        policy = self.library.get(self.mode)
        if policy is None:
            return None
        target = self._clamped(policy)
        previous = self._command
        if previous is None:  # cleared on every switch and reset: same policy, same shape
            return target
        lo, hi, _ = policy.metadata.command_bounds()
        step = sweep_step(lo, hi, DT)
        # Within the rate (a tolerance for rounding) the command passes bit for bit, so a
        # sender that sweeps as training does (sim.evaluate) is not altered at all.
        return np.where(np.abs(target - previous) <= step * (1.0 + 1e-6), target,
                        sweep(previous, target, step))

    def command(self) -> np.ndarray:
        """The active policy's command this tick: clamped to its trained ranges and at most at
        the trained rate ((0,) for episodic)."""
        if self._command is not None:
            return self._command
        return self._clamped(self.policy)

    def observation(self, state: RobotState) -> np.ndarray:
        """(D,) observation of the active policy, built by the training code's own function."""
        policy = self.policy
        return build_observation(
            policy.layout, state.torso_pos[None], state.torso_quat[None], state.torso_linvel[None],
            state.torso_angvel[None], state.q[None], state.qdot[None], self.action_prev1[None],
            self.action_prev2[None], self.path_frame[None], np.array([self.phase]),
            self.command()[None])[0]

    def act(self, state: RobotState) -> np.ndarray:
        """The active policy's action (J,); updates the action history. Raises
        NonFiniteAction (history untouched) when the policy misbehaves."""
        a = self.policy.act(self.observation(state))
        self.action_prev2 = self.action_prev1
        self.action_prev1 = a
        return a

    def advance(self, state: RobotState, dt: float = DT) -> None:
        """Path frame and phase over one policy period, after the low-level steps
        (the shared ``puppet.control.path_frame.advance``, as in training)."""
        kind = self.policy.kind
        cmd = self.command()[None]
        feet = rate = duration = None
        if kind == "perpetual":
            feet = self.feet_frame(state)[None]
        elif kind == "periodic":
            table = self.policy.metadata.walk.phase_rate
            rate = table.evaluate(cmd[:, _walk_indices(table.axes)])
        else:
            duration = self.policy.metadata.duration
        frame, phase = pf.advance(kind, self.path_frame[None], np.array([self.phase]), cmd, dt,
                                  torso_xy=state.torso_pos[None, :2], torso_yaw=yaw_of(state.torso_quat[None]),
                                  feet=feet, phase_rate=rate, duration=duration)
        self.path_frame, self.phase = frame[0], float(phase[0])

    @property
    def display_phase(self) -> float | None:
        """Phase for telemetry: None when standing."""
        return None if self.mode == "stand" else self.phase
