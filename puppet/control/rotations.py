"""Batched rotation, quaternion and planar-pose helpers, shared by control, animation and sim.

Conventions: rotation matrices have shape (..., 3, 3) and map body to world
coordinates; quaternions are (..., 4) in (w, x, y, z) order, as MuJoCo stores
them, unit norm; angles are radians. ZYX Euler angles are given as (roll,
pitch, yaw) and compose as R = Rz(yaw) @ Ry(pitch) @ Rx(roll). A planar pose
is (..., 3) = (x, y, yaw).
"""

from __future__ import annotations

import numpy as np


def _hamilton_table() -> np.ndarray:
    """(16, 4): the Hamilton product is bilinear, a * b = (a outer b).flat @ table."""
    t = np.zeros((4, 4, 4))
    for i in range(4):
        t[0, i, i] = t[i, 0, i] = 1.0  # the real unit
    # Products of the imaginary units (1 = i, 2 = j, 3 = k): e_a e_b = sign e_c.
    for (a, b), (c, sign) in {(1, 1): (0, -1), (2, 2): (0, -1), (3, 3): (0, -1),
                              (1, 2): (3, 1), (2, 3): (1, 1), (3, 1): (2, 1),
                              (2, 1): (3, -1), (3, 2): (1, -1), (1, 3): (2, -1)}.items():
        t[a, b, c] = sign
    return t.reshape(16, 4)


def _rotation_table() -> np.ndarray:
    """(16, 9): the rotation matrix of q is a quadratic form, |q|^2 R = (q outer q).flat @ table."""
    w, x, y, z = range(4)
    entries = {  # (row, column): {(i, j): coefficient of q_i q_j}
        (0, 0): {(w, w): 1, (x, x): 1, (y, y): -1, (z, z): -1},
        (1, 1): {(w, w): 1, (x, x): -1, (y, y): 1, (z, z): -1},
        (2, 2): {(w, w): 1, (x, x): -1, (y, y): -1, (z, z): 1},
        (0, 1): {(x, y): 2, (w, z): -2}, (1, 0): {(x, y): 2, (w, z): 2},
        (0, 2): {(x, z): 2, (w, y): 2}, (2, 0): {(x, z): 2, (w, y): -2},
        (1, 2): {(y, z): 2, (w, x): -2}, (2, 1): {(y, z): 2, (w, x): 2},
    }
    t = np.zeros((4, 4, 3, 3))
    for (row, col), terms in entries.items():
        for (i, j), c in terms.items():
            t[i, j, row, col] = c
    return t.reshape(16, 9)


# One outer product and one matrix product each: these helpers run every tick on (1, 4)
# arrays, where numpy's per-call overhead costs more than the maths, and on the training
# batches, where the same two calls are as fast as component-wise code.
_HAMILTON = _hamilton_table()
_ROTATION = _rotation_table()


