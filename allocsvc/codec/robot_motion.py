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
from ..allocation.limits.constraints import LimitConstraints
from ..allocation.limits.effort import EffortLimits, effort_limits_along, packed_effort_rows
from ..allocation.limits.verification import fast_path
from ..core.problem import AllocationProblem
from ..motion.hands import ArmMount, hand_states
from ..motion.robot_plan import (
    ArmFollowing,
    JointPath,
    Violation,
    arm_following,
    joint_path,
    sample_effort_ratios,
)
from ..motion.trajectory import LoadFrameStates
from ..robots import ArmRobot, TorqueMaps, torque_maps
from .limits import decode_arm_limits
from .robot import decode_robot, effort_constraints_along, join_effort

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
    """The arms' limits at each sample of a plan, and the robots' torque maps along it.

    Called by `allocsvc.motion.plan.plan_trajectory` once per sample, in order: the bounds and
    friction of ``limits`` (their grapple axes turn with the load) and each enforcing robot's
    effort rows at that sample's joint state. Once the joint paths are known, every sample's
    torque maps and effort rows are made in one robot-kernel call per arm (`torque_maps`,
    `effort_limits_along`); a sample then only looks its rows up.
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
        self.only_effort = all(arm.get("limits") is None for arm in raw_arms)
        self._maps: tuple[TorqueMaps | None, ...] | None = None
        self._efforts: tuple[list[EffortLimits] | None, ...] = (None,) * len(mounts)
        self._constraints: list[LimitConstraints] = []

    def _along_paths(self) -> tuple[TorqueMaps | None, ...]:
        """Every robot's torque maps at every sample, and the effort limits they make (once
        the joint paths are known)."""
        if self._maps is None:
            maps: list[TorqueMaps | None] = []
            efforts: list[list[EffortLimits] | None] = []
            for robot, path, mount in zip(self.robots, self.paths, self.mounts, strict=True):
                if robot is None or path is None:
                    maps.append(None)
                    efforts.append(None)
                    continue
                grapple_in_load = mount.transform_grapple_to_load.translation
                grapples = self.states.positions_in_task + (
                    self.states.rotations_load_to_task @ grapple_in_load
                )
                torque = torque_maps(
                    robot, (path.q, path.dq, path.ddq), grapples, self.gravity_in_task
                )
                maps.append(torque)
                efforts.append(
                    effort_limits_along(
                        torque.bias,
                        torque.matrix,
                        robot.effort_limit,
                        robot.robot.joint_names,
                        packed_effort_rows(
                            torque.effort_rows,
                            torque.effort_rhs,
                            torque.kept[0],
                            robot.robot.joint_names,
                        )
                        if torque.uniform
                        else None,
                    )
                    if robot.enforce_effort_limit and robot.has_effort_limit
                    else None
                )
            self._maps, self._efforts = tuple(maps), tuple(efforts)
            self._constraints = effort_constraints_along(efforts, len(self.states))
        return self._maps

    def _efforts_at(self, index: int) -> list[EffortLimits | None]:
        if any(path is not None for path in self.paths):
            self._along_paths()
        return [None if along is None else along[index] for along in self._efforts]

    def __call__(self, index: int) -> tuple[ArmLimits | None, ...]:
        rotation_load = self.states.rotations_load_to_task[index]
        limits: list[ArmLimits | None] = []
        for i, (arm, mount, effort) in enumerate(
            zip(self.raw_arms, self.mounts, self._efforts_at(index), strict=True)
        ):
            rotation_grapple = rotation_load @ mount.transform_grapple_to_load.rotation
            arm_limits = decode_arm_limits(
                arm.get("limits"), rotation_grapple, rotation_load, f"/arms/{i}/limits"
            )
            limits.append(join_effort(arm_limits, effort, rotation_grapple))
        return tuple(limits)

    def allocate(
        self, index: int, problem: AllocationProblem, options: SolveOptions | None
    ) -> Allocation:
        """Sample `index`'s allocation with the limits there: when they are only robots'
        effort limits and the closed form keeps every joint within them, the closed form
        (the limits' fast path, taken before their problem is built), else `allocate`."""
        if self.only_effort and (options is None or options.method == "auto"):
            if all(effort is None for effort in self._efforts_at(index)):
                return allocate(problem, options)
            closed = allocate(problem, options)
            if closed.wrenches is not None:
                phi = np.asarray(closed.wrenches, dtype=float).reshape(-1)
                constraints = self._constraints[index]
                standing = fast_path(constraints, phi, problem.required_wrench)
                if standing is not None:
                    return replace(closed, active_limits=standing.active)
        limits = self(index)
        if all(arm_limits is None for arm_limits in limits):
            return allocate(problem, options)
        return allocate(replace(problem, limits=limits), options)

    def torques(self, wrenches_in_task: Array, arm: int) -> Array | None:
        """τ per sample (K, nv) of arm `arm` for the plan's φ (K, n, 6); None without robot."""
        maps = self._along_paths()[arm]
        return None if maps is None else maps.torques(wrenches_in_task[:, arm])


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
