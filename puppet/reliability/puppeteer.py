"""A random but valid puppeteer: gamepad frames and screen presses, as an operator makes them.

``RandomPuppeteer(mapping, rng).step(t, policy)`` returns the ``InputFrame``
and the screen buttons for one 50 Hz tick, given the policy the onboard
side last reported. It drives the controls the button map binds -- nothing
is hard-coded to one device -- through *activities* chosen at random with
the robot's state in mind:

=============  =================================================================
activity       what the operator does
=============  =================================================================
sweep          posture and gaze: smooth sine sweeps on a random set of the map's
               axes (sticks, triggers, d-pad pairs), faded in and out
clip           a triggered clip (its binding's short, long or plain press), then
               a sweep while it plays
walk           the walk toggle, then segments of constant stick deflection
               (forward/backward velocity, turn, lateral on the triggers) with
               smooth ramps, the full-velocity-gain hold now and then, the walk
               toggle again to stop
episodic       an episodic motion's binding (trackpad quadrant), then hands off
               until it has ended
motion_stop    the motion-stop binding, a pause
other          one of the remaining bindings (lamp, background, cancel, tuck,
               audio level, sound)
robot_on       whenever telemetry shows startup or motion stop (after a fall: once the
               robot has been picked up and restarted): the
               screen's "robot on", then waiting for the stand policy (again after
               ROBOT_ON_WAIT_S, or at once when the state has changed meanwhile)
=============  =================================================================

The random generator is injected: a seeded one repeats the same session.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from puppet.input.frame import AXES, BUTTONS, PADDLES, InputFrame
from puppet.input.mapping import TOUCH_INPUTS, AxisBinding, Binding, ButtonMap
from puppet.operator.outbox import ROBOT_ON
from puppet.show.timeline import quadrant_touch
from puppet.control.modes import FROZEN_STATES, is_episodic

SHORT_PRESS_S = 0.1
FADE_S = 0.5  # axis sweeps fade in and out over this long; walk segments ramp over it
WEIGHTS = {"sweep": 0.3, "clip": 0.2, "walk": 0.25, "episodic": 0.1, "motion_stop": 0.05,
           "other": 0.1}
FROZEN = FROZEN_STATES
# Walking: the posture axes steer (forward and turn on the left stick, lateral on the triggers).
WALK_AXES = ("posture_pitch", "posture_yaw", "posture_roll")
HANDS_OFF = ("robot_on", "wait", "motion_stop")  # activities that expect a frozen robot
ROBOT_ON_WAIT_S = 15.0  # give the robot-on sequence (homing, resume) this long before pressing again

Axes = Callable[[float], dict[str, float]]  # time since the step began -> intent values


@dataclass
class _Step:
    """One piece of an activity: until ``end`` (s), hold ``held`` and the intents ``axes``."""

    end: float
    held: frozenset[str] = frozenset()
    axes: Axes | None = None
    buttons: tuple[str, ...] = ()
    start: float = 0.0
    wait_for_stand: bool = False  # after ``end``, keep idling until telemetry shows stand


@dataclass
class _Plan:
    name: str
    steps: list[_Step] = field(default_factory=list)


class RandomPuppeteer:
    """Random valid operator input for ``mapping`` (a gamepad map); see the module docstring."""

    def __init__(self, mapping: ButtonMap, rng: np.random.Generator,
                 weights: dict[str, float] | None = None) -> None:
        self.mapping, self.rng = mapping, rng
        self.weights = dict(weights or WEIGHTS)
        unknown = set(self.weights) - set(WEIGHTS)
        if unknown:
            raise ValueError(f"unknown puppeteer activities {sorted(unknown)}; "
                             f"valid: {', '.join(WEIGHTS)}")
        by_action: dict[str, Binding] = {}
        for b in mapping.bindings:
            if b.modifier is None:
                by_action.setdefault(b.action, b)
        self._by_action = by_action
        self._clip_bindings = [b for a, b in by_action.items() if a.startswith("clip:")]
        self._episodic_bindings = [b for a, b in by_action.items() if is_episodic(a)]
        others = ("lamp_toggle", "background_on", "cancel", "tuck", "audio_level")
        self._other_bindings = [b for a, b in by_action.items()
                        if a in others or a.startswith("audio:")]
        self._axes = {a.intent: a for a in mapping.axes}
        self.plan = _Plan("idle")
        self.activities: Counter[str] = Counter()
        self._last_robot_on: tuple[float, str | None] = (-math.inf, None)  # (t, policy then)

    # -- the tick ---------------------------------------------------------------------------
    @property
    def activity(self) -> str:
        return self.plan.name

    def step(self, t: float, policy: str | None) -> tuple[InputFrame, tuple[str, ...]]:
        """The frame and screen buttons at ``t`` (s) with the reported ``policy`` (None: none)."""
        steps = self.plan.steps
        frozen = policy is None or policy in FROZEN
        if not frozen:
            self._last_robot_on = (-math.inf, None)  # running again: the next stop gets a press
        if frozen and (self.plan.name not in HANDS_OFF or (
                self.plan.name == "robot_on" and policy != self._last_robot_on[1])):
            steps.clear()  # the robot stopped, fell or restarted under this activity: abandon it
        while steps and t >= steps[0].end and not (steps[0].wait_for_stand and policy != "stand"
                                                    and t < steps[0].end + ROBOT_ON_WAIT_S):
            steps.pop(0)
            if steps:
                steps[0].start = t
                steps[0].end += t
        if not steps:
            self.plan = self._choose(t, policy)
            steps = self.plan.steps
            steps[0].start = t
            steps[0].end += t
            self.activities[self.plan.name] += 1
        s = steps[0]
        buttons, s.buttons = s.buttons, ()
        held, axes = set(s.held), {}
        if s.axes is not None:
            self._apply_axes(s.axes(t - s.start), held, axes)
        frame = InputFrame(
            t=t, axes=axes,
            buttons=frozenset(h for h in held if h in BUTTONS),
            paddles=frozenset(h for h in held if h in PADDLES),
            touches=tuple(quadrant_touch(h) for h in sorted(held) if h in TOUCH_INPUTS),
            source="soak")
        return frame, buttons

    def _apply_axes(self, intents: dict[str, float], held: set[str], axes: dict[str, float]) -> None:
        for intent, value in intents.items():
            binding: AxisBinding = self._axes[intent]
            value = float(np.clip(value, -1.0, 1.0))
            if binding.input is not None:
                axes[binding.input] = value
                continue
            for name, part in ((binding.positive, max(value, 0.0)), (binding.negative,
                                                                     max(-value, 0.0))):
                if name is None:
                    continue
                if name in AXES:
                    axes[name] = part
                elif part > 0.5:
                    held.add(name)

    # -- choosing what to do ------------------------------------------------------------------
    def _choose(self, t: float, policy: str | None) -> _Plan:
        if policy == "fall":  # lying down: wait to be picked up (the soak resets the twin)
            return _Plan("wait", [_Step(0.5)])
        if policy is None or policy in FROZEN:
            last_t, last_policy = self._last_robot_on
            if t - last_t >= ROBOT_ON_WAIT_S or policy != last_policy:
                self._last_robot_on = (t, policy)
                return _Plan("robot_on", [_Step(0.02, buttons=(ROBOT_ON,)),
                                          _Step(1.0, wait_for_stand=True)])
            return _Plan("wait", [_Step(0.5)])
        if policy == "walk":  # left over (the stop request still waits for double support)
            return _Plan("walk_stop", [*self._press(self._by_action.get("walk_toggle")),
                                       _Step(1.5)])
        if policy != "stand":  # episodic, stopping, link loss: hands off
            return _Plan("wait", [_Step(0.5)])
        names = [n for n in self.weights if self._possible(n)]
        p = np.array([self.weights[n] for n in names], dtype=float)
        name = names[int(self.rng.choice(len(names), p=p / p.sum()))]
        return _Plan(name, getattr(self, "_" + name)())

    def _possible(self, name: str) -> bool:
        return {"clip": bool(self._clip_bindings), "episodic": bool(self._episodic_bindings),
                "walk": "walk_toggle" in self._by_action,
                "motion_stop": "motion_stop" in self._by_action,
                "other": bool(self._other_bindings)}.get(name, True) and self.weights[name] > 0

    def _press(self, binding: Binding | None) -> list[_Step]:
        """A press of ``binding``'s input as its ``when`` needs, then a release."""
        if binding is None:
            return [_Step(0.1)]
        length = binding.long_s + 0.2 if binding.when == "long" else SHORT_PRESS_S
        return [_Step(length, held=frozenset({binding.input})), _Step(0.1)]

    def _pick(self, options: list[Binding]) -> Binding:
        return options[int(self.rng.integers(len(options)))]

    def _sweeper(self, duration: float) -> Axes:
        rng = self.rng
        intents = [i for i in self._axes if rng.random() < 0.6] or list(self._axes)[:1]
        params = {i: (rng.uniform(0.3, 1.0), rng.uniform(0.1, 0.6), rng.uniform(0, 2 * math.pi))
                  for i in intents}

        def axes(s: float) -> dict[str, float]:
            env = min(1.0, s / FADE_S, max(0.0, (duration - s) / FADE_S))
            return {i: env * a * math.sin(2 * math.pi * f * s + ph) for i, (a, f, ph) in
                    params.items()}
        return axes

    def _sweep(self) -> list[_Step]:
        d = float(self.rng.uniform(3.0, 10.0))
        return [_Step(d, axes=self._sweeper(d))]

    def _clip(self) -> list[_Step]:
        d = float(self.rng.uniform(2.0, 5.0))
        return [*self._press(self._pick(self._clip_bindings)), _Step(d, axes=self._sweeper(d))]

    def _walk(self) -> list[_Step]:
        rng = self.rng
        toggle = self._by_action["walk_toggle"]
        gain = self._by_action.get("velocity_gain_full")
        steps = [*self._press(toggle), _Step(0.6)]
        previous = {i: 0.0 for i in WALK_AXES if i in self._axes}
        for _ in range(int(rng.integers(1, 5))):
            target = {"posture_pitch": rng.uniform(-0.5, 1.0), "posture_yaw": rng.uniform(-1, 1)
                      if rng.random() < 0.7 else 0.0,
                      "posture_roll": rng.uniform(-1, 1) if rng.random() < 0.3 else 0.0}
            target = {k: float(v) for k, v in target.items() if k in previous}
            d = float(rng.uniform(2.0, 6.0))
            held = frozenset({gain.input}) if gain is not None and rng.random() < 0.3 else \
                frozenset()
            steps.append(_Step(d, held=held, axes=_ramp(dict(previous), target)))
            previous = target
        steps.append(_Step(FADE_S + 0.1, axes=_ramp(previous, {k: 0.0 for k in previous})))
        steps += [*self._press(toggle), _Step(1.5)]
        return steps

    def _episodic(self) -> list[_Step]:
        return [*self._press(self._pick(self._episodic_bindings)), _Step(1.0, wait_for_stand=True)]

    def _motion_stop(self) -> list[_Step]:
        return [*self._press(self._by_action["motion_stop"]), _Step(float(self.rng.uniform(1, 3)))]

    def _other(self) -> list[_Step]:
        return [*self._press(self._pick(self._other_bindings)), _Step(float(self.rng.uniform(0.5, 2)))]


def _ramp(start: dict[str, float], end: dict[str, float]) -> Axes:
    """Intents moving linearly from ``start`` to ``end`` over FADE_S, then held."""
    def axes(s: float) -> dict[str, float]:
        w = min(1.0, s / FADE_S)
        return {k: (1 - w) * start.get(k, 0.0) + w * v for k, v in end.items()}
    return axes
