"""An arm's ``robot`` object → `ArmRobot`; joint torques, effort ratios and ``grasp_mismatch``
warnings into the reply.

The robot of an arm is optional (solve, motion, plan). Decoding checks what the schema cannot:
a known model or a URDF that parses, a frame the model has, vector lengths nq / nv, unit
quaternions, unit (cos, sin) pairs of continuous joints. Errors point into
``/arms/<i>/robot``.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from dataclasses import replace
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..allocation.limits.arm_limits import ArmLimits
from ..allocation.limits.constraints import LimitConstraints, limit_constraints
from ..allocation.limits.effort import EffortLimits, effort_limits_along, packed_effort_rows
from ..core.spatial import rotation_from_quaternion
from ..errors import AllocError, InvalidRequest
from ..robots import (
    ArmRobot,
    RobotModel,
    TorqueMaps,
    arm_states,
    effort_ratio,
    effort_ratios,
    named_model,
    placement_rows,
    robot_maps,
    urdf_model,
)
from ..tolerances import (
    GRASP_MISMATCH_ANGLE_THRESHOLD,
    GRASP_MISMATCH_POSITION_THRESHOLD,
    QUATERNION_NORM_TOLERANCE,
)
from .geometry import IDENTITY_QUATERNION, decode_pose, vector

Array = NDArray[np.float64]


def decode_robot(obj: dict[str, Any], path: str) -> ArmRobot:
    """The `ArmRobot` of one arm's (schema-valid) ``robot`` object at JSON pointer `path`.

    The state (q, dq, ddq) is converted and checked finite in one pass; only when that check
    fails are the fields looked at one by one, to name the one to blame. The rest (model,
    frame, base, frame_in_grapple, effort limits) is what a control loop sends unchanged
    every tick: it is decoded once and kept (`_mounted`), keyed by its numbers.

    Raises
    ------
    AllocError
        ``invalid_request`` (or ``too_large`` for an oversized URDF) with a pointer below
        `path`.
    """
    try:
        robot = named_model(obj["model"]) if "model" in obj else urdf_model(obj["urdf"])
    except AllocError as error:
        raise error.at(path) from None
    frame = obj.get("frame", robot.default_frame)
    if frame is None:
        raise InvalidRequest("a robot given as urdf needs a frame", path + "/frame")
    nq, nv = robot.nq, robot.nv
    fields: list[tuple[str, Any, int]] = [("/q", obj["q"], nq)]
    for name in ("dq", "ddq"):
        if name in obj:
            fields.append(("/" + name, obj[name], nv))
    for where, values, size in fields:
        if len(values) != size:
            raise InvalidRequest(f"must be an array of {size} numbers", path + where)
    numbers = np.array([value for _, values, _ in fields for value in values], dtype=float)
    if not math.isfinite(float(np.add.reduce(numbers))):
        for where, values, size in fields:  # find the field (a finite sum can overflow too)
            vector(values, path + where, size)
    if len(numbers) == nq + 2 * nv:
        state = numbers  # q, dq, ddq all given: the state row as it is
    else:
        state = np.zeros(nq + 2 * nv)
        state[:nq] = numbers[:nq]
        start = nq
        for offset, name in ((nq, "dq"), (nq + nv, "ddq")):
            if name in obj:
                state[offset : offset + nv] = numbers[start : start + nv]
                start += nv
    if nq != nv and not pin.isNormalized(robot.model, state[:nq], QUATERNION_NORM_TOLERANCE):
        raise InvalidRequest(
            "the (cos, sin) pairs of continuous joints must have unit norm", path + "/q"
        )
    base, held, limit = obj.get("base"), obj.get("frame_in_grapple"), obj.get("effort_limit")
    enforce = bool(obj.get("enforce_effort_limit", True))
    key = (robot.key, frame, _pose_key(base), _pose_key(held), _numbers_key(limit), enforce)
    mounted = _MOUNTED.get(key)
    if mounted is None or mounted.robot is not robot:
        mounted = _mounted(robot, frame, base, held, limit, enforce, path)
        with _MOUNTED_LOCK:
            _MOUNTED[key] = mounted
            while len(_MOUNTED) > MOUNTED_CAPACITY:
                del _MOUNTED[next(iter(_MOUNTED))]  # the oldest first
    return mounted.at_state(state)


MOUNTED_CAPACITY = 256
"""Decoded robot mounts kept (model, frame, base, held frame, effort limits): a service's arms
rarely change them, and a request with ever new ones only churns this bounded cache."""

_MOUNTED: dict[tuple[Any, ...], ArmRobot] = {}
_MOUNTED_LOCK = threading.Lock()


def _pose_key(pose: dict[str, Any] | None) -> tuple[Any, ...] | None:
    """A pose object's numbers as a hashable key (None when omitted)."""
    if pose is None:
        return None
    return (tuple(pose.get("position", _ORIGIN)), tuple(pose.get("orientation", ())))


