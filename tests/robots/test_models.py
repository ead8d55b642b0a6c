"""The robot registry, URDF text in a request, and the errors a bad ``robot`` gets."""

from __future__ import annotations

import copy
from typing import Any

import pinocchio as pin
import pytest

from allocsvc.codec.operations import OperationContext, info_operation, solve_operation
from allocsvc.errors import AllocError
from allocsvc.robots.models import (
    MAX_URDF_BYTES,
    REGISTRY,
    named_model,
    robots_directory,
    urdf_model,
)

from .scenes import oracle_model, two_ur5_box


def test_info_lists_every_registry_model_with_its_urdf_facts() -> None:
    reply = info_operation({}, OperationContext())
    listed = {robot["name"]: robot for robot in reply["robots"]}
    assert set(listed) == set(REGISTRY) >= {"ur5", "ur10", "panda", "kinova"}
    for name, robot in listed.items():
        model = oracle_model(name)
        assert (robot["nq"], robot["nv"]) == (model.nq, model.nv)
        assert robot["joint_names"] == list(model.names[1:])
        assert robot["effort_limit"] == list(model.effortLimit)
        assert model.existFrame(robot["default_frame"])
    assert listed["ur5"]["effort_limit"] == [150, 150, 150, 28, 28, 28]
    assert listed["ur5"]["default_frame"] == "tool0"
    assert reply["limits"]["max_urdf_bytes"] == MAX_URDF_BYTES


def _ur5_text() -> str:
    return (robots_directory() / REGISTRY["ur5"].urdf).read_text(encoding="utf-8")


def test_urdf_text_gives_the_same_torques_as_the_named_model_and_is_parsed_once() -> None:
    named = solve_operation(two_ur5_box(), OperationContext())
    request = two_ur5_box()
    for arm in request["arms"]:
        del arm["robot"]["model"]
        arm["robot"]["urdf"] = _ur5_text()
        arm["robot"]["frame"] = "tool0"
    by_text = solve_operation(request, OperationContext())
    for left, right in zip(named["arms"], by_text["arms"], strict=True):
        assert left["joint_torques"] == right["joint_torques"]
    assert urdf_model(_ur5_text()) is urdf_model(_ur5_text())
    assert urdf_model(_ur5_text()).model is not named_model("ur5").model


def _error(request: dict[str, Any]) -> AllocError:
    with pytest.raises(AllocError) as caught:
        solve_operation(request, OperationContext())
    return caught.value


def _with_robot(**fields: Any) -> dict[str, Any]:
    request = two_ur5_box()
    robot = request["arms"][1]["robot"]
    for key, value in fields.items():
        if value is None:
            robot.pop(key, None)
        else:
            robot[key] = value
    return request


@pytest.mark.parametrize(
    ("fields", "code", "path"),
    [
        ({"model": "iiwa"}, "invalid_request", "/arms/1/robot/model"),
        ({"frame": "no_such_frame"}, "invalid_request", "/arms/1/robot/frame"),
        ({"q": [0.0] * 5}, "invalid_request", "/arms/1/robot/q"),
        ({"dq": [0.0] * 7}, "invalid_request", "/arms/1/robot/dq"),
        ({"ddq": [0.0]}, "invalid_request", "/arms/1/robot/ddq"),
        ({"q": [0, 0, 0, 0, 0, float("nan")]}, "invalid_request", "/arms/1/robot/q"),
        ({"effort_limit": [1.0] * 5}, "invalid_request", "/arms/1/robot/effort_limit"),
        ({"effort_limit": [1, 1, 1, 0, 1, 1]}, "invalid_request", "/arms/1/robot/effort_limit/3"),
        (
            {"base": {"orientation": [0, 0, 0, 2]}},
            "invalid_request",
            "/arms/1/robot/base/orientation",
        ),
        (
            {"model": None, "urdf": "<robot name='x'/>", "frame": "a"},
            "invalid_request",
            "/arms/1/robot/urdf",
        ),
        ({"model": None, "urdf": _ur5_text()}, "invalid_request", "/arms/1/robot/frame"),
        ({"model": None, "urdf": " " * (MAX_URDF_BYTES + 1)}, "too_large", "/arms/1/robot/urdf"),
        ({"typo": 1}, "invalid_request", "/arms/1/robot"),
    ],
)
def test_bad_robots_get_structured_errors(fields: dict[str, Any], code: str, path: str) -> None:
    error = _error(_with_robot(**fields))
    assert error.code == code
    assert error.path is not None and error.path.startswith(path), (error.path, error.message)


def test_continuous_joints_take_unit_cos_sin_pairs() -> None:
    """kinova: nq = 9, nv = 6 (three continuous joints as (cos, sin))."""
    robot = named_model("kinova")
    assert (robot.nq, robot.nv) == (9, 6)
    request = two_ur5_box()
    q = pin.neutral(robot.model)
    request["arms"][0]["robot"] = {
        "model": "kinova",
        "q": q.tolist(),
        "enforce_effort_limit": False,
    }
    reply = solve_operation(copy.deepcopy(request), OperationContext())
    assert len(reply["arms"][0]["joint_torques"]) == 6
    bad = q.copy()
    continuous = [j for j in range(1, robot.model.njoints) if robot.model.joints[j].nq == 2]
    bad[robot.model.joints[continuous[0]].idx_q] = 2.0
    request["arms"][0]["robot"]["q"] = bad.tolist()
    error = _error(request)
    assert error.path == "/arms/0/robot/q"
