"""The robot part of a solve in one kernel call (`allocsvc.kernels.robot_rows.request_terms`).

- Its placement rows against the grapples computed here from the request's own numbers
  (Pinocchio's quaternion → rotation, p_L + R_L p_G), and its τ at the closed form φ against
  ``pin.rnea`` with the external force (`scenes.rnea_with_fext`);
- its effort ratio and unreachable-joint count against their definitions in numpy;
- its standing (slack verdict and active limits) against `fast_path` on `effort_constraints`
  of the arms' `EffortLimits` (the limits engineer's one test), slack and binding, an arm that
  enforces nothing, and one group or two;
- compiled against interpreted, bit for bit.
"""

from __future__ import annotations

import copy
import runpy
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.allocation.limits.verification import fast_path
from allocsvc.codec import solve
from allocsvc.codec.robot import RobotArms, effort_constraints, request_gravity
from allocsvc.kernels import request_rows as kernel
from allocsvc.kernels import robot_kernels
from allocsvc.kernels import robot_rows as rows
from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.kernels.requests import solve_packed

from .scenes import rnea_with_fext

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "two_ur5_carry.py"


def _request(mass: float, com_y: float, enforce_second: bool = True) -> dict[str, Any]:
    """The worked example's two UR5s under a box (moving joints, tilted gravity), the second
    one's limits optionally not enforced."""
    load = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.8]))
    arms = runpy.run_path(str(EXAMPLE))["arms_holding"](load)
    for index, arm in enumerate(arms):
        arm["robot"]["dq"] = [0.1, -0.2, 0.05, 0.0, 0.3, -0.1]
        if index == 1 and not enforce_second:
            arm["robot"]["enforce_effort_limit"] = False
    return {
        "load": {
            "mass": mass,
            "inertia": [[0.2, 0, 0], [0, 0.3, 0], [0, 0, 0.4]],
            "com": [0.0, com_y, 0.0],
            "pose": {"position": load.translation.tolist()},
        },
        "gravity": [0.3, 0.0, -9.81],
        "arms": arms,
    }


def _solved(request: dict[str, Any]) -> tuple[Any, Any, Any, Any, Any]:
    entry, load_row, arm_rows = solve.decode_request(0, request, False, 16)
    loads = np.array(load_row, dtype=float).reshape(1, -1)
    arms = np.array(arm_rows, dtype=float).reshape(-1, kernel.ARM_FIELDS)
    arm_out, summary = solve_packed(loads, arms, np.array([0, len(entry.names)]))
    assert summary[0, kernel.OUT_STATUS] == kernel.SOLVED
    return entry, arms, arm_out, loads[0], summary[0]


def _robot_arms(request: dict[str, Any]) -> tuple[RobotArms, Any, Any]:
    entry, arms, arm_out, load_row, summary_row = _solved(request)
    robots = RobotArms(entry.robots, arms, arm_out, load_row, summary_row, request_gravity(request))
    return robots, arm_out, summary_row


def _normalised(quaternion: list[float]) -> pin.Quaternion:
    x, y, z, w = np.asarray(quaternion) / np.linalg.norm(quaternion)
    return pin.Quaternion(w, x, y, z)


@pytest.mark.parametrize("mass", [12.0, 40.0])
def test_the_grapples_and_torques_at_the_closed_form_are_rnea_with_the_external_force(
    mass: float,
) -> None:
    request = _request(mass, 0.1)
    robots, arm_out, _ = _robot_arms(request)
    (group,) = robots.groups
    pose = request["load"]["pose"]
    load = pin.SE3(
        _normalised(pose.get("orientation", [0.0, 0.0, 0.0, 1.0])).matrix(),
        np.array(pose["position"]),
    )
    limit = robots.robots[0].robot.effort_limit  # type: ignore[union-attr]
    for row, arm in enumerate(request["arms"]):
        grapple_in_load = pin.SE3(
            _normalised(arm["grapple"]["orientation"]).matrix(),
            np.array(arm["grapple"]["position"]),
        )
        grapple = load * grapple_in_load
        placement = group.placements[row]
        np.testing.assert_allclose(
            placement[rows.PLACEMENT_GRAPPLE : rows.PLACEMENT_GRAPPLE + 9],
            grapple.rotation.reshape(-1), rtol=0, atol=1e-12,
        )  # fmt: skip
        np.testing.assert_allclose(
            placement[rows.PLACEMENT_GRAPPLE + 9 : rows.PLACEMENT_HELD],
            grapple.translation, rtol=0, atol=1e-12,
        )  # fmt: skip
        wrench = arm_out[row, kernel.ARM_OUT_WRENCH : kernel.ARM_OUT_WRENCH + 6]
        robot = arm["robot"]
        base = pin.SE3(
            _normalised(robot["base"]["orientation"]).matrix(), np.array(robot["base"]["position"])
        )
        expected = rnea_with_fext(
            "ur5", np.array(robot["q"]), np.array(robot["dq"]), np.zeros(6), base,
            np.array(request["gravity"]), grapple.translation, wrench,
        )  # fmt: skip
        torques = group.maps.loaded[row]
        np.testing.assert_allclose(torques, expected, rtol=0, atol=1e-10 * np.abs(expected).max())
        ratio = float(np.max(np.abs(torques) / limit))
        assert group.maps.ratios[row] == ratio  # the same divisions, the same max
        assert group.maps.checks[row, 3] == 0.0  # every UR5 joint moves with the hand's wrench


