"""One arm state's torque map and the arm's derived fields, against Pinocchio called directly.

`torque_map` gives τ = τ₀ + A φ at the arm's own state or at a state handed to it; the oracle is
``rnea(q, dq, ddq, fext)`` with the load's wrench on the hand as an external force
(`scenes.rnea_with_fext`, the oracle of test_joint_torques).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.codec.robot import decode_robot
from allocsvc.robots import effort_ratios, torque_map
from allocsvc.robots.arm_robot import ArmRobot, effort_ratio, joint_torques

from .scenes import rnea_with_fext

UR5_Q = [0.1, -1.2, 1.5, -1.8, -1.57, 0.3]
GRAVITY = np.array([0.5, -1.0, -9.81])


def ur5() -> ArmRobot:
    half = math.sqrt(0.5)
    arm = decode_robot(
        {
            "model": "ur5",
            "q": UR5_Q,
            "dq": [0.2, -0.1, 0.3, 0.0, 0.1, -0.2],
            "ddq": [0.5, 0.0, -0.4, 0.2, 0.0, 0.1],
            "base": {"position": [0.3, -0.2, 0.1], "orientation": [half, 0.0, 0.0, half]},
        },
        "/arms/0/robot",
    )
    assert isinstance(arm, ArmRobot)
    return arm


@pytest.mark.parametrize("own_state", [True, False], ids=["own_state", "given_state"])
def test_a_torque_map_is_rnea_with_the_wrench_on_the_hand(own_state: bool) -> None:
    rng = np.random.default_rng(5)
    arm = ur5()
    state = (arm.q, arm.dq, arm.ddq) if own_state else (
        arm.q + 0.4 * rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
    )  # fmt: skip
    grapple = pin.SE3(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3), np.array([0.4, 0.1, 0.5]))
    mapped = torque_map(arm, grapple, GRAVITY, None if own_state else state)
    for wrench in (np.zeros(6), rng.normal(size=6) * [30, 30, 30, 3, 3, 3]):
        expected = rnea_with_fext(
            "ur5", *state, arm.base_in_task, GRAVITY, grapple.translation, wrench
        )
        np.testing.assert_allclose(
            mapped.torques(wrench), expected, rtol=0, atol=1e-9 * np.abs(expected).max()
        )
    model = arm.robot.model  # the hand's pose at that state, by forward kinematics
    data = model.createData()
    pin.framesForwardKinematics(model, data, state[0])
    hand = arm.base_in_task * data.oMf[arm.frame_id]
    wanted = grapple * arm.frame_in_grapple
    position, angle = mapped.pose_error
    assert position == pytest.approx(np.linalg.norm(hand.translation - wanted.translation), 1e-12)
    assert angle == pytest.approx(np.linalg.norm(pin.log3(hand.rotation.T @ wanted.rotation)), 1e-9)


def test_the_arm_s_derived_fields_follow_its_own_limits_and_state() -> None:
    """The model's limits: finite for a UR5; a caller's all-infinite array: none; the state row
    is q, dq, ddq, and `at_state` moves only the state."""
    arm = ur5()
    assert arm.has_effort_limit
    unlimited = replace(arm, effort_limit=np.full(6, np.inf))
    assert not unlimited.has_effort_limit
    assert replace(arm, effort_limit=np.full(6, 50.0)).has_effort_limit
    np.testing.assert_array_equal(arm.state, np.concatenate((arm.q, arm.dq, arm.ddq)))
    moved = arm.at_state(np.arange(18.0))
    np.testing.assert_array_equal(moved.q, np.arange(6.0))
    np.testing.assert_array_equal(moved.ddq, np.arange(12.0, 18.0))
    assert moved.placement is arm.placement and moved.joint_id == arm.joint_id
    np.testing.assert_array_equal(arm.q, UR5_Q)


def test_effort_ratios_are_none_without_any_finite_limit() -> None:
    torques = np.array([[1.0, -4.0], [0.5, 2.0], [0.0, 0.0]])
    assert effort_ratios(torques, np.full(2, np.inf)) == [None, None, None]
    assert effort_ratios(torques, np.array([2.0, np.inf])) == [0.5, 0.25, 0.0]


def test_joint_torques_at_the_arm_s_own_state_are_rnea_with_the_wrench_on_the_hand() -> None:
    arm = ur5()
    grapple = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.1, 0.2), np.array([0.2, 0.4, 0.3]))
    wrench = np.array([10.0, -20.0, 35.0, 1.0, 2.0, -3.0])
    expected = rnea_with_fext(
        "ur5", arm.q, arm.dq, arm.ddq, arm.base_in_task, GRAVITY, grapple.translation, wrench
    )
    torques = joint_torques(arm, grapple, GRAVITY, wrench)
    np.testing.assert_allclose(torques, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


def test_the_effort_ratio_of_one_state_is_its_largest_share_of_a_finite_limit() -> None:
    torques = np.array([1.0, -4.0, 9.0])
    assert effort_ratio(torques, np.array([2.0, 8.0, np.inf])) == 0.5
    assert effort_ratio(torques, np.full(3, np.inf)) is None


def test_the_pose_error_measures_the_held_frame_s_own_offset() -> None:
    """An arm built here (not from a cache) holding a frame offset from its hand by a rotation
    and 3 cm: at the grapple where that frame sits, no pose error; with the grapple moved by
    d, a position error of |d| and the angle of the grapple's own turn."""
    from allocsvc.robots.models import named_model

    robot = named_model("ur5")
    held = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([0.01, -0.02, 0.03]))
    base = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, 0.4), np.array([0.3, -0.2, 0.1]))
    q = np.array(UR5_Q)
    arm = ArmRobot(
        robot=robot, frame="tool0", frame_id=robot.frame_id("tool0"), frame_in_grapple=held,
        base_in_task=base, q=q, dq=np.zeros(6), ddq=np.zeros(6),
        effort_limit=robot.effort_limit,
    )  # fmt: skip
    assert arm.joint_id == robot.model.frames[arm.frame_id].parentJoint  # the wrist's joint
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    grapple = base * data.oMf[arm.frame_id] * held.inverse()
    position, angle = torque_map(arm, grapple, GRAVITY).pose_error
    assert position < 1e-14 and angle < 1e-7
    moved = pin.SE3(grapple.rotation, grapple.translation + np.array([0.003, -0.004, 0.0]))
    position, angle = torque_map(arm, moved, GRAVITY).pose_error
    wanted = moved * held
    hand = base * data.oMf[arm.frame_id]
    assert position == pytest.approx(np.linalg.norm(hand.translation - wanted.translation), 1e-12)
    assert angle < 1e-7
