"""The playback report: what happened while a show played, from telemetry and engine requests.

``ReportBuilder.observe(t, state, requests)`` is called once per tick with the
onboard side's latest ``StateMsg`` (in-process or over Zenoh) and the mode
requests the engine made that tick. ``result()`` gives a JSON-ready dict:

* ``policy_timeline``: ``{from_s, to_s, policy}`` segments of the active
  policy as telemetry reports it (safety states such as ``startup`` included);
* ``falls``: times at which the robot fell;
* ``tracking_error_rad``: per policy, the RMS over joints of setpoint minus
  measured position (``q_des - q``), averaged over that policy's ticks, for
  all joints, legs and neck, and its maximum;
* ``command_latency_s``: per request kind, the time from the engine's request
  until telemetry shows it honoured (``walk_start`` -> ``walk``, ``stand`` and
  ``walk_stop`` -> ``stand``, ``episodic:<m>`` -> ``episodic:<m>``,
  ``motion_stop`` -> ``stopping``/``motion_stop``); requests never honoured are
  listed with their time under ``unhonoured``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from puppet.robot import ROBOT
from puppet.transport.messages import StateMsg
from puppet.control.modes import FROZEN_FALL, is_episodic

HONOUR_TIMEOUT_S = 5.0  # a request not honoured within this long counts as unhonoured
_LEGS = ROBOT.indices("leg")
_NECK = ROBOT.indices("neck")


def honoured(request: str, policy: str) -> bool:
    """Whether telemetry reporting ``policy`` shows that ``request`` took effect."""
    if request == "walk_start":
        return policy == "walk"
    if request in ("stand", "walk_stop"):
        return policy == "stand"
    if request == "motion_stop":
        return policy in ("stopping", "motion_stop")
    if is_episodic(request):
        return policy == request
    return True  # homing and the like have no telemetry form


@dataclass
class _Errors:
    sums: np.ndarray = field(default_factory=lambda: np.zeros(3))
    peak: float = 0.0
    n: int = 0


class ReportBuilder:
    """Accumulates one playback's report (see the module docstring)."""

    def __init__(self) -> None:
        self._timeline: list[list] = []
        self._falls: list[float] = []
        self._errors: dict[str, _Errors] = {}
        self._pending: list[tuple[str, float]] = []
        self._latency: dict[str, list[float]] = {}
        self._unhonoured: list[tuple[float, str]] = []
        self._faults: set[str] = set()
        self._fallen = False
        self.ticks = 0
        self.last_t = 0.0

    def observe(self, t: float, state: StateMsg | None, requests: tuple[str, ...] = ()) -> None:
        """One tick at show time ``t`` (s): the latest telemetry and this tick's requests."""
        self.ticks += 1
        self.last_t = t
        for r in requests:
            if r != "homing":
                self._pending.append((r, t))
        if state is None:
            return
        policy = state.policy
        if self._timeline and self._timeline[-1][2] == policy:
            self._timeline[-1][1] = t
        else:
            if self._timeline:
                self._timeline[-1][1] = t
            self._timeline.append([t, t, policy])
        fallen = policy == FROZEN_FALL or FROZEN_FALL in state.faults
        if fallen and not self._fallen:
            self._falls.append(round(t, 3))
        self._fallen = fallen
        self._faults |= set(state.faults)
        if state.q and state.q_des:
            e = np.asarray(state.q_des) - np.asarray(state.q)
            acc = self._errors.setdefault(policy, _Errors())
            rms = (math.sqrt(float(np.mean(e * e))), math.sqrt(float(np.mean(e[_LEGS] ** 2))),
                   math.sqrt(float(np.mean(e[_NECK] ** 2))))
            acc.sums += rms
            acc.peak = max(acc.peak, rms[0])
            acc.n += 1
        still = []
        for r, t0 in self._pending:
            if honoured(r, policy):
                self._latency.setdefault(r.split(":")[0], []).append(t - t0)
            elif t - t0 > HONOUR_TIMEOUT_S:
                self._unhonoured.append((round(t0, 3), r))
            else:
                still.append((r, t0))
        self._pending = still

    def result(self) -> dict:
        """The report's telemetry part, JSON-ready."""
        unhonoured = self._unhonoured + [(round(t0, 3), r) for r, t0 in self._pending]
        return {
            "policy_timeline": [{"from_s": round(a, 3), "to_s": round(b, 3), "policy": p}
                                for a, b, p in self._timeline],
            "falls": self._falls,
            "faults_seen": sorted(self._faults),
            "tracking_error_rad": {
                p: {"all_rms": round(float(e.sums[0] / e.n), 5),
                    "legs_rms": round(float(e.sums[1] / e.n), 5),
                    "neck_rms": round(float(e.sums[2] / e.n), 5),
                    "all_rms_max": round(e.peak, 5), "ticks": e.n}
                for p, e in self._errors.items() if e.n},
            "command_latency_s": {
                k: {"n": len(v), "mean": round(float(np.mean(v)), 4),
                    "max": round(float(np.max(v)), 4)}
                for k, v in sorted(self._latency.items())},
            "unhonoured_requests": [{"t_s": t, "request": r} for t, r in sorted(unhonoured)],
        }
