"""What the operator screen shows: a plain model built from telemetry and engine diagnostics.

``build_status`` turns the latest ``StateMsg`` (onboard telemetry), the
operator side's view of the telemetry stream (``TelemetryMonitor``) and the
animation engine's ``Diagnostics`` into a ``StatusModel``: numbers and short
strings, already formatted for display where formatting is a decision
(warning levels, link quality). The pygame renderer (puppet/operator/draw.py)
only draws a StatusModel, so everything here is testable without a window.

The paper's Steam Deck screen shows battery voltage, motor temperatures and
connection stability; the model adds the active policy and phase, fault
flags, and the animation layers (walking gain, playing clips with their
alpha/beta weights, background, lamp, joystick layer).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

from puppet.animation.engine import Diagnostics
from puppet.control.modes import EPISODIC_PREFIX, FROZEN_FALL, FROZEN_MOTION_STOP, REPORTED_MODES
from puppet.robot import POLICY_RATE_HZ, ROBOT
from puppet.transport.messages import StateMsg

TELEMETRY_RATE_HZ = POLICY_RATE_HZ  # the onboard side sends state at the policy rate
LINK_LOST_S = 0.5  # no telemetry for this long: the link is shown as lost
RATE_WINDOW_S = 1.0
GOOD_RATE_FRACTION = 0.8  # telemetry rate at or above 80 % of nominal counts as good
POOR_LATENCY_MS = 100.0
TEMP_WARN_C = 70.0  # motor temperature levels for colouring (deg C)
TEMP_HOT_C = 85.0

# Safety states the onboard side may report as its policy; the engine's view of each.
_SAFETY_MODES = {"link_loss": FROZEN_MOTION_STOP, FROZEN_FALL: FROZEN_MOTION_STOP, "policy_error": FROZEN_MOTION_STOP}


def reported_mode(policy: str | None) -> str:
    """The engine's ``reported_mode`` for a telemetry ``policy`` string (None: no telemetry).

    ``episodic:<motion>`` -> ``episodic``; a name of ``REPORTED_MODES`` passes through;
    a safety state counts as motion stop; anything else (and no telemetry) as startup.
    """
    if policy is None:
        return "startup"
    if policy.startswith(EPISODIC_PREFIX) or policy == "episodic":
        return "episodic"
    if policy in REPORTED_MODES:
        return policy
    return _SAFETY_MODES.get(policy, "startup")


class TelemetryMonitor:
    """Arrival times of telemetry on the operator's clock: rate and time since the last one.

    ``observe(now)`` per received state message; ``rate_hz(now)`` counts arrivals in the
    last ``window_s`` seconds; ``since_last(now)`` is None before the first message.
    """

    def __init__(self, window_s: float = RATE_WINDOW_S) -> None:
        self.window_s = window_s
        self._arrivals: deque[float] = deque()
        self._last: float | None = None
        self.received = 0

    def observe(self, now: float) -> None:
        self._arrivals.append(now)
        self._last = now if self._last is None else max(self._last, now)
        self.received += 1
        self._trim(now)

    def _trim(self, now: float) -> None:
        while self._arrivals and self._arrivals[0] <= now - self.window_s:
            self._arrivals.popleft()

    def rate_hz(self, now: float) -> float:
        self._trim(now)
        return len(self._arrivals) / self.window_s

    def since_last(self, now: float) -> float | None:
        return None if self._last is None else max(0.0, now - self._last)


@dataclass(frozen=True)
class MotorTemp:
    """One joint's motor temperature (deg C) and its display level: ok, warn or hot."""

    joint: str
    celsius: float
    level: str


@dataclass(frozen=True)
class LinkStatus:
    """Connection stability as the operator sees it.

    ``state``: "waiting" (no telemetry yet), "good", "poor" or "lost". ``telemetry_hz``:
    state messages per second arriving here; ``stability``: that rate over nominal, 0..1.
    ``since_last_s``: seconds since the last telemetry (None: never). ``latency_ms``:
    mean one-way latency of what arrived in the last second (None: unknown). ``dropped``:
    messages this side dropped (bad MAC, malformed, stale). ``onboard_hz``: the rate at
    which the onboard side receives our commands (from its telemetry; None: unknown).
    """

    state: str
    telemetry_hz: float
    stability: float
    since_last_s: float | None
    latency_ms: float | None
    dropped: int
    onboard_hz: float | None
    onboard_dropped: int


