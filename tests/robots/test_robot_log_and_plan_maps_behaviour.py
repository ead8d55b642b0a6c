"""The robot kernel's log6 against Pinocchio's at small and ordinary angles, and a plan's
torque maps' pose errors against forward kinematics (grapples aligned with the task axes)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.codec.robot import decode_robot
from allocsvc.kernels.robot_rows import log6_into
from allocsvc.robots.arm_robot import ArmRobot, torque_maps

GRAVITY = np.array([0.5, -1.0, -9.81])


@pytest.mark.parametrize("theta", [0.9e-4, 3e-5, 0.5, 2.0])
def test_log6_is_pinocchio_s_at_small_and_ordinary_angles(theta: float) -> None:
    """Below θ = 1e-4 the kernel takes the series of V⁻¹'s [ω]×² coefficient: 1/12 + θ²/720."""
    axis = np.array([0.36, -0.48, 0.8])
    pose = pin.SE3(pin.exp3(theta * axis), np.array([0.3, -0.2, 0.5]))
    row = np.concatenate([pose.rotation.reshape(9), pose.translation])
    out = np.full(6, np.nan)
    log6_into(row, out)
    np.testing.assert_allclose(out, pin.log6(pose).vector, rtol=0, atol=1e-15)


def test_a_plan_s_pose_errors_are_the_held_frame_s_distance_from_a_task_aligned_grapple() -> None:
    half = math.sqrt(0.5)
    arm = decode_robot(
        {"model": "ur5", "q": [0.1, -1.2, 1.5, -1.8, -1.57, 0.3],
         "base": {"position": [0.3, -0.2, 0.1], "orientation": [half, 0.0, 0.0, half]}},
        "/arms/0/robot",
    )  # fmt: skip
    assert isinstance(arm, ArmRobot)
    rng = np.random.default_rng(3)
    q = arm.q + 0.3 * rng.normal(size=(4, 6))
    zeros = np.zeros((4, 6))
    origins = rng.normal(size=(4, 3)) * 0.3
    maps = torque_maps(arm, (q, zeros, zeros), origins, GRAVITY)
    model = arm.robot.model
    data = model.createData()
    for k in range(4):
        pin.framesForwardKinematics(model, data, q[k])
        hand = arm.base_in_task * data.oMf[arm.frame_id]
        wanted = pin.SE3(np.eye(3), origins[k]) * arm.frame_in_grapple
        position, angle = maps.pose_errors[k]
        assert position == pytest.approx(
            np.linalg.norm(hand.translation - wanted.translation), 1e-12
        )
        assert angle == pytest.approx(
            np.linalg.norm(pin.log3(hand.rotation.T @ wanted.rotation)), 1e-9
        )
        assert angle > 0.1  # the hand is turned from the task axes: the grapple's rotation counts
