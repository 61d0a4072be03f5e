"""The paper's weighted reward terms (reward table), vectorised over N environments.

Every term is returned separately (for logging) and summed with its weight.
Episodic motions may raise selected weights inside a phase window
(w~(phi) = w0 + I[phi_start < phi < phi_end] w_extra, Policy Training appendix).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from puppet.control.rotations import box_minus
from puppet.robot import ROBOT

LEG = ROBOT.indices("leg")
NECK = ROBOT.indices("neck")

WEIGHTS: dict[str, float] = {
    # imitation
    "torso_pos_xy": 1.0,
    "torso_orientation": 1.0,
    "linvel_xy": 1.0,
    "linvel_z": 1.0,
    "angvel_xy": 0.5,
    "angvel_z": 0.5,
    "leg_pos": 15.0,
    "neck_pos": 100.0,
    "leg_vel": 1.0e-3,
    "neck_vel": 1.0,
    "contact": 1.0,
    # regularisation
    "torque": 1.0e-3,
    "joint_acc": 2.5e-6,
    "leg_action_rate": 1.5,
    "neck_action_rate": 5.0,
    "leg_action_acc": 0.45,
    "neck_action_acc": 5.0,
    # survival
    "survival": 20.0,
    # only weighted inside an episodic boost window (the jump's torso height)
    "torso_height": 0.0,
}


@dataclass(frozen=True)
class WeightBoost:
    """Extra weight on ``term`` while phi_start < phase < phi_end."""

    term: str
    phi_start: float
    phi_end: float
    extra: float

    def __post_init__(self):
        if self.term not in WEIGHTS:
            raise ValueError(f"unknown reward term {self.term!r}; valid: {', '.join(WEIGHTS)}")


@dataclass
class RewardInputs:
    """Simulated and reference quantities for N environments (world frame, rad, m, s)."""

    torso_pos: np.ndarray  # (N, 3)
    torso_quat: np.ndarray  # (N, 4)
    torso_linvel: np.ndarray  # (N, 3) world
    torso_angvel: np.ndarray  # (N, 3) world
    q: np.ndarray  # (N, J)
    qdot: np.ndarray  # (N, J)
    qddot: np.ndarray  # (N, J)
    tau: np.ndarray  # (N, J)
    contact: np.ndarray  # (N, 2) bool
    action: np.ndarray  # (N, J) a_t
    action_prev1: np.ndarray  # a_{t-1}
    action_prev2: np.ndarray  # a_{t-2}
    ref: object  # RefState of the same time step
    phase: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N,) for boosts


def _sq(x: np.ndarray) -> np.ndarray:
    return np.sum(x * x, axis=-1)


def reward_terms(x: RewardInputs) -> dict[str, np.ndarray]:
    """Unweighted value of every term, each (N,)."""
    r = x.ref
    a, a1, a2 = x.action, x.action_prev1, x.action_prev2
    return {
        "torso_pos_xy": np.exp(-200.0 * _sq(x.torso_pos[:, :2] - r.torso_pos[:, :2])),
        "torso_orientation": np.exp(-20.0 * _sq(box_minus(x.torso_quat, r.torso_quat))),
        "linvel_xy": np.exp(-8.0 * _sq(x.torso_linvel[:, :2] - r.torso_linvel[:, :2])),
        "linvel_z": np.exp(-8.0 * (x.torso_linvel[:, 2] - r.torso_linvel[:, 2]) ** 2),
        "angvel_xy": np.exp(-2.0 * _sq(x.torso_angvel[:, :2] - r.torso_angvel[:, :2])),
        "angvel_z": np.exp(-2.0 * (x.torso_angvel[:, 2] - r.torso_angvel[:, 2]) ** 2),
        "leg_pos": -_sq(x.q[:, LEG] - r.q[:, LEG]),
        "neck_pos": -_sq(x.q[:, NECK] - r.q[:, NECK]),
        "leg_vel": -_sq(x.qdot[:, LEG] - r.qdot[:, LEG]),
        "neck_vel": -_sq(x.qdot[:, NECK] - r.qdot[:, NECK]),
        "contact": np.sum(x.contact == r.contact, axis=-1).astype(float),
        "torque": -_sq(x.tau),
        "joint_acc": -_sq(x.qddot),
        "leg_action_rate": -_sq(a[:, LEG] - a1[:, LEG]),
        "neck_action_rate": -_sq(a[:, NECK] - a1[:, NECK]),
        "leg_action_acc": -_sq(a[:, LEG] - 2 * a1[:, LEG] + a2[:, LEG]),
        "neck_action_acc": -_sq(a[:, NECK] - 2 * a1[:, NECK] + a2[:, NECK]),
        "survival": np.ones(x.q.shape[0]),
        "torso_height": np.exp(-100.0 * (x.torso_pos[:, 2] - r.torso_pos[:, 2]) ** 2),
    }


def weighted_reward(x: RewardInputs, boosts: tuple[WeightBoost, ...] = (),
                    clip_negative: bool = True) -> tuple[np.ndarray, dict]:
    """(total (N,), {term: weighted mean}) with the boosts applied by phase.

    ``clip_negative`` clips the total at zero, so that ending an episode early can
    never pay off while tracking is still poor (the survival term alone cannot
    guarantee that early in training)."""
    terms = reward_terms(x)
    total = np.zeros(x.q.shape[0])
    logged = {}
    for name, value in terms.items():
        weight = np.full(x.q.shape[0], WEIGHTS[name])
        for b in boosts:
            if b.term == name:
                weight = weight + b.extra * ((x.phase > b.phi_start) & (x.phase < b.phi_end))
        weighted = weight * value
        total += weighted
        logged[name] = float(weighted.mean())
    if clip_negative:
        total = np.maximum(total, 0.0)
    return total, logged
