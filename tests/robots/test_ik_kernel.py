"""The compiled differential IK (`allocsvc.kernels.robot_rows.follow_frame_path`, through
`allocsvc.robots.ik.follow_frame`) against the same algorithm written with Pinocchio's own
forward kinematics, Jacobians, log6 and integrate (`ik_oracle`), on every registry model and a
URDF with continuous and prismatic joints, along a moving target that starts away from the
seed; and compiled against interpreted, bit for bit."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.codec.robot import decode_robot
from allocsvc.kernels import robot_kernels
from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.robots import registry_models, urdf_model
from allocsvc.robots.ik import follow_frame

from .ik_oracle import follow_frame_with_pinocchio
from .test_robot_kernel import MIXED_URDF


def _arms() -> list[object]:
    arms = []
    for robot in registry_models():
        q = pin.integrate(robot.model, pin.neutral(robot.model), np.linspace(0.2, 0.7, robot.nv))
        arms.append(decode_robot({"model": robot.name, "q": q.tolist()}, "/arms/0/robot"))
    mixed = urdf_model(MIXED_URDF)
    q = pin.integrate(mixed.model, pin.neutral(mixed.model), np.array([0.3, 0.4, 0.1, 0.05]))
    arms.append(decode_robot({"urdf": MIXED_URDF, "frame": "tool", "q": q.tolist()}, "/a"))
    return arms


def _path(arm: object, count: int) -> tuple[list[pin.SE3], np.ndarray, np.ndarray]:
    """Targets the robot can reach (any number of joints): FK along the joint path
    q(t) = q_seed ⊕ (δ + t·v), which starts a few centimetres from FK(q_seed), and the frame's
    twists J(q(t))·v."""
    model = pin.Model(arm.robot.model)  # type: ignore[attr-defined]
    data = model.createData()
    nv = model.nv
    offset = np.linspace(0.03, -0.04, nv)
    rate = np.linspace(0.2, -0.15, nv)
    times = np.linspace(0.0, 1.0, count)
    targets, twists = [], np.empty((count, 6))
    for k, t in enumerate(times):
        q = pin.integrate(model, arm.q, offset + t * rate)  # type: ignore[attr-defined]
        pin.computeJointJacobians(model, data, q)
        targets.append(pin.updateFramePlacement(model, data, arm.frame_id).copy())  # type: ignore[attr-defined]
        jacobian = pin.getFrameJacobian(model, data, arm.frame_id, pin.LOCAL_WORLD_ALIGNED)  # type: ignore[attr-defined]
        twists[k] = np.asarray(jacobian).reshape(6, -1) @ rate
    return targets, twists, times


@pytest.mark.parametrize("index", range(len(registry_models()) + 1))
def test_the_kernels_ik_follows_as_pinocchios_does(index: int) -> None:
    arm = _arms()[index]
    targets, twists, times = _path(arm, 25)
    path = follow_frame(arm, targets, twists, times)  # type: ignore[arg-type]
    oracle = follow_frame_with_pinocchio(arm, targets, twists, times)  # type: ignore[arg-type]
    np.testing.assert_allclose(path.q, oracle.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(path.dq, oracle.dq, rtol=0, atol=1e-7)
    np.testing.assert_allclose(path.ddq, oracle.ddq, rtol=0, atol=1e-5)
    np.testing.assert_allclose(path.position_error, oracle.position_error, rtol=0, atol=1e-9)
    np.testing.assert_allclose(path.angle_error, oracle.angle_error, rtol=0, atol=1e-9)
    assert path.position_error.max() < 1e-6  # reached, not merely equal


def test_a_target_half_a_turn_away_is_still_reached() -> None:
    """log6 near π: the first Gauss–Newton step starts from a rotation error close to π."""
    arm = _arms()[0]
    model = pin.Model(arm.robot.model)  # type: ignore[attr-defined]
    data = model.createData()
    pin.framesForwardKinematics(model, data, arm.q)  # type: ignore[attr-defined]
    reached = data.oMf[arm.frame_id]  # type: ignore[attr-defined]
    target = reached * pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, 3.1), np.zeros(3))
    path = follow_frame(arm, [target], np.zeros((1, 6)), np.array([0.0]))  # type: ignore[arg-type]
    oracle = follow_frame_with_pinocchio(arm, [target], np.zeros((1, 6)), np.array([0.0]))  # type: ignore[arg-type]
    assert path.angle_error[0] < 1e-6 and oracle.angle_error[0] < 1e-6


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is off or missing: nothing compiles")
def test_the_compiled_ik_gives_the_interpreted_bits() -> None:
    arm = _arms()[1]
    targets, twists, times = _path(arm, 6)
    rows_of = np.array([np.concatenate((t.rotation.reshape(-1), t.translation)) for t in targets])
    robot = arm.robot  # type: ignore[attr-defined]
    joint, held = robot.held_frame(arm.frame_id)  # type: ignore[attr-defined]
    assert robot_kernels.kernel("follow_frame_path", compiled=True) is not (
        robot_kernels.kernel("follow_frame_path", compiled=False)
    ), "the compiled IK did not install"
    settings = np.array([1e-10, 50.0, 1e-6])
    settings.setflags(write=False)  # as `allocsvc.robots.ik` passes them: the warm-up's signature
    results = []
    for compiled in (False, True):
        qs, dqs, errors = np.empty((6, robot.nq)), np.empty((6, robot.nv)), np.empty((6, 2))
        robot_kernels.kernel("follow_frame_path", compiled=compiled)(
            robot.tree.joints, robot.tree.bodies, joint, held, np.array(arm.q), rows_of,  # type: ignore[attr-defined]
            twists, times, settings, qs, dqs, errors,
        )  # fmt: skip
        results.append((qs, dqs, errors))
    for interpreted, compiled_result in zip(results[0], results[1], strict=True):
        np.testing.assert_array_equal(interpreted, compiled_result)
