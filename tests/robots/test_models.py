"""The robot registry, URDF text in a request, and the errors a bad ``robot`` gets."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.codec.operations import OperationContext, info_operation, solve_operation
from allocsvc.errors import AllocError
from allocsvc.robots.arm_robot import ArmRobot
from allocsvc.robots.ik import follow_frame
from allocsvc.robots.models import (
    MAX_ROBOT_JOINTS,
    MAX_URDF_BYTES,
    MAX_URDF_ELEMENTS,
    REGISTRY,
    named_model,
    registry_models,
    robots_directory,
    urdf_model,
)

from .scenes import (
    ONE_JOINT_URDF,
    arm_pose,
    grapple_in_task,
    oracle_model,
    rnea_with_fext,
    two_ur5_box,
)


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
        (
            {
                "model": None,
                "urdf": ONE_JOINT_URDF.replace('mass value="2"', 'mass value="-2"'),
                "frame": "b",
                "q": [0.0],
            },
            "invalid_request",
            "/arms/1/robot/urdf",
        ),
    ],
)
def test_bad_robots_get_structured_errors(fields: dict[str, Any], code: str, path: str) -> None:
    error = _error(_with_robot(**fields))
    assert error.code == code
    assert error.path is not None and error.path.startswith(path), (error.path, error.message)


@pytest.mark.parametrize(
    ("good", "bad", "field_name"),
    [
        ('ixx="0.01"', 'ixx="abc"', "inertia/@ixx"),
        ('ixx="0.01"', 'ixx="nan"', "inertia/@ixx"),
        ('ixx="0.01"', 'ixx="1_0"', "inertia/@ixx"),
        ('ixx="0.01"', f'ixx="{"1" * 200_000}x"', "inertia/@ixx"),  # read once, not n² times
        ('ixx="0.01"', "", "inertia/@ixx is missing"),
        ('mass value="2"', 'mass value="two"', "mass/@value"),
        ('<mass value="2"/>', "", "no <mass>"),
        ('origin xyz="0.1 0 0"', 'origin xyz="0.1 a 0"', "origin/@xyz"),
        ('origin xyz="0.1 0 0"', 'origin xyz="0.1 0"', "origin/@xyz"),
    ],
)
def test_an_inertial_that_does_not_parse_is_refused_naming_its_field(
    good: str, bad: str, field_name: str
) -> None:
    # urdfdom would drop the link's mass and inertia (and say so only on stderr).
    urdf = ONE_JOINT_URDF.replace(good, bad)
    assert urdf != ONE_JOINT_URDF
    error = _error(_with_robot(model=None, urdf=urdf, frame="b", q=[0.0]))
    assert error.code == "invalid_request"
    assert error.path == "/arms/1/robot/urdf"
    assert "link 'b'" in error.message and field_name in error.message, error.message


def test_the_inertial_check_keeps_what_urdfdom_reads() -> None:
    """Every registry URDF passes, and the one-joint robot keeps its link's weight: with
    gravity along −y, 2 kg at x = 0.1 m needs τ = m g · 0.1 about z beside the hand's wrench."""
    assert [robot.name for robot in registry_models()] == sorted(REGISTRY)
    request = _with_robot(model=None, urdf=ONE_JOINT_URDF, frame="b", q=[0.0], base=None)
    request["gravity"] = [0.0, -9.81, 0.0]
    reply = solve_operation(request, OperationContext())
    arm = reply["arms"][1]
    grapple = grapple_in_task(request, request["arms"][1]).translation
    torque = np.array(arm["torque"]) + np.cross(grapple, np.array(arm["force"]))
    assert arm["joint_torques"] == pytest.approx([2.0 * 9.81 * 0.1 + torque[2]], abs=1e-9)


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


def _chain_urdf(joints: int) -> str:
    """A serial chain of `joints` revolute joints (each link 1 kg), as URDF text."""
    inertial = (
        '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" '
        'iyz="0"/></inertial>'
    )
    links = ['<link name="l0"/>'] + [
        f'<link name="l{i}">{inertial}</link>' for i in range(1, 1 + joints)
    ]
    chain = [
        f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
        '<origin xyz="0 0 0.01"/><axis xyz="0 0 1"/>'
        '<limit effort="100" velocity="1" lower="-3" upper="3"/></joint>'
        for i in range(1, 1 + joints)
    ]
    return f'<robot name="chain">{"".join(links)}{"".join(chain)}</robot>'


