"""``motion`` and ``plan`` requests ↔ core trajectories, hand states and plans."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..allocation import SolveOptions
from ..core.load import STANDARD_GRAVITY_IN_TASK
from ..errors import InvalidRequest, TooLarge
from ..motion.hands import (
    ArmMount,
    HandStates,
    continuous_quaternions,
    coordinates_from_transform,
    hand_states,
)
from ..motion.plan import LoadBody, Plan, PlanArm, plan_trajectory
from ..motion.robot_plan import Violation
from ..motion.trajectory import (
    LoadFrameStates,
    Waypoint,
    WaypointTrajectory,
    sample_count,
    sample_times,
    states_from_samples,
)
from ..robots import ArmRobot
from .deadline import deadline_checker
from .envelope import check_envelope, envelope
from .geometry import (
    decode_cost,
    decode_pair,
    decode_pose,
    decode_wrench,
    encode_wrench,
    spd_at,
    vector,
)
from .robot_motion import (
    PlanLimits,
    add_joint_samples,
    decode_motion_robots,
    feasibility,
    joint_paths,
)
from .schemas import validator

Array = NDArray[np.float64]

MAX_SAMPLES = 100_000
"""Load samples per request (given or generated from waypoints and rate)."""

MAX_HAND_SAMPLES = 1_000_000
"""Samples × arms per request: the reply's size is proportional to it."""

MAX_ROBOT_HAND_SAMPLES = 20_000
"""Samples × arms with a robot per request: each such hand sample is an IK solve (in plan also
a torque map and an allocation with effort rows), milliseconds where a hand alone takes
microseconds, so at `MAX_HAND_SAMPLES` one request would hold a worker for hours (and its
reply would be gigabytes). 20 000 is 10 s of two robots at 1 kHz."""

_validate_motion = validator("motion.request.schema.json")
_validate_plan = validator("plan.request.schema.json")


@dataclass(frozen=True)
class DecodedTrajectory:
    """Load-frame states and how they were read (echoed as the reply's ``trajectory``)."""

    states: LoadFrameStates
    used: dict[str, Any]


def _check_times(times: list[float], path: str, key: str) -> None:
    for index in range(1, len(times)):
        if not times[index] > times[index - 1]:
            raise InvalidRequest(
                f"times must increase strictly ({times[index]!r} after {times[index - 1]!r})",
                f"{path}/{key}/{index}/t",
            )


def decode_trajectory(trajectory: dict[str, Any], path: str = "/trajectory") -> DecodedTrajectory:
    """The ``trajectory`` object (samples, or waypoints + rate) as load-frame states.

    Raises
    ------
    InvalidRequest
        Times not strictly increasing, bad quaternions, non-finite numbers.
    TooLarge
        More than `MAX_SAMPLES` samples given or to be generated.
    """
    interpolation = trajectory.get("interpolation", "decoupled")
    if "samples" in trajectory:
        samples = trajectory["samples"]
        if len(samples) > MAX_SAMPLES:
            raise TooLarge(f"{len(samples)} samples exceed the cap of {MAX_SAMPLES}", path)
        times = [float(s["t"]) for s in samples]
        _check_times(times, path, "samples")
        base = f"{path}/samples"
        transforms = [decode_pose(s["pose"], f"{base}/{i}/pose") for i, s in enumerate(samples)]
        twists = [
            decode_pair(s["twist"], "linear", "angular", f"{base}/{i}/twist")
            if "twist" in s
            else None
            for i, s in enumerate(samples)
        ]
        accelerations = [
            decode_pair(s["acceleration"], "linear", "angular", f"{base}/{i}/acceleration")
            if "acceleration" in s
            else None
            for i, s in enumerate(samples)
        ]
        fill = trajectory.get("missing_derivatives", "interpolate")
        ends = trajectory.get("ends", "free")
        states = states_from_samples(
            times, transforms, twists, accelerations, fill, interpolation, ends
        )
        used = {
            "kind": "samples",
            "interpolation": interpolation,
            "ends": ends,
            "missing_derivatives": fill,
            "count": len(states),
        }
        return DecodedTrajectory(states, used)
    waypoints = trajectory["waypoints"]
    if len(waypoints) > MAX_SAMPLES:
        raise TooLarge(f"{len(waypoints)} waypoints exceed the cap of {MAX_SAMPLES}", path)
    times = [float(w["t"]) for w in waypoints]
    _check_times(times, path, "waypoints")
    rate = float(trajectory["rate"])
    estimate = (times[-1] - times[0]) * rate  # checked as a float first: it may overflow
    count = sample_count(times[0], times[-1], rate) if estimate < MAX_SAMPLES else MAX_SAMPLES + 1
    if not np.isfinite(estimate) or count > MAX_SAMPLES:
        raise TooLarge(
            f"about {max(estimate, count):.6g} samples ({times[-1] - times[0]:g} s at "
            f"{rate:g} Hz) exceed the cap of {MAX_SAMPLES}",
            f"{path}/rate",
        )
    ends = trajectory.get("ends", "rest")
    path_object = WaypointTrajectory(
        [
            Waypoint(t, decode_pose(w["pose"], f"{path}/waypoints/{i}/pose"), bool(w.get("stop")))
            for i, (t, w) in enumerate(zip(times, waypoints, strict=True))
        ],
        interpolation,
        ends,
    )
    states = path_object.evaluate(sample_times(times[0], times[-1], rate))
    used = {
        "kind": "waypoints",
        "interpolation": interpolation,
        "ends": ends,
        "rate": rate,
        "count": len(states),
    }
    return DecodedTrajectory(states, used)


