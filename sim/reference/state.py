"""The kinematic reference state x_t that the policies learn to imitate (paper, Animation Input)."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass
class RefState:
    """A batch of N reference states; all quantities in world coordinates.

    torso_pos    (N, 3) m, torso body origin
    torso_quat   (N, 4) (w, x, y, z), torso orientation
    torso_linvel (N, 3) m/s, torso origin velocity
    torso_angvel (N, 3) rad/s, torso angular velocity
    q            (N, J) rad, joint positions in ``ROBOT`` joint order
    qdot         (N, J) rad/s
    contact      (N, 2) bool, foot contact (left, right)
    """

    torso_pos: np.ndarray
    torso_quat: np.ndarray
    torso_linvel: np.ndarray
    torso_angvel: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    contact: np.ndarray

    def __len__(self) -> int:
        return int(self.torso_pos.shape[0])

    def take(self, idx) -> "RefState":
        """The states at ``idx`` (an index array, slice or boolean mask)."""
        return RefState(**{f.name: getattr(self, f.name)[idx] for f in fields(self)})

    def where(self, mask: np.ndarray, other: "RefState") -> "RefState":
        """These states with the rows at boolean ``mask`` (N,) replaced, in order, by ``other``'s."""
        out = {}
        for f in fields(self):
            values = getattr(self, f.name).copy()
            values[mask] = getattr(other, f.name)
            out[f.name] = values
        return RefState(**out)

    @staticmethod
    def concatenate(states: list["RefState"]) -> "RefState":
        return RefState(**{f.name: np.concatenate([getattr(s, f.name) for s in states])
                           for f in fields(RefState)})

    def qpos(self, model_qpos0: np.ndarray, qpos_adr: np.ndarray) -> np.ndarray:
        """(N, nq) MuJoCo qpos: the free joint from the torso pose, the joints at ``qpos_adr``."""
        out = np.repeat(model_qpos0[None], len(self), axis=0)
        out[:, 0:3] = self.torso_pos
        out[:, 3:7] = self.torso_quat
        out[:, qpos_adr] = self.q
        return out
