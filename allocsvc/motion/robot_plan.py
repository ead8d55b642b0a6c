"""Robots along a plan: joint paths from the hand motions, torque maps per sample, and whether
a robot can follow (joint position, velocity and effort limits, IK tracking).

The hand frame of an arm with a robot is the robot's held frame: its nominal motion (eq. 2,
`hand_states`) is the IK target, so a joint path exists wherever the robot reaches. The effort
limits then join each sample's allocation (`allocsvc.allocation.limits.effort`) exactly as in
a solve request, with the torque map at that sample's joint state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..robots import ArmRobot, effort_ratios
from ..robots.ik import JointPath, follow_frame
from ..tolerances import (
    EFFORT_RATIO_TOLERANCE,
    GRASP_MISMATCH_ANGLE_THRESHOLD,
    GRASP_MISMATCH_POSITION_THRESHOLD,
)
from .hands import HandStates

Array = NDArray[np.float64]


def joint_path(robot: ArmRobot, hands: HandStates) -> JointPath:
    """The robot's joint path along its hand's nominal motion (seeded by ``robot.q``)."""
    targets = [hands.transform_hand_to_base(k) for k in range(len(hands))]
    return follow_frame(robot, targets, hands.twists_in_base, hands.times_s)


@dataclass(frozen=True)
class Violation:
    """The first sample where an arm's robot cannot follow the plan.

    Attributes
    ----------
    time_s
        t of the sample [s].
    arm
        The arm's name.
    joint
        The joint's name (None for ``tracking`` and ``wrench``).
    kind
        ``position``, ``velocity`` or ``effort`` (a joint beyond its URDF limit), ``tracking``
        (IK missed the hand pose by more than 1 mm or 0.01 rad), or ``wrench`` (no distribution
        within the limits reaches h at that sample: the least-squares one is in the plan).
    value, limit
        The offending magnitude and its bound (position: the bound crossed) [SI units].
    """

    time_s: float
    arm: str
    joint: str | None
    kind: str
    value: float
    limit: float


@dataclass(frozen=True)
class ArmFollowing:
    """How one robot follows the plan, over every sample."""

    name: str
    max_effort_ratio: float | None
    max_velocity_ratio: float | None
    max_position_error: float
    max_angle_error: float
    first_violation: Violation | None


def _first(candidates: list[Violation]) -> Violation | None:
    return min(candidates, key=lambda v: v.time_s) if candidates else None


def arm_following(
    name: str,
    robot: ArmRobot,
    path: JointPath,
    times_s: Array,
    torques: Array | None,
) -> ArmFollowing:
    """Limits and tracking of one robot along its path; `torques` (K, nv) from the plan, or
    None for a motion (no wrenches, no effort check)."""
    model = robot.robot
    candidates: list[Violation] = []
    tracking = (path.position_error > GRASP_MISMATCH_POSITION_THRESHOLD) | (
        path.angle_error > GRASP_MISMATCH_ANGLE_THRESHOLD
    )
    if tracking.any():
        k = int(np.argmax(tracking))
        candidates.append(
            Violation(
                float(times_s[k]),
                name,
                None,
                "tracking",
                float(path.position_error[k]),
                GRASP_MISMATCH_POSITION_THRESHOLD,
            )
        )
    joint_of_q = _joint_names_of_q(robot)
    for bound, beyond in (
        (model.position_lower, path.q < model.position_lower),
        (model.position_upper, path.q > model.position_upper),
    ):
        if beyond.any():
            k, j = np.argwhere(beyond)[0]
            candidates.append(
                Violation(
                    float(times_s[k]),
                    name,
                    joint_of_q[j],
                    "position",
                    float(path.q[k, j]),
                    float(bound[j]),
                )
            )
    ratios: dict[str, float | None] = {}
    for kind, values, limit in (
        ("velocity", path.dq, model.velocity_limit),
        ("effort", torques, robot.effort_limit),
    ):
        if values is None:
            ratios[kind] = None
            continue
        finite = np.isfinite(limit)
        if not finite.any():
            ratios[kind] = None
            continue
        ratio = np.abs(values[:, finite]) / limit[finite]
        ratios[kind] = float(ratio.max())
        beyond = ratio > 1.0 + EFFORT_RATIO_TOLERANCE
        if beyond.any():
            k, column = np.argwhere(beyond)[0]
            j = int(np.flatnonzero(finite)[column])
            candidates.append(
                Violation(
                    float(times_s[k]),
                    name,
                    model.joint_names[j],
                    kind,
                    float(abs(values[k, j])),
                    float(limit[j]),
                )
            )
    return ArmFollowing(
        name=name,
        max_effort_ratio=ratios["effort"],
        max_velocity_ratio=ratios["velocity"],
        max_position_error=float(path.position_error.max()),
        max_angle_error=float(path.angle_error.max()),
        first_violation=_first(candidates),
    )


def _joint_names_of_q(robot: ArmRobot) -> list[str]:
    """The joint name of every configuration coordinate (nq)."""
    model = robot.robot.model
    names = [""] * model.nq
    for joint_id in range(1, model.njoints):
        joint = model.joints[joint_id]
        for offset in range(joint.nq):
            names[joint.idx_q + offset] = str(model.names[joint_id])
    return names


def sample_effort_ratios(robot: ArmRobot, torques: Array) -> list[float | None]:
    """effort_ratio per sample of a (K, nv) torque array."""
    return effort_ratios(
        np.asarray(torques, dtype=float).reshape(len(torques), -1), robot.effort_limit
    )


__all__ = [
    "ArmFollowing",
    "JointPath",
    "Violation",
    "arm_following",
    "joint_path",
    "sample_effort_ratios",
]