def _numbers_key(values: Sequence[Any] | None) -> tuple[Any, ...] | None:
    return None if values is None else tuple(values)


def _mounted(
    robot: RobotModel,
    frame: str,
    base: dict[str, Any] | None,
    held: dict[str, Any] | None,
    limit: Sequence[Any] | None,
    enforce: bool,
    path: str,
) -> ArmRobot:
    """An `ArmRobot` at the zero state with the request's frame, poses and effort limits
    checked and decoded (the part `decode_robot` keeps)."""
    try:
        frame_id = robot.frame_id(frame)
    except AllocError as error:
        raise error.at(path) from None
    nv = robot.nv
    base_in_task = _IDENTITY_POSE
    if base is not None:
        position = vector(base.get("position", _ORIGIN), path + "/base/position", 3)
        quaternion = vector(
            base.get("orientation", IDENTITY_QUATERNION), path + "/base/orientation", 4
        )
        try:
            rotation = rotation_from_quaternion(quaternion)
        except InvalidRequest as error:
            raise error.at(path + "/base/orientation") from None
        base_in_task = pin.SE3(rotation, position)
    effort_limit = robot.effort_limit
    if limit is not None:
        effort_limit = _effort_override(limit, nv, path + "/effort_limit")
    zero = np.zeros(nv)
    return ArmRobot(
        robot=robot,
        frame=frame,
        frame_id=frame_id,
        frame_in_grapple=(
            _IDENTITY_POSE if held is None else decode_pose(held, path + "/frame_in_grapple")
        ),
        base_in_task=base_in_task,
        q=np.zeros(robot.nq),
        dq=zero,
        ddq=zero,
        effort_limit=effort_limit,
        enforce_effort_limit=enforce,
    )


_ORIGIN = (0.0, 0.0, 0.0)
_IDENTITY_POSE = pin.SE3.Identity()
"""An omitted pose (shared: nothing mutates a decoded robot's poses)."""


def _effort_override(values: Sequence[Any], nv: int, path: str) -> Array:
    if len(values) != nv:
        raise InvalidRequest(f"must be an array of {nv} numbers or nulls", path)
    limit = np.empty(nv)
    for j, value in enumerate(values):
        number = math.inf if value is None else float(value)
        if math.isnan(number) or number <= 0.0:
            raise InvalidRequest("effort limits must be numbers > 0 or null", f"{path}/{j}")
        limit[j] = number
    return limit


def decode_arm_robots(arms: Sequence[dict[str, Any]]) -> tuple[ArmRobot | None, ...] | None:
    """Each arm's robot (None for an arm without), or None when no arm has one."""
    if not any("robot" in arm for arm in arms):
        return None
    return tuple(
        None if "robot" not in arm else decode_robot(arm["robot"], f"/arms/{index}/robot")
        for index, arm in enumerate(arms)
    )


def enforces_effort(robots: Sequence[ArmRobot | None] | None) -> bool:
    """True if some arm's effort limits constrain the allocation."""
    return robots is not None and any(
        r is not None and r.enforce_effort_limit and r.has_effort_limit for r in robots
    )


