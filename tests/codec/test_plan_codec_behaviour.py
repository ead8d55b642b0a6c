"""``motion`` and ``plan`` through the codec, as a caller sees them: sampled accelerations kept,
each sample's cost, the conditioning warning of a plan of one sample, the pointer of a plan's
bad limits, and plans with robots — a robot on the second arm only, the closed form asked for
with effort limits, the closed form's standing listed per sample, the second robot's limits
checked on the fast path, and the deadline checked after each robot's inverse kinematics.

Oracles: the request's own numbers, φᵀCφ and the scaled condition number of M computed here
with numpy, Pinocchio's ``rnea`` with the external force on a fresh model of the URDF, and the
robots' effort limits from that URDF.
"""

from __future__ import annotations

import copy
from types import SimpleNamespace
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.codec import deadline
from allocsvc.codec.motion import decode_plan, run_plan
from allocsvc.codec.operations import OperationContext, motion_operation, plan_operation
from allocsvc.core.grasp import grasp_blocks
from allocsvc.errors import AllocError, SolverFailed
from tests.robots.scenes import arm_pose, oracle_model, rnea_with_fext, two_ur5_box

pytestmark = pytest.mark.fast

INERTIA = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]]
DIAGONALS = ([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [2.0, 1.0, 1.0, 3.0, 1.0, 2.0])
SAMPLES: list[dict[str, Any]] = [
    {"t": 0.0, "pose": {"position": [0.0, 0.0, 1.0]},
     "twist": {"linear": [0.1, 0.0, 0.0], "angular": [0.0, 0.2, 0.0]},
     "acceleration": {"linear": [0.5, -0.3, 0.2], "angular": [0.1, 0.4, -0.2]}},
    {"t": 0.1, "pose": {"position": [0.01, 0.0, 1.0]},
     "twist": {"linear": [0.1, 0.0, 0.0], "angular": [0.0, 0.2, 0.0]},
     "acceleration": {"linear": [0.4, -0.2, 0.1], "angular": [0.2, 0.3, -0.1]}},
]  # fmt: skip
"""Two load samples with every derivative given (none to fill in)."""


def _arms(diagonals: tuple[list[float], ...] = DIAGONALS) -> list[dict[str, Any]]:
    return [
        {"name": name, "grapple": {"position": position}, "cost": {"diagonal": diagonal}}
        for name, position, diagonal in zip(
            ("a", "b"), ([0.3, 0.1, 0.0], [-0.3, 0.0, 0.1]), diagonals, strict=True
        )
    ]


def _plan(samples: list[dict[str, Any]] = SAMPLES, **fields: Any) -> dict[str, Any]:
    request = {
        "load": {"mass": 3.0, "inertia": INERTIA, "com": [0.01, 0.02, 0.0]},
        "arms": _arms(),
        "trajectory": {"samples": copy.deepcopy(samples)},
    }
    request.update(fields)
    return request


def _refusal(operation: Any, request: dict[str, Any]) -> tuple[str, str, str | None]:
    with pytest.raises(AllocError) as caught:
        operation(copy.deepcopy(request), OperationContext())
    return caught.value.code, caught.value.message, caught.value.path


def test_given_sample_accelerations_and_twists_are_the_load_s_in_motion_and_plan() -> None:
    arms = [{"name": arm["name"], "grapple": arm["grapple"]} for arm in _arms()]
    motion = {"arms": arms, "trajectory": {"samples": copy.deepcopy(SAMPLES)}}
    for reply in (
        motion_operation(motion, OperationContext()),
        plan_operation(_plan(), OperationContext()),
    ):
        for given, sample in zip(SAMPLES, reply["load"]["samples"], strict=True):
            assert sample["acceleration"] == given["acceleration"]
            assert sample["twist"] == given["twist"]


def test_each_plan_sample_s_cost_is_the_sum_of_its_wrenches_weighted_by_the_costs() -> None:
    reply = plan_operation(_plan(), OperationContext())
    for k, sample in enumerate(reply["load"]["samples"]):
        expected = 0.0
        for arm, diagonal in zip(reply["arms"], DIAGONALS, strict=True):
            wrench = arm["samples"][k]["wrench"]
            phi = np.array([*wrench["force"], *wrench["torque"]])
            expected += float(phi @ (np.array(diagonal) * phi))
        assert expected > 1.0
        assert sample["cost"] == pytest.approx(expected, rel=1e-12)


TORQUE_COST = 1e12
"""Each arm's torque cost: M's scaled condition number is then ≈ 1e10 or more, past the gate."""


def _scaled_condition(positions: list[list[float]], diagonal: list[float]) -> float:
    """cond(S M S), S = diag(M)^-½, M = Σ B_i C_i⁻¹ B_iᵀ."""
    blocks = grasp_blocks(np.array(positions), np.zeros(3))
    c_inv = np.diag(1.0 / np.array(diagonal))
    m = sum(block @ c_inv @ block.T for block in blocks)
    s = 1.0 / np.sqrt(np.diag(m))
    return float(np.linalg.cond(m * s[:, None] * s[None, :]))


def test_a_plan_of_one_ill_conditioned_sample_warns_once_with_its_condition_number() -> None:
    diagonal = [1.0, 1.0, 1.0, TORQUE_COST, TORQUE_COST, TORQUE_COST]
    request = _plan([{"t": 0.5, "pose": {"position": [0.0, 0.0, 1.0]}}])
    request["arms"] = _arms((diagonal, diagonal))
    request["load"]["com"] = [0.0, 0.0, 0.0]
    reply = plan_operation(request, OperationContext())
    assert reply["status"] == "optimal"
    [warning] = reply["warnings"]
    assert sorted(warning) == ["code", "condition_number", "count", "first_t", "message"]
    assert (warning["code"], warning["count"], warning["first_t"]) == ("ill_conditioned", 1, 0.5)
    condition = _scaled_condition([[0.3, 0.1, 0.0], [-0.3, 0.0, 0.1]], diagonal)
    assert condition > 1e10
    assert warning["condition_number"] == pytest.approx(condition, rel=1e-4)
    assert warning["message"].startswith(
        f"M = B C^-1 B^T is ill-conditioned (scaled condition number {condition:.3g}); "
    )
    assert warning["message"].endswith(" (first of 1 sample(s))")


def test_a_plan_s_contradictory_bounds_are_refused_at_their_pointer() -> None:
    request = _plan()
    request["arms"][1]["limits"] = {"frame": "task", "force_min": [0, 0, 5], "force_max": [0, 0, 1]}
    assert _refusal(plan_operation, request) == (
        "invalid_request",
        "force_max[2] (1) is below force_min[2] (5)",
        "/arms/1/limits/force_max/2",
    )


def _lift(mass: float = 12.0, com_y: float = 0.0, rate: float = 5.0) -> dict[str, Any]:
    """The two UR5s lift the box 5 cm in 0.4 s (waypoints, rest ends): 3 samples at 5 Hz."""
    box = two_ur5_box(mass=mass, com=(0.0, com_y, 0.0))
    start = np.array(box["load"]["pose"]["position"])
    end = start + np.array([0.0, 0.0, 0.05])
    return {
        "load": {"mass": mass, "inertia": box["load"]["inertia"], "com": [0.0, com_y, 0.0]},
        "trajectory": {
            "waypoints": [
                {"t": 0.0, "pose": {"position": start.tolist()}},
                {"t": 0.4, "pose": {"position": end.tolist()}},
            ],
            "rate": rate,
        },
        "arms": [
            {"name": a["name"], "grapple": a["grapple"], "robot": a["robot"]} for a in box["arms"]
        ],
    }


def _assert_torques_are_rnea(request: dict[str, Any], reply: dict[str, Any], index: int) -> None:
    arm_request, arm = request["arms"][index], reply["arms"][index]
    base = arm_pose(arm_request, "base")
    for load_sample, sample in zip(reply["load"]["samples"], arm["samples"], strict=True):
        x, y, z, w = load_sample["pose"]["orientation"]
        load = pin.SE3(
            pin.Quaternion(w, x, y, z).normalized().matrix(),
            np.array(load_sample["pose"]["position"]),
        )
        grapple = load * arm_pose(arm_request, "grapple")
        phi = np.array([*sample["wrench"]["force"], *sample["wrench"]["torque"]])
        expected = rnea_with_fext(
            "ur5", np.array(sample["q"]), np.array(sample["dq"]), np.array(sample["ddq"]),
            base, np.array([0.0, 0.0, -9.81]), grapple.translation, phi,
        )  # fmt: skip
        tau = np.array(sample["joint_torques"])
        assert np.abs(tau - expected).max() <= 1e-9 * max(1.0, float(np.abs(tau).max()))


def test_a_plan_with_a_robot_on_its_second_arm_only() -> None:
    request = _lift()
    del request["arms"][0]["robot"]
    reply = plan_operation(copy.deepcopy(request), OperationContext())
    assert reply["status"] == "optimal"
    assert "robot" not in reply["arms"][0]
    assert "joint_torques" not in reply["arms"][0]["samples"][0]
    assert reply["arms"][1]["robot"]["model"] == "ur5"
    _assert_torques_are_rnea(request, reply, 1)
    assert [arm["name"] for arm in reply["feasibility"]["arms"]] == ["right"]


def test_a_plan_asking_for_the_closed_form_with_effort_limits_is_refused() -> None:
    request = _lift()
    request["options"] = {"method": "closed_form"}
    assert _refusal(plan_operation, request) == (
        "invalid_request",
        "method closed_form cannot honour limits; use auto (closed form when it satisfies "
        "them, else a solver) or qp",
        "/options/method",
    )


def test_a_plan_within_its_effort_limits_lists_no_active_limit_at_each_sample() -> None:
    request = _lift()
    reply = plan_operation(copy.deepcopy(request), OperationContext())
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    limit = oracle_model("ur5").effortLimit
    for index, arm in enumerate(reply["arms"]):
        assert [sample["active_limits"] for sample in arm["samples"]] == [[]] * 3
        for sample in arm["samples"]:
            assert max(np.abs(sample["joint_torques"]) / limit) < 0.9
        _assert_torques_are_rnea(request, reply, index)


def test_the_second_robot_s_effort_limits_bind_on_the_closed_form_s_route_too() -> None:
    """The box's centre of mass towards the right arm: only the right UR5's wrist breaks its
    limit at the closed form, and the plan keeps it within at every sample."""
    request = _lift(mass=30.0, com_y=-0.15)
    reply = plan_operation(copy.deepcopy(request), OperationContext())
    assert reply["status"] == "optimal" and reply["method"] != "closed_form"
    limit = oracle_model("ur5").effortLimit
    left, right = reply["arms"]
    assert all(sample["active_limits"] == [] for sample in left["samples"])
    for sample in right["samples"]:
        assert sample["active_limits"]
        assert all(name.startswith("effort:") for name in sample["active_limits"])
    for arm in (left, right):
        for sample in arm["samples"]:
            assert max(np.abs(sample["joint_torques"]) / limit) <= 1.0 + 1e-6
    assert max(s["effort_ratio"] for s in right["samples"]) == pytest.approx(1.0, abs=1e-6)
    _assert_torques_are_rnea(request, reply, 1)


def test_a_plan_s_deadline_is_checked_after_each_robot_s_inverse_kinematics(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A clock that moves one second at each reading, a budget of 1000 ms counted from half a
    second before the first reading: the check before the plan passes (0.5 s), the one after
    the first robot's inverse kinematics cuts the plan (1.5 s)."""
    request = _lift()
    request["options"] = {"deadline_ms": 1000.0}
    decoded = decode_plan(request, default_cross_check=False)
    readings = iter(range(1, 1000))
    monkeypatch.setattr(deadline, "time", SimpleNamespace(monotonic=lambda: next(readings)))
    with pytest.raises(SolverFailed) as caught:
        run_plan(decoded, received_at=0.5)
    assert caught.value.path == "/options/deadline_ms"
    assert caught.value.message == (
        "deadline of 1000 ms exceeded in the inverse kinematics of arm 0 (1.5e+03 ms since receipt)"
    )