def test_the_unreachable_count_is_the_joints_beyond_their_limit_that_the_hand_cannot_move() -> None:
    bias = np.array([[3.0, -5.0, 1.0, 9.0]])
    matrix = np.zeros((1, 4, 6))
    matrix[0, 1, 2] = 1.0  # joint 1 moves with the wrench; 0, 2 and 3 do not
    limit = np.array([2.0, 4.0, 2.0, np.inf])
    count = rows.unreachable(bias[0], 0, matrix.reshape(-1), 0, limit, 4)
    beyond = (np.abs(bias[0]) > limit) & ~np.any(matrix[0], axis=1)
    assert count == int(beyond.sum()) == 1


@pytest.mark.parametrize(
    ("mass", "com_y", "enforce_second"),
    [(12.0, 0.0, True), (40.0, 0.15, True), (40.0, 0.15, False), (35.0, 0.1, True)],
)
def test_the_standing_is_the_fast_path_on_the_effort_constraints(
    mass: float, com_y: float, enforce_second: bool
) -> None:
    standing = _standing_against_fast_path(_request(mass, com_y, enforce_second))
    assert (standing is not None) == (mass == 12.0)  # the slack case and the binding ones


def _standing_against_fast_path(request: dict[str, Any]) -> tuple[tuple[str, ...], ...] | None:
    """The kernel's standing, checked equal to `fast_path` on `effort_constraints` of the
    arms' `EffortLimits`, whose rows it also checks against the kernel's stacked ones."""
    robots, arm_out, summary_row = _robot_arms(request)
    phi = arm_out[:, kernel.ARM_OUT_WRENCH : kernel.ARM_OUT_WRENCH + 6].reshape(-1)
    h = summary_row[kernel.OUT_REQUIRED_WRENCH : kernel.OUT_REQUIRED_WRENCH + 6]
    independent = effort_constraints(robots.efforts)
    fast = fast_path(independent, phi, h)
    assert robots.standing == (None if fast is None else fast.active)
    from_kernel = robots.effort_constraints()
    np.testing.assert_array_equal(from_kernel.arm_rows, independent.arm_rows)
    np.testing.assert_array_equal(from_kernel.g, independent.g)
    np.testing.assert_array_equal(from_kernel.row_arm, independent.row_arm)
    assert from_kernel.linear_labels == independent.linear_labels
    enforced = [robot.get("enforce_effort_limit", True) for robot in
                (arm["robot"] for arm in request["arms"])]  # fmt: skip
    assert [effort is not None for effort in robots.efforts] == enforced
    return robots.standing


def test_two_groups_stand_as_one_fast_path() -> None:
    request = _request(40.0, 0.15)
    other = copy.deepcopy(request)
    other["arms"][1]["robot"]["model"] = "ur10"
    robots, arm_out, summary_row = _robot_arms(other)
    assert len(robots.groups) == 2
    phi = arm_out[:, kernel.ARM_OUT_WRENCH : kernel.ARM_OUT_WRENCH + 6].reshape(-1)
    h = summary_row[kernel.OUT_REQUIRED_WRENCH : kernel.OUT_REQUIRED_WRENCH + 6]
    fast = fast_path(effort_constraints(robots.efforts), phi, h)
    assert robots.standing == (None if fast is None else fast.active)


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is off or missing: nothing compiles")
@pytest.mark.parametrize("mass", [12.0, 40.0])
def test_the_compiled_request_terms_give_the_interpreted_bits(mass: float) -> None:
    entry, arms, arm_out, load_row, summary_row = _solved(_request(mass, 0.15))
    first = entry.robots[0]
    joint, held = first.robot.held_frame(first.frame_id)
    nv = first.robot.nv
    assert robot_kernels.kernel("request_terms", compiled=True) is not (
        robot_kernels.kernel("request_terms", compiled=False)
    ), "the compiled kernel did not install"
    results = []
    for compiled in (False, True):
        out = np.empty((2, rows.out_layout(nv)[rows.OUT_FIELDS]))
        placements = np.empty((2, rows.PLACEMENT_FIELDS))
        stacked = np.empty((4 * nv, 6))
        floats = np.empty(8 * nv)
        ints = np.empty(8 * nv, dtype=np.int64)
        verdict = robot_kernels.kernel("request_terms", compiled=compiled)(
            first.robot.tree.joints, first.robot.tree.bodies, joint, held,
            np.array([arm.state for arm in entry.robots]),
            np.array([arm.placement for arm in entry.robots]),
            np.array([arm.effort_limit for arm in entry.robots]), np.array([0, 1]), arms,
            arm_out, load_row, summary_row, request_gravity(entry.raw),
            np.array([1e-9, 1e-7]), placements, out, stacked, floats, ints,
        )  # fmt: skip
        m = verdict[1]
        results.append((verdict, out, placements, stacked[:m], floats[:m], ints[:m]))
    assert results[0][0] == results[1][0]
    for interpreted, compiled_array in zip(results[0][1:], results[1][1:], strict=True):
        np.testing.assert_array_equal(interpreted, compiled_array)


def test_an_effort_limit_met_exactly_is_active_and_named() -> None:
    request = _request(12.0, 0.0)
    robots, _, _ = _robot_arms(request)
    torques = robots.groups[0].maps.loaded[0]
    limit = [None] * 6
    limit[1] = abs(float(torques[1]))  # the shoulder's torque at the closed form, as its limit
    request["arms"][0]["robot"]["effort_limit"] = limit
    standing = _standing_against_fast_path(request)
    assert standing is not None and standing[1] == ()
    assert len(standing[0]) == 1 and standing[0][0].startswith("effort:shoulder_lift_joint:")
