"""Random disturbance forces and torques (paper, disturbance parameters table).

For each (category, body) slot a force and torque, drawn uniformly per
dimension with a random sign, is applied for a random "on" duration, then a
random "off" duration follows. The process runs independently per body and
per environment; ``scale`` implements the training curriculum (0 to 1), and
``set_category_scale`` one category's own ramp on top of it. ``PushLog``
watches one robot's process, to say which pushes came before a fall.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DisturbanceCategory:
    name: str
    bodies: tuple[str, ...]
    force_xy: tuple[float, float]  # N, magnitude per dimension
    force_z: tuple[float, float]
    torque_xy: tuple[float, float]  # N m
    torque_z: tuple[float, float]
    on: tuple[float, float]  # s
    off: tuple[float, float]  # s


SHORT_SMALL = DisturbanceCategory(
    "short_small", ("left_hip_yaw_link", "right_hip_yaw_link", "left_foot", "right_foot"),
    (0.0, 5.0), (0.0, 5.0), (0.0, 0.25), (0.0, 0.25), (0.25, 2.0), (1.0, 3.0))
LONG_SMALL = DisturbanceCategory(
    "long_small", ("torso", "head"),
    (0.0, 5.0), (0.0, 5.0), (0.0, 0.25), (0.0, 0.25), (2.0, 10.0), (1.0, 3.0))
SHORT_LARGE = DisturbanceCategory(
    "short_large", ("torso",),
    (90.0, 150.0), (0.0, 10.0), (0.0, 15.0), (0.0, 15.0), (0.1, 0.1), (12.0, 15.0))

SMALL = (SHORT_SMALL, LONG_SMALL)
ALL = (SHORT_SMALL, LONG_SMALL, SHORT_LARGE)


class DisturbanceProcess:
    """On/off random wrenches for N environments.

    ``wrenches()`` returns (N, B, 6) world-frame [force, torque] per body in
    ``self.bodies`` (the distinct bodies of the categories, in first-seen order).
    """

    def __init__(self, num_envs: int, categories=ALL, rng: np.random.Generator | None = None,
                 scale: float = 1.0):
        self.num_envs = num_envs
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.scale = scale
        self.slots = [(c, b) for c in categories for b in c.bodies]
        self.bodies = list(dict.fromkeys(b for _, b in self.slots))
        self._slot_body = np.array([self.bodies.index(b) for _, b in self.slots], dtype=int)
        S = len(self.slots)
        lo = lambda attr: np.array([getattr(c, attr)[0] for c, _ in self.slots])  # noqa: E731
        hi = lambda attr: np.array([getattr(c, attr)[1] for c, _ in self.slots])  # noqa: E731
        self._wrench_lo = np.stack([lo("force_xy"), lo("force_xy"), lo("force_z"),
                                    lo("torque_xy"), lo("torque_xy"), lo("torque_z")], -1)
        self._wrench_hi = np.stack([hi("force_xy"), hi("force_xy"), hi("force_z"),
                                    hi("torque_xy"), hi("torque_xy"), hi("torque_z")], -1)
        self._on = (lo("on"), hi("on"))
        self._off = (lo("off"), hi("off"))
        self.active = np.zeros((num_envs, S), dtype=bool)
        self.timer = np.zeros((num_envs, S))
        self.wrench = np.zeros((num_envs, S, 6))
        self._slot_scale = np.ones(S)
        self.reset()

    def _category_slots(self, name: str) -> list[int]:
        slots = [i for i, (c, _) in enumerate(self.slots) if c.name == name]
        if not slots:
            raise ValueError(f"no disturbance category {name!r} here; have "
                             f"{', '.join(dict.fromkeys(c.name for c, _ in self.slots))}")
        return slots

    def set_category_scale(self, name: str, value: float) -> None:
        """Scale one category's wrenches (0 to 1) on top of ``scale``."""
        self._slot_scale[self._category_slots(name)] = value

    def category_scale(self, name: str) -> float:
        """The effective scale of one category's wrenches (``scale`` times its own)."""
        return self.scale * float(self._slot_scale[self._category_slots(name)[0]])

    def reset(self, env_ids: np.ndarray | slice | None = None) -> None:
        """All slots off, each at a random point of a random off duration.

        A whole fresh off duration would hold every push back for at least its minimum: the
        large torso push (off 12-15 s) would then never come within a 12 s training episode.
        """
        ids = slice(None) if env_ids is None else env_ids
        n = np.arange(self.num_envs)[ids].size
        self.active[ids] = False
        self.wrench[ids] = 0.0
        off = self.rng.uniform(*self._off, size=(n, len(self.slots)))
        self.timer[ids] = off * self.rng.random((n, len(self.slots)))

    def step(self, dt: float) -> bool:
        """Advance the on/off timers by ``dt``; True when a slot switched (the wrenches changed)."""
        self.timer -= dt
        expired = self.timer <= 0.0
        if not expired.any():
            return False
        turn_on = expired & ~self.active
        turn_off = expired & self.active
        env, slot = np.nonzero(turn_on)
        if env.size:
            mag = self.rng.uniform(self._wrench_lo[slot], self._wrench_hi[slot])
            sign = self.rng.choice([-1.0, 1.0], size=mag.shape)
            self.wrench[env, slot] = mag * sign
            self.timer[env, slot] = self.rng.uniform(self._on[0][slot], self._on[1][slot])
        env, slot = np.nonzero(turn_off)
        if env.size:
            self.wrench[env, slot] = 0.0
            self.timer[env, slot] = self.rng.uniform(self._off[0][slot], self._off[1][slot])
        self.active ^= expired
        return True

    def wrenches(self) -> np.ndarray:
        """(N, B, 6) summed world-frame wrench per body, times the curriculum scales."""
        out = np.zeros((self.num_envs, len(self.bodies), 6))
        np.add.at(out, (slice(None), self._slot_body), self.wrench * self._slot_scale[:, None])
        return out * self.scale


