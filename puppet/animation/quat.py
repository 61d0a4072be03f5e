"""Scalar quaternion helpers for the engine's per-tick path (pure Python floats, no numpy).

Same conventions as puppet/control/rotations.py (which is batched numpy, for
arrays): quaternions are (w, x, y, z) tuples of unit norm; ZYX Euler angles
are (roll, pitch, yaw) in radians with R = Rz(yaw) Ry(pitch) Rx(roll). At
one pose per tick, plain floats are several times faster than numpy calls.
"""

from __future__ import annotations

import math

Quat = tuple[float, float, float, float]
IDENTITY: Quat = (1.0, 0.0, 0.0, 0.0)


def mul(a: Quat, b: Quat) -> Quat:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def conj(q: Quat) -> Quat:
    return (q[0], -q[1], -q[2], -q[3])


def normalize(q: Quat) -> Quat:
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n < 1e-12:
        return IDENTITY
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def from_zyx(roll: float, pitch: float, yaw: float) -> Quat:
    """Quaternion of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


def to_zyx(q: Quat) -> tuple[float, float, float]:
    """(roll, pitch, yaw) with pitch in [-pi/2, pi/2]."""
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    pitch = math.asin(1.0 if s > 1.0 else -1.0 if s < -1.0 else s)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def slerp(a: Quat, b: Quat, u: float) -> Quat:
    """Spherical interpolation from ``a`` (u = 0) to ``b`` (u = 1), the short way round."""
    dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
    if dot < 0.0:
        b = (-b[0], -b[1], -b[2], -b[3])
        dot = -dot
    if dot > 0.9995:  # nearly parallel: normalised lerp is exact to ~1e-7
        return normalize((a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]),
                          a[2] + u * (b[2] - a[2]), a[3] + u * (b[3] - a[3])))
    theta = math.acos(dot)
    s = math.sin(theta)
    wa, wb = math.sin((1.0 - u) * theta) / s, math.sin(u * theta) / s
    return (wa * a[0] + wb * b[0], wa * a[1] + wb * b[1], wa * a[2] + wb * b[2],
            wa * a[3] + wb * b[3])


def angle_between(a: Quat, b: Quat) -> float:
    """The rotation angle (rad, 0..pi) that takes orientation ``a`` to ``b``."""
    dot = abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3])
    return 2.0 * math.acos(min(1.0, dot))
