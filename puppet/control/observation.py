"""The policy observation s_t (+ phase features + command), built identically in
training and at runtime. Every input is normalised by its expected range.

Layout (in order; J = ROBOT.num_joints):
  torso_xy_path   2   torso position in path coordinates / 0.2 m
  torso_rot_path  6   first two columns of the torso rotation relative to the path frame
  linvel_body     3   torso linear velocity in body coordinates / 1 m/s
  angvel_body     3   torso angular velocity in body coordinates / 3 rad/s
  joint_pos       J   (q - nominal) / action_scale
  joint_vel       J   qdot / 10 rad/s
  action_prev1    J   a_{t-1}
  action_prev2    J   a_{t-2}
  phase           0 | 4 | 50   (perpetual | periodic | episodic)
  command         8 | 7 | 0    StandCommand | WalkCommand | none, mapped to [-1, 1]
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from puppet.control import phase as phase_features
from puppet.control.commands import StandCommand, WalkCommand
from puppet.control.rotations import quat_from_yaw, quat_mul, quat_conj, quat_to_matrix
from puppet.control.path_frame import to_path
from puppet.robot import ROBOT, RobotDescription

KINDS = ("perpetual", "periodic", "episodic")
COMMAND_TYPES = {"perpetual": StandCommand, "periodic": WalkCommand, "episodic": None}

POSITION_SCALE = 0.2
LINVEL_SCALE = 1.0
ANGVEL_SCALE = 3.0
JOINT_VEL_SCALE = 10.0


@dataclass(frozen=True)
class ObservationLayout:
    kind: str
    blocks: tuple[tuple[str, int], ...]

    @classmethod
    def for_kind(cls, kind: str, robot: RobotDescription = ROBOT) -> "ObservationLayout":
        if kind not in KINDS:
            raise ValueError(f"unknown policy kind {kind!r}; valid: {', '.join(KINDS)}")
        J = robot.num_joints
        command = COMMAND_TYPES[kind]
        return cls(kind, (
            ("torso_xy_path", 2), ("torso_rot_path", 6), ("linvel_body", 3), ("angvel_body", 3),
            ("joint_pos", J), ("joint_vel", J), ("action_prev1", J), ("action_prev2", J),
            ("phase", phase_features.FEATURE_SIZES[kind]),
            ("command", len(command.names()) if command else 0),
        ))

    @functools.cached_property
    def size(self) -> int:
        return sum(n for _, n in self.blocks)

    def slice(self, name: str) -> slice:
        start = 0
        for block, n in self.blocks:
            if block == name:
                return slice(start, start + n)
            start += n
        raise KeyError(f"no observation block {name!r}")

    def to_metadata(self) -> dict:
        return {"kind": self.kind, "blocks": [[n, s] for n, s in self.blocks],
                "scales": {"position": POSITION_SCALE, "linvel": LINVEL_SCALE,
                           "angvel": ANGVEL_SCALE, "joint_vel": JOINT_VEL_SCALE}}


@functools.cache
def _command_centre_and_half_range(kind: str) -> tuple[np.ndarray, np.ndarray]:
    ctype = COMMAND_TYPES[kind]
    lo, hi = ctype.lower(), ctype.upper()
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


def normalise_command(kind: str, command: np.ndarray) -> np.ndarray:
    """(N, C) command in physical units -> [-1, 1] over its declared range."""
    if COMMAND_TYPES[kind] is None:
        return np.zeros((command.shape[0], 0))
    centre, half = _command_centre_and_half_range(kind)
    return (command - centre) / half


def torso_relative_rotation(torso_quat: np.ndarray, path_yaw: np.ndarray) -> np.ndarray:
    """(N, 6): first two columns of R_path^T R_torso."""
    rel = quat_mul(quat_conj(quat_from_yaw(path_yaw)), torso_quat)
    mat = quat_to_matrix(rel)
    return mat[:, :, :2].transpose(0, 2, 1).reshape(-1, 6)  # column 0, then column 1


def build_observation(
    layout: ObservationLayout,
    torso_pos: np.ndarray,
    torso_quat: np.ndarray,
    linvel_body: np.ndarray,
    angvel_body: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    action_prev1: np.ndarray,
    action_prev2: np.ndarray,
    path_frame: np.ndarray,
    phase: np.ndarray,
    command: np.ndarray,
    robot: RobotDescription = ROBOT,
) -> np.ndarray:
    """(N, layout.size) float32 observation. All inputs batched over N; see the module doc."""
    parts = (
        to_path(path_frame, torso_pos[:, :2]) / POSITION_SCALE,
        torso_relative_rotation(torso_quat, path_frame[:, 2]),
        linvel_body / LINVEL_SCALE,
        angvel_body / ANGVEL_SCALE,
        (q - robot.nominal) / robot.action_scale,
        qdot / JOINT_VEL_SCALE,
        action_prev1,
        action_prev2,
        phase_features.features(layout.kind, phase),
        normalise_command(layout.kind, command),
    )
    out = np.empty((torso_pos.shape[0], layout.size), dtype=np.float32)
    start = 0
    for part in parts:  # written in place: cheaper than concatenate + astype on one row
        end = start + part.shape[1]
        out[:, start:end] = part
        start = end
    return out