def decode_mounts(arms: list[dict[str, Any]], path: str = "/arms") -> tuple[ArmMount, ...]:
    """The arms' base, grapple and hand-in-grapple transforms; names must be unique."""
    mounts: list[ArmMount] = []
    for index, arm in enumerate(arms):
        where = f"{path}/{index}"
        name = arm["name"]
        if any(m.name == name for m in mounts):
            raise InvalidRequest(f"arm name {name!r} is used twice", where + "/name")
        mounts.append(
            ArmMount(
                name=name,
                transform_base_to_task=decode_pose(arm.get("base"), where + "/base"),
                transform_grapple_to_load=decode_pose(arm.get("grapple"), where + "/grapple"),
                transform_hand_to_grapple=decode_pose(
                    arm.get("hand_in_grapple"), where + "/hand_in_grapple"
                ),
            )
        )
    return tuple(mounts)


def _check_size(
    states: LoadFrameStates, n_arms: int, robots: tuple[ArmRobot | None, ...] | None
) -> None:
    if len(states) * n_arms > MAX_HAND_SAMPLES:
        raise TooLarge(
            f"{len(states)} samples × {n_arms} arms exceed the cap of {MAX_HAND_SAMPLES}",
            "/trajectory",
        )
    n_robots = 0 if robots is None else sum(robot is not None for robot in robots)
    if len(states) * n_robots > MAX_ROBOT_HAND_SAMPLES:
        raise TooLarge(
            f"{len(states)} samples × {n_robots} arms with a robot exceed the cap of "
            f"{MAX_ROBOT_HAND_SAMPLES}",
            "/trajectory",
        )


def _encode_se3(transform: pin.SE3) -> dict[str, list[float]]:
    quaternion = continuous_quaternions(transform.rotation[None])[0]
    return {
        "position": np.asarray(transform.translation).tolist(),
        "orientation": quaternion.tolist(),
    }


def _pair(values: Array, first: str, second: str) -> dict[str, list[float]]:
    return {first: values[:3].tolist(), second: values[3:].tolist()}


def encode_load_samples(states: LoadFrameStates) -> list[dict[str, Any]]:
    """The load-frame states as reply samples."""
    quaternions = continuous_quaternions(states.rotations_load_to_task)
    twists = np.concatenate([states.velocities_in_task, states.angular_velocities_in_task], 1)
    accelerations = np.concatenate(
        [states.accelerations_in_task, states.angular_accelerations_in_task], 1
    )
    return [
        {
            "t": float(states.times_s[k]),
            "pose": {
                "position": states.positions_in_task[k].tolist(),
                "orientation": quaternions[k].tolist(),
            },
            "twist": _pair(twists[k], "linear", "angular"),
            "acceleration": _pair(accelerations[k], "linear", "angular"),
        }
        for k in range(len(states))
    ]


