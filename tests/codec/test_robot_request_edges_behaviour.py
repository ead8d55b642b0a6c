"""More of a robot request through the codec: the pointer of a q of the wrong length, the
robots' gravity when ``required_wrench`` replaces the load's dynamics, an effort limit binding on
arms of two models (two robot groups), and a plan's bound stated in the load frame.

Oracles: Pinocchio's ``rnea`` with the external force on a fresh model of the URDF, the robots'
effort limits from that URDF, and the bound as the request states it.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from allocsvc.codec import robot as robot_codec
from allocsvc.codec.operations import OperationContext, plan_operation, solve_operation
from allocsvc.errors import AllocError
from allocsvc.robots import named_model
from tests.codec.test_plan_codec_behaviour import _lift
from tests.robots.scenes import arm_pose, grapple_in_task, rnea_with_fext, two_ur5_box
from tests.robots.test_request_robots import _panda_arm

pytestmark = pytest.mark.fast


def _forget_mounts() -> None:
    for cache in (
        robot_codec._REQUEST_MOUNTS,
        robot_codec._MOUNTED,
        robot_codec._MOUNTS,
        robot_codec._MOUNT_ROBOTS,
    ):
        cache.clear()


def _refusal(request: dict[str, Any]) -> tuple[str, str, str | None]:
    with pytest.raises(AllocError) as caught:
        solve_operation(copy.deepcopy(request), OperationContext())
    return caught.value.code, caught.value.message, caught.value.path


def _assert_torques(
    request: dict[str, Any], reply: dict[str, Any], index: int, gravity: list[float]
) -> np.ndarray:
    arm = request["arms"][index]
    robot = arm["robot"]
    nv = named_model(robot["model"]).nv
    answer = reply["arms"][index]
    expected = rnea_with_fext(
        robot["model"], np.array(robot["q"], dtype=float),
        np.array(robot.get("dq", [0.0] * nv), dtype=float), np.zeros(nv),
        arm_pose(arm, "base"), np.array(gravity), grapple_in_task(request, arm).translation,
        np.array([*answer["force"], *answer["torque"]]),
    )  # fmt: skip
    scale = max(1.0, float(np.abs(expected).max()))
    np.testing.assert_allclose(answer["joint_torques"], expected, rtol=0, atol=1e-9 * scale)
    return expected


def test_a_q_of_the_wrong_length_is_refused_at_q_with_the_mounts_kept_or_not() -> None:
    request = two_ur5_box()
    request["arms"][1]["robot"]["q"] = [0.0] * 5
    expected = ("invalid_request", "must be an array of 6 numbers", "/arms/1/robot/q")
    _forget_mounts()
    assert _refusal(request) == expected
    solve_operation(two_ur5_box(), OperationContext())
    solve_operation(two_ur5_box(), OperationContext())
    assert _refusal(request) == expected


def test_the_robots_weigh_under_the_request_s_gravity_beside_a_required_wrench() -> None:
    """``required_wrench`` replaces the load's dynamics; the robots' own weight still falls
    along the request's (tilted) gravity."""
    request = two_ur5_box()
    request["required_wrench"] = {"force": [0.0, 0.0, 117.72], "torque": [0.0, 0.0, 0.0]}
    request["gravity"] = [0.3, 0.0, -9.81]
    reply = solve_operation(copy.deepcopy(request), OperationContext())
    assert reply["status"] == "optimal"
    for index in range(2):
        _assert_torques(request, reply, index, [0.3, 0.0, -9.81])


def test_an_effort_limit_binds_on_arms_of_two_models() -> None:
    """A UR5 and a Panda (two robot groups) under a heavy box off-centre towards the UR5: its
    joints are held within their limits, the Panda takes the rest."""
    request = two_ur5_box(mass=40.0, com=(0.0, 0.15, 0.0))
    request["arms"] = [request["arms"][0], _panda_arm("middle", 0.0)]
    reply = solve_operation(copy.deepcopy(request), OperationContext())
    assert reply["status"] == "optimal" and reply["method"] != "closed_form"
    [ur5, panda] = reply["active_limits"]
    assert ur5["name"] == "left" and ur5["limits"]
    assert all(name.startswith("effort:") for name in ur5["limits"])
    assert panda == {"name": "middle", "limits": []}
    for index, model in enumerate(("ur5", "panda")):
        expected = _assert_torques(request, reply, index, [0.0, 0.0, -9.81])
        assert np.all(np.abs(expected) <= named_model(model).effort_limit * (1 + 1e-6))
    assert reply["arms"][0]["effort_ratio"] == pytest.approx(1.0, abs=1e-6)
    forces = sum(np.array(arm["force"]) for arm in reply["arms"])
    np.testing.assert_allclose(forces, [0.0, 0.0, 40.0 * 9.81], rtol=0, atol=1e-6)


