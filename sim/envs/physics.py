"""Batched MuJoCo physics for N training environments, stepped with mujoco.rollout.

One low-level step (1/600 s) for all environments per call; torques and
external wrenches come from numpy (the shared actuator model and the
disturbance process), so the whole low-level path runs between physics steps
exactly as on the twin. Each environment may have its own MjModel copy
(domain randomisation of masses, friction and armature).
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
from mujoco import rollout

from puppet.model import ModelIndex

STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
CONTROL_SPEC = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_XFRC_APPLIED


class BatchPhysics:
    """State of N environments as one (N, nstate) array: [time, qpos, qvel]."""

    def __init__(self, model: mujoco.MjModel, num_envs: int, num_threads: int = 2,
                 per_env_models: bool = True):
        self.base = model
        self.num_envs = num_envs
        self.models = [copy.copy(model) for _ in range(num_envs)] if per_env_models else [model] * num_envs
        self.index = ModelIndex.of(model)
        self.nq, self.nv, self.nu, self.nbody = model.nq, model.nv, model.nu, model.nbody
        self._datas = [mujoco.MjData(model) for _ in range(num_threads)]
        self._pool = rollout.Rollout(nthread=num_threads)
        if mujoco.mj_stateSize(model, STATE_SPEC) != 1 + self.nq + self.nv:
            raise ValueError("model has activations, history or plugins; the state layout assumes none")
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key("nominal").id)
        self.state = np.tile(self._get_state(model, data), (num_envs, 1))
        self.ctrl = np.zeros((num_envs, self.nu))
        self.xfrc = np.zeros((num_envs, self.nbody, 6))
        self.sensordata = np.zeros((num_envs, model.nsensordata))
        self._state_out = np.zeros((num_envs, 1, self.state.shape[1]))
        self._sensor_out = np.zeros((num_envs, 1, model.nsensordata))
        self._sensor_slices = {model.sensor(i).name: slice(model.sensor_adr[i], model.sensor_adr[i] + model.sensor_dim[i])
                               for i in range(model.nsensor)}

    @staticmethod
    def _get_state(model, data) -> np.ndarray:
        out = np.empty(mujoco.mj_stateSize(model, STATE_SPEC))
        mujoco.mj_getState(model, data, out, STATE_SPEC)
        return out

    @property
    def qpos(self) -> np.ndarray:
        return self.state[:, 1:1 + self.nq]

    @property
    def qvel(self) -> np.ndarray:
        return self.state[:, 1 + self.nq:]

    def sensor(self, name: str) -> np.ndarray:
        return self.sensordata[:, self._sensor_slices[name]]

    def set_state(self, ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray) -> None:
        self.state[ids, 0] = 0.0
        self.state[ids, 1:1 + self.nq] = qpos
        self.state[ids, 1 + self.nq:] = qvel

    def step(self) -> None:
        """One physics step of every environment with the current ``ctrl`` and ``xfrc``."""
        control = np.concatenate([self.ctrl, self.xfrc.reshape(self.num_envs, -1)], axis=1)[:, None, :]
        self._pool.rollout(self.models, self._datas, self.state, control, control_spec=CONTROL_SPEC,
                           nstep=1, skip_checks=True, state=self._state_out, sensordata=self._sensor_out)
        self.state = self._state_out[:, 0, :].copy()
        self.sensordata = self._sensor_out[:, 0, :].copy()

    def forward_sensors(self, ids: np.ndarray, lift_geoms: np.ndarray | None = None) -> None:
        """Recompute sensors for ``ids`` after their state was set directly (resets).

        ``lift_geoms`` (capsule geom ids): raise the floating base so that none of
        them penetrates the floor, as a kinematic reference pose with noise can.
        """
        data = self._datas[0]
        for i in ids:
            model = self.models[i]
            mujoco.mj_setState(model, data, self.state[i], STATE_SPEC)
            mujoco.mj_kinematics(model, data)
            if lift_geoms is not None:
                axis_z = data.geom_xmat[lift_geoms, 8]  # world z of each capsule's axis
                half, radius = model.geom_size[lift_geoms, 1], model.geom_size[lift_geoms, 0]
                lowest = np.min(data.geom_xpos[lift_geoms, 2] - np.abs(axis_z) * half - radius)
                if lowest < 0.0:
                    self.state[i, 3] -= lowest  # qpos[2], the base height
                    mujoco.mj_setState(model, data, self.state[i], STATE_SPEC)
            mujoco.mj_forward(model, data)
            self.sensordata[i] = data.sensordata

    def close(self) -> None:
        self._pool.close()
