"""Left-right mirror symmetry of the robot, for the mirror loss in training.

The character is symmetric about the sagittal plane of its torso (y -> -y), and so are
standing and walking: the mirror image of a state is another valid state (for walking
half a gait cycle later, with the other foot leading), and the right action there is the
mirrored action. rsl_rl's Symmetry extension mirrors each mini-batch with ``augment``
and adds the mirror loss, the mean squared difference between pi(M s) and M pi(s), so
what the robot learns on one side holds for the other. Episodic motions are
choreographed and not symmetric.

Every mirror here is a signed permutation, ``x[..., perm] * sign``:

- vectors (positions, linear velocities, forces) keep x and z and negate y;
- pseudo-vectors (angular velocities, torques) negate x and z and keep y;
- joints swap left and right; a joint's value changes sign unless it turns about y
  (derived from the model's joint axes);
- commands negate their roll, yaw and sideways fields (their ranges are symmetric);
- the walking phase moves half a cycle: harmonic k's sin and cos change sign for odd k.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import torch

from puppet.control.observation import COMMAND_TYPES, ObservationLayout
from puppet.control.phase import HARMONICS
from puppet.robot import ROBOT, RobotDescription

VECTOR = np.array([1.0, -1.0, 1.0])
PSEUDO_VECTOR = np.array([-1.0, 1.0, -1.0])
MIRRORED_COMMAND_FIELDS = {"head_roll", "head_yaw", "torso_roll", "torso_yaw", "vy", "yaw_rate"}
SYMMETRIC_KINDS = ("perpetual", "periodic")


def mirror_name(name: str) -> str:
    """The mirror partner of a joint or body name: left_* <-> right_*, others themselves."""
    for a, b in (("left_", "right_"), ("right_", "left_")):
        if name.startswith(a):
            return b + name[len(a):]
    return name


@dataclass(frozen=True)
class SignedPermutation:
    perm: np.ndarray
    sign: np.ndarray

    def __call__(self, x):
        """Mirror ``x`` (..., n): numpy arrays or torch tensors."""
        if isinstance(x, torch.Tensor):
            return x[..., torch.from_numpy(self.perm)] * torch.from_numpy(self.sign).to(x.dtype)
        return x[..., self.perm] * self.sign

    @staticmethod
    def concatenate(parts: list["SignedPermutation"]) -> "SignedPermutation":
        perms, start = [], 0
        for p in parts:
            perms.append(p.perm + start)
            start += p.perm.size
        return SignedPermutation(np.concatenate(perms) if perms else np.zeros(0, int),
                                 np.concatenate([p.sign for p in parts]) if parts else np.zeros(0))


def _signs(values) -> SignedPermutation:
    sign = np.asarray(values, dtype=float)
    return SignedPermutation(np.arange(sign.size), sign)


def joint_mirror(model: mujoco.MjModel | None = None, robot: RobotDescription = ROBOT) -> SignedPermutation:
    """Mirror of joint-space vectors (positions relative to nominal, velocities, actions)."""
    if model is None:
        from puppet.model import load_model

        model = load_model()
    names = robot.joint_names
    perm = np.array([names.index(mirror_name(n)) for n in names])
    sign = []
    for n in names:
        axis = model.jnt_axis[model.joint(n).id]
        if np.count_nonzero(np.abs(axis) > 1e-9) != 1:
            raise ValueError(f"joint {n}: mirroring needs an axis along x, y or z, not {axis}")
        sign.append(PSEUDO_VECTOR[int(np.argmax(np.abs(axis)))])
    sign = np.array(sign)
    offset = robot.nominal - sign * robot.nominal[perm]
    if np.any(np.abs(offset) > 1e-9) or np.any(robot.action_scale[perm] != robot.action_scale):
        raise ValueError("the nominal pose or the action scales are not left-right symmetric")
    return SignedPermutation(perm, sign)


def command_mirror(kind: str) -> SignedPermutation:
    ctype = COMMAND_TYPES[kind]
    if ctype is None:
        return _signs([])
    names = ctype.names()
    for n in MIRRORED_COMMAND_FIELDS & set(names):
        r = ctype.RANGES[n]
        if r.lower != -r.upper or r.default != 0.0:
            raise ValueError(f"{ctype.__name__}.{n}: mirroring needs a range symmetric about 0")
    return _signs([-1.0 if n in MIRRORED_COMMAND_FIELDS else 1.0 for n in names])


def observation_mirror(layout: ObservationLayout, joints: SignedPermutation) -> SignedPermutation:
    """Mirror of the policy observation (puppet/control/observation.py's layout)."""
    if layout.kind not in SYMMETRIC_KINDS:
        raise ValueError(f"{layout.kind} policies are not left-right symmetric")
    blocks = {
        "torso_xy_path": _signs(VECTOR[:2]),
        # Columns R e_x and R e_y of the torso rotation: M R M e_x = M c0, M R M e_y = -M c1.
        "torso_rot_path": _signs(np.concatenate([VECTOR, -VECTOR])),
        "linvel_body": _signs(VECTOR),
        "angvel_body": _signs(PSEUDO_VECTOR),
        "joint_pos": joints, "joint_vel": joints, "action_prev1": joints, "action_prev2": joints,
        "phase": _signs([-1.0 if k % 2 else 1.0 for k in HARMONICS] * 2 if layout.kind == "periodic" else []),
        "command": command_mirror(layout.kind),
    }
    parts = [blocks[name] for name, _ in layout.blocks]
    for (name, size), part in zip(layout.blocks, parts):
        assert part.perm.size == size, name
    return SignedPermutation.concatenate(parts)


def wrench_mirror(bodies: tuple[str, ...]) -> SignedPermutation:
    """Mirror of per-body wrenches (force, torque) for ``bodies``, flattened (6 B,)."""
    perm = np.concatenate([6 * bodies.index(mirror_name(b)) + np.arange(6) for b in bodies])
    sign = np.tile(np.concatenate([VECTOR, PSEUDO_VECTOR]), len(bodies))
    return SignedPermutation(perm, sign)


@dataclass(frozen=True)
class MirrorMaps:
    actor: SignedPermutation
    critic: SignedPermutation
    action: SignedPermutation

    @classmethod
    def for_env(cls, env) -> "MirrorMaps":
        """The maps for a sim.envs.env.PuppetEnv: its critic input is the noise-free policy
        observation, the friction, and the wrenches on WRENCH_BODIES."""
        from sim.envs.env import WRENCH_BODIES

        joints = joint_mirror(env.model)
        actor = observation_mirror(env.layout, joints)
        critic = SignedPermutation.concatenate([actor, _signs([1.0]), wrench_mirror(WRENCH_BODIES)])
        return cls(actor, critic, joints)


def augment(env, obs=None, actions=None):
    """The batch followed by its mirror image: rsl_rl Symmetry's data_augmentation_func,
    which its mirror loss calls.

    ``env`` is sim.train.RslEnv, whose ``mirror`` holds the MirrorMaps."""
    maps: MirrorMaps = env.mirror
    obs_aug = actions_aug = None
    if obs is not None:
        mirrored = obs.clone()
        mirrored["policy"] = maps.actor(obs["policy"])
        mirrored["critic"] = maps.critic(obs["critic"])
        obs_aug = torch.cat([obs, mirrored], dim=0)
    if actions is not None:
        actions_aug = torch.cat([actions, maps.action(actions)], dim=0)
    return obs_aug, actions_aug

