"""The robot path's batched forms against their one-state definitions and Pinocchio.

- `torque_maps` over K states (a plan's samples) against τ = RNEA with the external wrench
  called directly (the oracle of test_joint_torques), one state at a time.
- `stacked_effort_rows` / `effort_limits_along` against `EffortLimits` built state by state,
  including states whose kept joints differ (a joint the hand's wrench stops moving).
- `effort_constraints` against `limit_constraints` of the same effort limits as `ArmLimits`:
  the same rows, right-hand sides, arms and labels, so the fast path reads the same thing.
"""

from __future__ import annotations

import numpy as np

from allocsvc.allocation.limits import ArmLimits, limit_constraints
from allocsvc.allocation.limits.effort import (
    EffortLimits,
    effort_limits_along,
    stacked_effort_rows,
)
from allocsvc.codec.robot import decode_robot, effort_constraints
from allocsvc.robots import torque_maps

from .scenes import rnea_with_fext

UR5_Q = [0.1, -1.2, 1.5, -1.8, -1.57, 0.3]
NAMES = ("a", "b", "c", "d", "e")


def _ur5(base_position: list[float], base_quaternion: list[float]) -> object:
    return decode_robot(
        {
            "model": "ur5",
            "q": UR5_Q,
            "base": {"position": base_position, "orientation": base_quaternion},
        },
        "/arms/0/robot",
    )


def test_torque_maps_over_samples_equal_rnea_with_the_external_wrench() -> None:
    rng = np.random.default_rng(11)
    quaternion = rng.normal(size=4)
    quaternion /= np.linalg.norm(quaternion)
    arm = _ur5([0.3, -0.2, 0.1], quaternion.tolist())
    count = 7
    q = np.array(UR5_Q) + 0.3 * rng.normal(size=(count, 6))
    dq = rng.normal(size=(count, 6))
    ddq = rng.normal(size=(count, 6))
    grapples = rng.normal(size=(count, 3))
    gravity = np.array([0.5, -1.0, -9.81])
    maps = torque_maps(arm, (q, dq, ddq), grapples, gravity)  # type: ignore[arg-type]
    wrenches = rng.normal(size=(count, 6)) * [30, 30, 30, 3, 3, 3]
    torques = maps.torques(wrenches)
    base = arm.base_in_task  # type: ignore[attr-defined]
    for k in range(count):
        expected = rnea_with_fext(
            "ur5", q[k], dq[k], ddq[k], base, gravity, grapples[k], wrenches[k]
        )
        scale = np.abs(expected).max()
        np.testing.assert_allclose(torques[k], expected, rtol=0, atol=1e-9 * scale)


def test_stacked_effort_rows_are_each_states_effort_rows() -> None:
    rng = np.random.default_rng(5)
    bias = rng.normal(size=(4, 5))
    matrix = rng.normal(size=(4, 5, 6))
    limit = np.array([3.0, np.inf, 2.0, 4.0, 1.5])
    along = effort_limits_along(bias, matrix, limit, NAMES)
    for k, effort in enumerate(along):
        alone = EffortLimits(bias[k], matrix[k], limit, NAMES).rows()
        np.testing.assert_array_equal(effort.rows()[0], alone[0])
        np.testing.assert_array_equal(effort.rows()[1], alone[1])
        assert effort.rows()[2] == alone[2]
    # Joint c stops being moved by the hand's wrench at state 2: its blocks differ in size.
    matrix[2, 2] = 0.0
    assert stacked_effort_rows(bias, matrix, limit, NAMES) is None
    along = effort_limits_along(bias, matrix, limit, NAMES)
    assert along[2].rows()[2] == tuple(
        f"effort:{j}:{side}" for side in ("max", "min") for j in "ade"
    )
    assert along[1].rows()[0].shape == (8, 6)
    # Per-state limits (several arms of one model, one with an override).
    limits = np.stack([limit, limit * 2.0, limit, limit])
    matrix[2, 2] = 1.0
    along = effort_limits_along(bias, matrix, limits, NAMES)
    np.testing.assert_array_equal(
        along[1].rows()[1], EffortLimits(bias[1], matrix[1], limit * 2.0, NAMES).rows()[1]
    )


def test_effort_constraints_are_limit_constraints_of_the_effort_limits() -> None:
    rng = np.random.default_rng(9)
    efforts: list[EffortLimits | None] = []
    for kept_all in (True, None, False):
        if kept_all is None:
            efforts.append(None)  # an arm without a robot
            continue
        matrix = rng.normal(size=(5, 6))
        if not kept_all:
            matrix[3] = 0.0
        limit = np.array([3.0, 2.0, np.inf if not kept_all else 5.0, 4.0, 1.5])
        efforts.append(EffortLimits(rng.normal(size=5), matrix, limit, NAMES))
    direct = effort_constraints(efforts)
    rotation = np.eye(3)
    built = limit_constraints(
        [
            None if e is None else ArmLimits(rotation_grapple_to_task=rotation, effort=e)
            for e in efforts
        ]
    )
    np.testing.assert_array_equal(direct.arm_rows, built.arm_rows)
    np.testing.assert_array_equal(direct.g, built.g)
    np.testing.assert_array_equal(direct.row_arm, built.row_arm)
    assert direct.linear_labels == built.linear_labels
    assert direct.n_arms == built.n_arms == 3
    assert not direct.has_cones
    phi = rng.normal(size=18)
    np.testing.assert_array_equal(direct.all_slacks(phi), built.all_slacks(phi))
    empty = effort_constraints([None, None])
    assert empty.arm_rows.shape == (0, 6) and empty.n_arms == 2


def test_a_plans_constraints_at_every_sample_are_each_samples_effort_constraints() -> None:
    from allocsvc.codec.robot import effort_constraints_along

    rng = np.random.default_rng(13)
    limit = np.array([3.0, 2.0, 5.0, 4.0, 1.5])
    along = [
        effort_limits_along(rng.normal(size=(4, 5)), rng.normal(size=(4, 5, 6)), limit, NAMES)
        for _ in range(2)
    ]
    shifted = rng.normal(size=(4, 5, 6))
    shifted[1, 3] = 0.0  # sample 1 of the third arm keeps one joint less: per sample then
    for per_arm in (
        [along[0], None, along[1]],
        [along[0], effort_limits_along(rng.normal(size=(4, 5)), shifted, limit, NAMES)],
    ):
        stacked = effort_constraints_along(per_arm, 4)
        for k in range(4):
            alone = effort_constraints([None if a is None else a[k] for a in per_arm])
            np.testing.assert_array_equal(stacked[k].arm_rows, alone.arm_rows)
            np.testing.assert_array_equal(stacked[k].g, alone.g)
            np.testing.assert_array_equal(stacked[k].row_arm, alone.row_arm)
            assert stacked[k].linear_labels == alone.linear_labels
            assert stacked[k].arm_rows.flags.c_contiguous
    assert len(effort_constraints_along([None, None], 3)) == 3
