"""Robots and limits in ``motion`` and ``plan``: decoding, the per-sample limits of a plan, and
the joint samples and feasibility summary of the reply.

In motion and plan an arm already states its base (``base``) and its hand in the grapple
(``hand_in_grapple``). A robot's ``base`` and ``frame_in_grapple`` default to those; given, they
replace them, so that the hand frame whose motion the reply lists is always the robot's held
frame (the IK target).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..allocation import Allocation, SolveOptions, allocate
from ..allocation.limits.arm_limits import ArmLimits
from ..core.problem import AllocationProblem
from ..motion.hands import ArmMount, hand_states
from ..motion.robot_plan import (
    ArmFollowing,
    JointPath,
    Violation,
    arm_following,
    joint_path,
    sample_effort_ratios,
    torque_map_at,
)
from ..motion.trajectory import LoadFrameStates
from ..robots import ArmRobot, TorqueMap
from .limits import decode_arm_limits
from .robot import closed_form_active, decode_robot, with_effort_limit

Array = NDArray[np.float64]


def decode_motion_robots(
    arms: list[dict[str, Any]], mounts: tuple[ArmMount, ...]
) -> tuple[tuple[ArmRobot | None, ...] | None, tuple[ArmMount, ...]]:
    """Each arm's robot (None for an arm without; None when no arm has one) and the mounts
    with the robots' base and held frame (module docstring)."""
    if not any("robot" in arm for arm in arms):
        return None, mounts
    robots: list[ArmRobot | None] = []
    resolved: list[ArmMount] = []
    for index, (arm, mount) in enumerate(zip(arms, mounts, strict=True)):
        if "robot" not in arm:
            robots.append(None)
            resolved.append(mount)
            continue
        obj = arm["robot"]
        robot = decode_robot(obj, f"/arms/{index}/robot")
        base = robot.base_in_task if "base" in obj else mount.transform_base_to_task
        held = (
            robot.frame_in_grapple if "frame_in_grapple" in obj else mount.transform_hand_to_grapple
        )
        robots.append(replace(robot, base_in_task=base, frame_in_grapple=held))
        resolved.append(replace(mount, transform_base_to_task=base, transform_hand_to_grapple=held))
    return tuple(robots), tuple(resolved)


def joint_paths(
    robots: tuple[ArmRobot | None, ...],
    mounts: tuple[ArmMount, ...],
    states: LoadFrameStates,
    check_deadline: Callable[[str], None] | None = None,
) -> tuple[JointPath | None, ...]:
    """Each robot's joint path along its hand's nominal motion (`check_deadline`, if given,
    after each arm's inverse kinematics)."""
    paths = []
    for index, (robot, mount) in enumerate(zip(robots, mounts, strict=True)):
        paths.append(None if robot is None else joint_path(robot, hand_states(mount, states)))
        if robot is not None and check_deadline is not None:
            check_deadline(f"in the inverse kinematics of arm {index}")
    return tuple(paths)