@pytest.mark.parametrize(
    ("joints", "message"),
    [(MAX_ROBOT_JOINTS + 1, "joint coordinates"), (MAX_URDF_ELEMENTS // 2 + 1, "tags")],
)
def test_urdf_with_too_many_joints_is_too_large_before_its_data_is_made(
    joints: int, message: str
) -> None:
    """A URDF far under the byte cap can still hold thousands of joints; Pinocchio's data for
    such a model takes seconds to gigabytes to make, so the joint count has caps of its own."""
    text = _chain_urdf(joints)
    assert len(text.encode()) < MAX_URDF_BYTES
    fields = {"model": None, "urdf": text, "frame": f"l{joints}", "q": [0.0] * joints}
    error = _error(_with_robot(**fields))
    assert (error.code, error.path) == ("too_large", "/arms/1/robot/urdf")
    assert message in error.message
    assert info_operation({}, OperationContext())["limits"]["max_robot_joints"] == MAX_ROBOT_JOINTS


def test_a_chain_at_the_joint_cap_is_served() -> None:
    joints = MAX_ROBOT_JOINTS
    request = _with_robot(
        model=None, urdf=_chain_urdf(joints), frame=f"l{joints}", q=[0.0] * joints
    )
    request["arms"][1]["robot"]["enforce_effort_limit"] = False
    reply = solve_operation(request, OperationContext())
    assert len(reply["arms"][1]["joint_torques"]) == joints


def test_a_requests_gravity_is_its_own_whatever_requests_came_before() -> None:
    """Other URDF texts (here the UR5's with a comment) and gravities in between change
    nothing: the robot kernel reads each request's gravity and model tree."""
    gravity = [1.0, -2.0, -9.0]
    first = _with_robot(model=None, urdf=_ur5_text() + "<!-- 0 -->", frame="tool0")
    first["gravity"] = gravity
    before = solve_operation(copy.deepcopy(first), OperationContext())
    for k in range(1, 4):
        other = _with_robot(model=None, urdf=_ur5_text() + f"<!-- {k} -->", frame="tool0")
        other["gravity"] = [0.0, 0.0, -9.81 * k]
        solve_operation(other, OperationContext())
    after = solve_operation(copy.deepcopy(first), OperationContext())
    assert after["arms"][1]["joint_torques"] == before["arms"][1]["joint_torques"]
    expected = rnea_with_fext(
        "ur5",
        np.array(first["arms"][1]["robot"]["q"]),
        np.zeros(6),
        np.zeros(6),
        arm_pose(first["arms"][1], "base"),
        np.array(gravity),
        grapple_in_task(first, first["arms"][1]).translation,
        np.array([*after["arms"][1]["force"], *after["arms"][1]["torque"]]),
    )
    assert np.allclose(after["arms"][1]["joint_torques"], expected, rtol=0, atol=1e-9)


def test_a_bad_robot_fails_its_own_batch_item_only() -> None:
    from allocsvc.codec.operations import solve_batch

    good = two_ur5_box()
    bad = two_ur5_box()
    bad["arms"][0]["robot"]["frame"] = "no_such_frame"
    results = solve_batch([good, bad, good], OperationContext(single=False))
    assert [isinstance(r, AllocError) for r in results] == [False, True, False]
    error = results[1]
    assert isinstance(error, AllocError) and error.path == "/arms/0/robot/frame"
    assert results[0]["arms"][0]["joint_torques"] == results[2]["arms"][0]["joint_torques"]


def test_method_closed_form_needs_the_effort_limits_off() -> None:
    request = two_ur5_box()
    request["options"] = {"method": "closed_form"}
    error = _error(copy.deepcopy(request))
    assert error.path == "/options/method"
    for arm in request["arms"]:
        arm["robot"]["enforce_effort_limit"] = False
    reply = solve_operation(request, OperationContext())
    assert reply["method"] == "closed_form" and "active_limits" not in reply


def test_a_one_joint_robot_gets_the_torque_of_the_wrench_about_its_axis() -> None:
    """τ = e_z · (t + (r − o) × f) with o the joint at the base origin (base = task frame):
    gravity along −z puts no torque on a vertical axis. Effort limits enforced (slack)."""
    request = _with_robot(model=None, urdf=ONE_JOINT_URDF, frame="b", q=[0.0], base=None)
    request["load"]["acceleration"]["linear"] = [2.0, 0.0, 0.0]  # horizontal forces
    reply = solve_operation(request, OperationContext())
    assert reply["status"] == "optimal"
    arm = reply["arms"][1]
    grapple = grapple_in_task(request, request["arms"][1]).translation
    torque = np.array(arm["torque"]) + np.cross(grapple, np.array(arm["force"]))
    assert arm["joint_torques"] == pytest.approx([torque[2]], abs=1e-9)
    assert abs(torque[2]) > 1.0  # the check is not 0 = 0
    assert arm["effort_ratio"] == pytest.approx(abs(torque[2]) / 1000.0)


def test_ik_turns_a_one_joint_robot_to_its_target() -> None:
    robot = urdf_model(ONE_JOINT_URDF)
    arm = ArmRobot(
        robot=robot,
        frame="b",
        frame_id=robot.frame_id("b"),
        frame_in_grapple=pin.SE3.Identity(),
        base_in_task=pin.SE3.Identity(),
        q=np.zeros(1),
        dq=np.zeros(1),
        ddq=np.zeros(1),
        effort_limit=robot.effort_limit,
    )
    angles = np.array([0.1, 0.2, 0.3])
    targets = [pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, angle), np.zeros(3)) for angle in angles]
    twists = np.tile([0.0, 0.0, 0.0, 0.0, 0.0, 2.0], (3, 1))  # 2 rad/s about z
    path = follow_frame(arm, targets, twists, np.array([0.0, 0.05, 0.1]))
    assert path.q[:, 0] == pytest.approx(angles, abs=1e-8)
    assert path.dq[:, 0] == pytest.approx([2.0] * 3, abs=1e-8)


@pytest.mark.parametrize(
    ("field", "path"), [("model", "/arms/1/robot/model"), ("frame", "/arms/1/robot/frame")]
)
def test_an_unknown_name_of_a_megabyte_is_not_echoed_whole(field: str, path: str) -> None:
    error = _error(_with_robot(**{field: "x" * 1_000_000}))
    assert (error.code, error.path) == ("invalid_request", path)
    assert "xxxx" in error.message and len(error.message) < 300
