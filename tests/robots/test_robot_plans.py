"""Motions and plans with robots: joint paths the robots can follow, torques along the plan,
and the feasibility summary — checked against Pinocchio directly (FK, Jacobians, rnea with
external forces) on a fresh model of the same URDF."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.codec.motion import MAX_ROBOT_HAND_SAMPLES
from allocsvc.codec.operations import OperationContext, motion_operation, plan_operation
from allocsvc.errors import TooLarge

from .scenes import arm_pose, oracle_model, rnea_with_fext, two_ur5_box

TRACKING_TOLERANCE = 1e-8  # [m, rad]: IK converges to 1e-10 in pose error
TORQUE_TOLERANCE = 1e-9  # relative to max(1, max|τ|)


def _carry(
    mass: float = 12.0,
    com: tuple[float, float, float] = (0.0, 0.0, 0.0),
    duration: float = 2.0,
    rate: float = 50.0,
    lift: tuple[float, float, float] = (0.15, 0.0, 0.1),
    with_load: bool = True,
) -> dict[str, Any]:
    """Two UR5s carry a box from its grasp pose along a straight lift (waypoints, rest ends)."""
    box = two_ur5_box(mass=mass, com=com)
    start = np.array(box["load"]["pose"]["position"])
    request: dict[str, Any] = {
        "trajectory": {
            "waypoints": [
                {"t": 0.0, "pose": {"position": start.tolist()}},
                {"t": duration, "pose": {"position": (start + np.array(lift)).tolist()}},
            ],
            "rate": rate,
        },
        "arms": [
            {"name": a["name"], "grapple": a["grapple"], "robot": a["robot"]} for a in box["arms"]
        ],
    }
    if with_load:
        request["load"] = {"mass": mass, "inertia": box["load"]["inertia"], "com": list(com)}
    return request


def _hand_in_base(sample: dict[str, Any]) -> pin.SE3:
    x, y, z, w = sample["pose"]["orientation"]
    return pin.SE3(
        pin.Quaternion(w, x, y, z).normalized().matrix(), np.array(sample["pose"]["position"])
    )


def test_motion_joint_paths_reach_every_hand_pose_with_its_twist() -> None:
    request = _carry(with_load=False)
    reply = motion_operation(request, OperationContext())
    assert reply["feasibility"]["feasible"] is True
    model = oracle_model("ur5")
    data = model.createData()
    frame = model.getFrameId("tool0")
    for arm in reply["arms"]:
        assert arm["robot"] == {
            "model": "ur5",
            "frame": "tool0",
            "joint_names": list(model.names[1:]),
        }
        for sample in arm["samples"]:
            q, dq = np.array(sample["q"]), np.array(sample["dq"])
            pin.framesForwardKinematics(model, data, q)
            reached = data.oMf[frame]
            target = _hand_in_base(sample)
            assert np.linalg.norm(reached.translation - target.translation) <= TRACKING_TOLERANCE
            assert np.linalg.norm(pin.log3(reached.rotation.T @ target.rotation)) <= 1e-8
            jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
            twist = np.array([*sample["twist"]["linear"], *sample["twist"]["angular"]])
            assert np.abs(jacobian @ dq - twist).max() <= 1e-8 * max(1.0, np.abs(twist).max())
            assert sample["tracking_error"]["position"] <= TRACKING_TOLERANCE


def test_plan_torques_equal_rnea_with_external_forces_at_every_sample() -> None:
    request = _carry(rate=25.0)
    reply = plan_operation(request, OperationContext())
    assert reply["status"] == "optimal"
    for arm_request, arm in zip(request["arms"], reply["arms"], strict=True):
        base = arm_pose(arm_request, "base")
        limit = oracle_model("ur5").effortLimit
        for load_sample, sample in zip(reply["load"]["samples"], arm["samples"], strict=True):
            x, y, z, w = load_sample["pose"]["orientation"]
            load = pin.SE3(
                pin.Quaternion(w, x, y, z).normalized().matrix(),
                np.array(load_sample["pose"]["position"]),
            )
            grapple = load * arm_pose(arm_request, "grapple")
            phi = np.array([*sample["wrench"]["force"], *sample["wrench"]["torque"]])
            expected = rnea_with_fext(
                "ur5",
                np.array(sample["q"]),
                np.array(sample["dq"]),
                np.array(sample["ddq"]),
                base,
                np.array([0.0, 0.0, -9.81]),
                grapple.translation,
                phi,
            )
            tau = np.array(sample["joint_torques"])
            assert np.abs(tau - expected).max() <= TORQUE_TOLERANCE * max(1, np.abs(tau).max())
            assert sample["effort_ratio"] == pytest.approx(float(np.max(np.abs(tau) / limit)))


def test_ddq_are_finite_differences_of_dq() -> None:
    reply = plan_operation(_carry(rate=25.0), OperationContext())
    times = np.array([s["t"] for s in reply["load"]["samples"]])
    for arm in reply["arms"]:
        dq = np.array([s["dq"] for s in arm["samples"]])
        ddq = np.array([s["ddq"] for s in arm["samples"]])
        assert np.allclose(ddq, np.gradient(dq, times, axis=0), atol=1e-9)


def test_a_heavy_box_saturates_the_wrists_and_stays_within_every_limit() -> None:
    reply = plan_operation(_carry(mass=40.0, com=(0.0, 0.15, 0.0), rate=10.0), OperationContext())
    assert reply["status"] == "optimal"
    active = {name for s in reply["arms"][0]["samples"] for name in s["active_limits"]}
    assert any(name.startswith("effort:wrist") for name in active)
    for arm in reply["arms"]:
        ratios = [s["effort_ratio"] for s in arm["samples"]]
        assert max(ratios) == pytest.approx(1.0, abs=1e-6)
        assert max(ratios) <= 1.0 + 1e-6
    assert reply["feasibility"]["feasible"] is True
    summary = {a["name"]: a for a in reply["feasibility"]["arms"]}
    assert summary["left"]["max_effort_ratio"] == pytest.approx(1.0, abs=1e-6)


def test_an_impossible_box_is_infeasible_at_its_first_sample() -> None:
    reply = plan_operation(_carry(mass=60.0, com=(0.0, 0.15, 0.0), rate=10.0), OperationContext())
    assert reply["status"] == "infeasible"
    violation = reply["feasibility"]["first_violation"]
    assert violation["kind"] == "wrench" and violation["t"] == 0.0
    first = reply["load"]["samples"][0]
    assert first["status"] == "infeasible"
    missing = np.array(
        [*first["unallocated_wrench"]["force"], *first["unallocated_wrench"]["torque"]]
    )
    assert violation["value"] == pytest.approx(float(np.linalg.norm(missing)))
    for arm in reply["arms"]:  # the least-squares wrenches keep the effort limits
        assert max(s["effort_ratio"] for s in arm["samples"]) <= 1.0 + 1e-6


def test_a_fast_move_violates_a_velocity_limit_where_the_reply_says() -> None:
    request = _carry(with_load=False, duration=0.25, lift=(0.4, 0.0, 0.3), rate=200.0)
    reply = motion_operation(request, OperationContext())
    violation = reply["feasibility"]["first_violation"]
    assert reply["feasibility"]["feasible"] is False
    assert violation["kind"] == "velocity"
    limits = oracle_model("ur5").velocityLimit
    names = list(oracle_model("ur5").names[1:])
    # The first sample (and arm) where some |dq_j| exceeds its limit, from the reply's dq.
    first = min(
        (sample["t"], index, j)
        for index, arm in enumerate(reply["arms"])
        for sample in arm["samples"]
        for j in range(6)
        if abs(sample["dq"][j]) > limits[j] * (1 + 1e-6)
    )
    assert violation["t"] == first[0]
    assert violation["joint"] == names[first[2]]
    assert violation["limit"] == limits[first[2]]


def test_robot_hand_samples_have_a_cap_of_their_own() -> None:
    """Each hand sample of an arm with a robot costs an IK solve (and in plan an allocation
    with effort rows): 10⁴ samples × 2 robots is refused at once, before any IK runs; the same
    trajectory without robots is within the plain cap."""
    rate = (MAX_ROBOT_HAND_SAMPLES // 2 + 1000) / 2.0  # 2 s: just over the cap with 2 robots
    for operation in (motion_operation, plan_operation):
        request = _carry(rate=rate, with_load=operation is plan_operation)
        with pytest.raises(TooLarge) as caught:
            operation(request, OperationContext())
        assert caught.value.path == "/trajectory"
        assert "with a robot" in caught.value.message
    request = _carry(rate=rate, with_load=False)
    for arm in request["arms"]:
        del arm["robot"]
    reply = motion_operation(request, OperationContext())
    assert len(reply["load"]["samples"]) * 2 > MAX_ROBOT_HAND_SAMPLES