def encode_hand_samples(hands: HandStates) -> tuple[list[dict[str, Any]], list[float]]:
    """One arm's hand states as reply samples, and the times where they are near-singular."""
    quaternions = continuous_quaternions(hands.rotations_hand_to_base)
    samples: list[dict[str, Any]] = []
    singular_times: list[float] = []
    for k in range(len(hands)):
        coordinates, near_singular = coordinates_from_transform(hands.transform_hand_to_base(k))
        t = float(hands.times_s[k])
        if near_singular:
            singular_times.append(t)
        samples.append(
            {
                "t": t,
                "pose": {
                    "position": hands.positions_in_base[k].tolist(),
                    "orientation": quaternions[k].tolist(),
                },
                "coordinates": coordinates.tolist(),
                "near_singular": near_singular,
                "twist": _pair(hands.twists_in_base[k], "linear", "angular"),
                "acceleration": _pair(hands.accelerations_in_base[k], "linear", "angular"),
            }
        )
    return samples, singular_times


def _singular_warning(name: str, times: list[float]) -> dict[str, Any]:
    return {
        "code": "near_singular",
        "message": f"arm {name!r}: roll-pitch-yaw coordinates near gimbal lock (|cos pitch| "
        f"< 1e-3) at {len(times)} sample(s); use the quaternion there",
        "arm": name,
        "count": len(times),
        "first_t": times[0],
    }


