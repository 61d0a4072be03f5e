"""A turn on the spot that steps as the walk does, written as a motion file's keys.

The legs have no ankle roll, so a slow single support tips this robot toward the
swing side (docs/reference_motions.md, Single support on this robot). The walk
steps dynamically instead, and so does this turn: short steps alternating with
the walk's timing, step height and torso height (the gait file's sample for the
turn's mean yaw rate), the feet leapfrogging around the start frame's origin in
equal yaw increments with a last step that closes the stance, and the centre of
mass on the linear-inverted-pendulum trajectory through the footsteps' zero-moment
points. That trajectory is the pendulum's boundary-value solution: at rest over
the standing CoM at both ends, so it starts its sway before the first lift as the
walk's periodic plan does in every cycle.

    python -m sim.reference.turn_in_place --out sim/motions/spin.yaml

writes the spin (a half turn, nine steps). The torso is keyed every ``KEY_DT``,
so the motion file's monotone cubics reproduce the plan; the feet are keyed at
their lift-offs, apexes and touch-downs, and the plan uses the curves the file
gives them. The poses go through the same IK as every motion
(``EpisodicMotion``), with the torso placed so the pose's CoM follows the plan.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from puppet.control.commands import StandCommand
from puppet.control.rotations import euler_zyx, quat_to_matrix, rot_axis
from sim.reference.gait import DEFAULT_GAIT, GaitSamples
from sim.reference.pose import PoseSolver, PoseTargets
from sim.reference.episodic import key_curve
from sim.reference.splines import GRAVITY
from sim.reference.standing import StandingReference
from sim.reference.walk_plan import min_jerk

KEY_DT = 0.02  # s, the torso's key spacing (event times are multiples of it)
PLAN_DT = 0.005  # s, the pendulum's grid
LEFT, RIGHT = 0, 1


@dataclass(frozen=True)
class TurnSpec:
    """What to turn and how: ``steps`` - 1 equal yaw increments, then a closing step."""

    turn: float = np.pi  # rad, left positive
    steps: int = 9
    swing: float = 0.20  # s (its middle, the lift's apex, on a key)
    double_support: float = 0.06  # s
    lead_in: float = 0.5  # s standing before the first lift (the sway starts in it)
    settle: float = 0.6  # s standing after the last touch-down

    @property
    def description(self) -> str:
        turn = "half turn" if np.isclose(abs(self.turn), np.pi) else f"{np.degrees(abs(self.turn)):.0f} degree turn"
        side = "left" if self.turn >= 0 else "right"
        return f"{turn} to the {side} on the spot in {self.steps} quick steps, as the walk turns"

    @property
    def step_time(self) -> float:
        return self.swing + self.double_support

    @property
    def duration(self) -> float:
        return self.lead_in + self.steps * self.step_time + self.settle

    def check(self) -> None:
        for name in ("swing", "double_support", "lead_in", "settle"):
            value = getattr(self, name)
            if value <= 0 or abs(value / KEY_DT - round(value / KEY_DT)) > 1e-9:
                raise ValueError(f"{name}: {value} s must be a positive multiple of {KEY_DT} s")
        if self.steps < 2:
            raise ValueError(f"steps: {self.steps}: a turn needs at least two steps")


@dataclass
class FootPlan:
    """Per time sample: ankle xy (N, 2, 2), yaw (N, 2), lift (N, 2) and the stance weight on
    the left foot for the zero-moment point (N,)."""

    xy: np.ndarray
    yaw: np.ndarray
    lift: np.ndarray
    left_weight: np.ndarray


class TurnInPlace:
    """Plans the turn of ``spec`` and turns it into motion-file keys."""

    def __init__(self, spec: TurnSpec = TurnSpec(), standing: StandingReference | None = None,
                 gait: GaitSamples | None = None):
        spec.check()
        self.spec = spec
        self.standing = standing if standing is not None else StandingReference()
        self.kin = self.standing.kin
        self.solver = PoseSolver(self.kin)
        gait = gait if gait is not None else GaitSamples.load(DEFAULT_GAIT)
        mean_rate = spec.turn / (spec.steps * spec.step_time)
        p = gait.params(np.array([[0.0, 0.0, mean_rate]]))
        self.step_height = float(p.step_height[0])
        self.torso_drop = float(self.kin.robot.nominal_torso_height - p.torso_height[0])
        self.torso_roll = float(p.torso_roll[0])  # rad, over the stance foot
        nominal = self.standing.evaluate(np.zeros((1, 3)), StandCommand().to_array()[None])
        self.torso0 = nominal.torso_pos[0]
        self.q0 = nominal.q[0]
        self.com0 = self.kin.com(nominal.torso_pos, quat_to_matrix(nominal.torso_quat), nominal.q)[0]

    # -- plan --------------------------------------------------------------------------------
    def step_yaws(self) -> np.ndarray:
        """(steps,) the yaw each step lands at: equal increments, the last one closing."""
        s = self.spec
        yaws = s.turn * np.arange(1, s.steps) / (s.steps - 1)
        return np.append(yaws, s.turn)

    def first_foot(self) -> int:
        return LEFT if self.spec.turn >= 0 else RIGHT  # step into the turn

    def step_times(self) -> np.ndarray:
        """(steps,) lift-off times; each swing lasts ``spec.swing``."""
        s = self.spec
        return s.lead_in + np.arange(s.steps) * s.step_time

    def foot_keys(self) -> dict[str, list[tuple[float, float]]]:
        """Keys of the feet channels: per step the swing foot's yaw at lift-off and touch-down
        and its height at lift-off, apex and touch-down. A foot keeps the nominal stance turned
        by its yaw (x, y offsets stay zero), so it swings on an arc about the start frame's
        origin; the monotone cubics make each swing a smooth step (zero speed at both ends)."""
        s = self.spec
        keys: dict[str, list[tuple[float, float]]] = {}
        yaw = [0.0, 0.0]
        foot = self.first_foot()
        for t0, land in zip(self.step_times(), self.step_yaws()):
            name = ("left_foot", "right_foot")[foot]
            t1 = t0 + s.swing
            keys.setdefault(f"{name}.yaw", []).extend([(t0, yaw[foot]), (t1, float(land))])
            keys.setdefault(f"{name}.z", []).extend(
                [(t0, 0.0), (t0 + 0.5 * s.swing, self.step_height), (t1, 0.0)])
            yaw[foot] = float(land)
            foot = 1 - foot
        return keys

    def feet(self, t: np.ndarray) -> FootPlan:
        """The feet as the motion file's curves give them, and the stance weight."""
        s = self.spec
        curves = {name: key_curve(points) for name, points in self.foot_keys().items()}
        n = t.shape[0]
        yaw = np.stack([curves[f"{f}.yaw"](t) for f in ("left_foot", "right_foot")], -1)
        lift = np.stack([curves[f"{f}.z"](t) for f in ("left_foot", "right_foot")], -1)
        xy = np.stack([rot_axis(2, yaw[:, side])[:, :2, :2] @ self.standing.stance[side]
                       for side in (LEFT, RIGHT)], 1)
        # The stance weight on the left foot: 0.5 at rest, 0 or 1 in single support, moving
        # linearly in each double support (and onto the first stance foot before the first lift).
        w = np.full(n, 0.5)
        foot = self.first_foot()
        ds = s.double_support

        def ramp(a: float, w0: float, w1: float) -> None:  # from w0 at a to w1 at a + ds, held
            on = t >= a
            w[on] = w0 + (w1 - w0) * np.clip((t[on] - a) / ds, 0.0, 1.0)

        ramp(s.lead_in - ds, 0.5, float(foot == RIGHT))
        for i, t0 in enumerate(self.step_times()):
            stance = float(foot == RIGHT)  # the weight on the left foot while this foot swings
            ramp(t0 + s.swing, stance, 0.5 if i == s.steps - 1 else 1.0 - stance)
            foot = 1 - foot
        return FootPlan(xy, yaw, lift, w)

    def zmp(self, f: FootPlan) -> np.ndarray:
        """(N, 2) the zero-moment point: a stance sole's centre, the standing CoM at rest."""
        centre = np.zeros(f.xy.shape)
        for side in (LEFT, RIGHT):
            R = rot_axis(2, f.yaw[:, side])[:, :2, :2]
            centre[:, side] = f.xy[:, side] + R @ self.standing.support_centre
        w = f.left_weight[:, None]
        p = w * centre[:, LEFT] + (1 - w) * centre[:, RIGHT]
        # At rest (weight between the feet) the ZMP is the standing CoM of that stance.
        rest_yaw = 0.5 * (f.yaw[:, LEFT] + f.yaw[:, RIGHT])
        rest = (rot_axis(2, rest_yaw)[:, :2, :2] @ self.com0[:2])
        between = 1.0 - 2.0 * np.abs(f.left_weight - 0.5)  # 1 at rest, 0 on one foot
        return between[:, None] * rest + (1 - between[:, None]) * p

    def pendulum(self, t: np.ndarray, zmp: np.ndarray) -> np.ndarray:
        """(N, D) the pendulum c'' = (g / z) (c - p) driven by ``zmp`` (N, D), held at p at both
        ends: the CoM plan, and a zero-phase smoothing (about 0.16 s) of the torso's roll and
        yaw, which then ease in and out as the CoM does."""
        z = self.com0[2] - self.torso_drop
        k = GRAVITY / z * PLAN_DT ** 2
        n = t.shape[0]
        A = np.zeros((n, n))
        A[np.arange(1, n - 1), np.arange(0, n - 2)] = 1.0
        A[np.arange(1, n - 1), np.arange(1, n - 1)] = -2.0 - k
        A[np.arange(1, n - 1), np.arange(2, n)] = 1.0
        A[0, 0] = A[-1, -1] = 1.0
        b = -k * zmp
        b[0], b[-1] = zmp[0], zmp[-1]
        return np.linalg.solve(A, b)

    # -- poses -------------------------------------------------------------------------------
    def targets(self, t: np.ndarray, f: FootPlan, com: np.ndarray
                ) -> tuple[PoseTargets, np.ndarray, np.ndarray]:
        """Pose targets with a first guess of the torso position, and the torso's roll and yaw:
        it faces between the feet and leans over the stance foot as the walk does."""
        n = t.shape[0]
        s = self.spec
        end = s.duration - s.settle
        down = _smooth(t / s.lead_in) * (1 - _smooth((t - end) / s.settle))
        z = self.torso0[2] - self.torso_drop * down
        # Face between the feet and lean over the stance foot as the walk does.
        between = 0.5 * (f.yaw[:, LEFT] + f.yaw[:, RIGHT])
        lean = self.torso_roll * (1.0 - 2.0 * f.left_weight)
        roll, yaw = self.pendulum(t, np.stack([lean, between], -1)).T
        R = euler_zyx(roll, np.zeros(n), yaw)
        guess = com - (rot_axis(2, yaw)[:, :2, :2] @ (self.com0[:2] - self.torso0[:2]))
        ankle = np.concatenate([f.xy, (self.standing.ankle_height + f.lift)[..., None]], -1)
        foot_x = np.stack([np.cos(f.yaw), np.sin(f.yaw), np.zeros_like(f.yaw)], -1)
        head = np.zeros(n)
        targets = PoseTargets(np.concatenate([guess, z[:, None]], -1), R, ankle, foot_x, head,
                              np.broadcast_to(np.eye(3), (n, 3, 3)))
        return targets, roll, yaw

    def pose(self, targets: PoseTargets, com: np.ndarray, iterations: int = 6) -> np.ndarray:
        """Shift the torso (in place) so the pose's CoM lies over ``com``; the neck stays at
        the standing pose's, as the motion file leaves it. Returns the joint angles."""
        return self.solver.balance(targets, com, iterations, tol=0.0, neck=self.q0[self.kin.neck_columns])[0]

    # -- keys --------------------------------------------------------------------------------
    def plan(self) -> dict:
        """Everything planned on the pendulum's grid: t, feet, zmp, com, targets, q, roll, yaw."""
        t = np.arange(int(round(self.spec.duration / PLAN_DT)) + 1) * PLAN_DT
        f = self.feet(t)
        p = self.zmp(f)
        c = self.pendulum(t, p)
        targets, roll, yaw = self.targets(t, f, c)
        q = self.pose(targets, c)
        return {"t": t, "feet": f, "zmp": p, "com": c, "targets": targets, "q": q, "roll": roll,
                "yaw": yaw}

    def keys(self) -> list[dict]:
        """The motion file's keys, offsets from the standing pose as ``EpisodicMotion`` reads
        them: the torso every ``KEY_DT`` (the last key exactly at rest, turned by the turn),
        the feet at their lift-offs, apexes and touch-downs."""
        plan = self.plan()
        t, tg, yaw, roll = plan["t"], plan["targets"], plan["yaw"], plan["roll"]
        every = int(round(KEY_DT / PLAN_DT))
        rows = np.arange(every, t.shape[0], every)
        Rt = rot_axis(2, yaw[rows])[:, :2, :2]
        off = (np.swapaxes(Rt, -1, -2) @ tg.torso_pos[rows, :2, None])[..., 0] - self.torso0[:2]
        torso = {"x": off[:, 0], "y": off[:, 1], "z": tg.torso_pos[rows, 2] - self.torso0[2],
                 "roll": roll[rows], "yaw": yaw[rows]}
        by_time = {_time(t[r]): {"t": _time(t[r]), "torso": {ch: float(v[i]) for ch, v in torso.items()}}
                   for i, r in enumerate(rows)}
        by_time[max(by_time)]["torso"] = {"x": 0.0, "y": 0.0, "z": 0.0, "roll": 0.0,
                                          "yaw": float(self.spec.turn)}
        for name, points in self.foot_keys().items():
            group, channel = name.split(".")
            for tk, value in points:
                by_time.setdefault(_time(tk), {"t": _time(tk)}).setdefault(group, {})[channel] = value
        return [by_time[k] for k in sorted(by_time)]

    def document(self) -> str:
        """The motion file's text."""
        s = self.spec
        keys = [_rounded(k) for k in self.keys()]
        head = ("# Generated by `python -m sim.reference.turn_in_place` (sim/reference/turn_in_place.py;\n"
                "# change TurnSpec there and regenerate, do not edit by hand): "
                f"{s.steps} steps of {s.swing} s\n# swing and {s.double_support} s double support "
                f"turning {s.turn:.4f} rad, the CoM on the pendulum\n# through the footsteps.\n")
        body = yaml.safe_dump({"description": s.description, "duration": round(s.duration, 4),
                               "keys": keys}, sort_keys=False, default_flow_style=None, width=200)
        return head + body


def _smooth(u: np.ndarray) -> np.ndarray:
    return min_jerk(np.clip(u, 0.0, 1.0))


def _rounded(key: dict) -> dict:
    return {g: (v if g == "t" else {c: round(x, 6) + 0.0 for c, x in v.items()})
            for g, v in key.items()}


def _time(t: float) -> float:
    return round(float(t), 4)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="motion file to write")
    ap.add_argument("--turn", type=float, default=TurnSpec.turn, help="rad, left positive")
    ap.add_argument("--steps", type=int, default=TurnSpec.steps)
    args = ap.parse_args()
    spec = TurnSpec(turn=args.turn, steps=args.steps)
    args.out.write_text(TurnInPlace(spec).document())
    print(f"wrote {args.out}: {spec.steps} steps, {spec.duration:.2f} s")


if __name__ == "__main__":
    main()