class PlanLimits:
    """The arms' limits at each sample of a plan, and the robots' torque maps found on the way.

    Called by `allocsvc.motion.plan.plan_trajectory` once per sample, in order: the bounds and
    friction of ``limits`` (their grapple axes turn with the load) and each enforcing robot's
    effort rows at that sample's joint state.
    """

    def __init__(
        self,
        raw_arms: list[dict[str, Any]],
        mounts: tuple[ArmMount, ...],
        robots: tuple[ArmRobot | None, ...] | None,
        paths: tuple[JointPath | None, ...] | None,
        states: LoadFrameStates,
        gravity_in_task: Array,
    ) -> None:
        self.raw_arms = raw_arms
        self.mounts = mounts
        self.robots = robots or (None,) * len(mounts)
        self.paths = paths or (None,) * len(mounts)
        self.states = states
        self.gravity_in_task = gravity_in_task
        self.maps: list[list[TorqueMap | None]] = []

    def __call__(self, index: int) -> tuple[ArmLimits | None, ...]:
        rotation_load = self.states.rotations_load_to_task[index]
        limits: list[ArmLimits | None] = []
        maps: list[TorqueMap | None] = []
        for i, (arm, mount, robot, path) in enumerate(
            zip(self.raw_arms, self.mounts, self.robots, self.paths, strict=True)
        ):
            rotation_grapple = rotation_load @ mount.transform_grapple_to_load.rotation
            arm_limits = decode_arm_limits(
                arm.get("limits"), rotation_grapple, rotation_load, f"/arms/{i}/limits"
            )
            torque = None
            if robot is not None and path is not None:
                torque = torque_map_at(robot, path, mount, self.states, index, self.gravity_in_task)
            limits.append(with_effort_limit(arm_limits, robot, torque, rotation_grapple))
            maps.append(torque)
        self.maps.append(maps)
        return tuple(limits)

    def allocate(
        self, index: int, problem: AllocationProblem, options: SolveOptions | None
    ) -> Allocation:
        """Sample `index`'s allocation with the limits there: when they are only robots'
        effort limits and the closed form keeps every joint within them, the closed form
        (the limits' fast path, taken before their problem is built), else `allocate`."""
        limits = self(index)
        if all(arm_limits is None for arm_limits in limits):
            return allocate(problem, options)
        only_effort = all(arm.get("limits") is None for arm in self.raw_arms)
        if only_effort and (options is None or options.method == "auto"):
            closed = allocate(problem, options)
            if closed.wrenches is not None:
                active = closed_form_active(limits, closed.wrenches, problem.required_wrench)
                if active is not None:
                    return replace(closed, active_limits=active)
        return allocate(replace(problem, limits=limits), options)

    def torques(self, wrenches_in_task: Array, arm: int) -> Array | None:
        """τ per sample (K, nv) of arm `arm` for the plan's φ (K, n, 6); None without robot."""
        if self.robots[arm] is None:
            return None
        return np.array(
            [
                sample_maps[arm].torques(wrenches_in_task[k, arm])  # type: ignore[union-attr]
                for k, sample_maps in enumerate(self.maps)
            ]
        )


def add_joint_samples(
    arm_reply: dict[str, Any],
    robot: ArmRobot,
    path: JointPath,
    torques: Array | None,
) -> None:
    """Per hand sample: q, dq, the IK tracking error and, in a plan, ddq, τ and effort ratio."""
    arm_reply["robot"] = {
        "model": robot.robot.name,
        "frame": robot.frame,
        "joint_names": list(robot.robot.joint_names),
    }
    ratios = None if torques is None else sample_effort_ratios(robot, torques)
    for k, sample in enumerate(arm_reply["samples"]):
        sample["q"] = path.q[k].tolist()
        sample["dq"] = path.dq[k].tolist()
        sample["tracking_error"] = {
            "position": float(path.position_error[k]),
            "angle": float(path.angle_error[k]),
        }
        if torques is not None and ratios is not None:
            sample["ddq"] = path.ddq[k].tolist()
            sample["joint_torques"] = torques[k].tolist()
            sample["effort_ratio"] = ratios[k]


def _violation(violation: Violation | None) -> dict[str, Any] | None:
    if violation is None:
        return None
    return {
        "t": violation.time_s,
        "arm": violation.arm,
        "joint": violation.joint,
        "kind": violation.kind,
        "value": violation.value,
        "limit": violation.limit,
    }


def _following(following: ArmFollowing) -> dict[str, Any]:
    return {
        "name": following.name,
        "max_effort_ratio": following.max_effort_ratio,
        "max_velocity_ratio": following.max_velocity_ratio,
        "max_position_error": following.max_position_error,
        "max_angle_error": following.max_angle_error,
    }


def feasibility(
    names: tuple[str, ...],
    robots: tuple[ArmRobot | None, ...] | None,
    paths: tuple[JointPath | None, ...] | None,
    times_s: Array,
    torques: list[Array | None] | None,
    wrench_violation: Violation | None = None,
) -> dict[str, Any]:
    """The reply's ``feasibility``: can the robots follow, and the first sample where not."""
    followings: list[ArmFollowing] = []
    candidates: list[Violation] = [] if wrench_violation is None else [wrench_violation]
    for i, name in enumerate(names):
        robot = None if robots is None else robots[i]
        path = None if paths is None else paths[i]
        if robot is None or path is None:
            continue
        following = arm_following(
            name, robot, path, times_s, None if torques is None else torques[i]
        )
        followings.append(following)
        if following.first_violation is not None:
            candidates.append(following.first_violation)
    first = min(candidates, key=lambda v: v.time_s) if candidates else None
    return {
        "feasible": first is None,
        "first_violation": _violation(first),
        "arms": [_following(f) for f in followings],
    }
