"""The periodic (walking) reference f_peri(path frame, phase, g_peri) -> (x_t, phase rate).

``WalkingGenerator`` is the procedural gait: gait samples (sim/gaits/walk.yaml)
blended for the command, footsteps and a LIPM CoM plan (``walk_plan``), torso
bob, lean, roll and twist, a stabilised head with its bob, and whole-body IK
with the torso shifted so the CoM follows the plan. Velocities are central
differences in time of the generated poses, with the path frame moving.

``WalkingReference`` is what training calls: the generator densely sampled
over (phase, vx, vy, yaw_rate), cached under sim/reference/cache/, looked up
by multilinear interpolation. The neck is solved at look-up for the head
commands (offsets from the walk's nominal head motion).

Phase: one cycle is a left step then a right step; ``LEFT_STEP_PHASE`` lifts
the left foot, ``RIGHT_STEP_PHASE`` the right. ``double_support`` tells where
both feet are down (the runtime stops walking only there).
"""

from __future__ import annotations

import hashlib
import logging
from pathlib import Path

import numpy as np

from puppet.control.commands import WalkCommand
from puppet.robot import MODEL_PATH
from sim.reference.gait import DEFAULT_GAIT, GaitParams, GaitSamples
from sim.reference.pose import PoseSolver, PoseTargets
from puppet.control.rotations import (angular_velocity, euler_zyx, matrix_to_quat, quat_to_matrix,
                                   rot_axis, rotation_exp, se2_exp)
from sim.reference.standing import StandingReference
from sim.reference.state import RefState
from sim.reference.tables import Axis, cached_table
from sim.reference.walk_plan import (LEFT_STEP_PHASE, RIGHT_STEP_PHASE, ComPlan, Feet,
                                     double_support, feet)

log = logging.getLogger(__name__)

__all__ = ["WalkingGenerator", "WalkingReference", "LEFT_STEP_PHASE", "RIGHT_STEP_PHASE"]

_CMD = {name: i for i, name in enumerate(WalkCommand.names())}
_VEL = [_CMD["vx"], _CMD["vy"], _CMD["yaw_rate"]]
_HEAD = [_CMD["head_height"], _CMD["head_roll"], _CMD["head_pitch"], _CMD["head_yaw"]]
GENERATOR_VERSION = "4"  # bump when the generator changes, to invalidate cached tables
HEAD_REACH_SOFTNESS = 0.01  # m, soft limit of the head height at the neck's reach (bobbing)


