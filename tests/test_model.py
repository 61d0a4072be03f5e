"""The character model against the paper's numbers and the robot description."""

import mujoco
import numpy as np
import pytest

from puppet.model import ModelIndex, load_model
from puppet.robot import ACTUATOR_CLASSES, ROBOT


@pytest.fixture(scope="module")
def model():
    return load_model()


@pytest.fixture(scope="module")
def nominal(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("nominal").id)
    mujoco.mj_forward(model, data)
    return data


def subtree_mass(model, body_name):
    return model.body_subtreemass[model.body(body_name).id]


def test_total_and_part_masses_match_the_paper(model):
    assert model.body_subtreemass[0] == pytest.approx(15.4, rel=0.02)
    torso = model.body_mass[model.body("torso").id]
    assert torso == pytest.approx(5.8, rel=0.02)
    assert subtree_mass(model, "neck") == pytest.approx(2.4, rel=0.02)
    assert subtree_mass(model, "left_hip_yaw_link") == pytest.approx(3.6, rel=0.02)
    assert subtree_mass(model, "right_hip_yaw_link") == pytest.approx(3.6, rel=0.02)


def _geom_z_extent(model, data, name):
    """(lowest, highest) world z of a box or capsule geom."""
    g = model.geom(name).id
    size, pos, rot = model.geom_size[g], data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3)
    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * size
        z = (corners @ rot.T + pos)[:, 2]
        return z.min(), z.max()
    ends = np.array([[0, 0, -size[1]], [0, 0, size[1]]]) @ rot.T + pos
    return ends[:, 2].min() - size[0], ends[:, 2].max() + size[0]


def test_height_and_leg_lengths(model, nominal):
    sole_bottom = _geom_z_extent(model, nominal, "left_sole_in")[0]
    head_top = _geom_z_extent(model, nominal, "head")[1]
    assert sole_bottom == pytest.approx(0.0, abs=1e-3)
    assert head_top - sole_bottom == pytest.approx(0.66, rel=0.02)
    hip = nominal.xpos[model.body("left_thigh").id][2]
    assert hip - sole_bottom == pytest.approx(0.28, rel=0.02)
    # Fully extended leg: hip, knee and ankle pitch at zero.
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("nominal").id)
    for name in ("left_hip_pitch", "left_knee", "left_ankle"):
        data.qpos[model.joint(name).qposadr[0]] = 0.0
    mujoco.mj_forward(model, data)
    extended = data.xpos[model.body("left_thigh").id][2] - _geom_z_extent(model, data, "left_sole_in")[0]
    assert extended == pytest.approx(0.34, rel=0.02)


def test_joints_ranges_and_motors_come_from_the_description(model):
    index = ModelIndex.of(model)
    for i, joint in enumerate(ROBOT.joints):
        mj = model.joint(joint.name)
        assert mj.qposadr[0] == index.qpos[i]
        np.testing.assert_allclose(mj.range, [joint.lower, joint.upper])
        assert model.dof_armature[mj.dofadr[0]] == pytest.approx(ACTUATOR_CLASSES[joint.actuator].armature)
        assert joint.lower <= joint.nominal <= joint.upper
    motors = [model.actuator(i).name for i in index.ctrl]
    assert motors == list(ROBOT.joint_names)
    assert model.opt.timestep == pytest.approx(1 / 600)


def test_actuator_classes_follow_the_paper():
    by_class = {}
    for j in ROBOT.joints:
        kind = j.name.removeprefix("left_").removeprefix("right_")
        by_class.setdefault(j.actuator, set()).add(kind)
    assert by_class == {
        "A1": {"hip_roll", "hip_pitch", "knee"},
        "Go1": {"hip_yaw", "ankle", "neck_forward"},
        "XH540": {"neck_pitch", "neck_yaw", "neck_roll"},
    }
    assert len(ROBOT.indices("leg")) == 10 and len(ROBOT.indices("neck")) == 4


def test_nominal_pose_stands_on_both_feet_with_com_over_support(model, nominal):
    feet = {model.body(n).id for n in ROBOT.foot_bodies}
    touching = {model.geom_bodyid[g] for pair in nominal.contact.geom[: nominal.ncon] for g in pair}
    assert feet <= touching
    com = nominal.subtree_com[model.body("torso").id]
    soles = np.array([nominal.geom_xpos[model.geom(n).id] for n in
                      ("left_sole_out", "right_sole_out")])
    assert soles[1, 1] < com[1] < soles[0, 1]
    assert -0.06 < com[0] < 0.08  # sole extent along x around the ankles


def test_show_function_parts_exist(model):
    for name in ROBOT.show.antenna_joints:
        assert model.actuator(name).trntype == mujoco.mjtTrn.mjTRN_JOINT
        assert model.body_mass[model.jnt_bodyid[model.joint(name).id]] < 0.01
    for name in ROBOT.show.eye_geoms:
        g = model.geom(name).id
        assert model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
    assert model.light(ROBOT.show.lamp_light).id >= 0
