"""A solve request's robots through the codec, as a caller sees them: the refusals of a robot's
fields with their pointers (whether the request's mounts are kept already or not), a mount told
apart from another by its base, the standing of the closed form against effort limits it meets
exactly, an arm that does not enforce its limits, an arm without a robot beside one whose limit
binds, effort ratios without a finite limit, and the ``grasp_mismatch`` warning.

Oracles: Pinocchio on a fresh model of the same URDF (``rnea`` with the external force, forward
kinematics, ``log3``), the same request decoded in a fresh process (the codec's kept mounts
emptied), and the closed form's answer without the limit.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from numpy.typing import NDArray

from allocsvc.codec import robot as robot_codec
from allocsvc.codec import solve
from allocsvc.codec.operations import OperationContext, solve_operation
from allocsvc.errors import AllocError
from allocsvc.kernels import request_rows as kernel
from allocsvc.kernels.requests import solve_packed
from allocsvc.robots import named_model
from tests.robots.scenes import (
    arm_pose,
    frame_in_base,
    grapple_in_task,
    rnea_with_fext,
    two_ur5_box,
)

pytestmark = pytest.mark.fast

Array = NDArray[np.float64]
UR5_JOINTS = named_model("ur5").joint_names


def _forget_mounts() -> None:
    """Empty the codec's kept mounts, as in a fresh process."""
    for cache in (
        robot_codec._REQUEST_MOUNTS,
        robot_codec._MOUNTED,
        robot_codec._MOUNTS,
        robot_codec._MOUNT_ROBOTS,
    ):
        cache.clear()


def _solved(request: dict[str, Any]) -> dict[str, Any]:
    return solve_operation(copy.deepcopy(request), OperationContext())


def _refusal(request: dict[str, Any]) -> tuple[str, str, str | None]:
    with pytest.raises(AllocError) as caught:
        solve_operation(copy.deepcopy(request), OperationContext())
    return caught.value.code, caught.value.message, caught.value.path


def _refusals_cold_and_kept(request: dict[str, Any]) -> list[tuple[str, str, str | None]]:
    """The refusal of `request` in a fresh process, then with the mounts of the same request
    without the fault kept (the one-pass decoder's route)."""
    _forget_mounts()
    cold = _refusal(request)
    _solved(two_ur5_box())
    _solved(two_ur5_box())
    return [cold, _refusal(request)]


def _rnea(request: dict[str, Any], index: int, answer: dict[str, Any]) -> Array:
    """τ of arm `index` under its reply's wrench (gravity of the request, ddq = 0)."""
    arm = request["arms"][index]
    robot = arm["robot"]
    nv = named_model(robot["model"]).nv
    return rnea_with_fext(
        robot["model"], np.array(robot["q"], dtype=float),
        np.array(robot.get("dq", [0.0] * nv), dtype=float), np.zeros(nv),
        arm_pose(arm, "base"), np.array([0.0, 0.0, -9.81]),
        grapple_in_task(request, arm).translation,
        np.array([*answer["force"], *answer["torque"]]),
    )  # fmt: skip


def _assert_torques(request: dict[str, Any], reply: dict[str, Any], index: int) -> Array:
    expected = _rnea(request, index, reply["arms"][index])
    scale = max(1.0, float(np.abs(expected).max()))
    np.testing.assert_allclose(
        reply["arms"][index]["joint_torques"], expected, rtol=0, atol=1e-9 * scale
    )
    return expected


@pytest.mark.parametrize("cancelled", [False, True])
@pytest.mark.parametrize("field", ["q", "dq", "ddq"])
def test_a_state_number_beyond_float_range_is_refused_at_its_field(
    field: str, cancelled: bool
) -> None:
    """A library caller's integer beyond float64 (10**400 passes the schema as a number) in a
    robot's state is refused as not finite at its field, not an internal error; also when a
    second one cancels it in the sum of the state's numbers."""
    request = two_ur5_box()
    robot = request["arms"][0]["robot"]
    values: list[Any] = [0.0, -1.2, 1.6, -1.9, -1.57, 0.0] if field == "q" else [0.0] * 6
    values[2] = 10**400
    if cancelled:
        values[3] = -(10**400)
    robot[field] = values
    for refusal in _refusals_cold_and_kept(request):
        assert refusal == ("invalid_request", "numbers must be finite", f"/arms/0/robot/{field}")


@pytest.mark.parametrize(
    ("key", "pose", "path"),
    [
        ("base", {"position": [10**400, 0.0, 0.5]}, "/arms/1/robot/base/position"),
        ("frame_in_grapple", {"position": [0.0, 0.0, 10**400]},
         "/arms/1/robot/frame_in_grapple/position"),
    ],
)  # fmt: skip
def test_a_mount_pose_beyond_float_range_is_refused_at_its_position(
    key: str, pose: dict[str, Any], path: str
) -> None:
    request = two_ur5_box()
    request["arms"][1]["robot"][key] = pose
    for refusal in _refusals_cold_and_kept(request):
        assert refusal == ("invalid_request", "numbers must be finite", path)


