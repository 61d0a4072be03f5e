"""The robot description: the one source of truth for joints, actuators and rates.

Every other module (the MuJoCo model loader, the actuator model, the animation
engine, the policies, the training environments) reads joint names, order,
groups, ranges, nominal pose and actuator parameters from here. Nothing else
keeps its own joint list.

Conventions: x forward, y left, z up; angles in radians. Leg joints bend the
knee backwards (negative knee angle). Positive pitch tips a link forward.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

# Control rates (paper, Low-level Control section).
POLICY_RATE_HZ = 50.0
LOWLEVEL_RATE_HZ = 600.0
POLICY_DT = 1.0 / POLICY_RATE_HZ  # s, one policy period
SUBSTEPS = int(round(LOWLEVEL_RATE_HZ / POLICY_RATE_HZ))  # 12 low-level steps per policy step
FILTER_CUTOFF_HZ = 37.5

MODEL_PATH = Path(__file__).resolve().parents[1] / "sim" / "character" / "puppet.xml"


@dataclass(frozen=True)
class ActuatorClass:
    """Gains and identified parameters of one actuator type (paper, actuator model table).

    ``qdot_s`` (static-friction activation) and ``tau_b`` (backlash activation)
    are not given in the paper's table; the values here are our estimates.
    ``pd`` selects the torque law: "qdd" (quasi-direct drive, derivative on the
    joint velocity) or "setpoint_error" (head servos, derivative of the error).
    """

    name: str
    kp: float  # N m / rad
    kd: float  # N m s / rad
    tau_max: float  # N m
    qdot_tau_max: float  # rad/s, speed above which the torque limit ramps down
    qdot_max: float  # rad/s, speed at which the torque limit reaches zero
    mu_s: float  # N m, static friction
    mu_d: float  # N m s / rad, viscous friction
    b_min: float  # rad, backlash range
    b_max: float
    eps_q_max: float  # rad, encoder offset range
    sigma_q0: float  # rad, position noise at rest
    sigma_q1: float  # s, position noise per rad/s
    armature: float  # kg m^2, reflected inertia
    pd: str
    qdot_s: float = 0.1  # rad/s
    tau_b: float = 0.5  # N m


ACTUATOR_CLASSES: dict[str, ActuatorClass] = {
    c.name: c
    for c in (
        ActuatorClass("A1", 15.0, 0.6, 34.0, 7.4, 20.0, 0.45, 0.023, 0.005, 0.015, 0.02,
                      1.80e-4, 3.61e-5, 0.011, "qdd"),
        ActuatorClass("Go1", 10.0, 0.3, 23.7, 10.6, 28.8, 0.15, 0.016, 0.002, 0.005, 0.02,
                      1.89e-4, 5.47e-5, 0.0043, "qdd"),
        ActuatorClass("XH540", 5.0, 0.2, 4.8, 0.2, 7.0, 0.05, 0.009, 0.002, 0.005, 0.02,
                      4.31e-4, 2.43e-5, 0.0058, "setpoint_error", tau_b=0.1),
    )
}


@dataclass(frozen=True)
class Joint:
    """One actuated joint. ``action_scale`` is the joint's expected range about nominal:
    a policy action of 1 moves the setpoint by that many radians."""

    name: str
    group: str  # "leg" or "neck"
    actuator: str  # key of ACTUATOR_CLASSES
    nominal: float
    lower: float
    upper: float
    action_scale: float


def _leg(side: str) -> tuple[Joint, ...]:
    # Roll ranges are mirrored so that "outward" has the larger range on both sides.
    roll = (-0.35, 0.55) if side == "left" else (-0.55, 0.35)
    return (
        Joint(f"{side}_hip_yaw", "leg", "Go1", 0.0, -0.7, 0.7, 0.5),
        Joint(f"{side}_hip_roll", "leg", "A1", 0.0, *roll, 0.4),
        Joint(f"{side}_hip_pitch", "leg", "A1", 0.6435, -0.9, 1.9, 1.0),
        Joint(f"{side}_knee", "leg", "A1", -1.2870, -2.5, 0.0, 1.0),
        Joint(f"{side}_ankle", "leg", "Go1", 0.6435, -0.9, 1.9, 1.0),
    )


JOINTS: tuple[Joint, ...] = (
    *_leg("left"),
    *_leg("right"),
    # Lower neck pitch ("neck forward") at the torso, then pitch, yaw, roll in the head.
    Joint("neck_forward", "neck", "Go1", 0.0, -0.6, 1.0, 0.6),
    Joint("neck_pitch", "neck", "XH540", 0.0, -0.9, 0.9, 0.6),
    Joint("neck_yaw", "neck", "XH540", 0.0, -1.3, 1.3, 0.8),
    Joint("neck_roll", "neck", "XH540", 0.0, -0.5, 0.5, 0.4),
)


@dataclass(frozen=True)
class ShowFunctions:
    """Show-function channels (paper, show-function table). They do not affect dynamics."""

    antenna_joints: tuple[str, str] = ("left_antenna", "right_antenna")
    antenna_range: tuple[float, float] = (-1.5, 1.0)  # rad; negative folds the antenna back
    eye_geoms: tuple[str, str] = ("left_eye", "right_eye")
    eye_radius_max: float = 0.022  # m, the eye radius at 100 %
    lamp_light: str = "head_lamp"
    lamp_geom: str = "head_lamp_lens"


@dataclass(frozen=True)
class RobotDescription:
    name: str = "puppet-biped"
    joints: tuple[Joint, ...] = JOINTS
    show: ShowFunctions = field(default_factory=ShowFunctions)
    torso_body: str = "torso"
    head_body: str = "head"
    foot_bodies: tuple[str, str] = ("left_foot", "right_foot")
    hip_bodies: tuple[str, str] = ("left_hip_yaw_link", "right_hip_yaw_link")
    # Nominal standing torso height above the ground (m) and the mass budget (kg, paper).
    nominal_torso_height: float = 0.34
    part_masses: tuple[tuple[str, float], ...] = (
        ("torso", 5.8), ("neck_head", 2.4), ("left_leg", 3.6), ("right_leg", 3.6))

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def num_joints(self) -> int:
        return len(self.joints)

    def indices(self, group: str) -> np.ndarray:
        """Indices (into the joint order) of the joints in ``group`` ("leg" or "neck")."""
        idx = [i for i, j in enumerate(self.joints) if j.group == group]
        if not idx:
            raise KeyError(f"unknown joint group {group!r}; valid: 'leg', 'neck'")
        return np.array(idx)

    def index(self, name: str) -> int:
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise KeyError(f"unknown joint {name!r}; valid: {', '.join(self.joint_names)}") from None

    # Per-joint arrays are built once and read-only: the runtime reads them every tick.
    @cached_property
    def nominal(self) -> np.ndarray:
        return _frozen([j.nominal for j in self.joints])

    @cached_property
    def lower(self) -> np.ndarray:
        return _frozen([j.lower for j in self.joints])

    @cached_property
    def upper(self) -> np.ndarray:
        return _frozen([j.upper for j in self.joints])

    @cached_property
    def action_scale(self) -> np.ndarray:
        return _frozen([j.action_scale for j in self.joints])

    def actuator(self, joint: Joint) -> ActuatorClass:
        return ACTUATOR_CLASSES[joint.actuator]

    def actuator_param(self, attr: str) -> np.ndarray:
        """One actuator parameter per joint, in joint order, e.g. ``actuator_param("kp")``."""
        return np.array([getattr(self.actuator(j), attr) for j in self.joints], dtype=float)

    def hash(self) -> str:
        """A short hash of everything a policy depends on (joints, actuators, rates)."""
        payload = {
            "name": self.name,
            "joints": [asdict(j) for j in self.joints],
            "actuators": {k: asdict(v) for k, v in ACTUATOR_CLASSES.items()},
            "rates": [POLICY_RATE_HZ, LOWLEVEL_RATE_HZ, FILTER_CUTOFF_HZ],
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]


def _frozen(values) -> np.ndarray:
    a = np.array(values, dtype=float)
    a.setflags(write=False)
    return a


ROBOT = RobotDescription()
