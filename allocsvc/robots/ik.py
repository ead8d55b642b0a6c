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

The robot kernel runs the whole path in one compiled call (`allocsvc.kernels.robot_rows`
`follow_frame_path`: the forward kinematics of the torque kernel, the frame's LOCAL and
world-aligned Jacobians, log6, a 6 × 6 Cholesky solve and the joints' integration), where
Pinocchio called from Python costs several calls per Gauss–Newton step; a task-based solver
(pink) would add constraints handling that a single frame task does not need.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..kernels import robot_kernels
from ..kernels import robot_rows as rows
from ..tolerances import IK_CONVERGENCE_TOLERANCE
from .arm_robot import ArmRobot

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


_SETTINGS = np.array([IK_CONVERGENCE_TOLERANCE, IK_MAX_ITERATIONS, IK_DAMPING])
_SETTINGS.setflags(write=False)


def follow_frame(
    arm: ArmRobot,
    targets_in_base: list[pin.SE3],
    twists_in_base: Array,
    times_s: Array,
) -> JointPath:
    """The joint path that holds `arm.frame` on `targets_in_base` (module docstring): one call
    of the robot kernel (`allocsvc.kernels.robot_rows.follow_frame_path`) for every sample.

    Parameters
    ----------
    targets_in_base
        T_k, the frame's pose in the robot's base (root) frame, one per sample.
    twists_in_base
        V_k = [velocity of the frame origin; angular velocity], base axes, (K, 6) [m/s, rad/s].
    times_s
        Sample times (K,), strictly increasing [s].
    """
    robot = arm.robot
    k_count = len(targets_in_base)
    targets = np.empty((k_count, rows.POSE_FIELDS))
    for k, target in enumerate(targets_in_base):
        targets[k, : rows.POSE_TRANSLATION] = target.rotation.reshape(-1)
        targets[k, rows.POSE_TRANSLATION :] = target.translation
    times = np.ascontiguousarray(times_s, dtype=float)
    qs = np.empty((k_count, robot.nq))
    dqs = np.empty((k_count, robot.nv))
    errors = np.empty((k_count, 2))
    joint, held = robot.held_frame(arm.frame_id)
    robot_kernels.kernel("follow_frame_path", states=k_count)(
        robot.tree.joints, robot.tree.bodies, joint, held, np.array(arm.q, dtype=float),
        targets, np.ascontiguousarray(twists_in_base, dtype=float), times, _SETTINGS, qs, dqs,
        errors,
    )  # fmt: skip
    ddqs: Array = np.zeros_like(dqs)
    if k_count > 1:
        ddqs = np.asarray(np.gradient(dqs, times, axis=0), float)
    return JointPath(qs, dqs, ddqs, errors[:, 0].copy(), errors[:, 1].copy())