@pytest.mark.parametrize("field", ["dq", "ddq"])
def test_a_velocity_or_acceleration_of_the_wrong_length_alone_is_refused_at_it(
    field: str,
) -> None:
    """q of the right length, the other of dq and ddq omitted: the one of 7 numbers is refused
    at its field, with the request's mounts kept or not."""
    request = two_ur5_box()
    request["arms"][0]["robot"][field] = [0.0] * 7
    for refusal in _refusals_cold_and_kept(request):
        assert refusal == (
            "invalid_request",
            "must be an array of 6 numbers",
            f"/arms/0/robot/{field}",
        )


def _with_kinova(q: list[float]) -> dict[str, Any]:
    """The two-UR5 box with its second arm a Kinova (three continuous joints: nq 9, nv 6)."""
    request = two_ur5_box()
    request["arms"][1]["robot"] = {"model": "kinova", "q": q}
    return request


def test_a_continuous_joint_off_the_unit_circle_is_refused_with_the_mounts_kept() -> None:
    model = named_model("kinova").model
    neutral = pin.neutral(model).tolist()
    assert len(neutral) == 9 and model.nv == 6
    bad = _with_kinova([1.5 * value for value in neutral])
    expected = (
        "invalid_request",
        "the (cos, sin) pairs of continuous joints must have unit norm",
        "/arms/1/robot/q",
    )
    _forget_mounts()
    assert _refusal(bad) == expected
    good = _with_kinova(neutral)
    assert _solved(good)["status"] == "optimal"
    assert _solved(good)["status"] == "optimal"  # the mounts are kept now
    assert _refusal(bad) == expected


def test_a_request_whose_base_moved_is_answered_for_its_own_base() -> None:
    """Two requests that differ only in a robot's base: the second is not answered with the
    first's kept mount."""
    request = two_ur5_box()
    moved = copy.deepcopy(request)
    base = moved["arms"][1]["robot"]["base"]
    tilted = arm_pose(request["arms"][1], "base").rotation @ pin.rpy.rpyToMatrix(0.05, 0.0, 0.0)
    base["orientation"] = pin.Quaternion(tilted).coeffs().tolist()  # gravity turns in its axes
    _forget_mounts()
    cold = _solved(moved)
    _forget_mounts()
    _solved(request)
    _solved(request)
    kept = _solved(moved)
    assert kept == cold
    _assert_torques(moved, kept, 1)
    assert kept["arms"][1]["joint_torques"] != _solved(request)["arms"][1]["joint_torques"]


def test_a_robot_holding_its_frame_away_from_the_grapple_is_warned_with_the_errors() -> None:
    request = two_ur5_box()
    request["arms"][1]["robot"]["base"]["position"][0] += 0.05
    reply = _solved(request)
    arm = request["arms"][1]
    held = arm_pose(arm, "base") * frame_in_base("ur5", np.array(arm["robot"]["q"]))
    grapple = grapple_in_task(request, arm)
    position = float(np.linalg.norm(held.translation - grapple.translation))
    angle = float(np.linalg.norm(pin.log3(grapple.rotation.T @ held.rotation)))
    [warning] = reply["warnings"]
    assert sorted(warning) == ["angle_error", "arm", "code", "message", "position_error"]
    assert (warning["code"], warning["arm"]) == ("grasp_mismatch", "right")
    assert warning["position_error"] == pytest.approx(position, rel=1e-9)
    assert position == pytest.approx(0.05, rel=1e-6)
    assert warning["angle_error"] == pytest.approx(angle, abs=1e-9)
    assert warning["message"] == (
        f"arm 'right': the robot's frame 'tool0' is {warning['position_error']:.6g} m and "
        f"{warning['angle_error']:.6g} rad from where the grasp puts it"
    )
    _assert_torques(request, reply, 0)


def test_an_effort_limit_the_closed_form_meets_exactly_is_named_active() -> None:
    """The left arm's largest joint torque at the closed form made its limit: the closed form
    still answers, and that joint's limit on the side of its torque is active."""
    request = two_ur5_box()
    plain = _solved(request)
    tau = np.array(plain["arms"][0]["joint_torques"])
    joint = int(np.argmax(np.abs(tau)))
    limit: list[float | None] = [None] * 6
    limit[joint] = abs(float(tau[joint]))
    request["arms"][0]["robot"]["effort_limit"] = limit
    reply = _solved(request)
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    side = "max" if tau[joint] > 0 else "min"
    assert reply["active_limits"] == [
        {"name": "left", "limits": [f"effort:{UR5_JOINTS[joint]}:{side}"]},
        {"name": "right", "limits": []},
    ]
    for answer, before in zip(reply["arms"], plain["arms"], strict=True):
        assert (answer["force"], answer["torque"]) == (before["force"], before["torque"])
    assert reply["arms"][0]["effort_ratio"] == pytest.approx(1.0, rel=1e-12)


