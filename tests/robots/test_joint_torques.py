"""Joint torques in solve replies against Pinocchio's rnea with the external forces directly.

Seeded random robots (every registry arm), base poses, load poses, grapples, joint states and
gravity. The reply's τ (τ₀ + A φ from the frame Jacobian) must equal
``rnea(q, dq, ddq, fext)`` with the load's wrench on the hand, −φ_i, given as an external
force: the same physics formulated independently. Tolerance 1e-9 · max(1, max|τ|) — both are
exact up to round-off (measured ≤ 1e-13 relative).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.codec.operations import OperationContext, solve_operation
from allocsvc.robots.models import REGISTRY

from .scenes import (
    arm_pose,
    base_holding,
    frame_in_base,
    grapple_in_task,
    oracle_model,
    pose_object,
    rnea_with_fext,
    two_ur5_box,
)

TORQUE_TOLERANCE = 1e-9


def _random_pose(rng: np.random.Generator, spread: float) -> pin.SE3:
    quaternion = rng.normal(size=4)
    quaternion /= np.linalg.norm(quaternion)
    return pin.SE3(pin.Quaternion(*quaternion).matrix(), rng.uniform(-spread, spread, 3))


def _random_request(rng: np.random.Generator, names: list[str]) -> dict[str, Any]:
    load_pose = _random_pose(rng, 1.0)
    arms = []
    for index, name in enumerate(names):
        model = oracle_model(name)
        q = pin.randomConfiguration(model, *_finite_bounds(model))
        grapple = _random_pose(rng, 0.3)
        robot = {
            "model": name,
            "q": q.tolist(),
            "dq": rng.normal(size=model.nv).tolist(),
            "ddq": rng.normal(size=model.nv).tolist(),
            "base": pose_object(_random_pose(rng, 1.0)),
            "enforce_effort_limit": False,
        }
        if index == 0:  # one arm held consistently: its FK is at the grapple
            robot["base"] = pose_object(base_holding(name, q, load_pose * grapple))
        arms.append({"name": f"{name}{index}", "grapple": pose_object(grapple), "robot": robot})
    return {
        "load": {
            "mass": float(rng.uniform(1, 30)),
            "inertia": [[0.3, 0, 0], [0, 0.2, 0], [0, 0, 0.1]],
            "com": rng.uniform(-0.1, 0.1, 3).tolist(),
            "pose": pose_object(load_pose),
            "twist": {
                "linear": rng.normal(size=3).tolist(),
                "angular": rng.normal(size=3).tolist(),
            },
            "acceleration": {
                "linear": rng.normal(size=3).tolist(),
                "angular": rng.normal(size=3).tolist(),
            },
        },
        "gravity": (rng.normal(size=3) * 4.0).tolist(),
        "arms": arms,
    }


def _finite_bounds(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    lower = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    upper = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    return np.maximum(lower, -np.pi), np.minimum(upper, np.pi)


@pytest.mark.parametrize("seed", range(8))
def test_joint_torques_equal_rnea_with_external_forces(seed: int) -> None:
    rng = np.random.default_rng(seed)
    names = sorted(REGISTRY)
    chosen = [names[int(k)] for k in rng.integers(0, len(names), size=int(rng.integers(1, 4)))]
    request = _random_request(rng, chosen)
    reply = solve_operation(request, OperationContext())
    assert reply["status"] == "optimal"
    for name, arm, answer in zip(chosen, request["arms"], reply["arms"], strict=True):
        robot = arm["robot"]
        phi = np.array([*answer["force"], *answer["torque"]])
        expected = rnea_with_fext(
            name,
            np.array(robot["q"]),
            np.array(robot["dq"]),
            np.array(robot["ddq"]),
            arm_pose(arm, "base"),
            np.array(request["gravity"]),
            grapple_in_task(request, arm).translation,
            phi,
        )
        torques = np.array(answer["joint_torques"])
        scale = max(1.0, float(np.abs(expected).max()))
        assert np.abs(torques - expected).max() <= TORQUE_TOLERANCE * scale
        limit = oracle_model(name).effortLimit
        assert answer["effort_ratio"] == pytest.approx(float(np.max(np.abs(expected) / limit)))
    # The first arm is held consistently, the others (random bases) are not.
    mismatched = {w["arm"] for w in reply["warnings"] if w["code"] == "grasp_mismatch"}
    assert request["arms"][0]["name"] not in mismatched
    assert mismatched == {arm["name"] for arm in request["arms"][1:]}


def test_the_arms_own_weight_is_in_the_torques() -> None:
    """A massless load (required_wrench zero): the torques are the robot's gravity torques,
    and they vanish without gravity."""
    request = two_ur5_box()
    request["required_wrench"] = {"force": [0, 0, 0], "torque": [0, 0, 0]}
    del request["load"]["mass"], request["load"]["inertia"]
    reply = solve_operation(request, OperationContext())
    model = oracle_model("ur5")
    base = arm_pose(request["arms"][0], "base")
    model.gravity = pin.Motion(base.rotation.T @ np.array([0, 0, -9.81]), np.zeros(3))
    gravity_torques = pin.computeGeneralizedGravity(
        model, model.createData(), np.array(request["arms"][0]["robot"]["q"])
    )
    assert np.abs(gravity_torques).max() > 1.0
    assert np.allclose(reply["arms"][0]["joint_torques"], gravity_torques, atol=1e-9)
    request["gravity"] = [0, 0, 0]
    reply = solve_operation(request, OperationContext())
    assert np.abs(reply["arms"][0]["joint_torques"]).max() < 1e-9


def test_a_consistent_grasp_has_no_mismatch_and_a_moved_joint_has_one() -> None:
    request = two_ur5_box()
    reply = solve_operation(request, OperationContext())
    assert [w for w in reply["warnings"] if w["code"] == "grasp_mismatch"] == []
    q = np.array(request["arms"][0]["robot"]["q"])
    q[0] += 0.01
    request["arms"][0]["robot"]["q"] = q.tolist()
    reply = solve_operation(request, OperationContext())
    (warning,) = [w for w in reply["warnings"] if w["code"] == "grasp_mismatch"]
    assert warning["arm"] == "left"
    held = arm_pose(request["arms"][0], "base") * frame_in_base("ur5", q)
    expected = grapple_in_task(request, request["arms"][0])
    assert warning["position_error"] == pytest.approx(
        float(np.linalg.norm(held.translation - expected.translation)), rel=1e-9
    )
    assert warning["angle_error"] == pytest.approx(0.01, rel=1e-6)  # a base-axis turn


def test_small_offsets_stay_below_the_mismatch_thresholds() -> None:
    request = two_ur5_box()
    request["arms"][1]["robot"]["frame_in_grapple"] = {"position": [0, 0, 0.0009]}
    reply = solve_operation(request, OperationContext())
    assert [w for w in reply["warnings"] if w["code"] == "grasp_mismatch"] == []
    request["arms"][1]["robot"]["frame_in_grapple"] = {"position": [0, 0, 0.0011]}
    reply = solve_operation(request, OperationContext())
    assert [w["arm"] for w in reply["warnings"] if w["code"] == "grasp_mismatch"] == ["right"]