class WalkingGenerator:
    """The procedural gait, evaluated directly (seconds for large batches; tabulate it)."""

    def __init__(self, gait: GaitSamples | None = None, standing: StandingReference | None = None,
                 balance_iterations: int = 3, fourier_samples: int = 128):
        self.gait = gait if gait is not None else GaitSamples.load(DEFAULT_GAIT)
        self.standing = standing if standing is not None else StandingReference()
        self.solver = PoseSolver(self.standing.kin, reach_softness=HEAD_REACH_SOFTNESS)
        self.kin = self.solver.kin
        self.balance_iterations = balance_iterations
        self.fourier_samples = fourier_samples
        self.ankle_height = self.standing.ankle_height
        self.sole_centre = float(self.standing.support_centre[0])
        nominal = self.standing.evaluate(np.zeros((1, 3)), np.array([[0, 0, 0, 0, 0.34, 0, 0, 0]]))
        t = self.standing.targets(np.zeros((1, 3)), np.array([[0, 0, 0, 0, 0.34, 0, 0, 0]]))
        t.torso_pos = nominal.torso_pos
        com = self.solver.com(t, nominal.q)[0]
        self.com_below_torso = float(nominal.torso_pos[0, 2] - com[2])  # m
        self.torso_to_com_xy = com[:2] - nominal.torso_pos[0, :2]  # first guess of the offset
        self.head_above_torso = self.standing.nominal_head_z - self.kin.robot.nominal_torso_height

    # -- plan ------------------------------------------------------------------------------
    def plan(self, v: np.ndarray) -> tuple[GaitParams, np.ndarray, ComPlan]:
        """Gait parameters, ankle spacing (N,) and CoM plan for velocity commands v (N, 3)."""
        p = self.gait.params(v)
        width = self.gait.stance_width(p, v[:, 1])
        com = ComPlan(v, p, width, p.torso_height - self.com_below_torso, self.ankle_height,
                      self.sole_centre, self.fourier_samples)
        return p, width, com

    def _targets(self, phase: np.ndarray, v: np.ndarray, p: GaitParams, width: np.ndarray,
                 com_xy: np.ndarray) -> tuple[PoseTargets, Feet]:
        """Targets in path coordinates (the path frame at the origin)."""
        f = feet(phase, v, p, width, self.ankle_height)
        d = p.double_support
        high = 0.25 - 0.5 * d  # mid-swing of the left foot: the torso is highest
        two = 4 * np.pi * (phase - high)  # twice per cycle
        one = 2 * np.pi * (phase - high)  # once per cycle, 0 at mid left swing
        roll = p.torso_roll * np.cos(one)  # lean over the right (stance) foot at mid left swing
        twist = -p.torso_twist * np.cos(one)
        torso_R = euler_zyx(roll, p.torso_pitch, twist)
        z = p.torso_height + p.torso_bob * np.cos(two)
        torso_pos = np.concatenate([com_xy - self.torso_to_com_xy, z[:, None]], axis=-1)
        # The head rides on the torso's bob, lowered by head_drop, with its own bob on top.
        head_z = (z + self.head_above_torso - p.head_drop
                  + p.head_bob * np.cos(two - 4 * np.pi * p.head_bob_lag))
        foot_x = np.stack([np.cos(f.yaw), np.sin(f.yaw), np.zeros_like(f.yaw)], axis=-1)
        n = phase.shape[0]
        return PoseTargets(torso_pos=torso_pos, torso_R=torso_R, ankle=f.ankle, foot_x=foot_x,
                           head_z=head_z,
                           head_R=np.broadcast_to(np.eye(3), (n, 3, 3)).copy()), f

    def _pose(self, phase: np.ndarray, v: np.ndarray, p: GaitParams, width: np.ndarray,
              com: ComPlan, rows: np.ndarray) -> tuple[PoseTargets, np.ndarray, Feet]:
        com_xy = com.at(np.mod(phase, 1.0), rows)
        t, f = self._targets(phase, v, p, width, com_xy)
        # A fixed iteration count keeps the pose a smooth function of the phase.
        q, _ = self.solver.balance(t, com_xy, iterations=self.balance_iterations, tol=0.0)
        return t, q, f

    # -- evaluation ------------------------------------------------------------------------
    def path_state(self, phase: np.ndarray, v: np.ndarray, plan=None, rows=None) -> dict:
        """The reference in path coordinates with the nominal head, for phases (N,) and
        velocity commands v (N, 3). Velocities include the path frame's own motion and are
        expressed in path axes. Keys: torso_pos, torso_R, linvel, angvel, q, qdot, contact,
        head_z, head_zdot, phase_rate."""
        phase = np.asarray(phase, dtype=float)
        v = np.asarray(v, dtype=float)
        if plan is None:
            plan, rows = self.plan(v), np.arange(len(v))
        p_all, w_all, com = plan
        p = GaitParams(*(getattr(p_all, k)[rows] for k in p_all.__dataclass_fields__))
        width = w_all[rows]
        rate = p.step_frequency
        t0, q0, f0 = self._pose(phase, v, p, width, com, rows)
        dt = 1e-3 / rate  # s, a thousandth of a cycle
        moved = []
        for sign in (-1.0, 1.0):
            t, q, _ = self._pose(phase + sign * dt * rate, v, p, width, com, rows)
            # Express the shifted pose in the path frame at the evaluation time.
            x, y, yaw = se2_exp(v, sign * dt).T  # the path frame's motion over the shift
            Rz = rot_axis(2, yaw)
            pos = (Rz @ t.torso_pos[..., None])[..., 0] + np.stack([x, y, np.zeros_like(x)], -1)
            moved.append((pos, Rz @ t.torso_R, q, t.head_z))
        (p_m, R_m, q_m, h_m), (p_p, R_p, q_p, h_p) = moved
        return {
            "torso_pos": t0.torso_pos, "torso_R": t0.torso_R,
            "linvel": (p_p - p_m) / (2 * dt[:, None]),
            "angvel": angular_velocity(R_m, R_p, 2 * dt[:, None]),
            "q": q0, "qdot": (q_p - q_m) / (2 * dt[:, None]), "contact": f0.contact,
            "head_z": t0.head_z, "head_zdot": (h_p - h_m) / (2 * dt), "phase_rate": rate,
        }