def grapple_rows_in_task(
    raw: dict[str, Any], grapple_rotations_in_task: Array, rotation_load_to_task: Array
) -> Array:
    """G_i in the task frame as the robot kernel's pose rows (n, 12): axes from the request
    kernel (n × 3 × 3), origin p_L + R_L p_G."""
    pose = raw["load"].get("pose") or {}
    load_position = np.asarray(pose.get("position", _ORIGIN), dtype=float)
    grapples_in_load = np.array(
        [arm["grapple"].get("position", _ORIGIN) for arm in raw["arms"]], dtype=float
    )
    count = len(grapples_in_load)
    grapple_rows = np.empty((count, 12))
    grapple_rows[:, :9] = grapple_rotations_in_task.reshape(count, 9)
    grapple_rows[:, 9:] = load_position + grapples_in_load @ rotation_load_to_task.T
    return grapple_rows


def request_gravity(raw: dict[str, Any]) -> Array:
    """The request's gravity, task axes [m/s²]: it weighs on the robots even when
    ``required_wrench`` replaces the load's dynamics."""
    return np.asarray(raw.get("gravity", (0.0, 0.0, -9.81)), dtype=float)


class RobotGroup(NamedTuple):
    """The arms of one request whose robots are one model holding one frame, and their torque
    maps from one robot-kernel call."""

    arms: tuple[int, ...]
    """The arms' indices in the request."""
    maps: TorqueMaps
    """τ₀, A and the pose error per arm, in the order of `arms`."""
    effort_limit: Array
    """The arms' effort limits, (K, nv) [N m or N]."""


