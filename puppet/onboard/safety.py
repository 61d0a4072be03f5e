"""The onboard safety supervisor: the robot side is the authority over what reaches the drives.

States (``SafetyState``) and what drives the actuators in each:

=============  ===============================================  =========================
state          meaning                                          actuators
=============  ===============================================  =========================
startup        before the operator's first ``resume``           frozen setpoints, high gains
active         the operator's commands are obeyed               policies
link_loss      no operator message for ``link_timeout_s``:      policies (standing with the
               standing (the walk stops at double support),     default command)
               then motion stop
stopping       motion stop, first part: forced standing         stand policy, default command
               for ``stop_stand_s``
motion_stop    motion stop: setpoints frozen                    frozen setpoints, high gains
               (entered from a policy: moved towards the
               measured pose so the drive torque is
               continuous as the gains rise)
fall           torso/head on the ground or tilt over the limit  frozen at the fall pose, low gains
=============  ===============================================  =========================

Motion stop overrides everything: it is entered from any state but ``fall``,
and no command leaves it except an explicit ``resume`` (a rising edge sent by
the operator). ``resume`` from ``fall`` leads to ``motion_stop``, from which
the operator may ``home`` (slowly, to the default pose: only in ``startup`` and
``motion_stop``) and ``resume`` again. Without a stand policy, motion stop
freezes at once, and ``resume`` is refused.

Times are the loop's clock (seconds); nothing here reads a clock.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from puppet.control.modes import FROZEN_FALL, FROZEN_MOTION_STOP, FROZEN_STARTUP
from puppet.onboard.backend import RobotState
from puppet.robot import ROBOT

log = logging.getLogger(__name__)


class SafetyState(str, Enum):
    STARTUP = FROZEN_STARTUP
    ACTIVE = "active"
    LINK_LOSS = "link_loss"
    STOPPING = "stopping"
    STOPPED = FROZEN_MOTION_STOP
    FALLEN = FROZEN_FALL


POLICY_STATES = (SafetyState.ACTIVE, SafetyState.LINK_LOSS, SafetyState.STOPPING)


@dataclass(frozen=True)
class SafetyConfig:
    link_timeout_s: float = 0.25  # no valid operator message for this long: link loss
    stop_stand_s: float = 0.5  # motion stop: stand this long, then freeze
    # Gain scale of frozen setpoints (kP, and kD by its square root). A statue under the small
    # pushes sags towards its heels before it tips: frozen for 60 s after standing, the twin
    # fell in 26 of 30 trials at the old 6x (kD scaled as kP), in 3 of 70 at 80x
    # (docs/reliability.md).
    frozen_gain: float = 80.0
    fall_gain: float = 0.3  # gain scale after a fall: compliant, not fighting the ground
    tilt_limit: float = 0.8  # rad, torso z axis from vertical that counts as a fall
    homing_speed: float = 0.25  # rad/s of the farthest joint towards the default pose

    def __post_init__(self) -> None:
        for name in ("link_timeout_s", "stop_stand_s", "frozen_gain", "fall_gain", "tilt_limit",
                     "homing_speed"):
            if not getattr(self, name) > 0:
                raise ValueError(f"safety config: {name} must be > 0, got {getattr(self, name)}")


def tilt(quat: np.ndarray) -> float:
    """Angle (rad) between the torso's z axis and the world's vertical; quat wxyz."""
    w, x, y, z = np.asarray(quat, dtype=float).tolist()  # Python floats: one quaternion per tick
    zz = w * w - x * x - y * y + z * z  # R[2, 2] times |q|^2, right for any norm
    norm2 = max(w * w + x * x + y * y + z * z, 1e-12)
    return math.acos(min(max(zz / norm2, -1.0), 1.0))


class Safety:
    """The state machine above. The loop reports events and reads ``state``, ``frozen``, ``gain``."""

    def __init__(self, config: SafetyConfig | None = None, initial_setpoints: np.ndarray | None = None,
                 has_stand: bool = True):
        self.config = config or SafetyConfig()
        self.state = SafetyState.STARTUP
        self.has_stand = has_stand
        self.frozen = (ROBOT.nominal if initial_setpoints is None else
                       np.asarray(initial_setpoints, dtype=float)).copy()
        self.gain = self.config.frozen_gain
        self.homing = False
        self.entered = 0.0  # time the present state was entered
        self.last_message: float | None = None
        self.faults: set[str] = {"startup"}
        self.events: list[tuple[float, str]] = []  # (time, "from->to") for tests and logs

    # -- queries ----------------------------------------------------------------------------
    @property
    def runs_policy(self) -> bool:
        return self.state in POLICY_STATES

    @property
    def obeys_operator(self) -> bool:
        return self.state == SafetyState.ACTIVE

    # -- events -----------------------------------------------------------------------------
    def message(self, now: float) -> None:
        """A valid operator message arrived (any type): the link is alive."""
        self.last_message = now

    def motion_stop(self, now: float, setpoints: np.ndarray, reason: str = "motion_stop",
                    measured: np.ndarray | None = None) -> None:
        """Request motion stop (operator, link loss or a failed stand policy). ``setpoints``: the
        last ones written; ``measured``: the joint positions they act against."""
        self.faults.add(reason)
        if self.state in (SafetyState.STARTUP, SafetyState.STOPPED):
            self.homing = False  # stop moving; stay frozen where we are
            return
        if self.state == SafetyState.FALLEN or self.state == SafetyState.STOPPING:
            return
        if self.has_stand:
            self._enter(SafetyState.STOPPING, now)
        else:
            self._freeze(now, setpoints, measured)

    def resume(self, now: float, state: RobotState) -> bool:
        """The operator's explicit resume; returns True when policies take over now."""
        if self.state == SafetyState.FALLEN:
            self.frozen = state.q.copy()
            self.gain = self.config.frozen_gain
            self.faults.discard("fall")
            self._enter(SafetyState.STOPPED, now)
            return False
        if self.state not in (SafetyState.STARTUP, SafetyState.STOPPED, SafetyState.LINK_LOSS):
            return False
        if not self.has_stand:
            log.error("resume refused: there is no stand policy to hand over to")
            self.faults.add("no_policy:stand")
            return False
        was_frozen = self.state != SafetyState.LINK_LOSS
        self.homing = False
        self.faults -= {"startup", "motion_stop", "link_loss"}
        self._enter(SafetyState.ACTIVE, now)
        return was_frozen

    def home(self, now: float) -> bool:
        """Start homing to the default pose; only in startup and motion stop."""
        if self.state not in (SafetyState.STARTUP, SafetyState.STOPPED):
            log.warning("home ignored in state %s: only at startup or in motion stop", self.state.value)
            return False
        self.homing = True
        return True

    def check(self, now: float, state: RobotState, setpoints: np.ndarray, standing: bool) -> None:
        """Once per tick, before acting: falls, link loss, and the timed transitions."""
        cfg = self.config
        if self.state != SafetyState.FALLEN and (
                state.body_ground_contact or tilt(state.torso_quat) > cfg.tilt_limit):
            self.faults.add("fall")
            self.frozen = state.q.copy()
            self.gain = cfg.fall_gain
            self.homing = False
            self._enter(SafetyState.FALLEN, now)
            return
        if self.state == SafetyState.ACTIVE and (
                self.last_message is None or now - self.last_message > cfg.link_timeout_s):
            self.faults.add("link_loss")
            self._enter(SafetyState.LINK_LOSS, now)
        elif self.state == SafetyState.LINK_LOSS and standing:
            self.motion_stop(now, setpoints, "link_loss", state.q)
        elif self.state == SafetyState.STOPPING and now - self.entered >= cfg.stop_stand_s - 1e-9:
            self._freeze(now, setpoints, state.q)

    def frozen_output(self, dt: float) -> tuple[np.ndarray, float]:
        """The setpoints (J,) and gain scale for one low-level step in a frozen state."""
        if self.homing:
            # A straight line in joint space, the farthest joint at homing_speed: joint by joint
            # at one speed, the joints with little to travel arrived first and the poses on
            # the way were not between the two, which tipped a posed robot over on its feet.
            remaining = ROBOT.nominal - self.frozen
            far, step = float(np.abs(remaining).max()), self.config.homing_speed * dt
            if far <= step:
                self.frozen, self.homing = ROBOT.nominal.copy(), False
            else:
                self.frozen = self.frozen + remaining * (step / far)
        return self.frozen, self.gain

    def handover_target(self, measured: np.ndarray) -> np.ndarray:
        """The gain-1 setpoints that pull like the frozen ones do now, for a policy taking over
        at ``measured``: kP (s - q) = kP g (frozen - q). The inverse of ``_freeze``'s scaling,
        so the torque neither drops nor jumps when the gains fall back (at gain g, the frozen
        setpoints lie within 1/g of the policy's offsets from the pose)."""
        return measured + self.gain * (self.frozen - measured)

    # -- internals --------------------------------------------------------------------------
    def _freeze(self, now: float, setpoints: np.ndarray, measured: np.ndarray | None = None) -> None:
        frozen = np.asarray(setpoints, dtype=float).copy()
        gain = self.config.frozen_gain
        if measured is not None and self.state in POLICY_STATES:
            # A policy drives at gain 1 with setpoints offset from the pose to hold it against
            # gravity (0.1 rad and more at the knees). Frozen as they are at high gains, the
            # torque would jump g-fold and throw the robot over; scaled towards the measured
            # pose, kP g (s' - q) = kP (s - q) at the moment of freezing.
            frozen = measured + (frozen - measured) / gain
        self.frozen = frozen
        self.gain = gain
        self._enter(SafetyState.STOPPED, now)

    def _enter(self, new: SafetyState, now: float) -> None:
        if new != self.state:
            log.warning("safety %s -> %s at t=%.3f s", self.state.value, new.value, now)
            self.events.append((now, f"{self.state.value}->{new.value}"))
        self.state = new
        self.entered = now
