"""The differential IK of `allocsvc.robots.ik` written with Pinocchio's own algorithms (the
oracle of the robot kernel's `follow_frame_path`): the same Gauss–Newton steps on
e = log6(FK(q)⁻¹ · T_k) in the frame's LOCAL Jacobian, the same predictor, the same damped
least squares (numpy's solve) and the same joint velocities from the world-aligned Jacobian."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from allocsvc.robots import ArmRobot
from allocsvc.robots.ik import IK_DAMPING, IK_MAX_ITERATIONS, JointPath
from allocsvc.tolerances import IK_CONVERGENCE_TOLERANCE

Array = NDArray[np.float64]


def _damped(jacobian: Array, rhs: Array) -> Array:
    gram = jacobian @ jacobian.T + IK_DAMPING * IK_DAMPING * np.eye(6)
    return np.asarray(jacobian.T @ np.linalg.solve(gram, rhs), dtype=float)


def follow_frame_with_pinocchio(
    arm: ArmRobot, targets_in_base: list[pin.SE3], twists_in_base: Array, times_s: Array
) -> JointPath:
    """`allocsvc.robots.ik.follow_frame` by Pinocchio's algorithms."""
    model = pin.Model(arm.robot.model)
    data = model.createData()
    frame_id = arm.frame_id
    count, nv = len(targets_in_base), arm.robot.nv
    qs = np.empty((count, arm.robot.nq))
    dqs = np.empty((count, nv))
    position_error = np.empty(count)
    angle_error = np.empty(count)
    q = np.array(arm.q, dtype=float)
    for k, target in enumerate(targets_in_base):
        if k > 0:
            q = pin.integrate(model, q, dqs[k - 1] * (times_s[k] - times_s[k - 1]))
        for iteration in range(IK_MAX_ITERATIONS + 1):
            pin.computeJointJacobians(model, data, q)
            reached = pin.updateFramePlacement(model, data, frame_id)
            error = pin.log6(reached.actInv(target)).vector
            if np.linalg.norm(error) <= IK_CONVERGENCE_TOLERANCE or iteration == IK_MAX_ITERATIONS:
                break
            jacobian = np.asarray(pin.getFrameJacobian(model, data, frame_id, pin.LOCAL))
            q = pin.integrate(model, q, _damped(jacobian.reshape(6, -1), error))
        position_error[k] = np.linalg.norm(reached.translation - target.translation)
        angle_error[k] = np.linalg.norm(pin.log3(reached.rotation.T @ target.rotation))
        aligned = np.asarray(
            pin.getFrameJacobian(model, data, frame_id, pin.LOCAL_WORLD_ALIGNED)
        ).reshape(6, -1)
        qs[k] = q
        dqs[k] = _damped(aligned, twists_in_base[k])
    ddqs = np.gradient(dqs, times_s, axis=0) if count > 1 else np.zeros_like(dqs)
    assert math.isfinite(float(qs.sum()))
    return JointPath(qs, dqs, np.asarray(ddqs, float), position_error, angle_error)
