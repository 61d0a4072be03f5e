"""Reward terms against hand-computed values (paper, reward table)."""

import numpy as np
import pytest

from puppet.robot import ROBOT
from sim.envs.rewards import WEIGHTS, RewardInputs, WeightBoost, reward_terms, weighted_reward
from sim.reference.state import RefState

J = ROBOT.num_joints
LEG, NECK = ROBOT.indices("leg"), ROBOT.indices("neck")


def ref_state(n=1):
    return RefState(torso_pos=np.tile([0.0, 0.0, 0.34], (n, 1)), torso_quat=np.tile([1.0, 0, 0, 0], (n, 1)),
                    torso_linvel=np.zeros((n, 3)), torso_angvel=np.zeros((n, 3)),
                    q=np.tile(ROBOT.nominal, (n, 1)), qdot=np.zeros((n, J)), contact=np.ones((n, 2), bool))


def inputs(**over):
    base = dict(torso_pos=np.array([[0.0, 0.0, 0.34]]), torso_quat=np.array([[1.0, 0, 0, 0]]),
                torso_linvel=np.zeros((1, 3)), torso_angvel=np.zeros((1, 3)), q=ROBOT.nominal[None].copy(),
                qdot=np.zeros((1, J)), qddot=np.zeros((1, J)), tau=np.zeros((1, J)),
                contact=np.ones((1, 2), bool), action=np.zeros((1, J)), action_prev1=np.zeros((1, J)),
                action_prev2=np.zeros((1, J)), ref=ref_state(), phase=np.zeros(1))
    base.update(over)
    return RewardInputs(**base)


def test_perfect_tracking_scores_every_imitation_term_at_its_maximum():
    t = reward_terms(inputs())
    for name in ("torso_pos_xy", "torso_orientation", "linvel_xy", "linvel_z", "angvel_xy", "angvel_z"):
        assert t[name][0] == pytest.approx(1.0)
    for name in ("leg_pos", "neck_pos", "leg_vel", "neck_vel", "torque", "joint_acc"):
        assert t[name][0] == pytest.approx(0.0)
    assert t["contact"][0] == 2.0
    total, _ = weighted_reward(inputs())
    expected = 1 + 1 + 1 + 1 + 0.5 + 0.5 + 2 * 1.0 + 20.0
    assert total[0] == pytest.approx(expected)


def test_hand_computed_terms():
    quat = np.array([[np.cos(0.05), np.sin(0.05), 0.0, 0.0]])  # 0.1 rad roll
    q = ROBOT.nominal[None].copy()
    q[0, LEG[0]] += 0.1
    q[0, NECK[0]] += 0.05
    a = np.zeros((1, J))
    a[0, LEG[1]] = 0.2
    a1 = np.zeros((1, J))
    a2 = np.zeros((1, J))
    a2[0, LEG[1]] = -0.1
    x = inputs(torso_pos=np.array([[0.03, 0.04, 0.34]]), torso_quat=quat,
               torso_linvel=np.array([[0.1, 0.0, 0.2]]), torso_angvel=np.array([[0.0, 0.3, 0.5]]),
               q=q, tau=np.full((1, J), 2.0), contact=np.array([[True, False]]), action=a,
               action_prev1=a1, action_prev2=a2)
    t = reward_terms(x)
    assert t["torso_pos_xy"][0] == pytest.approx(np.exp(-200 * 0.0025))
    assert t["torso_orientation"][0] == pytest.approx(np.exp(-20 * 0.01))
    assert t["linvel_xy"][0] == pytest.approx(np.exp(-8 * 0.01))
    assert t["linvel_z"][0] == pytest.approx(np.exp(-8 * 0.04))
    assert t["angvel_xy"][0] == pytest.approx(np.exp(-2 * 0.09))
    assert t["angvel_z"][0] == pytest.approx(np.exp(-2 * 0.25))
    assert t["leg_pos"][0] == pytest.approx(-0.01)
    assert t["neck_pos"][0] == pytest.approx(-0.0025)
    assert t["contact"][0] == 1.0
    assert t["torque"][0] == pytest.approx(-4.0 * J)
    assert t["leg_action_rate"][0] == pytest.approx(-0.04)
    assert t["leg_action_acc"][0] == pytest.approx(-(0.2 - 0 + -0.1) ** 2)
    total, logged = weighted_reward(x, clip_negative=False)
    assert total[0] == pytest.approx(sum(WEIGHTS[k] * v[0] for k, v in t.items()))
    assert logged["neck_pos"] == pytest.approx(100 * -0.0025)


def test_boost_applies_only_inside_its_phase_window():
    boost = (WeightBoost("torso_height", 0.4, 0.6, 5.0),)
    inside, _ = weighted_reward(inputs(phase=np.array([0.5])), boost)
    outside, _ = weighted_reward(inputs(phase=np.array([0.7])), boost)
    assert inside[0] - outside[0] == pytest.approx(5.0)  # exp(0) = 1 at perfect height


def test_negative_totals_clip_to_zero_only_when_asked():
    bad = inputs(q=ROBOT.nominal[None] + 1.0)
    assert weighted_reward(bad)[0][0] == 0.0
    assert weighted_reward(bad, clip_negative=False)[0][0] < 0.0


def test_unknown_boost_term_is_refused():
    with pytest.raises(ValueError, match="unknown reward term"):
        WeightBoost("nope", 0, 1, 1)
