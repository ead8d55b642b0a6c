"""A solve request's robots decoded in one pass (`decode_arm_robots`): the same states, mounts
and errors as arm by arm through `decode_robot`, whether the request's mounts are kept already
or not; arms of several models in any order, checked against Pinocchio's ``rnea`` with the
external forces."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.codec import robot as robot_codec
from allocsvc.codec.operations import OperationContext, solve_operation
from allocsvc.errors import AllocError
from allocsvc.robots import named_model, parsed_urdf_model, urdf_model
from allocsvc.robots.models import REGISTRY, robots_directory

from .scenes import arm_pose, base_holding, grapple_in_task, rnea_with_fext, two_ur5_box


def _forget_mounts() -> None:
    """Empty the codec's kept mounts, as in a fresh process."""
    for cache in (
        robot_codec._REQUEST_MOUNTS,
        robot_codec._MOUNTED,
        robot_codec._MOUNTS,
        robot_codec._MOUNT_ROBOTS,
    ):
        cache.clear()


def _moved(request: dict[str, Any], dx: float) -> dict[str, Any]:
    """`request` with every robot base moved by dx along x (a mount no request had before)."""
    moved = copy.deepcopy(request)
    for arm in moved["arms"]:
        arm["robot"]["base"]["position"][0] += dx
        arm["robot"]["dq"] = [0.1, -0.2, 0.05, 0.0, 0.3, -0.1]
    return moved


def test_a_request_decoded_again_is_decoded_as_arm_by_arm() -> None:
    request = _moved(two_ur5_box(), 0.0123)
    arms = request["arms"]
    first = robot_codec.decode_arm_robots(arms)  # new mounts: arm by arm
    again = robot_codec.decode_arm_robots(arms)  # kept mounts: one pass
    assert first is not None and again is not None
    assert again.mounts is first.mounts
    assert again.states.tobytes() == first.states.tobytes()
    for index, arm in enumerate(arms):
        alone = robot_codec.decode_robot(arm["robot"], f"/arms/{index}/robot")
        decoded = again[index]
        assert decoded is not None
        for name in ("q", "dq", "ddq", "placement", "effort_limit", "state"):
            assert getattr(decoded, name).tobytes() == getattr(alone, name).tobytes(), name
        assert (decoded.robot, decoded.frame_id) == (alone.robot, alone.frame_id)
        assert decoded.enforce_effort_limit is alone.enforce_effort_limit


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@pytest.mark.parametrize(
    ("arm_fields", "path"),
    [
        ({0: {"dq": [0.0, float("inf"), 0, 0, 0, 0]}, 1: {"q": [0.0] * 5}}, "/arms/0/robot/dq"),
        ({0: {"ddq": [0.0] * 7}, 1: {"q": [0.0] * 7}}, "/arms/0/robot/ddq"),
        ({1: {"dq": [1e300] * 6}}, "/arms/1/robot"),
        ({1: {"q": [1e308, 1e308, 1.6, -1.9, -1.57, 0.0]}}, None),
        ({1: {"frame": "no_such_frame"}}, "/arms/1/robot/frame"),
    ],
)
def test_errors_are_the_same_with_the_mounts_kept_or_not(
    arm_fields: dict[int, dict[str, Any]], path: str | None
) -> None:
    """The first error in arm order, as `decode_robot` arm by arm gives it; a state whose sum
    overflows but whose numbers are finite is no error."""
    good = two_ur5_box()
    bad = copy.deepcopy(good)
    for index, fields in arm_fields.items():
        bad["arms"][index]["robot"].update(fields)

    def outcome() -> tuple[str, str | None] | dict[str, Any]:
        try:
            return solve_operation(copy.deepcopy(bad), OperationContext())
        except AllocError as error:
            return error.code, error.path

    _forget_mounts()
    cold = outcome()
    solve_operation(copy.deepcopy(good), OperationContext())  # keeps the good mounts
    kept = outcome()
    if path is None:
        assert isinstance(cold, dict) and isinstance(kept, dict)
        assert kept["arms"] == cold["arms"]
    else:
        assert cold == kept
        code, where = kept  # type: ignore[misc]
        assert code == "invalid_request" and where is not None and where.startswith(path)


def _panda_arm(name: str, y: float) -> dict[str, Any]:
    """A Panda holding its hand at a grapple at y in the load frame (load at 0.8 m), its base
    where that posture grasps exactly."""
    q = pin.neutral(named_model("panda").model)
    grapple = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0.0, 0.0), np.array([0.3, y, 0.0]))
    load = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.8]))
    base = base_holding("panda", q, load * grapple)
    quaternion = pin.Quaternion(base.rotation)
    return {
        "name": name,
        "grapple": {
            "position": grapple.translation.tolist(),
            "orientation": pin.Quaternion(grapple.rotation).coeffs().tolist(),
        },
        "robot": {
            "model": "panda",
            "q": q.tolist(),
            "dq": [0.05] * named_model("panda").nv,
            "base": {
                "position": base.translation.tolist(),
                "orientation": [quaternion.x, quaternion.y, quaternion.z, quaternion.w],
            },
        },
    }


def test_arms_of_two_models_in_any_order_get_the_oracles_torques() -> None:
    """UR5, Panda, UR5: the UR5s' states are not next to each other in the request's state
    array; each arm's τ is ``rnea`` with the external force of its reply's wrench."""
    request = two_ur5_box(mass=6.0)
    left, right = request["arms"]
    request["arms"] = [left, _panda_arm("middle", 0.0), right]
    for _ in range(2):  # new mounts, then kept ones
        reply = solve_operation(copy.deepcopy(request), OperationContext())
        assert reply["status"] == "optimal"
        for arm, answer in zip(request["arms"], reply["arms"], strict=True):
            robot = arm["robot"]
            model = robot["model"]
            nv = named_model(model).nv
            grapple = grapple_in_task(request, arm)
            expected = rnea_with_fext(
                model, np.array(robot["q"]), np.array(robot.get("dq", [0.0] * nv)),
                np.zeros(nv), arm_pose(arm, "base"), np.array([0.0, 0.0, -9.81]),
                grapple.translation, np.array([*answer["force"], *answer["torque"]]),
            )  # fmt: skip
            scale = max(1.0, float(np.abs(expected).max()))
            np.testing.assert_allclose(answer["joint_torques"], expected, rtol=0, atol=1e-9 * scale)


def test_a_urdf_text_sent_again_is_found_by_its_text() -> None:
    text = (robots_directory() / REGISTRY["ur5"].urdf).read_text(encoding="utf-8") + " "
    request = two_ur5_box()
    for arm in request["arms"]:
        robot = arm["robot"]
        del robot["model"]
        robot["urdf"] = text
        robot["frame"] = "tool0"
    first = solve_operation(copy.deepcopy(request), OperationContext())
    model = parsed_urdf_model(text)
    assert model is not None and model is urdf_model(text)
    again = solve_operation(copy.deepcopy(request), OperationContext())
    assert again["arms"] == first["arms"]
    named = solve_operation(two_ur5_box(), OperationContext())
    for by_text, by_name in zip(again["arms"], named["arms"], strict=True):
        assert by_text["joint_torques"] == by_name["joint_torques"]
    assert parsed_urdf_model(text + " ") is None  # another text: parsed (and checked) anew