def _to_world(solver: PoseSolver, path_frame: np.ndarray, cmd: np.ndarray, s: dict
              ) -> RefState:
    """Map a path-coordinate walk state ``s`` to world and solve the neck for the head
    commands; the neck velocity is a central difference along the torso's motion."""
    kin = solver.kin
    px, py, yaw = np.asarray(path_frame, dtype=float).T
    Rz = rot_axis(2, yaw)
    torso_pos = (Rz @ s["torso_pos"][..., None])[..., 0] + np.stack([px, py, 0 * px], -1)
    torso_R = Rz @ s["torso_R"]
    linvel = (Rz @ s["linvel"][..., None])[..., 0]
    angvel = (Rz @ s["angvel"][..., None])[..., 0]
    hh, hr, hp, hy = cmd[:, _HEAD].T
    head_R = Rz @ euler_zyx(hr, hp, hy)
    head_z = s["head_z"] + hh
    q = s["q"].copy()
    qdot = s["qdot"].copy()
    neck = kin.neck_columns

    def neck_at(pos: np.ndarray, R: np.ndarray, z: np.ndarray, R_head: np.ndarray) -> np.ndarray:
        return kin.neck_ik(pos, R, z, R_head, reach_softness=HEAD_REACH_SOFTNESS)

    q[:, neck] = neck_at(torso_pos, torso_R, head_z, head_R)
    dt = 1e-3
    turn = rot_axis(2, cmd[:, _CMD["yaw_rate"]] * dt)
    ahead = neck_at(torso_pos + linvel * dt, rotation_exp(angvel * dt) @ torso_R,
                    head_z + s["head_zdot"] * dt, turn @ head_R)
    behind = neck_at(torso_pos - linvel * dt, rotation_exp(-angvel * dt) @ torso_R,
                     head_z - s["head_zdot"] * dt, np.swapaxes(turn, -1, -2) @ head_R)
    qdot[:, neck] = (ahead - behind) / (2 * dt)
    return RefState(torso_pos=torso_pos, torso_quat=matrix_to_quat(torso_R), torso_linvel=linvel,
                    torso_angvel=angvel, q=q, qdot=qdot, contact=np.asarray(s["contact"], bool))


def _clip_cmd(cmd: np.ndarray) -> np.ndarray:
    cmd = np.asarray(cmd, dtype=float).reshape(-1, len(_CMD))
    return np.clip(cmd, WalkCommand.lower(), WalkCommand.upper())


def generate_direct(gen: WalkingGenerator, path_frame: np.ndarray, phase: np.ndarray,
                    cmd: np.ndarray) -> tuple[RefState, np.ndarray]:
    """f_peri straight from the generator (no table): for tests and previews."""
    cmd = _clip_cmd(cmd)
    s = gen.path_state(np.asarray(phase, dtype=float), cmd[:, _VEL])
    return _to_world(gen.solver, path_frame, cmd, s), s["phase_rate"]


# Table layout: features of the path-coordinate state, in this order.
_LAYOUT = (("torso_pos", 3), ("torso_quat", 4), ("linvel", 3), ("angvel", 3), ("q_legs", 10),
           ("qdot_legs", 10), ("contact", 2), ("head_z", 1), ("head_zdot", 1))


