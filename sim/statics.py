"""Static joint torques that hold a reference pose on its planned support feet.

The balance controller of sim/warmstart.py adds these, divided by kP, to its
setpoints. At this robot's PD gains the difference between holding a pose on
two feet and on one is large: on a single foot the stance hip roll carries
about 12 N m and the knee 15 N m (0.8 and 1.0 rad of setpoint offset at
kP = 15), against 0 and 6 N m standing. A controller that holds the standing
feed-forward through a step tips over the swing side before the foot is off
the ground, and so only shuffles.

The torques are exact statics of the nominal model (no velocity, no
acceleration): gravity, balanced by a wrench at each support foot. On one
foot that wrench is unique. On two, of the splits that balance, the one of
least norm with a foot torque costing as much as a force ``TORQUE_COST``
times larger: the feet then share the weight by where the centre of mass lies
between them, as a sole's centre of pressure does, and do not squeeze each
other through the floor.
"""

from __future__ import annotations

import mujoco
import numpy as np

from puppet.model import ModelIndex, load_model
from sim.reference.state import RefState

TORQUE_COST = 20.0  # N per N m: a foot torque is about a force 5 cm off the foot's origin


class SupportStatics:
    """``torques(ref)``: (N, J) joint torques holding each reference pose on its ``contact`` feet."""

    def __init__(self, torque_cost: float = TORQUE_COST):
        self.model = load_model()
        self.data = mujoco.MjData(self.model)
        self.index = ModelIndex.of(self.model)
        nv = self.model.nv
        self._jacp, self._jacr = np.zeros((3, nv)), np.zeros((3, nv))
        self._gravity = np.zeros(nv)
        # Inverse squared weights of one foot's (force, torque) in the least-norm wrench split.
        self._inverse_weight = np.repeat([1.0, torque_cost ** -2], 3)

    def torques(self, ref: RefState) -> np.ndarray:
        m, d, idx = self.model, self.data, self.index
        qpos = ref.qpos(m.qpos0, idx.qpos)
        out = np.zeros((len(ref), idx.qvel.size))
        for i in range(len(ref)):
            d.qpos[:] = qpos[i]
            d.qvel[:] = 0.0
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_rne(m, d, 0, self._gravity)  # at zero velocity: the gravity forces
            feet = [f for f, on in zip(idx.feet, ref.contact[i]) if on] or list(idx.feet)
            jac = np.concatenate([self._foot_jacobian(f) for f in feet])  # (6 k, nv)
            # The foot wrenches must cancel gravity on the floating base (6 equations); of
            # the wrenches that do, take the least weighted norm (unique on one foot).
            base = jac[:, :6].T
            inv_w = np.tile(self._inverse_weight, len(feet))
            wrench = inv_w * (base.T @ np.linalg.solve((base * inv_w) @ base.T, self._gravity[:6]))
            out[i] = (self._gravity - jac.T @ wrench)[idx.qvel]
        return out

    def _foot_jacobian(self, foot: int) -> np.ndarray:
        """(6, nv) of the foot body's origin: translation, then rotation."""
        mujoco.mj_jacBody(self.model, self.data, self._jacp, self._jacr, foot)
        return np.concatenate([self._jacp, self._jacr])
