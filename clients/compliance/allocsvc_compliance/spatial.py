"""Spatial algebra for the simulation: rotations, quaternions, poses, rotation vectors.

Numpy only, no I/O. Quaternions are [x, y, z, w] (scalar last, the wire convention of
docs/design.md §3). A rotation matrix ``R_a_b`` takes b-axes coordinates to a-axes coordinates; a
`Pose` ``T_a_b`` is frame b in frame a. Functions that take stacks work on the last axes, so
``(n, 3)`` rotation vectors give ``(n, 3, 3)`` matrices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

_SMALL_ANGLE = 1e-8
"""Below this angle [rad] the series forms of Rodrigues' formula and its inverse are used."""


def cross3(a: FloatArray, b: FloatArray) -> FloatArray:
    """a × b of two 3-vectors (np.cross is ~10× slower on single vectors)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def cross_rows(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise a_i × b_i of two (n, 3) stacks."""
    return np.stack(
        [
            a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
        ],
        axis=1,
    )


def skew(vector: ArrayLike) -> FloatArray:
    """The skew matrix X(r) with X(r) @ f = r × f; stacks ``(..., 3)`` → ``(..., 3, 3)``."""
    v = np.asarray(vector, dtype=float)
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def _rotation_from_single_rotvec(rv: FloatArray) -> FloatArray:
    x, y, z = float(rv[0]), float(rv[1]), float(rv[2])
    angle2 = x * x + y * y + z * z
    if angle2 < _SMALL_ANGLE**2:
        a, b = 1.0 - angle2 / 6.0, 0.5 - angle2 / 24.0
    else:
        angle = math.sqrt(angle2)
        a, b = math.sin(angle) / angle, (1.0 - math.cos(angle)) / angle2
    return np.array(
        [
            [1.0 - b * (y * y + z * z), b * x * y - a * z, b * x * z + a * y],
            [b * x * y + a * z, 1.0 - b * (x * x + z * z), b * y * z - a * x],
            [b * x * z - a * y, b * y * z + a * x, 1.0 - b * (x * x + y * y)],
        ]
    )


def rotation_from_rotvec(rotvec_rad: ArrayLike) -> FloatArray:
    """Rodrigues' formula: rotation vector (axis · angle [rad]) → rotation matrix, stackable."""
    rv = np.asarray(rotvec_rad, dtype=float)
    if rv.ndim == 1:
        return _rotation_from_single_rotvec(rv)
    angle = np.linalg.norm(rv, axis=-1)[..., None, None]
    k = skew(rv)
    k2 = k @ k
    small = angle < _SMALL_ANGLE
    safe = np.where(small, 1.0, angle)
    a = np.where(small, 1.0 - angle**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - angle**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    return np.asarray(np.eye(3) + a * k + b * k2)


def _rotvec_from_single_rotation(r: FloatArray) -> FloatArray:
    """`rotvec_from_rotation` of one 3 × 3 matrix, in scalars (the controllers call it per tick)."""
    cos_angle = min(1.0, max(-1.0, 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)))
    angle = math.acos(cos_angle)
    x = 0.5 * (r[2, 1] - r[1, 2])
    y = 0.5 * (r[0, 2] - r[2, 0])
    z = 0.5 * (r[1, 0] - r[0, 1])
    factor = 1.0 + angle * angle / 6.0 if angle < _SMALL_ANGLE else angle / math.sin(angle)
    return np.array([factor * x, factor * y, factor * z])


def rotvec_from_rotation(rotation: ArrayLike) -> FloatArray:
    """Inverse of `rotation_from_rotvec` for angles below π (log map), stackable.

    Accurate for the small relative rotations of the grasp springs and for tracking errors;
    angles within 1e-6 of π are not expected here and lose accuracy.
    """
    r = np.asarray(rotation, dtype=float)
    if r.ndim == 2:
        return _rotvec_from_single_rotation(r)
    cos_angle = np.clip((np.trace(r, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos_angle)
    axis_sin = 0.5 * np.stack(
        [r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]],
        axis=-1,
    )  # = sin(angle) · axis
    small = angle < _SMALL_ANGLE
    sin_angle = np.sin(angle)
    factor = np.where(small, 1.0 + angle**2 / 6.0, angle / np.where(small, 1.0, sin_angle))
    return np.asarray(factor[..., None] * axis_sin)


def rotation_angle_rad(rotation: FloatArray) -> float:
    """Angle [rad] of one rotation, in [0, π] (atan2 form: accurate near 0 and near π)."""
    r = np.asarray(rotation, dtype=float)
    sin_axis = (r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1])
    sin_twice = math.sqrt(sin_axis[0] ** 2 + sin_axis[1] ** 2 + sin_axis[2] ** 2)
    return math.atan2(0.5 * sin_twice, 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0))


