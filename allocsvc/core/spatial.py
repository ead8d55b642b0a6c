"""Spatial algebra: skew matrices, unit quaternions [x, y, z, w], roll-pitch-yaw, grasp blocks.

Conventions (docs/design.md §3): wrenches are [force; torque], twists [linear; angular]; quaternions
are [x, y, z, w] (scipy/ROS order; `pin.Quaternion(w, x, y, z)` takes w first, `coeffs()` returns
[x, y, z, w]); roll-pitch-yaw is R = Rz(yaw)·Ry(pitch)·Rx(roll), Pinocchio's `pin.rpy` convention.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidRequest
from ..tolerances import QUATERNION_NORM_TOLERANCE

GIMBAL_LOCK_COS_PITCH = 1e-3
"""|cos(pitch)| below this marks roll-pitch-yaw coordinates as near their singularity."""

Array = NDArray[np.float64]


def skew(vector: ArrayLike) -> Array:
    """Return X(r), the skew matrix with X(r)·f = r × f.

    Parameters
    ----------
    vector
        3-vector r.
    """
    x, y, z = np.asarray(vector, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rotation_from_quaternion(quaternion_xyzw: ArrayLike) -> Array:
    """Rotation matrix of a unit quaternion [x, y, z, w].

    Raises
    ------
    InvalidRequest
        If the norm is off by more than `QUATERNION_NORM_TOLERANCE` or an entry is not finite
        (without a path: the caller knows which field it decoded).
    """
    # Four Python floats: cheaper than numpy calls on a 4-vector (once per pose per request).
    x, y, z, w = np.asarray(quaternion_xyzw, dtype=float).tolist()
    norm = math.sqrt(x * x + y * y + z * z + w * w)  # inf or NaN if an entry is not finite
    if not abs(norm - 1.0) <= QUATERNION_NORM_TOLERANCE:
        raise InvalidRequest(
            f"quaternion [x, y, z, w] must have unit norm (|q| = {norm:.9g}, "
            f"tolerance {QUATERNION_NORM_TOLERANCE:g})"
        )
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_from_rotation(rotation: ArrayLike) -> Array:
    """Unit quaternion [x, y, z, w] of a rotation matrix, with w ≥ 0 (q and −q are one rotation)."""
    coeffs = np.array(pin.Quaternion(np.asarray(rotation, dtype=float)).coeffs(), dtype=float)
    coeffs /= np.linalg.norm(coeffs)
    return -coeffs if coeffs[3] < 0 else coeffs


def rpy_from_rotation(rotation: ArrayLike) -> tuple[Array, bool]:
    """Roll, pitch, yaw [rad] with R = Rz(yaw)·Ry(pitch)·Rx(roll), and the near-singularity flag.

    Returns
    -------
    rpy, near_singular
        The angles (Ψ, Θ, Φ) of eq. 3 and whether |cos Θ| < `GIMBAL_LOCK_COS_PITCH`.
    """
    angles = np.asarray(pin.rpy.matrixToRpy(np.asarray(rotation, dtype=float)), dtype=float)
    return angles, bool(abs(np.cos(angles[1])) < GIMBAL_LOCK_COS_PITCH)


def rotation_from_rpy(rpy: ArrayLike) -> Array:
    """Rotation matrix Rz(yaw)·Ry(pitch)·Rx(roll) of roll-pitch-yaw angles [rad]."""
    roll, pitch, yaw = np.asarray(rpy, dtype=float)
    return np.asarray(pin.rpy.rpyToMatrix(roll, pitch, yaw), dtype=float)


def grasp_block(lever_in_task: ArrayLike) -> Array:
    """Grasp block B_i = [[I3, 0], [X(r_i − r_c), I3]] (eq. 10) of a lever arm r_i − r_c [m].

    Maps the wrench [f_i; t_i] applied at grapple origin i to the same wrench reduced to the
    CoM, task axes. Equal to ``pin.SE3(I, r_i − r_c).toDualActionMatrix()`` (tested); built in
    numpy because that is 20× faster than the Pinocchio object round trip on this hot path.
    """
    block = np.eye(6)
    block[3:, :3] = skew(lever_in_task)
    return block


def block_rotation(rotation: ArrayLike) -> Array:
    """Q = diag(R, R): rotates a wrench [force; torque] or a twist from frame F to task axes."""
    rotation = np.asarray(rotation, dtype=float)
    q = np.zeros((6, 6))
    q[:3, :3] = rotation
    q[3:, 3:] = rotation
    return q