class WalkingReference:
    """f_peri for training: the generator tabulated over (phase, vx, vy, yaw_rate).

    ``evaluate(path_frame (N, 3), phase (N,), cmd (N, 7) WalkCommand order)`` returns
    ``(RefState, phase_rate (N,) cycles/s)``. The table is built on first use (about a
    minute) and cached by a hash of the gait file, the robot and the model.
    """

    def __init__(self, gait_path: Path | str = DEFAULT_GAIT, phase_points: int = 100,
                 vx_points: int = 11, vy_points: int = 9, yaw_points: int = 13,
                 cache_dir: Path | None = None):
        self.gait = GaitSamples.load(gait_path)
        self.generator = WalkingGenerator(self.gait)
        self.solver = self.generator.solver
        lo, hi = WalkCommand.lower(), WalkCommand.upper()
        # Phase varies fastest, so each build chunk holds whole cycles of a few commands.
        self.axes = (
            Axis("vx", lo[_CMD["vx"]], hi[_CMD["vx"]], vx_points),
            Axis("vy", lo[_CMD["vy"]], hi[_CMD["vy"]], vy_points),
            Axis("yaw_rate", lo[_CMD["yaw_rate"]], hi[_CMD["yaw_rate"]], yaw_points),
            Axis("phase", 0.0, 1.0, phase_points, periodic=True),
        )
        self._legs = np.concatenate(self.solver.kin.leg_columns)
        robot = self.solver.kin.robot
        key = hashlib.sha256("|".join([
            self.gait.digest, robot.hash(), hashlib.sha256(MODEL_PATH.read_bytes()).hexdigest(),
            GENERATOR_VERSION, repr(self.axes)]).encode()).hexdigest()[:16]
        kwargs = {} if cache_dir is None else {"cache_dir": Path(cache_dir)}
        self.table = cached_table(key, self.axes, self._sample, chunk=phase_points * 64,
                                  label="walk", **kwargs)

    def _sample(self, points: np.ndarray) -> np.ndarray:
        """Table features (M, F) at grid points (M, 4) = (vx, vy, yaw_rate, phase)."""
        v = points[:, :3]
        unique, rows = np.unique(v, axis=0, return_inverse=True)
        plan = self.generator.plan(unique)
        s = self.generator.path_state(points[:, 3], v, plan=plan, rows=rows.reshape(-1))
        return np.concatenate([
            s["torso_pos"], matrix_to_quat(s["torso_R"]), s["linvel"], s["angvel"],
            s["q"][:, self._legs], s["qdot"][:, self._legs], s["contact"].astype(float),
            s["head_z"][:, None], s["head_zdot"][:, None]], axis=-1)

    def _unpack(self, values: np.ndarray) -> dict:
        out, i = {}, 0
        for name, width in _LAYOUT:
            out[name] = values[:, i:i + width]
            i += width
        n = values.shape[0]
        q = np.zeros((n, self.solver.kin.robot.num_joints))
        qdot = np.zeros_like(q)
        q[:, self._legs], qdot[:, self._legs] = out["q_legs"], out["qdot_legs"]
        return {"torso_pos": out["torso_pos"], "torso_R": quat_to_matrix(out["torso_quat"]),
                "linvel": out["linvel"], "angvel": out["angvel"], "q": q, "qdot": qdot,
                "contact": out["contact"] > 0.5, "head_z": out["head_z"][:, 0],
                "head_zdot": out["head_zdot"][:, 0]}

    def evaluate(self, path_frame: np.ndarray, phase: np.ndarray, cmd: np.ndarray
                 ) -> tuple[RefState, np.ndarray]:
        cmd = _clip_cmd(cmd)
        phase = np.asarray(phase, dtype=float).reshape(-1)
        s = self._unpack(self.table.lookup(np.concatenate([cmd[:, _VEL], phase[:, None]], -1)))
        return _to_world(self.solver, path_frame, cmd, s), self.phase_rate(cmd)

    def phase_rate(self, cmd: np.ndarray) -> np.ndarray:
        """(N,) phase rate (gait cycles per second) for commands (N, 7)."""
        return self.gait.params(_clip_cmd(cmd)[:, _VEL]).step_frequency

    def double_support(self, phase: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """(N,) True where both feet are down at ``phase`` for commands (N, 7)."""
        return double_support(np.asarray(phase, dtype=float),
                              self.gait.params(_clip_cmd(cmd)[:, _VEL]))

    def double_support_windows(self, cmd: np.ndarray) -> np.ndarray:
        """(N, 2, 2) the two double-support windows [start, end) in phase, for commands (N, 7)."""
        d = self.gait.params(_clip_cmd(cmd)[:, _VEL]).double_support
        return np.stack([np.stack([RIGHT_STEP_PHASE - d, np.full_like(d, RIGHT_STEP_PHASE)], -1),
                         np.stack([1.0 - d, np.ones_like(d)], -1)], axis=1)
