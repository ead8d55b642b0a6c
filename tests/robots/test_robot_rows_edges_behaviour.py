"""Edges of the robot kernel that the other robot tests leave open: log6 of a pose with no
rotation at all (against Pinocchio), the IK's position errors at a target out of reach
(against Pinocchio's forward kinematics of the joints it returns), every entry of a state's
output row written, and the unreachable-joint count of a row read at an offset."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.codec.robot import decode_robot
from allocsvc.kernels import robot_kernels
from allocsvc.kernels import robot_rows as rows
from allocsvc.kernels.robot_rows import log6_into
from allocsvc.robots import named_model
from allocsvc.robots.ik import follow_frame


@pytest.mark.parametrize("translation", [[0.3, -0.2, 0.5], [0.0, 0.0, 0.0]])
def test_log6_of_a_pure_translation_is_pinocchio_s(translation: list[float]) -> None:
    """R = I exactly: sin θ = 0, the series branch of log3 (θ / (2 sin θ) → 1/2)."""
    pose = pin.SE3(np.eye(3), np.array(translation))
    row = np.concatenate([pose.rotation.reshape(9), pose.translation])
    out = np.full(6, np.nan)
    log6_into(row, out)
    np.testing.assert_array_equal(out, pin.log6(pose).vector)


def test_the_ik_s_position_errors_at_a_target_out_of_reach_are_forward_kinematics() -> None:
    """A target 5 m from a UR5's base: the IK stops where it gets to; the position error it
    reports is that pose's distance from the target, as Pinocchio's FK of its q puts it."""
    arm = decode_robot({"model": "ur5", "q": [0.1, -1.2, 1.5, -1.8, -1.57, 0.3]}, "/a")
    model = arm.robot.model  # type: ignore[attr-defined]
    data = model.createData()
    targets = [
        pin.SE3(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3), np.array([5.0, 0.0, 0.5])),
        pin.SE3(pin.rpy.rpyToMatrix(-0.2, 0.1, 0.0), np.array([0.0, -4.0, 1.0])),
    ]
    path = follow_frame(arm, targets, np.zeros((2, 6)), np.array([0.0, 0.1]))  # type: ignore[arg-type]
    for k, target in enumerate(targets):
        pin.framesForwardKinematics(model, data, path.q[k])
        reached = data.oMf[arm.frame_id]  # type: ignore[attr-defined]
        distance = np.linalg.norm(reached.translation - target.translation)
        assert distance > 3.0  # out of reach: the error is no round-off
        assert path.position_error[k] == pytest.approx(distance, rel=1e-12)
        angle = np.linalg.norm(pin.log3(reached.rotation.T @ target.rotation))
        assert path.angle_error[k] == pytest.approx(angle, abs=1e-9)


def test_the_robot_kernel_writes_every_entry_of_its_output_rows() -> None:
    """A UR5 (every joint limited) at two states, its output rows handed in as NaN: each
    entry of the row's length comes back written (the row is exactly its sections)."""
    robot = named_model("ur5")
    nv = robot.nv
    rng = np.random.default_rng(5)
    count = 2
    state = np.concatenate(
        [rng.uniform(-1.0, 1.0, size=(count, nv)), rng.normal(size=(count, 2 * nv))], axis=1
    )
    placements = np.zeros((count, rows.PLACEMENT_FIELDS))
    for start in (0, 12, 24):
        placements[:, start : start + 9] = np.eye(3).reshape(-1)
    placements[:, rows.PLACEMENT_GRAVITY : rows.PLACEMENT_WRENCH] = [0.0, 0.0, -9.81]
    placements[:, rows.PLACEMENT_WRENCH :] = [5.0, -3.0, 20.0, 0.5, 0.2, -0.1]
    limit = np.broadcast_to(robot.effort_limit, (count, nv)).copy()
    assert np.isfinite(limit).all()
    out = np.full((count, rows.out_layout(nv)[rows.OUT_FIELDS]), np.nan)
    joint, held = robot.held_frame(robot.frame_id(str(robot.default_frame)))
    robot_kernels.kernel("robot_terms", compiled=False)(
        robot.tree.joints, robot.tree.bodies, joint, held, state, placements, limit, out
    )
    assert not np.isnan(out).any()


def test_the_unreachable_count_reads_the_joints_at_their_offset_in_a_longer_row() -> None:
    """τ₀ at offset 3 of a row, A at offset 2 of another (as a state's output row holds them
    after other sections): joints 0 and 2 are beyond their limits and not moved by the hand."""
    bias = np.array([3.0, -5.0, 5.0, 9.0])
    matrix = np.zeros((4, 6))
    matrix[1, 2] = 1.0  # joint 1 moves with the wrench; 0, 2 and 3 do not
    limit = np.array([2.0, 4.0, 2.0, np.inf])
    row_bias = np.concatenate([np.zeros(3), bias, np.zeros(2)])
    row_matrix = np.concatenate([np.zeros(2), matrix.reshape(-1), np.zeros(3)])
    beyond = (np.abs(bias) > limit) & ~np.any(matrix, axis=1)
    assert int(beyond.sum()) == 2
    assert rows.unreachable(row_bias, 3, row_matrix, 2, limit, 4) == 2