class PushLog:
    """The pushes of a one-robot process as an observer sees them, sampled once per tick.

    Only reads ``disturbances`` (a DisturbanceProcess with num_envs 1, or None): its random
    draws stay untouched, so observing changes nothing. ``recent(t)`` lists the pushes on at
    ``t`` or ended within ``RECENT_S`` before, for a fall's report (sim.evaluate, the soak).
    Sampled at the policy rate, a push is seen to a tick's precision.
    """

    RECENT_S = 1.0

    def __init__(self, disturbances) -> None:
        self.process = disturbances
        slots = disturbances.slots if disturbances is not None else []
        self.names = [(c.name, body) for c, body in slots]
        self.pushes: list[dict | None] = [None] * len(slots)  # the latest push per slot

    def sample(self, t: float) -> None:
        if self.process is None:
            return
        active, wrench = self.process.active[0], self.process.wrench[0]
        for i, on in enumerate(active):
            push = self.pushes[i]
            if on and (push is None or push["ended"] is not None):
                category, body = self.names[i]
                w = wrench[i] * self.process.category_scale(category)
                self.pushes[i] = {"category": category, "body": body, "start": t, "ended": None,
                                  "force_n": round(float(np.linalg.norm(w[:3])), 2),
                                  "torque_nm": round(float(np.linalg.norm(w[3:])), 3),
                                  "force_xyz": [round(float(f), 2) for f in w[:3]]}
            elif not on and push is not None and push["ended"] is None:
                push["ended"] = t

    def recent(self, t: float) -> list[dict]:
        out = []
        for push in self.pushes:
            if push is None or (push["ended"] is not None and t - push["ended"] > self.RECENT_S):
                continue
            end = t if push["ended"] is None else push["ended"]
            out.append({"category": push["category"], "body": push["body"], "force_n": push["force_n"],
                        "torque_nm": push["torque_nm"], "force_xyz": push["force_xyz"],
                        "held_s": round(end - push["start"], 2), "still_on": push["ended"] is None})
        return out