def _encode_arms(
    mounts: tuple[ArmMount, ...], hands: tuple[HandStates, ...]
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    arms: list[dict[str, Any]] = []
    warnings: list[dict[str, Any]] = []
    for mount, hand in zip(mounts, hands, strict=True):
        samples, singular = encode_hand_samples(hand)
        arms.append(
            {
                "name": mount.name,
                "base": _encode_se3(mount.transform_base_to_task),
                "samples": samples,
            }
        )
        if singular:
            warnings.append(_singular_warning(mount.name, singular))
    return arms, warnings


def handle_motion(request: Any, received_at: float | None = None) -> dict[str, Any]:
    """Decode, compute and encode one motion request (`received_at`: `time.monotonic()` at
    receipt [s], for ``options.deadline_ms``)."""
    check_envelope(request)
    _validate_motion(request)
    check_deadline = deadline_checker(request, received_at)
    if check_deadline is not None:
        check_deadline("before the motion")
    mounts = decode_mounts(request["arms"])
    robots, mounts = decode_motion_robots(request["arms"], mounts)
    trajectory = decode_trajectory(request["trajectory"])
    _check_size(trajectory.states, len(mounts), robots)
    hands = tuple(hand_states(mount, trajectory.states) for mount in mounts)
    reply = envelope(request)
    reply["trajectory"] = trajectory.used
    reply["load"] = {"samples": encode_load_samples(trajectory.states)}
    reply["arms"], reply["warnings"] = _encode_arms(mounts, hands)
    if robots is not None:
        paths = joint_paths(robots, mounts, trajectory.states, check_deadline)
        for arm_reply, robot, path in zip(reply["arms"], robots, paths, strict=True):
            if robot is not None and path is not None:
                add_joint_samples(arm_reply, robot, path, None)
        names = tuple(mount.name for mount in mounts)
        reply["feasibility"] = feasibility(names, robots, paths, trajectory.states.times_s, None)
    if check_deadline is not None:  # the samples' encoding counts too: never a late answer
        check_deadline("after the motion")
    return reply


@dataclass(frozen=True)
class PlanRequest:
    """A decoded plan request."""

    body: LoadBody
    arms: tuple[PlanArm, ...]
    trajectory: DecodedTrajectory
    gravity_in_task: Array
    task_wrench_in_task: Array
    options: SolveOptions
    raw: dict[str, Any]
    robot_limits: PlanLimits | None = None
    """With robots or limits: their per-sample limits (and, after `run_plan`, the robots' joint
    paths and torque maps)."""


def decode_plan(request: Any, default_cross_check: bool) -> PlanRequest:
    """Validate and convert one plan request (`default_cross_check` as in `decode_solve`)."""
    check_envelope(request)
    _validate_plan(request)
    load = request["load"]
    mass = float(load["mass"])
    if not (np.isfinite(mass) and mass > 0.0):
        raise InvalidRequest("mass must be a finite number > 0 [kg]", "/load/mass")
    body = LoadBody(
        mass=mass,
        inertia_in_load=spd_at(load["inertia"], "inertia about the CoM", "/load/inertia"),
        com_in_load=vector(load.get("com", (0.0, 0.0, 0.0)), "/load/com", 3),
    )
    mounts = decode_mounts(request["arms"])
    robots, mounts = decode_motion_robots(request["arms"], mounts)
    arms = tuple(
        PlanArm(
            mount=mount,
            cost_in_frame=decode_cost(arm.get("cost"), f"/arms/{index}/cost"),
            cost_frame=arm.get("cost_frame", "task"),
        )
        for index, (mount, arm) in enumerate(zip(mounts, request["arms"], strict=True))
    )
    trajectory = decode_trajectory(request["trajectory"])
    _check_size(trajectory.states, len(arms), robots)
    options = request.get("options") or {}
    cross = options.get("cross_check")
    gravity = vector(request.get("gravity", STANDARD_GRAVITY_IN_TASK), "/gravity", 3)
    robot_limits = None
    if robots is not None or any(arm.get("limits") for arm in request["arms"]):
        robot_limits = PlanLimits(request["arms"], mounts, robots, None, trajectory.states, gravity)
        robot_limits(0)  # bad limits fail here, before any work, with their pointer
    return PlanRequest(
        body=body,
        arms=arms,
        trajectory=trajectory,
        gravity_in_task=gravity,
        task_wrench_in_task=decode_wrench(request.get("task_wrench"), "/task_wrench"),
        options=SolveOptions(
            method=options.get("method", "auto"),
            solver=options.get("solver"),
            cross_check=default_cross_check if cross is None else bool(cross),
            # With limits a sample may be infeasible: the plan goes on with the closest
            # achievable wrench there and says so (status, feasibility).
            on_infeasible="report" if robot_limits is None else "least_squares",
        ),
        raw=request,
        robot_limits=robot_limits,
    )


def run_plan(request: PlanRequest, received_at: float | None = None) -> Plan:
    """The plan of a decoded request (through `allocate`, like solve); `received_at` as in
    `handle_motion`."""
    check_deadline = deadline_checker(request.raw, received_at)
    if check_deadline is not None:
        check_deadline("before the plan")
    hook = request.robot_limits
    if hook is not None and any(robot is not None for robot in hook.robots):
        mounts = tuple(arm.mount for arm in request.arms)
        hook.paths = joint_paths(hook.robots, mounts, request.trajectory.states, check_deadline)
    return plan_trajectory(
        request.body,
        request.arms,
        request.trajectory.states,
        request.gravity_in_task,
        request.task_wrench_in_task,
        request.options,
        allocate_sample=None if hook is None else hook.allocate,
        check_deadline=check_deadline,
    )


def _max_or_none(values: list[float]) -> float | None:
    """The largest value, or None if any is NaN (a cross-check solver that found nothing)."""
    return None if any(math.isnan(v) for v in values) else max(values)


def encode_plan(request: PlanRequest, plan: Plan) -> dict[str, Any]:
    """The reply object of one plan (schemas/plan.reply.schema.json)."""
    reply = envelope(request.raw)
    allocations = plan.allocations
    checks = [a.cross_check for a in allocations if a.cross_check is not None]
    failed = any(a.status == "cross_check_failed" for a in allocations)
    infeasible = [k for k, a in enumerate(allocations) if a.status == "infeasible"]
    reply["status"] = "cross_check_failed" if failed else "infeasible" if infeasible else "optimal"
    reply["method"] = allocations[0].method
    if checks:
        reply["cross_check"] = {
            "solver": checks[0].solver,
            "max_abs_diff": _max_or_none([float(c.max_abs_diff) for c in checks]),
            "tolerance": max(float(c.tolerance) for c in checks),
            "agrees": all(c.agrees for c in checks),
        }
    reply["trajectory"] = request.trajectory.used
    reply["gravity"] = request.gravity_in_task.tolist()
    reply["task_wrench"] = encode_wrench(request.task_wrench_in_task)
    load_samples = encode_load_samples(plan.load_states)
    for k, sample in enumerate(load_samples):
        allocation = allocations[k]
        sample["com"] = {
            "position": plan.com_positions_in_task[k].tolist(),
            "twist": _pair(plan.com_twists_in_task[k], "linear", "angular"),
            "acceleration": _pair(plan.com_accelerations_in_task[k], "linear", "angular"),
        }
        sample["required_wrench"] = encode_wrench(allocation.required_wrench)
        sample["cost"] = float(allocation.cost) if allocation.cost is not None else 0.0
        sample["residual"] = float(allocation.residual) if allocation.residual is not None else 0.0
    reply["load"] = {"samples": load_samples}
    mounts = tuple(arm.mount for arm in request.arms)
    arms, warnings = _encode_arms(mounts, plan.hands)
    for i, arm in enumerate(arms):
        for k, sample in enumerate(arm["samples"]):
            sample["wrench"] = encode_wrench(plan.wrenches_in_task[k, i])
            sample["wrench_at_hand"] = encode_wrench(plan.wrenches_at_hands[k, i])
    reply["arms"] = arms
    hook = request.robot_limits
    if hook is not None:
        _add_robot_samples(reply, plan, hook, infeasible)
    warnings.extend(_conditioning_warnings(plan))
    reply["warnings"] = warnings
    return reply


def _add_robot_samples(
    reply: dict[str, Any], plan: Plan, hook: PlanLimits, infeasible: list[int]
) -> None:
    """Joint samples of the robots, the samples' status and the feasibility summary."""
    times = plan.load_states.times_s
    for k in infeasible:
        allocation = plan.allocations[k]
        reply["load"]["samples"][k]["status"] = "infeasible"
        if allocation.unallocated_wrench is not None:
            reply["load"]["samples"][k]["unallocated_wrench"] = encode_wrench(
                allocation.unallocated_wrench
            )
    torques = [hook.torques(plan.wrenches_in_task, i) for i in range(len(hook.mounts))]
    for i, arm_reply in enumerate(reply["arms"]):
        robot, path = hook.robots[i], hook.paths[i]
        if robot is not None and path is not None:
            add_joint_samples(arm_reply, robot, path, torques[i])
        if plan.allocations[0].active_limits is not None:
            for k, sample in enumerate(arm_reply["samples"]):
                active = plan.allocations[k].active_limits
                sample["active_limits"] = list(active[i]) if active is not None else []
    wrench_violation = None
    if infeasible:
        k = infeasible[0]
        allocation = plan.allocations[k]
        active = allocation.active_limits or ()
        blamed = next(
            (reply["arms"][i]["name"] for i, names in enumerate(active) if names),
            reply["arms"][0]["name"],
        )
        missing = allocation.unallocated_wrench
        wrench_violation = Violation(
            float(times[k]),
            blamed,
            None,
            "wrench",
            0.0 if missing is None else float(np.linalg.norm(missing)),
            0.0,
        )
    names = tuple(arm["name"] for arm in reply["arms"])
    reply["feasibility"] = feasibility(
        names, hook.robots, hook.paths, times, torques, wrench_violation
    )


def _conditioning_warnings(plan: Plan) -> list[dict[str, Any]]:
    flagged = [
        (float(plan.load_states.times_s[k]), d)
        for k, a in enumerate(plan.allocations)
        for d in a.diagnostics
    ]
    if not flagged:
        return []
    worst = max(
        (d.condition_number for _, d in flagged if d.condition_number is not None), default=None
    )
    warning: dict[str, Any] = {
        "code": flagged[0][1].code,
        "message": f"{flagged[0][1].message} (first of {len(flagged)} sample(s))",
        "count": len(flagged),
        "first_t": flagged[0][0],
    }
    if worst is not None and np.isfinite(worst):
        warning["condition_number"] = float(worst)
    return [warning]
