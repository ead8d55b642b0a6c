"""Differential inverse kinematics along a hand trajectory: joint paths a robot can follow.

For each sample k the held frame F must be at its target pose T_k (in the robot's base
frame). Starting from the previous sample's configuration (the first from the request's q),
Gauss–Newton steps on the frame's pose error,

    e = log6(FK(q)⁻¹ · T_k)  (F's local frame),   q ← q ⊕ Jᵀ (J Jᵀ + λ² I)⁻¹ e,

run until ‖e‖ ≤ `IK_CONVERGENCE_TOLERANCE` or `IK_MAX_ITERATIONS` (damped least squares: near
a singularity the step stays bounded and the remaining error is reported, not hidden). From the
second sample on, the start is the previous configuration moved along its joint velocity for
the time step, q_{k−1} ⊕ dq_{k−1} Δt: first order in Δt closer to the target, so one
Gauss–Newton step usually reaches the tolerance where two were needed from q_{k−1}. The
joint velocities follow the frame's twist, dq_k = J⁺ V_k (V_k the frame origin's velocity and
angular velocity, base axes, world-aligned Jacobian), and the accelerations are the
second-order finite differences of dq over time.

Plain Pinocchio does this in a few calls per sample; a task-based solver (pink) would add
constraints handling that a single frame task does not need.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg import lapack

from ..tolerances import IK_CONVERGENCE_TOLERANCE
from .arm_robot import ArmRobot, frame_jacobian, workspace

Array = NDArray[np.float64]

IK_MAX_ITERATIONS = 50
"""Gauss–Newton steps per sample at most (the first sample may start far from its target;
later ones start one sample away and take one to three)."""

IK_DAMPING = 1e-6
"""λ of the damped least-squares step [-]: far below any well-conditioned Jacobian's singular
values, it only bounds the step at a singularity."""


@dataclass(frozen=True)
class JointPath:
    """A robot's joint trajectory along K samples.

    Attributes
    ----------
    q
        Configurations, (K, nq) [rad or m].
    dq, ddq
        Velocities and accelerations, (K, nv) [per s, per s²].
    position_error
        ‖p_FK(q_k) − p_target‖ per sample [m], (K,).
    angle_error
        Angle between FK(q_k)'s and the target's rotation per sample [rad], (K,).
    """

    q: Array
    dq: Array
    ddq: Array
    position_error: Array
    angle_error: Array


def _damped_solve(jacobian: Array, rhs: Array) -> Array:
    """Jᵀ (J Jᵀ + λ² I)⁻¹ rhs.

    J Jᵀ + λ² I is symmetric positive definite, so LAPACK's Cholesky solve (``dposv``, called
    directly: on a 6 × 6, np.linalg.solve's wrapper costs far more than the solve) does it; a
    Gram matrix that is not numerically positive definite (λ² lost against its scale) falls
    back to the LU solve.
    """
    gram = jacobian @ jacobian.T
    gram.flat[:: gram.shape[0] + 1] += IK_DAMPING * IK_DAMPING
    _, solution, info = lapack.dposv(gram, rhs)
    if info != 0:
        solution = np.linalg.solve(gram, rhs)
    return np.asarray(jacobian.T @ solution, dtype=float)


def follow_frame(
    arm: ArmRobot,
    targets_in_base: list[pin.SE3],
    twists_in_base: Array,
    times_s: Array,
) -> JointPath:
    """The joint path that holds `arm.frame` on `targets_in_base` (module docstring).

    Parameters
    ----------
    targets_in_base
        T_k, the frame's pose in the robot's base (root) frame, one per sample.
    twists_in_base
        V_k = [velocity of the frame origin; angular velocity], base axes, (K, 6) [m/s, rad/s].
    times_s
        Sample times (K,), strictly increasing [s].
    """
    model, data = workspace(arm.robot)
    frame_id = arm.frame_id
    k_count = len(targets_in_base)
    nv = arm.robot.nv
    qs = np.empty((k_count, arm.robot.nq))
    dqs = np.empty((k_count, nv))
    position_error = np.empty(k_count)
    angle_error = np.empty(k_count)
    times = np.asarray(times_s, dtype=float)
    q = np.array(arm.q, dtype=float)
    for k, target in enumerate(targets_in_base):
        if k > 0:  # the predictor: q_{k-1} moved along dq_{k-1} for the step
            q = pin.integrate(model, q, dqs[k - 1] * (times[k] - times[k - 1]))
        for iteration in range(IK_MAX_ITERATIONS + 1):
            # One kinematics pass: joint placements and Jacobians, then the frame's.
            pin.computeJointJacobians(model, data, q)
            reached = pin.updateFramePlacement(model, data, frame_id)
            error = pin.log6(reached.actInv(target)).vector
            # ‖e‖ as sqrt(e·e), what np.linalg.norm computes for a vector, without its dispatch.
            if (
                math.sqrt(error.dot(error)) <= IK_CONVERGENCE_TOLERANCE
                or iteration == IK_MAX_ITERATIONS
            ):
                break
            jacobian = frame_jacobian(pin.getFrameJacobian(model, data, frame_id, pin.LOCAL))
            q = pin.integrate(model, q, _damped_solve(jacobian, error))
        offset = reached.translation - target.translation
        rotation_vector = pin.log3(reached.rotation.T @ target.rotation)
        position_error[k] = math.sqrt(offset.dot(offset))
        angle_error[k] = math.sqrt(rotation_vector.dot(rotation_vector))
        world_aligned = frame_jacobian(
            pin.getFrameJacobian(model, data, frame_id, pin.LOCAL_WORLD_ALIGNED)
        )
        qs[k] = q
        dqs[k] = _damped_solve(world_aligned, twists_in_base[k])
    ddqs: Array = np.zeros_like(dqs)
    if k_count > 1:
        ddqs = np.asarray(np.gradient(dqs, times, axis=0), float)
    return JointPath(qs, dqs, ddqs, position_error, angle_error)
