"""Spatial algebra against Pinocchio and against itself."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.core.grasp import grasp_blocks, grasp_matrix
from allocsvc.core.spatial import (
    grasp_block,
    quaternion_from_rotation,
    rotation_from_quaternion,
    rotation_from_rpy,
    rpy_from_rotation,
    skew,
)
from allocsvc.errors import InvalidRequest

from ..random_problems import random_rotation


@pytest.mark.parametrize("seed", range(10))
def test_grasp_block_is_pinocchios_dual_action_matrix(seed: int) -> None:
    """B_i = SE3(I, r_i − r_c).toDualActionMatrix(), [linear; angular] order (docs/design.md §5)."""
    lever = np.random.default_rng(seed).normal(size=3)
    expected = pin.SE3(np.eye(3), lever).toDualActionMatrix()
    np.testing.assert_array_equal(grasp_block(lever), expected)


def test_grasp_matrix_reduces_wrenches_to_the_com() -> None:
    """B·φ sums forces and adds the moments (r_i − r_c) × f_i."""
    rng = np.random.default_rng(1)
    positions, com = rng.normal(size=(3, 3)), rng.normal(size=3)
    phi = rng.normal(size=(3, 6))
    net = grasp_matrix(positions, com) @ phi.reshape(-1)
    np.testing.assert_allclose(net[:3], phi[:, :3].sum(axis=0), atol=1e-14)
    torque = sum(phi[i, 3:] + np.cross(positions[i] - com, phi[i, :3]) for i in range(3))
    np.testing.assert_allclose(net[3:], torque, atol=1e-13)
    assert grasp_blocks(positions, com).shape == (3, 6, 6)


def test_skew_is_the_cross_product() -> None:
    r, f = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.7, -1.1])
    np.testing.assert_allclose(skew(r) @ f, np.cross(r, f), atol=1e-15)


@pytest.mark.parametrize("seed", range(10))
def test_quaternion_round_trip_xyzw(seed: int) -> None:
    """[x, y, z, w] order as scipy/ROS; q and −q are the same rotation."""
    rotation = random_rotation(np.random.default_rng(seed))
    q = quaternion_from_rotation(rotation)
    np.testing.assert_allclose(rotation_from_quaternion(q), rotation, atol=1e-14)
    np.testing.assert_allclose(rotation_from_quaternion(-q), rotation, atol=1e-14)
    pin_q = pin.Quaternion(q[3], q[0], q[1], q[2])  # pin takes w first
    np.testing.assert_allclose(pin_q.toRotationMatrix(), rotation, atol=1e-14)


def test_quarter_turn_about_z() -> None:
    s = np.sqrt(0.5)
    np.testing.assert_allclose(
        rotation_from_quaternion([0, 0, s, s]), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15
    )


@pytest.mark.parametrize("bad", [[0, 0, 0, 1.001], [0, 0, 0, 0], [0.1, 0, 0, 1]])
def test_non_unit_quaternion_is_rejected_without_a_wire_path(bad: list[float]) -> None:
    """The model says what is wrong; the codec, which knows the field, adds the pointer."""
    with pytest.raises(InvalidRequest, match="unit norm") as info:
        rotation_from_quaternion(bad)
    assert info.value.path is None


def test_nearly_unit_quaternion_is_accepted() -> None:
    rotation_from_quaternion([0, 0, 0, 1 + 5e-7])


@pytest.mark.parametrize("seed", range(10))
def test_rpy_round_trip_is_rz_ry_rx(seed: int) -> None:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll), away from the singularity."""
    rng = np.random.default_rng(seed)
    angles = rng.uniform([-3, -1.4, -3], [3, 1.4, 3])
    rotation = rotation_from_rpy(angles)
    rx = pin.utils.rotate("x", angles[0])
    ry = pin.utils.rotate("y", angles[1])
    rz = pin.utils.rotate("z", angles[2])
    np.testing.assert_allclose(rotation, rz @ ry @ rx, atol=1e-14)
    back, singular = rpy_from_rotation(rotation)
    np.testing.assert_allclose(back, angles, atol=1e-12)
    assert not singular


def test_rpy_flags_gimbal_lock() -> None:
    _, singular = rpy_from_rotation(rotation_from_rpy([0.2, np.pi / 2 - 1e-5, 0.1]))
    assert singular