class RobotArms:
    """The robots of one request with their torque maps (task-frame grapples known).

    The arms whose robots are one model holding one frame (two UR5s at their tool flange)
    are computed together: one robot-kernel call for their τ₀, A_i and pose errors
    (`allocsvc.robots.robot_maps`), their effort rows in one `stacked_effort_rows` pass
    (`effort_limits_along`), and in the reply their torques from one matrix product.
    """

    __slots__ = ("efforts", "grapple_rows", "groups", "robots")

    def __init__(
        self,
        robots: Sequence[ArmRobot | None],
        grapple_rows: Array,
        gravity_in_task: Array,
    ) -> None:
        self.robots = tuple(robots)
        self.grapple_rows = grapple_rows
        efforts: list[EffortLimits | None] = [None] * len(self.robots)
        members: dict[tuple[str, int], list[int]] = {}
        for index, robot in enumerate(self.robots):
            if robot is not None:
                members.setdefault((robot.robot.key, robot.frame_id), []).append(index)
        groups = []
        for indices in members.values():
            arms: list[ArmRobot] = [self.robots[index] for index in indices]  # type: ignore[misc]
            first = arms[0]
            limit = np.array([arm.effort_limit for arm in arms])
            maps = robot_maps(
                first,
                arm_states(arms),
                placement_rows(arms, grapple_rows[indices], gravity_in_task),
                limit,
            )
            groups.append(RobotGroup(tuple(indices), maps, limit))
            enforcing = [
                row
                for row, arm in enumerate(arms)
                if arm.enforce_effort_limit and arm.has_effort_limit
            ]
            if not enforcing:
                continue
            every = len(enforcing) == len(arms)
            kept = maps.kept if every else maps.kept[enforcing]
            stacked = None
            if maps.uniform if every else bool((kept == kept[0]).all()):
                stacked = packed_effort_rows(
                    maps.effort_rows if every else maps.effort_rows[enforcing],
                    maps.effort_rhs if every else maps.effort_rhs[enforcing],
                    kept[0],
                    first.robot.joint_names,
                )
            along = effort_limits_along(
                maps.bias if every else maps.bias[enforcing],
                maps.matrix if every else maps.matrix[enforcing],
                limit if every else limit[enforcing],
                first.robot.joint_names,
                stacked,
            )
            for row, effort in zip(enforcing, along, strict=True):
                efforts[indices[row]] = effort
        self.groups: tuple[RobotGroup, ...] = tuple(groups)
        self.efforts: tuple[EffortLimits | None, ...] = tuple(efforts)
        """Each arm's effort limits at this state (None where its robot enforces none)."""

    def effort_constraints(self) -> LimitConstraints:
        """The constraints of the effort limits alone (`effort_constraints`): a request whose
        only limits they are takes the closed form's fast path on them."""
        return effort_constraints(self.efforts)

    def with_effort_limits(
        self, limits: Sequence[ArmLimits | None] | None
    ) -> tuple[ArmLimits | None, ...]:
        """`limits` (per arm, or None) with each enforcing robot's effort rows added (the
        effort limits are built once per request, so their rows are normalised once whether
        the closed form's check, the solver or both use them).

        Raises
        ------
        InvalidRequest
            When an enforcing robot's torque map is not finite at its state (a q, dq or ddq
            so large that RNEA overflows): no effort limit can be checked on it, and a solver
            handed its rows would only fail (the closed form's check already refuses them).
        """
        self.check_effort_maps()
        return tuple(
            join_effort(
                None if limits is None else limits[index],
                effort,
                self.grapple_rows[index, :9].reshape(3, 3),
            )
            for index, effort in enumerate(self.efforts)
        )

    def check_effort_maps(self) -> None:
        """Raise `InvalidRequest` at ``/arms/i/robot`` for the first enforcing robot whose torque
        map is not finite at its state: no effort limit can be checked on it."""
        for index, effort in enumerate(self.efforts):
            if effort is not None and not _finite_map(effort.bias, effort.matrix):
                raise InvalidRequest(
                    "the robot's joint torques are not finite at this state (q, dq, ddq)",
                    f"/arms/{index}/robot",
                )

    def annotate(self, reply: dict[str, Any], names: Sequence[str]) -> None:
        """Add ``joint_torques`` and ``effort_ratio`` to the reply's arms (when it has
        wrenches) and ``grasp_mismatch`` / ``effort_limit_unreachable`` warnings."""
        arms = reply.get("arms") or []
        warnings = reply.setdefault("warnings", [])
        for group in self.groups:
            errors = group.maps.pose_errors.tolist()
            beyond = np.abs(group.maps.bias) > group.effort_limit
            any_beyond = bool(beyond.any())  # the usual case has none: skip the rest
            for row, index in enumerate(group.arms):
                robot = self.robots[index]
                assert robot is not None
                position, angle = errors[row]
                if (
                    position > GRASP_MISMATCH_POSITION_THRESHOLD
                    or angle > GRASP_MISMATCH_ANGLE_THRESHOLD
                ):
                    warnings.append(_mismatch(names[index], robot.frame, position, angle))
                if any_beyond:
                    moved = np.any(group.maps.matrix[row], axis=1)
                    unreachable = [
                        robot.robot.joint_names[j] for j in np.flatnonzero(beyond[row] & ~moved)
                    ]
                    if unreachable:
                        warnings.append(
                            {
                                "code": "effort_limit_unreachable",
                                "message": f"arm {names[index]!r}: joints "
                                f"{', '.join(unreachable)} exceed their effort limit whatever "
                                "the load's wrench (their own dynamics)",
                                "arm": names[index],
                            }
                        )
            if len(arms) < len(self.robots):
                continue  # a reply without wrenches (no allocation): no torques to report
            wrenches = np.array(
                [[*arms[index]["force"], *arms[index]["torque"]] for index in group.arms],
                dtype=float,
            )
            torques = group.maps.torques(wrenches)
            ratios = _ratios(torques, group.effort_limit)
            for index, tau, ratio in zip(group.arms, torques.tolist(), ratios, strict=True):
                arms[index]["joint_torques"] = tau
                arms[index]["effort_ratio"] = ratio


def _mismatch(name: str, frame: str, position: float, angle: float) -> dict[str, Any]:
    """The ``grasp_mismatch`` warning of arm `name` (errors in m and rad)."""
    return {
        "code": "grasp_mismatch",
        "message": f"arm {name!r}: the robot's frame {frame!r} is {position:.6g} m and "
        f"{angle:.6g} rad from where the grasp puts it",
        "arm": name,
        "position_error": position,
        "angle_error": angle,
    }


def _ratios(torques: Array, effort_limit: Array) -> list[float | None]:
    """Each arm's `effort_ratio` (rows of `torques` against rows of `effort_limit`): in one
    vectorised pass when every arm has the same limits (the model's, usually)."""
    if (effort_limit == effort_limit[0]).all():
        return effort_ratios(torques, effort_limit[0])
    return [effort_ratio(tau, limit) for tau, limit in zip(torques, effort_limit, strict=True)]