def test_a_plan_s_bound_in_the_load_frame_turns_with_the_load() -> None:
    """The load turns a quarter turn about z; arm a's force along the load's x is at most 1 N:
    at every sample the wrench read in the load's axes keeps it, and it binds."""
    samples = [
        {"t": t, "pose": {"position": [0.0, 0.0, 1.0],
                          "orientation": [0.0, 0.0, float(np.sin(a / 2)), float(np.cos(a / 2))]}}
        for t, a in ((0.0, 0.0), (0.5, np.pi / 4), (1.0, np.pi / 2))
    ]  # fmt: skip
    request = {
        "load": {"mass": 3.0, "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]],
                 "com": [0.05, 0.0, 0.0]},
        "arms": [
            {"name": "a", "grapple": {"position": [0.3, 0.1, 0.0]},
             "limits": {"frame": "load", "force_max": [1.0, None, None]}},
            {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.1]}},
        ],
        "trajectory": {"samples": samples, "missing_derivatives": "zero"},
        "task_wrench": {"force": [20.0, 20.0, 0.0], "torque": [0.0, 0.0, 0.0]},
    }  # fmt: skip
    reply = plan_operation(copy.deepcopy(request), OperationContext())
    assert reply["status"] == "optimal"
    for load_sample, sample in zip(
        reply["load"]["samples"], reply["arms"][0]["samples"], strict=True
    ):
        *_, z, w = load_sample["pose"]["orientation"]  # a turn about z alone
        angle = 2.0 * np.arctan2(z, w)
        force = np.array(sample["wrench"]["force"])
        along_load_x = force[0] * np.cos(angle) + force[1] * np.sin(angle)
        assert along_load_x <= 1.0 + 1e-9
        assert along_load_x == pytest.approx(1.0, abs=1e-6)
        assert sample["active_limits"] == ["force_max.x"]


def test_a_joint_the_hand_cannot_move_beyond_its_limit_is_warned_unreachable() -> None:
    """A Panda's first finger accelerating at 1 m/s² against a limit of 1 µN: its force comes
    from its own dynamics alone (the hand's wrench does not move a finger), so no allocation
    can keep it within the limit; the reply says so and still answers."""
    request = two_ur5_box(mass=6.0)
    panda = _panda_arm("middle", 0.0)
    panda["robot"]["ddq"] = [0.0] * 7 + [1.0, 0.0]
    panda["robot"]["effort_limit"] = [None] * 7 + [1e-6, None]
    request["arms"] = [request["arms"][0], panda]
    reply = solve_operation(copy.deepcopy(request), OperationContext())
    assert reply["status"] == "optimal"
    assert reply["warnings"] == [
        {
            "code": "effort_limit_unreachable",
            "message": "arm 'middle': joints panda_finger_joint1 exceed their effort limit "
            "whatever the load's wrench (their own dynamics)",
            "arm": "middle",
        }
    ]
    arm = request["arms"][1]
    robot = arm["robot"]
    finger = rnea_with_fext(
        "panda", np.array(robot["q"]), np.array(robot["dq"]), np.array(robot["ddq"]),
        arm_pose(arm, "base"), np.array([0.0, 0.0, -9.81]),
        grapple_in_task(request, arm).translation, np.zeros(6),
    )[7]  # fmt: skip
    assert abs(finger) > 1e-3
    assert reply["arms"][1]["joint_torques"][7] == pytest.approx(finger, rel=1e-9)


def test_a_plan_sample_whose_closed_form_meets_an_effort_limit_exactly_names_it() -> None:
    """The left UR5's largest joint torque at a plan's first sample made that joint's limit:
    the closed form still answers every sample, and the first sample names the limit active on
    the side of the torque (the later ones, further from it, name none)."""
    request = _lift()
    plain = plan_operation(copy.deepcopy(request), OperationContext())
    tau = np.array(plain["arms"][0]["samples"][0]["joint_torques"])
    joint = int(np.argmax(np.abs(tau)))
    limit: list[float | None] = [None] * 6
    limit[joint] = abs(float(tau[joint]))
    request["arms"][0]["robot"]["effort_limit"] = limit
    reply = plan_operation(copy.deepcopy(request), OperationContext())
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    side = "max" if tau[joint] > 0 else "min"
    name = f"effort:{named_model('ur5').joint_names[joint]}:{side}"
    assert [s["active_limits"] for s in reply["arms"][0]["samples"]] == [[name], [], []]
    assert [s["active_limits"] for s in reply["arms"][1]["samples"]] == [[], [], []]
    for before, after in zip(plain["arms"][0]["samples"], reply["arms"][0]["samples"], strict=True):
        assert after["wrench"] == before["wrench"]