def _outer_flat(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    outer = a[..., :, None] * b[..., None, :]
    return outer.reshape(outer.shape[:-2] + (16,))


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return _outer_flat(np.asarray(a, dtype=float), np.asarray(b, dtype=float)) @ _HAMILTON


_CONJ = np.array([1.0, -1.0, -1.0, -1.0])


def quat_conj(q: np.ndarray) -> np.ndarray:
    return q * _CONJ



def quat_from_yaw(yaw: np.ndarray) -> np.ndarray:
    half = 0.5 * np.asarray(yaw, dtype=float)
    out = np.zeros(half.shape + (4,))
    out[..., 0] = np.cos(half)
    out[..., 3] = np.sin(half)
    return out


def quat_from_euler_zyx(roll, pitch, yaw) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = np.cos(0.5 * np.asarray(roll)), np.sin(0.5 * np.asarray(roll))
    cp, sp = np.cos(0.5 * np.asarray(pitch)), np.sin(0.5 * np.asarray(pitch))
    cy, sy = np.cos(0.5 * np.asarray(yaw)), np.sin(0.5 * np.asarray(yaw))
    return np.stack([
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ], axis=-1)


def yaw_of(q: np.ndarray) -> np.ndarray:
    """Heading (rotation about world z) of the frame's x axis."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by q."""
    return (quat_to_matrix(q) @ np.asarray(v, dtype=float)[..., None])[..., 0]


def rotate_inverse(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Express world vectors v (..., 3) in q's frame."""
    return (np.swapaxes(quat_to_matrix(q), -1, -2) @ np.asarray(v, dtype=float)[..., None])[..., 0]


def box_minus(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation vector (..., 3) of b^-1 a: the orientation error a [-] b, in rad."""
    d = quat_mul(quat_conj(b), a)
    d = np.where(d[..., :1] < 0, -d, d)  # shortest way round
    s = np.linalg.norm(d[..., 1:], axis=-1, keepdims=True)
    angle = 2 * np.arctan2(s, d[..., :1])
    return np.where(s > 1e-9, d[..., 1:] / np.maximum(s, 1e-12) * angle, 2 * d[..., 1:])


def wrap_angle(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def rot_axis(axis: int, angle: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation by ``angle`` (...,) about the principal axis 0=x, 1=y, 2=z."""
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros(angle.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def euler_zyx(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(..., 3, 3) = Rz(yaw) Ry(pitch) Rx(roll)."""
    return rot_axis(2, yaw) @ rot_axis(1, pitch) @ rot_axis(0, roll)


def matrix_to_euler_zyx(R: np.ndarray) -> np.ndarray:
    """(..., 3) (roll, pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll); pitch in [-pi/2, pi/2]."""
    roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    pitch = np.arcsin(np.clip(-R[..., 2, 0], -1.0, 1.0))
    yaw = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternion (w, x, y, z) with w >= 0 of the rotation matrices R (..., 3, 3)."""
    R = np.asarray(R, dtype=float)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    # Four candidate magnitudes; pick the numerically largest per element.
    cand = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22,
                     1 - m00 + m11 - m22, 1 - m00 - m11 + m22], axis=-1)
    k = np.argmax(cand, axis=-1)
    r = 0.5 * np.sqrt(np.maximum(np.take_along_axis(cand, k[..., None], -1)[..., 0], 1e-300))
    f = 0.25 / r
    a21, a12 = R[..., 2, 1], R[..., 1, 2]
    a02, a20 = R[..., 0, 2], R[..., 2, 0]
    a10, a01 = R[..., 1, 0], R[..., 0, 1]
    d21, d02, d10 = a21 - a12, a02 - a20, a10 - a01
    s21, s02, s10 = a21 + a12, a02 + a20, a10 + a01
    q = np.stack([
        np.select([k == 0, k == 1, k == 2], [r, d21 * f, d02 * f], d10 * f),
        np.select([k == 0, k == 1, k == 2], [d21 * f, r, s10 * f], s02 * f),
        np.select([k == 0, k == 1, k == 2], [d02 * f, s10 * f, r], s21 * f),
        np.select([k == 0, k == 1, k == 2], [d10 * f, s02 * f, s21 * f], r),
    ], axis=-1)
    return q * np.where(q[..., :1] < 0, -1.0, 1.0)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices of the quaternions q (..., 4) (w, x, y, z), normalised here."""
    q = np.asarray(q, dtype=float)
    flat = _outer_flat(q, q)
    norm2 = flat[..., ::5].sum(axis=-1, keepdims=True)  # the diagonal: w^2 + x^2 + y^2 + z^2
    return (flat @ _ROTATION / norm2).reshape(q.shape[:-1] + (3, 3))


def rotation_log(R: np.ndarray) -> np.ndarray:
    """(..., 3) rotation vector (axis * angle, rad) of R (..., 3, 3); angles below pi."""
    cos = np.clip((np.trace(R, axis1=-2, axis2=-1) - 1) / 2, -1.0, 1.0)
    angle = np.arccos(cos)
    v = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                  R[..., 1, 0] - R[..., 0, 1]], axis=-1)
    sin = np.sin(angle)
    scale = np.where(sin > 1e-9, angle / (2 * np.where(sin > 1e-9, sin, 1.0)), 0.5)
    return v * scale[..., None]


def angular_velocity(R_prev: np.ndarray, R_next: np.ndarray, dt) -> np.ndarray:
    """(..., 3) world-frame angular velocity (rad/s) taking R_prev to R_next over ``dt`` s
    (a scalar or an array broadcasting against (..., 3))."""
    return rotation_log(R_next @ np.swapaxes(R_prev, -1, -2)) / dt



def se2_compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 3) planar pose a * b: b given in a's frame, returned in a's parent frame."""
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    return np.stack([a[..., 0] + c * b[..., 0] - s * b[..., 1],
                     a[..., 1] + s * b[..., 0] + c * b[..., 1],
                     a[..., 2] + b[..., 2]], axis=-1)


def se2_inverse(a: np.ndarray) -> np.ndarray:
    """(..., 3) inverse planar pose."""
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    return np.stack([-c * a[..., 0] - s * a[..., 1], s * a[..., 0] - c * a[..., 1], -a[..., 2]],
                    axis=-1)


def se2_exp(twist: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(..., 3) pose reached after ``t`` s (...,) moving with the body-frame twist (vx, vy, omega).

    This is how a path frame moves under a constant velocity command: a circular arc
    (a straight line when omega is zero).
    """
    vx, vy, w = twist[..., 0], twist[..., 1], twist[..., 2]
    th = w * t
    small = np.abs(th) < 1e-6
    th_safe = np.where(small, 1.0, th)
    # sin(th)/th and (1 - cos(th))/th, with their series near zero.
    a = np.where(small, 1 - th ** 2 / 6, np.sin(th_safe) / th_safe)
    b = np.where(small, th / 2 - th ** 3 / 24, (1 - np.cos(th_safe)) / th_safe)
    return np.stack([t * (a * vx - b * vy), t * (b * vx + a * vy), th], axis=-1)


def rotation_exp(v: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrix of the rotation vector v (..., 3) (axis * angle, rad)."""
    v = np.asarray(v, dtype=float)
    angle = np.linalg.norm(v, axis=-1)
    small = angle < 1e-9
    safe = np.where(small, 1.0, angle)
    a = np.where(small, 1.0 - angle ** 2 / 6, np.sin(angle) / safe)
    b = np.where(small, 0.5 - angle ** 2 / 24, (1 - np.cos(angle)) / safe ** 2)
    K = np.zeros(v.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)
