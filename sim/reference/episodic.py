"""Episodic references f_epis(start frame, phase): keyframed motions from sim/motions/*.yaml.

A motion file keys a few channels over its duration, as offsets from the
nominal standing pose (``StandingReference`` at the default command), in the
start path frame:

- ``torso``: x, y, z (m), roll, pitch, yaw (rad). The torso's xy offset turns
  with its yaw about the start frame's origin, so a yaw of pi faces backwards.
- ``left_foot`` / ``right_foot``: x, y, z (m), yaw (rad) of the ankle; the
  nominal stance is likewise turned by the foot's yaw. A foot touches the
  ground (contact) exactly where its z offset is zero.
- ``neck``: offsets of the neck joints (rad). Leg joints come from the IK.

Channels are monotone cubic curves through their keys (``splines``), zero at
t = 0. The last key must bring every channel back to zero except a consistent
end path frame (torso and feet x, y, yaw equal), so the standing policy can
take over. ``flight: [t0, t1]`` makes the torso height fall freely between two
keys (a real flight phase). ``reward_boosts`` list the paper's extra reward
weights between phi_start and phi_end.

The motion is sampled densely once on load into a phase table (``tables``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from sim.reference.pose import PoseSolver, PoseTargets
from puppet.control.rotations import (angular_velocity, euler_zyx, matrix_to_quat, quat_to_matrix,
                                   rot_axis)
from sim.reference.splines import GRAVITY, Curve
from sim.reference.standing import StandingReference
from sim.reference.state import RefState
from puppet.control.modes import EPISODIC_MOTIONS
from sim.envs.rewards import WEIGHTS
from sim.reference.tables import Axis, build_table

MOTIONS_DIR = Path(__file__).resolve().parents[1] / "motions"
MOTION_IDS = EPISODIC_MOTIONS  # the operator's trackpad motions, one file each
REWARD_TERMS = tuple(WEIGHTS)  # boost windows name terms of the reward table
_GROUPS = {"torso": ("x", "y", "z", "roll", "pitch", "yaw"),
           "left_foot": ("x", "y", "z", "yaw"), "right_foot": ("x", "y", "z", "yaw")}
CONTACT_HEIGHT = 1e-4  # m, a foot whose height offset is below this is on the ground
SAMPLE_RATE = 200.0  # Hz, table density


class MotionFileError(ValueError):
    """A motion file is malformed; the message names the file, the field and the reason."""


@dataclass(frozen=True)
class BoostWindow:
    """Extra reward weight on ``terms`` for phi_start < phase < phi_end (paper, App. A)."""

    phi_start: float
    phi_end: float
    terms: tuple[str, ...]
    extra_weight: float


def key_curve(points: list[tuple[float, float]], ballistic: list[tuple[float, float]] = ()
              ) -> Curve:
    """One channel's curve through its keys [(t, value)], from 0 at t = 0 as every channel
    starts. Raises ValueError on keys out of order or a bad ballistic interval."""
    times = np.array([0.0] + [t for t, _ in points])
    values = np.array([0.0] + [v for _, v in points])
    return Curve(times, values, ballistic, GRAVITY)


def available() -> tuple[str, ...]:
    """Motion ids with a file in sim/motions/."""
    return tuple(sorted(p.stem for p in MOTIONS_DIR.glob("*.yaml")))


class EpisodicMotion:
    """One keyframed motion. ``evaluate(start_frame (N, 3), phase (N,)) -> RefState``."""

    def __init__(self, name: str, duration: float, curves: dict[str, Curve],
                 boosts: tuple[BoostWindow, ...], standing: StandingReference, source: str,
                 description: str = ""):
        self.name, self.duration, self.curves, self.boosts = name, duration, curves, boosts
        self.description = description
        self.source = source
        self.standing = standing
        self.solver: PoseSolver = standing.solver
        nominal = standing.evaluate(np.zeros((1, 3)), _default_stand())
        self.nominal = nominal  # the standing pose every motion starts and ends in
        self._torso0 = nominal.torso_pos[0]
        self._neck0 = nominal.q[0, self.solver.kin.neck_columns]
        n = int(np.ceil(duration * SAMPLE_RATE)) + 1
        self.table = build_table((Axis("phase", 0.0, 1.0, n),), self._sample, chunk=n,
                                 label=f"motion {name}")

    # -- loading ---------------------------------------------------------------------------
    @classmethod
    def load(cls, name: str, standing: StandingReference | None = None,
             motions_dir: Path | str = MOTIONS_DIR) -> "EpisodicMotion":
        path = Path(motions_dir) / f"{name}.yaml"
        if not path.is_file():
            valid = ", ".join(sorted(p.stem for p in Path(motions_dir).glob("*.yaml")))
            raise FileNotFoundError(f"{path}: no motion {name!r}; valid: {valid}")
        doc = yaml.safe_load(path.read_text())
        standing = standing if standing is not None else StandingReference()
        neck_names = tuple(standing.kin.robot.joint_names[i] for i in standing.kin.neck_columns)
        duration, keys, flight, boosts = _parse(path, doc, neck_names)
        curves = {}
        for channel, points in keys.items():
            ballistic = [tuple(flight)] if flight and channel == "torso.z" else []
            try:
                curves[channel] = key_curve(points, ballistic)
            except ValueError as exc:
                raise MotionFileError(f"{path}: channel {channel!r}: {exc}") from None
        _check_end(path, curves, duration)
        return cls(name, duration, curves, boosts, standing, str(path),
                   str(doc.get("description", "")))

    # -- evaluation ------------------------------------------------------------------------
    def channel(self, name: str, t: np.ndarray) -> np.ndarray:
        curve = self.curves.get(name)
        return curve(t) if curve is not None else np.zeros_like(t)

    @property
    def end_frame(self) -> np.ndarray:
        """(3,) the path frame (x, y, yaw) at the end, relative to the start frame."""
        end = np.array([self.duration])
        yaw = self.channel("torso.yaw", end)[0]
        xy = rot_axis(2, yaw)[:2, :2] @ np.array([self.channel("torso.x", end)[0],
                                                  self.channel("torso.y", end)[0]])
        return np.array([xy[0], xy[1], yaw])

    def _targets(self, t: np.ndarray) -> tuple[PoseTargets, np.ndarray]:
        n = t.shape[0]
        c = lambda k: self.channel(k, t)  # noqa: E731
        yaw = c("torso.yaw")
        Rz = rot_axis(2, yaw)[:, :2, :2]
        xy = Rz @ (self._torso0[:2] + np.stack([c("torso.x"), c("torso.y")], -1))[..., None]
        torso_pos = np.concatenate([xy[..., 0], (self._torso0[2] + c("torso.z"))[:, None]], -1)
        torso_R = euler_zyx(c("torso.roll"), c("torso.pitch"), yaw)
        ankle = np.zeros((n, 2, 3))
        foot_x = np.zeros((n, 2, 3))
        lift = np.zeros((n, 2))
        for side, foot in enumerate(("left_foot", "right_foot")):
            fyaw = c(f"{foot}.yaw")
            off = self.standing.stance[side] + np.stack([c(f"{foot}.x"), c(f"{foot}.y")], -1)
            ankle[:, side, :2] = (rot_axis(2, fyaw)[:, :2, :2] @ off[..., None])[..., 0]
            lift[:, side] = c(f"{foot}.z")
            ankle[:, side, 2] = self.standing.ankle_height + lift[:, side]
            foot_x[:, side] = np.stack([np.cos(fyaw), np.sin(fyaw), np.zeros(n)], -1)
        head = np.zeros(n)  # unused: the neck is keyed in joint space
        return PoseTargets(torso_pos, torso_R, ankle, foot_x, head,
                           np.broadcast_to(np.eye(3), (n, 3, 3))), lift

    def _pose(self, t: np.ndarray) -> tuple[PoseTargets, np.ndarray, np.ndarray]:
        targets, lift = self._targets(t)
        kin = self.solver.kin
        q = np.zeros((t.shape[0], kin.robot.num_joints))
        self.solver.legs(targets, q)
        neck = kin.neck_columns
        names = kin.robot.joint_names
        q[:, neck] = self._neck0 + np.stack([self.channel(f"neck.{names[j]}", t) for j in neck], -1)
        q = np.clip(q, kin.robot.lower, kin.robot.upper)
        return targets, q, lift < CONTACT_HEIGHT

    def _sample(self, phase: np.ndarray) -> np.ndarray:
        """Table features at phases (M, 1): the pose relative to the start frame."""
        t = phase[:, 0] * self.duration
        target, q, contact = self._pose(t)
        h = 1e-5  # s
        (tm, qm, _), (tp, qp, _) = self._pose(t - h), self._pose(t + h)
        # At the ends the curves are held: one-sided there, which is right (the motion rests).
        span = (np.minimum(t + h, self.duration) - np.maximum(t - h, 0.0))[:, None]
        return np.concatenate([
            target.torso_pos, matrix_to_quat(target.torso_R),
            (tp.torso_pos - tm.torso_pos) / span, angular_velocity(tm.torso_R, tp.torso_R, span),
            q, (qp - qm) / span, contact.astype(float)], axis=-1)

    def evaluate(self, start_frame: np.ndarray, phase: np.ndarray) -> RefState:
        """The reference at ``phase`` (N,) in [0, 1] for motions started at ``start_frame``
        (N, 3) = world (x, y, yaw)."""
        start_frame = np.asarray(start_frame, dtype=float).reshape(-1, 3)
        phase = np.clip(np.asarray(phase, dtype=float).reshape(-1), 0.0, 1.0)
        v = self.table.lookup(phase[:, None])
        J = self.solver.kin.robot.num_joints
        pos, quat, lin, ang = v[:, 0:3], v[:, 3:7], v[:, 7:10], v[:, 10:13]
        q, qdot, contact = v[:, 13:13 + J], v[:, 13 + J:13 + 2 * J], v[:, 13 + 2 * J:]
        Rz = rot_axis(2, start_frame[:, 2])
        shift = np.concatenate([start_frame[:, :2], np.zeros((len(phase), 1))], -1)
        apply = lambda x: (Rz @ x[..., None])[..., 0]  # noqa: E731
        return RefState(torso_pos=apply(pos) + shift,
                        torso_quat=matrix_to_quat(Rz @ quat_to_matrix(quat)),
                        torso_linvel=apply(lin), torso_angvel=apply(ang), q=q, qdot=qdot,
                        contact=contact > 0.5)

    @property
    def phase_rate(self) -> float:
        """Phase units per second (1 / duration)."""
        return 1.0 / self.duration

    def extra_weights(self, phase: np.ndarray) -> dict[str, np.ndarray]:
        """{reward term: (N,) extra weight} active at ``phase`` (N,); absent terms get none."""
        phase = np.asarray(phase, dtype=float)
        out: dict[str, np.ndarray] = {}
        for b in self.boosts:
            on = (phase > b.phi_start) & (phase < b.phi_end)
            for term in b.terms:
                out[term] = out.get(term, np.zeros_like(phase)) + on * b.extra_weight
        return out


def _default_stand() -> np.ndarray:
    from puppet.control.commands import StandCommand
    return StandCommand().to_array()[None]


def _number(path: Path, where: str, value, lo: float = -np.inf, hi: float = np.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise MotionFileError(f"{path}: {where}: expected a number, got {value!r}")
    if not lo <= value <= hi:
        raise MotionFileError(f"{path}: {where}: {value} outside [{lo}, {hi}]")
    return float(value)


def _parse(path: Path, doc, neck_names: tuple[str, ...]):
    if not isinstance(doc, dict):
        raise MotionFileError(f"{path}: expected a mapping at the top level")
    unknown = set(doc) - {"duration", "description", "keys", "flight", "reward_boosts"}
    if unknown:
        raise MotionFileError(f"{path}: unknown field(s) {sorted(unknown)}; valid: duration, "
                              "description, keys, flight, reward_boosts")
    duration = _number(path, "field 'duration'", doc.get("duration"), 0.5, 10.0)
    groups = {**_GROUPS, "neck": neck_names}
    keys: dict[str, list[tuple[float, float]]] = {}
    if not isinstance(doc.get("keys"), list) or not doc["keys"]:
        raise MotionFileError(f"{path}: field 'keys': expected a non-empty list")
    last = 0.0
    for i, key in enumerate(doc["keys"]):
        where = f"keys[{i}]"
        if not isinstance(key, dict) or "t" not in key:
            raise MotionFileError(f"{path}: {where}: expected a mapping with a time 't'")
        t = _number(path, f"{where}.t", key["t"], 0.0, duration)
        if t <= last:
            raise MotionFileError(f"{path}: {where}.t: {t} must come after {last} (t=0 is "
                                  "the standing pose)")
        last = t
        for group, channels in key.items():
            if group == "t":
                continue
            if group not in groups:
                raise MotionFileError(f"{path}: {where}: unknown group {group!r}; valid: "
                                      f"{', '.join(groups)}")
            if not isinstance(channels, dict):
                raise MotionFileError(f"{path}: {where}.{group}: expected a mapping")
            for ch, value in channels.items():
                if ch not in groups[group]:
                    raise MotionFileError(f"{path}: {where}.{group}: unknown channel {ch!r}; "
                                          f"valid: {', '.join(groups[group])}")
                keys.setdefault(f"{group}.{ch}", []).append(
                    (t, _number(path, f"{where}.{group}.{ch}", value)))
    flight = doc.get("flight")
    if flight is not None:
        if not (isinstance(flight, list) and len(flight) == 2):
            raise MotionFileError(f"{path}: field 'flight': expected [t_takeoff, t_landing]")
        flight = [_number(path, "field 'flight'", f, 0.0, duration) for f in flight]
        times = [t for t, _ in keys.get("torso.z", [])]
        if not all(any(np.isclose(f, t) for t in times) for f in flight):
            raise MotionFileError(f"{path}: field 'flight': take-off and landing need torso.z keys")
    boosts = []
    for i, b in enumerate(doc.get("reward_boosts") or []):
        where = f"reward_boosts[{i}]"
        try:
            terms = tuple(b["terms"])
            window = BoostWindow(_number(path, f"{where}.phi_start", b["phi_start"], 0, 1),
                                 _number(path, f"{where}.phi_end", b["phi_end"], 0, 1), terms,
                                 _number(path, f"{where}.extra_weight", b["extra_weight"]))
        except (KeyError, TypeError):
            raise MotionFileError(f"{path}: {where}: needs phi_start, phi_end, terms, "
                                  "extra_weight") from None
        bad = [x for x in terms if x not in REWARD_TERMS]
        if bad:
            raise MotionFileError(f"{path}: {where}.terms: unknown {bad}; valid: "
                                  f"{', '.join(REWARD_TERMS)}")
        boosts.append(window)
    return duration, keys, flight, tuple(boosts)


def _check_end(path: Path, curves: dict[str, Curve], duration: float) -> None:
    """Every channel ends at rest in the standing pose relative to one end path frame."""
    end = {name: float(c(np.array([duration]))[0]) for name, c in curves.items()}
    for name, value in end.items():
        kind = name.split(".")[1]
        if kind in ("x", "y", "yaw"):
            continue
        if abs(value) > 1e-9:
            raise MotionFileError(f"{path}: channel {name!r} ends at {value}, not 0: motions "
                                  "end in the standing pose")
    for kind in ("yaw", "x", "y"):
        values = {g: end.get(f"{g}.{kind}", 0.0) for g in _GROUPS}
        if max(values.values()) - min(values.values()) > 1e-9:
            raise MotionFileError(f"{path}: torso and feet end with different {kind} "
                                  f"{values}: they must agree on the end path frame")
