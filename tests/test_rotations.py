"""The batched rotation helpers against MuJoCo's own single-quaternion functions."""

import mujoco
import numpy as np
import pytest

from puppet.control.rotations import quat_mul, quat_to_matrix, rotate, rotate_inverse


def unit_quats(n: int, seed: int) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_quat_mul_is_mujocos_product():
    a, b = unit_quats(50, 0), unit_quats(50, 1)
    expected = np.empty((50, 4))
    for i in range(50):
        mujoco.mju_mulQuat(expected[i], a[i], b[i])
    np.testing.assert_allclose(quat_mul(a, b), expected, atol=1e-15)
    # Broadcasting: one quaternion against a batch, and single quaternions.
    np.testing.assert_allclose(quat_mul(a[0], b), quat_mul(np.repeat(a[:1], 50, 0), b), atol=1e-15)
    assert quat_mul(a[0], b[0]).shape == (4,)


def test_quat_to_matrix_is_mujocos_and_normalises():
    q = unit_quats(50, 2)
    expected = np.empty((50, 9))
    for i in range(50):
        mujoco.mju_quat2Mat(expected[i], q[i])
    np.testing.assert_allclose(quat_to_matrix(q), expected.reshape(50, 3, 3), atol=1e-15)
    np.testing.assert_allclose(quat_to_matrix(3.0 * q), quat_to_matrix(q), atol=1e-15)
    assert quat_to_matrix(q[0]).shape == (3, 3)
    assert quat_to_matrix(q.reshape(5, 10, 4)).shape == (5, 10, 3, 3)


@pytest.mark.parametrize("shape", [(50,), (5, 10)])
def test_rotate_and_its_inverse(shape):
    q = unit_quats(50, 3).reshape(shape + (4,))
    v = np.random.default_rng(4).normal(size=shape + (3,))
    expected = np.empty((50, 3))
    for i, (qi, vi) in enumerate(zip(q.reshape(50, 4), v.reshape(50, 3))):
        mujoco.mju_rotVecQuat(expected[i], vi, qi)
    np.testing.assert_allclose(rotate(q, v), expected.reshape(shape + (3,)), atol=1e-14)
    np.testing.assert_allclose(rotate_inverse(q, rotate(q, v)), v, atol=1e-14)