def test_an_arm_that_does_not_enforce_its_limits_leaves_the_closed_form_alone() -> None:
    """The right arm's limits of 1 N m (which its torques at the closed form break) with
    ``enforce_effort_limit: false``: the closed form answers, and the ratio says how far off."""
    request = two_ur5_box()
    plain = _solved(request)
    request["arms"][1]["robot"]["effort_limit"] = [1.0] * 6
    request["arms"][1]["robot"]["enforce_effort_limit"] = False
    reply = _solved(request)
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    assert reply["active_limits"] == [
        {"name": "left", "limits": []},
        {"name": "right", "limits": []},
    ]
    for answer, before in zip(reply["arms"], plain["arms"], strict=True):
        assert (answer["force"], answer["torque"]) == (before["force"], before["torque"])
    expected = _assert_torques(request, reply, 1)
    assert reply["arms"][1]["effort_ratio"] == pytest.approx(
        float(np.abs(expected).max()), rel=1e-9
    )
    assert reply["arms"][1]["effort_ratio"] > 1.0


def test_a_robot_arm_whose_limit_binds_beside_an_arm_without_a_robot() -> None:
    """A heavy box off-centre towards the left UR5; the right arm has no robot. The solver
    moves weight to the right arm until the left arm's joints are within their limits; the
    left arm's torques are ``rnea``'s at the reply's wrench."""
    request = two_ur5_box(mass=40.0, com=(0.0, 0.15, 0.0))
    del request["arms"][1]["robot"]
    reply = _solved(request)
    assert reply["status"] == "optimal" and reply["method"] != "closed_form"
    [left, right] = reply["active_limits"]
    assert left["name"] == "left" and left["limits"]
    assert all(name.startswith("effort:") for name in left["limits"])
    assert right == {"name": "right", "limits": []}
    expected = _assert_torques(request, reply, 0)
    limit = named_model("ur5").effort_limit
    assert np.all(np.abs(expected) <= limit * (1 + 1e-6))
    assert reply["arms"][0]["effort_ratio"] == pytest.approx(1.0, abs=1e-6)
    assert "joint_torques" not in reply["arms"][1]
    weight = 40.0 * 9.81
    assert reply["arms"][1]["force"][2] > weight / 2


def test_effort_ratios_are_null_without_a_finite_limit() -> None:
    request = two_ur5_box()
    for arm in request["arms"]:
        arm["robot"]["effort_limit"] = [None] * 6
    reply = _solved(request)
    assert reply["method"] == "closed_form"
    for index, arm in enumerate(reply["arms"]):
        assert arm["effort_ratio"] is None
        _assert_torques(request, reply, index)


def _kernel_inputs(request: dict[str, Any]) -> tuple[Any, ...]:
    """The request kernel's run on `request`: (decoded entry, arm rows, arm outputs, load
    row, summary row), as the codec hands them to `RobotArms`."""
    entry, load_row, arm_rows = solve.decode_request(0, request, False, 16)
    loads = np.array(load_row, dtype=float).reshape(1, -1)
    arms = np.array(arm_rows, dtype=float).reshape(-1, kernel.ARM_FIELDS)
    arm_out, summary = solve_packed(loads, arms, np.array([0, len(entry.names)]))
    assert summary[0, kernel.OUT_STATUS] == kernel.SOLVED
    return entry, arms, arm_out, loads[0], summary[0]


def test_robot_arms_of_a_plain_sequence_of_arm_robots_are_those_of_the_request() -> None:
    """`RobotArms` takes each arm's `ArmRobot` as a plain sequence too (a library caller's):
    the same kernel outputs and standing as from the decoder's `RequestRobots`."""
    request = two_ur5_box(mass=40.0, com=(0.0, 0.15, 0.0))
    entry, arms, arm_out, load_row, summary_row = _kernel_inputs(request)
    gravity = robot_codec.request_gravity(request)
    decoded = robot_codec.RobotArms(entry.robots, arms, arm_out, load_row, summary_row, gravity)
    listed = robot_codec.RobotArms(
        list(entry.robots), arms, arm_out, load_row, summary_row, gravity
    )
    assert len(listed.groups) == len(decoded.groups) == 1
    assert listed.groups[0].out.tobytes() == decoded.groups[0].out.tobytes()
    assert listed.standing == decoded.standing is None  # the closed form breaks a limit
    for row, arm in enumerate(request["arms"]):
        wrench = arm_out[row, kernel.ARM_OUT_WRENCH : kernel.ARM_OUT_WRENCH + 6]
        expected = _rnea(request, row, {"force": wrench[:3], "torque": wrench[3:]})
        np.testing.assert_allclose(
            listed.groups[0].maps.loaded[row], expected, rtol=0,
            atol=1e-9 * float(np.abs(expected).max()),
        )  # fmt: skip
        assert arm["robot"]["model"] == "ur5"
