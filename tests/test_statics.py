"""The support statics of the walking and bow warm starts, and the controllers on them."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from puppet.model import ModelIndex, load_model
from puppet.robot import ROBOT
from sim.envs.env import EnvConfig, PuppetEnv
from sim.envs.tasks import make_task
from sim.statics import SupportStatics
from sim.warmstart import BalanceController, controller_for, gravity_feedforward

LEFT_SWING, RIGHT_SWING, DOUBLE = 0.25, 0.75, 0.45  # phases of the walk in place


@pytest.fixture(scope="module")
def statics():
    return SupportStatics()


def _walk_reference(phase: float):
    ref, _ = make_task("walking").reference(np.zeros((1, 3)), np.array([phase]), np.zeros((1, 7)))
    return ref


def _joint_drift(ref, torques: np.ndarray, seconds: float = 0.05) -> float:
    """Largest joint motion (rad) of the free robot started at rest in the reference pose,
    its motors applying constant ``torques``."""
    model = load_model()
    data = mujoco.MjData(model)
    index = ModelIndex.of(model)
    data.qpos[:] = ref.qpos(model.qpos0, index.qpos)[0]
    q0 = data.qpos[index.qpos].copy()
    for _ in range(int(seconds / model.opt.timestep)):
        data.ctrl[index.ctrl] = torques
        mujoco.mj_step(model, data)
    return float(np.abs(data.qpos[index.qpos] - q0).max())


def test_on_one_foot_the_stance_hip_roll_carries_the_body(statics):
    left_swing, right_swing = (statics.torques(_walk_reference(p))[0] for p in (LEFT_SWING, RIGHT_SWING))
    roll_l, roll_r = ROBOT.index("left_hip_roll"), ROBOT.index("right_hip_roll")
    assert abs(left_swing[roll_r]) > 8.0  # N m; about 0 standing on both feet
    assert np.all(np.abs(left_swing[ROBOT.indices("leg")[:5]]) < 1.5)  # the swing leg holds itself only
    # The gait is mirror-symmetric, and so are its statics.
    assert right_swing[roll_l] == pytest.approx(-left_swing[roll_r], abs=0.05)
    assert right_swing[ROBOT.index("left_knee")] == pytest.approx(left_swing[ROBOT.index("right_knee")], abs=0.05)


def test_on_two_feet_the_weight_is_shared_without_squeezing(statics):
    tau = statics.torques(_walk_reference(DOUBLE))[0]
    knee_l, knee_r = tau[ROBOT.index("left_knee")], tau[ROBOT.index("right_knee")]
    assert knee_l > 4.0 and knee_r > 4.0  # both legs carry weight
    assert abs(tau[ROBOT.index("left_hip_roll")]) < 1.0 and abs(tau[ROBOT.index("right_hip_roll")]) < 1.0


@pytest.mark.parametrize("phase, ratio", [(DOUBLE, 0.15), (LEFT_SWING, 0.5)])
def test_the_torques_hold_the_pose_where_none_let_it_collapse(statics, phase, ratio):
    ref = _walk_reference(phase)
    held = _joint_drift(ref, statics.torques(ref)[0])
    collapsed = _joint_drift(ref, np.zeros(ROBOT.num_joints))
    assert collapsed > 0.05
    assert held < ratio * collapsed


def _single_support(controller, steps: int = 100) -> float:
    """Fraction of robot-steps with exactly one foot down, walking in place."""
    env = PuppetEnv(make_task("walking"), EnvConfig(num_envs=8, seed=4, num_threads=1, disturbances=False))
    env.command_scale = 0.0
    single = 0
    try:
        env.reset(np.arange(env.num_envs))
        for _ in range(steps):
            env.step(controller(env))
            down = [env.physics.sensor(f"{side}_foot_touch")[:, 0] > 0 for side in ("left", "right")]
            single += int(np.sum(down[0] ^ down[1]))
    finally:
        env.close()
    return single / (steps * 8)


def test_the_walking_controller_steps_where_the_standing_feedforward_shuffles():
    # The reference walk in place has 76 % single support.
    shuffling = _single_support(BalanceController(gravity_feedforward(make_task("standing"))))
    stepping = _single_support(controller_for("walking"))
    assert shuffling < 0.25
    assert stepping > 0.5


def _bows_kept(controller, steps: int = 150) -> float:
    """Fraction of 8 bows from random phases (no disturbances) that no early end cuts short."""
    env = PuppetEnv(make_task("bow"), EnvConfig(num_envs=8, seed=2, num_threads=1, disturbances=False))
    kept = np.ones(env.num_envs, dtype=bool)
    try:
        env.reset(np.arange(env.num_envs))
        for k in range(steps):
            env.step(controller(env))
            kept &= env.episode_length == k + 1  # a reset starts the count again
    finally:
        env.close()
    return float(kept.mean())


def test_the_bow_controller_holds_the_lean_where_the_standing_feedforward_tips():
    # The bow leans the torso 0.3 rad forward: its hips carry more than standing's.
    assert controller_for("bow").statics is not None
    assert _bows_kept(controller_for("bow")) >= 7 / 8
    assert _bows_kept(BalanceController(gravity_feedforward(make_task("standing")))) <= 4 / 8