def _finite_map(bias: Array, matrix: Array) -> bool:
    """Every entry of τ₀ and A finite: a finite sum says so at once; only a sum that is not
    (an entry inf or NaN, or finite entries whose sum overflows) gets the per-entry test."""
    with np.errstate(over="ignore", invalid="ignore"):
        total = float(np.add.reduce(bias)) + float(np.add.reduce(matrix, axis=None))
    return math.isfinite(total) or bool(np.isfinite(bias).all() and np.isfinite(matrix).all())


def join_effort(
    arm_limits: ArmLimits | None, effort: EffortLimits | None, rotation_grapple_to_task: Array
) -> ArmLimits | None:
    """An arm's limits with `effort` as their effort member (unchanged when it is None)."""
    if effort is None:
        return arm_limits
    if arm_limits is None:
        return ArmLimits(rotation_grapple_to_task=rotation_grapple_to_task, effort=effort)
    return replace(arm_limits, effort=effort)


def effort_constraints(efforts: Sequence[EffortLimits | None]) -> LimitConstraints:
    """`limit_constraints` of arms whose only limits are these effort limits (one entry per
    arm, None for an arm without), stacked straight from their packed rows.

    The same rows, right-hand sides, arms and labels in the same order as `limit_constraints`
    gives for ``ArmLimits(effort=...)`` per arm (a test checks), without building the
    `ArmLimits` and the row-by-row builder: the closed form's fast path
    (`allocsvc.allocation.limits.verification.fast_path`) then runs on them, in a solve and at
    every sample of a plan.
    """
    blocks = [(arm, effort.rows()) for arm, effort in enumerate(efforts) if effort is not None]
    if not blocks:
        return limit_constraints([None] * len(efforts))
    names = tuple((arm, rows[2]) for arm, rows in blocks)
    return LimitConstraints(
        n_arms=len(efforts),
        arm_rows=np.concatenate([rows[0] for _, rows in blocks]),
        row_arm=_row_arms(tuple((arm, len(rows[2])) for arm, rows in blocks)).copy(),
        g=np.concatenate([rows[1] for _, rows in blocks]),
        linear_labels=_labels(names),
    )


def effort_constraints_along(
    efforts_per_arm: Sequence[Sequence[EffortLimits] | None], count: int
) -> list[LimitConstraints]:
    """`effort_constraints` at each of `count` samples of a plan (per arm its effort limits at
    every sample, or None), the rows of all samples stacked in one pass when every sample keeps
    the same rows (else sample by sample): the same arrays and labels either way."""
    present = [(arm, along) for arm, along in enumerate(efforts_per_arm) if along is not None]
    if not present:
        return [effort_constraints([None] * len(efforts_per_arm))] * count
    first = tuple((arm, along[0].rows()[2]) for arm, along in present)
    if any(
        effort.rows()[2] is not names and effort.rows()[2] != names
        for (_, along), (_, names) in zip(present, first, strict=True)
        for effort in along
    ):
        return [
            effort_constraints([None if along is None else along[k] for along in efforts_per_arm])
            for k in range(count)
        ]
    rows = np.concatenate([np.stack([e.rows()[0] for e in along]) for _, along in present], 1)
    rhs = np.concatenate([np.stack([e.rows()[1] for e in along]) for _, along in present], 1)
    row_arm = _row_arms(tuple((arm, len(names)) for arm, names in first)).copy()
    labels = _labels(first)
    return [
        LimitConstraints(
            n_arms=len(efforts_per_arm),
            arm_rows=rows[k],
            row_arm=row_arm,
            g=rhs[k],
            linear_labels=labels,
        )
        for k in range(count)
    ]


@lru_cache(maxsize=256)
def _row_arms(counts: tuple[tuple[int, int], ...]) -> NDArray[np.int64]:
    """The arm of every row: each (arm, number of rows) block in turn."""
    return np.concatenate([np.full(count, arm, dtype=np.int64) for arm, count in counts])


@lru_cache(maxsize=256)
def _labels(names: tuple[tuple[int, tuple[str, ...]], ...]) -> tuple[tuple[int, str], ...]:
    """(arm, name) of every row (a robot's row names rarely change between requests)."""
    return tuple((arm, name) for arm, arm_names in names for name in arm_names)