@dataclass(frozen=True)
class ClipRow:
    """A playing clip: name, playback time (s), body weight alpha and show weight beta (0..1)."""

    name: str
    time: float
    alpha: float
    beta: float
    released: bool


@dataclass(frozen=True)
class StatusModel:
    """Everything the status panel shows. Units: V, deg C, Hz, ms, s; weights 0..1."""

    link: LinkStatus
    onboard_present: bool
    policy: str  # active policy from telemetry, "-" without telemetry
    mode: str  # the engine's view of the active mode (REPORTED_MODES)
    phase: float | None
    battery_v: float | None
    motor_temps: tuple[MotorTemp, ...]
    faults: tuple[str, ...]
    requested_mode: str
    walking_gain: float | None
    speed_modulation: float | None
    joystick: str
    clips: tuple[ClipRow, ...]
    background: tuple[float, float]
    lamp: float
    audio_level: str
    episodic: str
    input_source: str
    notes: tuple[str, ...] = field(default=())  # recent "ignored" actions, twin child, recording

    @property
    def hottest(self) -> MotorTemp | None:
        return max(self.motor_temps, key=lambda m: m.celsius) if self.motor_temps else None


def temp_level(celsius: float) -> str:
    """ok / warn / hot for a motor temperature in deg C."""
    if not math.isfinite(celsius) or celsius >= TEMP_HOT_C:
        return "hot"
    return "warn" if celsius >= TEMP_WARN_C else "ok"


def link_status(monitor: TelemetryMonitor, now: float, *, latency_ms: float | None = None,
                dropped: int = 0, state: StateMsg | None = None) -> LinkStatus:
    """The link as seen from telemetry arrivals at ``now`` (operator clock, s)."""
    since = monitor.since_last(now)
    rate = monitor.rate_hz(now)
    onboard_hz = onboard_dropped = None
    if state is not None:
        onboard_hz = state.link.get("rate_hz")
        onboard_dropped = sum(int(v) for v in state.link.get("drops", {}).values())
    if since is None:
        label = "waiting"
    elif since > LINK_LOST_S:
        label = "lost"
    elif rate < GOOD_RATE_FRACTION * TELEMETRY_RATE_HZ or (
            latency_ms is not None and latency_ms > POOR_LATENCY_MS):
        label = "poor"
    else:
        label = "good"
    return LinkStatus(label, rate, min(1.0, rate / TELEMETRY_RATE_HZ), since, latency_ms, dropped,
                      onboard_hz, onboard_dropped or 0)


def build_status(state: StateMsg | None, link: LinkStatus, diagnostics: Diagnostics | None, *,
                 requested_mode: str = "stand", onboard_present: bool = False,
                 input_source: str = "", notes: tuple[str, ...] = ()) -> StatusModel:
    """The screen's model from the latest telemetry (None before the first) and engine state.

    Telemetry older than the link-loss limit is still shown (last known values), with the
    link marked lost, and the mode falls back to what the engine assumes without telemetry.
    """
    live = state is not None and link.state != "lost"
    temps: tuple[MotorTemp, ...] = ()
    if state is not None and len(state.motor_temp) == ROBOT.num_joints:
        temps = tuple(MotorTemp(name, float(c), temp_level(float(c)))
                      for name, c in zip(ROBOT.joint_names, state.motor_temp))
    faults = tuple(state.faults) if state is not None else ()
    if state is not None and link.state == "lost" and "link_loss" not in faults:
        faults = (*faults, "telemetry_lost")
    d = diagnostics
    return StatusModel(
        link=link,
        onboard_present=onboard_present,
        policy=state.policy if state is not None else "-",
        mode=reported_mode(state.policy if live else None),
        phase=state.phase if state is not None else None,
        battery_v=state.battery_v if state is not None else None,
        motor_temps=temps,
        faults=faults,
        requested_mode=requested_mode,
        walking_gain=d.velocity_gain if d else None,
        speed_modulation=d.speed_modulation if d else None,
        joystick=d.joystick if d else "off",
        clips=tuple(ClipRow(c.name, c.time, c.alpha, c.beta, c.released) for c in d.clips)
        if d else (),
        background=d.background if d else (0.0, 0.0),
        lamp=d.lamp if d else 0.0,
        audio_level=d.audio_level if d else "",
        episodic=d.episodic if d else "",
        input_source=input_source,
        notes=notes,
    )