def quat_from_rotation(rotation: FloatArray) -> FloatArray:
    """Rotation matrix → unit quaternion [x, y, z, w] with w ≥ 0 (Shepperd's method)."""
    r = np.asarray(rotation, dtype=float)
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    if trace > 0.0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = np.array(
            [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s]
        )
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = np.empty(4)
        q[i] = 0.25 * s
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
        q[3] = (r[k, j] - r[j, k]) / s
    q /= np.linalg.norm(q)
    return q if q[3] >= 0.0 else -q


def rotation_from_quat(quat_xyzw: FloatArray) -> FloatArray:
    """Unit quaternion [x, y, z, w] → rotation matrix (the quaternion is normalised first)."""
    x, y, z, w = np.asarray(quat_xyzw, dtype=float) / np.linalg.norm(quat_xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_multiply(a_xyzw: FloatArray, b_xyzw: FloatArray) -> FloatArray:
    """Hamilton product a ⊗ b of quaternions [x, y, z, w] (rotation a after rotation b)."""
    ax, ay, az, aw = a_xyzw
    bx, by, bz, bw = b_xyzw
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def quat_from_rotvec(rotvec_rad: ArrayLike) -> FloatArray:
    """Rotation vector (axis · angle [rad]) → unit quaternion [x, y, z, w]."""
    rv = np.asarray(rotvec_rad, dtype=float)
    angle = float(np.linalg.norm(rv))
    if angle < _SMALL_ANGLE:
        return np.array([0.5 * rv[0], 0.5 * rv[1], 0.5 * rv[2], 1.0 - angle**2 / 8.0])
    s = np.sin(0.5 * angle) / angle
    return np.array([s * rv[0], s * rv[1], s * rv[2], np.cos(0.5 * angle)])


def mean_rotation(rotations: FloatArray) -> FloatArray:
    """Chordal mean of a stack of rotations ``(n, 3, 3)``: the SO(3) matrix nearest their sum."""
    u, _, vt = np.linalg.svd(np.sum(rotations, axis=0))
    d = np.sign(np.linalg.det(u @ vt))
    return np.asarray(u @ np.diag([1.0, 1.0, d]) @ vt)


@dataclass(frozen=True)
class Pose:
    """A frame b in a frame a: ``position`` of b's origin in a [m], ``rotation`` R_a_b.

    Composition follows the frame algebra of the paper's eq. (1): ``T_a_c = T_a_b @ T_b_c``.
    """

    position: FloatArray
    rotation: FloatArray

    @staticmethod
    def identity() -> Pose:
        """The identity pose."""
        return Pose(np.zeros(3), np.eye(3))

    @staticmethod
    def from_rotvec(position_m: Any, rotvec_rad: Any) -> Pose:
        """A pose from a position [m] and a rotation vector [rad]."""
        return Pose(np.asarray(position_m, dtype=float), rotation_from_rotvec(rotvec_rad))

    @staticmethod
    def from_wire(pose: dict[str, Any]) -> Pose:
        """From the wire form ``{"position": [...], "orientation": [x, y, z, w]}``."""
        return Pose(
            np.asarray(pose.get("position", [0.0, 0.0, 0.0]), dtype=float),
            rotation_from_quat(np.asarray(pose.get("orientation", [0.0, 0.0, 0.0, 1.0]))),
        )

    def __matmul__(self, other: Pose) -> Pose:
        return Pose(self.position + self.rotation @ other.position, self.rotation @ other.rotation)

    def inverse(self) -> Pose:
        """The inverse transform (frame a in frame b)."""
        rt = self.rotation.T
        return Pose(-rt @ self.position, rt)

    def transform_point(self, point_in_b: FloatArray) -> FloatArray:
        """A point given in b, in a coordinates [m]."""
        return np.asarray(self.position + self.rotation @ point_in_b)

    def to_wire(self) -> dict[str, list[float]]:
        """The wire form ``{"position": [x, y, z], "orientation": [qx, qy, qz, qw]}``."""
        return {
            "position": [float(v) for v in self.position],
            "orientation": [float(v) for v in quat_from_rotation(self.rotation)],
        }

    def perturbed(self, position_offset_m: FloatArray, rotvec_offset_rad: FloatArray) -> Pose:
        """This pose moved by an offset expressed in the parent (a) axes: R ← exp(δθ)·R."""
        return Pose(
            self.position + position_offset_m,
            rotation_from_rotvec(rotvec_offset_rad) @ self.rotation,
        )
