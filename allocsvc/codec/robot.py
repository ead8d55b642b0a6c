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
from collections.abc import Iterator, Sequence
from dataclasses import replace
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..allocation.limits.arm_limits import ArmLimits
from ..allocation.limits.constraints import LimitConstraints, label_names, limit_constraints
from ..allocation.limits.effort import (
    EffortLimits,
    effort_limits_along,
    effort_row_names,
    packed_effort_rows,
)
from ..allocation.limits.row_program import RowAnswer, answer_from_rows, solve_from_rows
from ..core.spatial import rotation_from_quaternion
from ..errors import AllocError, InvalidRequest
from ..kernels import robot_kernels
from ..kernels import robot_rows as rows
from ..robots import (
    ArmRobot,
    RobotModel,
    TorqueMaps,
    loaded_model,
    named_model,
    parsed_urdf_model,
    urdf_model,
)
from ..robots.arm_robot import torques_and_ratios
from ..tolerances import (
    ACTIVE_TOLERANCE,
    FAST_PATH_TOLERANCE,
    GRASP_MISMATCH_ANGLE_THRESHOLD,
    GRASP_MISMATCH_POSITION_THRESHOLD,
    QUATERNION_NORM_TOLERANCE,
)
from .geometry import IDENTITY_QUATERNION, decode_pose, vector

Array = NDArray[np.float64]


def decode_robot(obj: dict[str, Any], path: str) -> ArmRobot:
    """The `ArmRobot` of one arm's (schema-valid) ``robot`` object at JSON pointer `path`.

    The state (q, dq, ddq; zero where omitted) is converted into the robot kernel's state row
    and checked finite in one pass; only when that check fails are the fields looked at one by
    one, to name the one to blame. The rest (model,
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
    q, dq, ddq = obj["q"], obj.get("dq"), obj.get("ddq")
    zeros = _zeros(nv)
    for where, values, size in (("/q", q, nq), ("/dq", dq, nv), ("/ddq", ddq, nv)):
        if values is not None and len(values) != size:
            raise InvalidRequest(f"must be an array of {size} numbers", path + where)
    values = [*q, *(zeros if dq is None else dq), *(zeros if ddq is None else ddq)]
    state = _state_row(values)  # q, dq, ddq: the kernel's state row
    if state is None:  # find the field to blame
        for where, values, size in (("/q", q, nq), ("/dq", dq, nv), ("/ddq", ddq, nv)):
            if values is not None:
                vector(values, path + where, size)
        raise InvalidRequest("numbers must be finite", path)  # not reached: a field fails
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


def _state_row(values: list[Any]) -> Array | None:
    """`values` as a float64 row, or None when an entry is not finite or has no float64 (a
    library caller's integer beyond its range, ``10**400``: the schema passes it as a number).
    A finite sum says at once that every entry is finite; only a sum that is not gets the
    per-entry test (finite entries can overflow their sum). The sum is Python's over the
    list: float addition there neither warns nor raises (inf and NaN propagate, an overflow
    is inf), where numpy's needs an ``errstate`` block that costs more than the sum."""
    try:
        row = np.array(values, dtype=float)
        total = sum(values, 0.0)
    except OverflowError:
        return None
    return row if math.isfinite(total) or bool(np.isfinite(row).all()) else None


@lru_cache(maxsize=64)
def _zeros(nv: int) -> tuple[float, ...]:
    """An omitted dq or ddq of nv coordinates."""
    return (0.0,) * nv


MOUNTED_CAPACITY = 256
"""Decoded robot mounts kept (model, frame, base, held frame, effort limits): a service's arms
rarely change them, and a request with ever new ones only churns this bounded cache."""

_MOUNTED: dict[tuple[Any, ...], ArmRobot] = {}
_MOUNTS: dict[tuple[int | None, ...], RequestMounts] = {}
_REQUEST_MOUNTS: dict[tuple[Any, ...], RequestMounts] = {}
_MOUNT_ROBOTS: dict[tuple[int | None, ...], tuple[ArmRobot | None, ...]] = {}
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


def decode_arm_robots(arms: Sequence[dict[str, Any]]) -> RequestRobots | None:
    """The robots of a solve request's arms (`RequestRobots`), or None when no arm has one.

    One pass over the arms: each robot's model is looked up, its joint state appended to one
    list of numbers and its mount (model, frame, base, frame_in_grapple, effort limits,
    enforcement) turned into a key; the request's mounts are then one lookup by those keys
    and the states one array. Anything else (a request's first sight of these mounts, a
    vector of the wrong length, a number that is not finite, an unknown model) goes arm by
    arm through `decode_robot`, which raises the error it would raise alone, in arm order.

    Raises
    ------
    AllocError
        As `decode_robot`, with a pointer below ``/arms/<i>/robot``.
    """
    keys: list[tuple[Any, ...] | None] = []
    values: list[Any] = []
    unit_checks: list[tuple[RobotModel, int]] | None = None
    for arm in arms:
        obj = arm.get("robot")
        if obj is None:
            keys.append(None)
            continue
        name = obj.get("model")
        robot = loaded_model(name) if name is not None else parsed_urdf_model(obj.get("urdf"))
        if robot is None:
            return _decoded_arm_by_arm(arms)  # a model to load or parse, or one to report
        q, dq, ddq = obj["q"], obj.get("dq"), obj.get("ddq")
        nv = robot.nv
        if (
            len(q) != robot.nq
            or (dq is not None and len(dq) != nv)
            or (ddq is not None and len(ddq) != nv)
        ):
            return _decoded_arm_by_arm(arms)
        if robot.nq != nv:
            if unit_checks is None:
                unit_checks = []
            unit_checks.append((robot, len(values)))
        zeros = _zeros(nv)
        values += q
        values += zeros if dq is None else dq
        values += zeros if ddq is None else ddq
        keys.append(_mount_key(robot, obj))
    mounts = _REQUEST_MOUNTS.get(tuple(keys))
    states = None if mounts is None else _state_row(values)
    if mounts is None or states is None:
        return _decoded_arm_by_arm(arms)
    if unit_checks is not None:
        for robot, start in unit_checks:
            if not pin.isNormalized(
                robot.model, states[start : start + robot.nq], QUATERNION_NORM_TOLERANCE
            ):
                return _decoded_arm_by_arm(arms)
    return RequestRobots(mounts, states)


def _mount_key(robot: RobotModel, obj: dict[str, Any]) -> tuple[Any, ...]:
    """What identifies a robot object's mount (everything but its joint state): the model
    itself (so a model parsed again is a new key), the frame as given and the numbers of its
    poses and effort limits."""
    base, held, limit = obj.get("base"), obj.get("frame_in_grapple"), obj.get("effort_limit")
    return (
        robot,
        obj.get("frame"),
        None if base is None else _pose_key(base),
        None if held is None else _pose_key(held),
        None if limit is None else tuple(limit),
        obj.get("enforce_effort_limit", True),
    )


def _decoded_arm_by_arm(arms: Sequence[dict[str, Any]]) -> RequestRobots | None:
    """`decode_arm_robots` through `decode_robot` arm by arm (which raises each arm's error in
    order), its mounts kept for the next request with the same ones."""
    robots = tuple(
        None if "robot" not in arm else decode_robot(arm["robot"], f"/arms/{index}/robot")
        for index, arm in enumerate(arms)
    )
    if all(robot is None for robot in robots):
        return None
    decoded = request_robots(robots)
    key = tuple(
        None if robot is None else _mount_key(robot.robot, arm["robot"])
        for robot, arm in zip(robots, arms, strict=True)
    )
    with _MOUNTED_LOCK:
        _REQUEST_MOUNTS[key] = decoded.mounts
        while len(_REQUEST_MOUNTS) > MOUNTED_CAPACITY:
            del _REQUEST_MOUNTS[next(iter(_REQUEST_MOUNTS))]  # the oldest first
    return decoded


def request_robots(robots: Sequence[ArmRobot | None]) -> RequestRobots:
    """The `RequestRobots` of decoded arm robots (None for an arm without; at least one)."""
    mounts = _request_mounts(robots)
    states = [robot.state for robot in robots if robot is not None]
    return RequestRobots(mounts, np.concatenate(states) if len(states) > 1 else states[0].copy())


class RequestRobots:
    """The robots of one solve request's arms as the robot kernel reads them: the request's
    mounts (`RequestMounts`, kept between requests) and every robot's joint state in one array
    (q, dq, ddq of each robot in arm order).

    A sequence of each arm's `allocsvc.robots.ArmRobot` at its state (None for an arm
    without), made on first use: the solve path reads the mounts and the states only.
    """

    __slots__ = ("_arms", "mounts", "states")

    def __init__(self, mounts: RequestMounts, states: Array) -> None:
        self.mounts = mounts
        self.states = states
        """Every robot's state row, in arm order (length: the sum of their nq + 2 nv)."""
        self._arms: tuple[ArmRobot | None, ...] | None = None

    @property
    def arms(self) -> tuple[ArmRobot | None, ...]:
        """Each arm's `ArmRobot` at its state (None for an arm without)."""
        if self._arms is None:
            self._arms = tuple(
                None
                if mount is None
                else mount.at_state(self.states[start : start + len(mount.state)])
                for mount, start in zip(
                    self.mounts.prototypes, self.mounts.state_starts, strict=True
                )
            )
        return self._arms

    @property
    def enforcing(self) -> bool:
        """True if some arm's effort limits constrain the allocation."""
        return self.mounts.enforcing

    def group_states(self, mount: Mount) -> Array:
        """The state rows (K, nq + 2 nv) of the arms of group `mount`, C-contiguous."""
        selected = self.states[mount.states]
        return selected.reshape(len(mount.arms), -1)

    def __len__(self) -> int:
        return len(self.mounts.prototypes)

    def __getitem__(self, index: int) -> ArmRobot | None:
        return self.arms[index]

    def __iter__(self) -> Iterator[ArmRobot | None]:
        return iter(self.arms)


def request_gravity(raw: dict[str, Any]) -> Array:
    """The request's gravity, task axes [m/s²]: it weighs on the robots even when
    ``required_wrench`` replaces the load's dynamics."""
    return np.asarray(raw.get("gravity", (0.0, 0.0, -9.81)), dtype=float)


class RobotGroup:
    """The arms of one request whose robots are one model holding one frame, and what one
    robot-kernel call gives of them (`allocsvc.kernels.robot_rows.request_terms`).

    Attributes
    ----------
    arms
        The arms' indices in the request.
    robot
        The first arm's robot (the model and frame every arm of the group shares).
    maps
        τ₀, A, τ and the effort ratio at the closed form φ, the pose error and the effort rows
        per arm, in the order of `arms`.
    mount
        The arms' mount rows, effort limits and kernel arm codes (`Mount`).
    placements
        The kernel's placement rows (K, PLACEMENT_FIELDS): the grapples in the task frame.
    rows, rhs, row_arm
        The enforcing arms' effort rows stacked (m × 6), their right-hand sides (m) and arms
        (m), as `LimitConstraints` holds them.
    active
        The rows active at the closed form φ (positions in `rows`), None when φ breaks one.
    """

    __slots__ = ("_labels", "_maps", "active", "arms", "mount", "out", "placements", "rhs",
                 "robot", "row_arm", "rows", "uniform")  # fmt: skip

    def __init__(
        self,
        mount: Mount,
        out: Array,
        uniform: bool,
        placements: Array,
        rows: Array,
        rhs: Array,
        row_arm: NDArray[np.int64],
        active: tuple[int, ...] | None,
    ) -> None:
        self.arms, self.robot, self.mount = mount.arms, mount.robot, mount
        self.out, self.uniform, self.placements = out, uniform, placements
        """The kernel's output rows (K, `out_layout(nv)[OUT_FIELDS]`) and whether every arm
        keeps the same joints in its effort rows."""
        self.rows, self.rhs, self.row_arm, self.active = rows, rhs, row_arm, active
        self._labels: tuple[tuple[int, str], ...] | None = None
        self._maps: TorqueMaps | None = None

    @property
    def maps(self) -> TorqueMaps:
        """τ₀, A, τ and the effort ratio at the closed form φ, the pose error and the effort
        rows per arm, as `TorqueMaps` over the kernel's output rows (made on first use)."""
        if self._maps is None:
            self._maps = TorqueMaps(self.out, self.robot.robot.nv, self.uniform, self.mount.limit)
        return self._maps

    @property
    def effort_limit(self) -> Array:
        """The arms' effort limits, (K, nv) [N m or N]."""
        return self.mount.limit

    @property
    def labels(self) -> tuple[tuple[int, str], ...]:
        """(arm, name) of each of `rows`: per enforcing arm its kept joints' row names
        (`packed_effort_rows`' order); made on first use, the mount's `Mount.every_labels` when
        every joint of every enforcing arm has rows (the usual arm)."""
        if self._labels is None:
            every = self.mount.every_labels
            if self.rows.shape[0] == len(every):  # every enforcing arm keeps every joint
                self._labels = every
            else:
                arm_of = tuple(self.mount.arm_of.tolist())
                names = self.robot.robot.joint_names
                kept = self.maps.kept
                labels: list[tuple[int, str]] = []
                for row, arm in enumerate(arm_of):
                    if arm >= 0:
                        keep = tuple(np.flatnonzero(kept[row]).tolist())
                        labels += ((arm, name) for name in effort_row_names(names, keep))
                self._labels = tuple(labels)
        return self._labels


@lru_cache(maxsize=256)
def _every_joints_labels(
    joint_names: tuple[str, ...], arm_of: tuple[int, ...]
) -> tuple[tuple[int, str], ...]:
    """`RobotGroup.labels` when every joint of every enforcing arm has rows."""
    every = effort_row_names(joint_names, tuple(range(len(joint_names))))
    return tuple((arm, name) for arm in arm_of if arm >= 0 for name in every)


class Mount(NamedTuple):
    """What the robot kernel reads of one group's mounts, and the sizes of its outputs (the
    same every tick of a control loop, so kept: `_request_mounts`)."""

    arms: tuple[int, ...]
    """The group's arms' indices in the request."""
    robot: ArmRobot
    """The first arm's robot (model and frame; its state is not read)."""
    placements: Array
    """Each arm's placement row with its base and held frame (`ArmRobot.placement`)."""
    limit: Array
    """Each arm's effort limits, (K, nv)."""
    arm_of: NDArray[np.int64]
    """Each arm's index in the request, or −1 − index when it enforces no effort limit."""
    model: tuple[NDArray[np.int64], Array, int, Array]
    """The robot kernel's first arguments: the model's tree (joints, bodies), the joint that
    carries the held frame and the frame's placement in it."""
    width: int
    """The kernel's output row length for the model's nv."""
    states: slice | NDArray[np.int64]
    """Where the group's state rows are in `RequestRobots.states` (a slice when they follow
    each other there, as when one model holds every robot arm)."""
    every_labels: tuple[tuple[int, str], ...]
    """(arm, name) of the group's effort rows when every enforcing arm keeps every joint's
    rows (the usual arm: `RobotGroup.labels`)."""
    size: int
    """How many effort rows the group's arms can have at most (2 nv per arm)."""
    checks_at: int
    """Where an output row's checks start (`OUT_POSE_ERROR`: position and angle errors, the
    effort ratio at the kernel's wrench, the unreachable count)."""
    torques_at: slice
    """An output row's torques at the kernel's wrench (`OUT_TORQUES`)."""


class RequestMounts(NamedTuple):
    """What a request's robots are besides their joint states, kept between requests
    (`decode_arm_robots`)."""

    groups: tuple[Mount, ...]
    """One per model holding one frame (two UR5s at their tool flange: one group)."""
    prototypes: tuple[ArmRobot | None, ...]
    """Each arm's robot at the zero state (None for an arm without)."""
    state_starts: tuple[int, ...]
    """Where each arm's state row starts in `RequestRobots.states` (−1 without a robot)."""
    enforcing: bool
    """True if some arm's effort limits constrain the allocation."""


class RobotArms:
    """The robots of one request at the closed form φ: one robot-kernel call per group of arms
    whose robots are one model holding one frame (two UR5s at their tool flange).

    The call (`allocsvc.kernels.robot_rows.request_terms`) reads the grapples and φ straight
    from the request kernel's outputs and gives τ₀, A_i, τ and the effort ratio at φ, the pose
    errors, the effort rows and the closed form's standing against them (the limit kernel's
    `limit_standing`): a request whose closed form keeps every joint within its limits is
    answered from these arrays (`standing`, `annotate`). The `EffortLimits` objects, the
    limits' `LimitConstraints` and the torques at another φ are made only when asked for (a
    binding limit, a request with other limits, ``method: qp``).
    """

    __slots__ = ("_efforts", "groups", "robots", "standing")

    def __init__(
        self,
        robots: RequestRobots | Sequence[ArmRobot | None],
        arms: Array,
        arm_out: Array,
        load_row: Array,
        summary_row: Array,
        gravity_in_task: Array,
    ) -> None:
        if not isinstance(robots, RequestRobots):
            robots = request_robots(robots)
        self.robots = robots
        """Per arm its robot (a sequence of `ArmRobot` or None: `RequestRobots`)."""
        self._efforts: tuple[EffortLimits | None, ...] | None = None
        mounts = robots.mounts
        self.groups: tuple[RobotGroup, ...] = tuple(
            [  # a list, not a generator: most requests have one group
                _group(mount, robots.group_states(mount), arms, arm_out, load_row, summary_row,
                       gravity_in_task)
                for mount in mounts.groups
            ]
        )  # fmt: skip
        self.standing = _standing(self.groups, len(mounts.prototypes))
        """Per arm the effort limits active at the closed form φ when φ keeps every joint
        within its limits (within FAST_PATH_TOLERANCE · s, as `fast_path` decides), None when
        it breaks one."""

    @property
    def grapple_rows(self) -> Array:
        """Each arm's grapple frame in the task frame as a pose row (n, 12); zeros for an arm
        without a robot."""
        grapples = np.zeros((len(self.robots), rows.POSE_FIELDS))
        for group in self.groups:
            grapples[list(group.arms)] = group.placements[
                :, rows.PLACEMENT_GRAPPLE : rows.PLACEMENT_HELD
            ]
        return grapples

    @property
    def efforts(self) -> tuple[EffortLimits | None, ...]:
        """Each arm's effort limits at this state (None where its robot enforces none), with
        the kernel's rows: built on first use."""
        if self._efforts is None:
            self._efforts = self._effort_limits()
        return self._efforts

    def _effort_limits(self) -> tuple[EffortLimits | None, ...]:
        efforts: list[EffortLimits | None] = [None] * len(self.robots)
        for group in self.groups:
            maps, limit, first = group.maps, group.effort_limit, group.robot
            prototypes = self.robots.mounts.prototypes
            enforcing = [
                row for row, index in enumerate(group.arms) if _enforces(prototypes[index])
            ]
            if not enforcing:
                continue
            every = len(enforcing) == len(group.arms)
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
                efforts[group.arms[row]] = effort
        return tuple(efforts)

    def effort_constraints(self) -> LimitConstraints:
        """The constraints of the effort limits alone (`effort_constraints`), for a request whose
        only limits they are: the kernel's stacked rows as they are when one group holds every
        robot (its arms in order), else arm by arm."""
        if len(self.groups) == 1:
            group = self.groups[0]
            return LimitConstraints(
                n_arms=len(self.robots),
                arm_rows=group.rows,
                row_arm=group.row_arm,
                g=group.rhs,
                linear_labels=group.labels,
            )
        return effort_constraints(self.efforts)

    def answer_from_rows(
        self, arms: Array, arm_out: Array, summary_row: Array, has_internal: bool
    ) -> RowAnswer | None:
        """`row_program.answer_from_rows` on the effort constraints alone (`effort_constraints`),
        for a request whose only limits they are: the kernel's stacked rows and their labels
        handed over as they are when one group holds every robot, no `LimitConstraints` made."""
        if len(self.groups) != 1:
            constraints = self.effort_constraints()
            return answer_from_rows(constraints, arms, arm_out, summary_row, has_internal)
        group = self.groups[0]
        solved = solve_from_rows(
            group.rows, group.rhs, group.row_arm, arms, arm_out, summary_row, has_internal
        )
        if solved is None:
            return None
        phi, active, cost, residual = solved
        return RowAnswer(phi, cost, residual, label_names(group.labels, active, len(self.robots)))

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
        grapples = self.grapple_rows
        return tuple(
            join_effort(
                None if limits is None else limits[index],
                effort,
                grapples[index, :9].reshape(3, 3),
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

    def annotate(
        self,
        reply: dict[str, Any],
        names: Sequence[str],
        at_closed_form: bool = False,
        wrenches_on_load: Array | None = None,
    ) -> None:
        """Add ``joint_torques`` and ``effort_ratio`` to the reply's arms (when it has
        wrenches) and ``grasp_mismatch`` / ``effort_limit_unreachable`` warnings.

        `at_closed_form`: the reply's wrenches are the closed form φ the kernel was given, so
        its τ and ratios are those the kernel computed; else they are computed at the reply's
        wrenches (one `torques_at` call per group): `wrenches_on_load` (n, 6) when given (the
        array the reply's were written from), else read from the reply."""
        arms = reply.get("arms") or []
        warnings = reply.setdefault("warnings", [])
        # no wrenches (no allocation): no torques
        with_torques = len(arms) >= len(self.robots.mounts.prototypes)
        for group in self.groups:
            out, mount = group.out, group.mount
            at = mount.checks_at
            checks = out[:, at : at + 4].tolist()  # per arm: position, angle, ratio, count
            for row, index in enumerate(group.arms):
                position, angle, _, unreachable = checks[row]
                if (
                    position > GRASP_MISMATCH_POSITION_THRESHOLD
                    or angle > GRASP_MISMATCH_ANGLE_THRESHOLD
                ):
                    warnings.append(_mismatch(names[index], group.robot.frame, position, angle))
                if unreachable:
                    warnings.append(_unreachable(names[index], group, row))
            if not with_torques:
                continue
            if at_closed_form:
                torques = out[:, mount.torques_at].tolist()
                ratios = [ratio for _, _, ratio, _ in checks]
            else:
                if wrenches_on_load is None:
                    wrenches = np.array(
                        [[*arms[index]["force"], *arms[index]["torque"]] for index in group.arms],
                        dtype=float,
                    )
                elif len(group.arms) == len(wrenches_on_load):  # every arm, in order
                    wrenches = wrenches_on_load
                else:
                    wrenches = wrenches_on_load[list(group.arms)]
                at_wrenches, at_ratios = torques_and_ratios(  # the group's rows as they are
                    group.out, group.robot.robot.nv, group.mount.limit, wrenches
                )
                torques, ratios = at_wrenches.tolist(), at_ratios.tolist()
            for index, tau, ratio in zip(group.arms, torques, ratios, strict=True):
                arms[index]["joint_torques"] = tau
                arms[index]["effort_ratio"] = None if ratio == rows.NO_RATIO else ratio


def _enforces(robot: ArmRobot | None) -> bool:
    """True if `robot`'s effort limits constrain the allocation."""
    return robot is not None and robot.enforce_effort_limit and robot.has_effort_limit


def _standing(groups: Sequence[RobotGroup], n_arms: int) -> tuple[tuple[str, ...], ...] | None:
    """`RobotArms.standing` from its groups' active rows."""
    names: list[list[str]] | None = None
    for group in groups:
        if group.active is None:
            return None
        if group.active:
            if names is None:
                names = [[] for _ in range(n_arms)]
            for position in group.active:
                arm, name = group.labels[position]
                if name not in names[arm]:
                    names[arm].append(name)
    return _none_active(n_arms) if names is None else tuple(tuple(arm) for arm in names)


@lru_cache(maxsize=64)
def _none_active(n_arms: int) -> tuple[tuple[str, ...], ...]:
    """`RobotArms.standing` of n arms none of whose effort limits is active."""
    return ((),) * n_arms


_STANDING_BOUNDS = np.array([FAST_PATH_TOLERANCE, ACTIVE_TOLERANCE])
"""The closed form's standing tolerances (`fast_path`'s), as the robot kernel reads them."""


def _group(
    mount: Mount,
    states: Array,
    arms: Array,
    arm_out: Array,
    load_row: Array,
    summary_row: Array,
    gravity_in_task: Array,
) -> RobotGroup:
    """One group's `RobotGroup`: one `request_terms` call for the arms of `mount` at their
    state rows `states` (K, nq + 2 nv)."""
    count = len(mount.arms)
    size = mount.size
    out = np.empty((count, mount.width))
    placements = np.empty((count, rows.PLACEMENT_FIELDS))
    stacked = np.empty((size, 6))
    floats = np.empty(2 * size)
    ints = np.empty(2 * size, dtype=np.int64)
    uniform, m, _, active = robot_kernels.kernel("request_terms")(
        *mount.model, states, mount.placements, mount.limit, mount.arm_of, arms, arm_out,
        load_row, summary_row, gravity_in_task, _STANDING_BOUNDS, placements, out, stacked,
        floats, ints,
    )  # fmt: skip
    return RobotGroup(
        mount, out, bool(uniform), placements, stacked[:m], floats[:m], ints[:m],
        None if active < 0 else (() if active == 0 else tuple(ints[size : size + active].tolist())),
    )  # fmt: skip


def _request_mounts(robots: Sequence[ArmRobot | None]) -> RequestMounts:
    """The `RequestMounts` of a request's decoded arm robots, kept by the identity of the arms'
    mount rows: a decoded robot shares its mount's `placement` row (`decode_robot`,
    `ArmRobot.at_state`), a placement row belongs to one mount, and the kept entry holds those
    rows, so no other row can take their ids while it is kept."""
    key = tuple(None if robot is None else id(robot.placement) for robot in robots)
    mounts = _MOUNTS.get(key)
    if mounts is not None:
        return mounts
    members: dict[tuple[str, int], list[int]] = {}
    starts: list[int] = []
    at = 0
    for index, robot in enumerate(robots):
        if robot is None:
            starts.append(-1)
            continue
        members.setdefault((robot.robot.key, robot.frame_id), []).append(index)
        starts.append(at)
        at += len(robot.state)
    built = []
    for indices in members.values():
        group: list[ArmRobot] = [robots[index] for index in indices]  # type: ignore[misc]
        first = group[0]
        width = len(first.state)
        positions = [starts[index] + c for index in indices for c in range(width)]
        contiguous = positions == list(range(positions[0], positions[0] + len(positions)))
        arm_of = [
            index if _enforces(arm) else -1 - index
            for index, arm in zip(indices, group, strict=True)
        ]
        model = first.robot
        layout = rows.out_layout(model.nv)
        built.append(
            Mount(
                tuple(indices),
                first,
                np.array([arm.placement for arm in group]),
                np.array([arm.effort_limit for arm in group]),
                np.array(arm_of, dtype=np.int64),
                model.kernel_frame(first.frame_id),
                layout[rows.OUT_FIELDS],
                slice(positions[0], positions[-1] + 1)
                if contiguous
                else np.array(positions, dtype=np.int64),
                _every_joints_labels(model.joint_names, tuple(arm_of)),
                2 * model.nv * len(indices),
                layout[rows.OUT_POSE_ERROR],
                slice(layout[rows.OUT_TORQUES], layout[rows.OUT_TORQUES + 1]),
            )
        )
    mounts = RequestMounts(
        tuple(built),
        tuple(None if robot is None else _prototype(robot) for robot in robots),
        tuple(starts),
        any(_enforces(robot) for robot in robots),
    )
    with _MOUNTED_LOCK:
        _MOUNTS[key] = mounts
        _MOUNT_ROBOTS[key] = tuple(robots)  # their placement rows stay alive with the key
        while len(_MOUNTS) > MOUNTED_CAPACITY:
            oldest = next(iter(_MOUNTS))
            del _MOUNTS[oldest], _MOUNT_ROBOTS[oldest]
    return mounts


def _prototype(robot: ArmRobot) -> ArmRobot:
    """`robot` at the zero state: what a kept mount holds of an arm (its state is each
    request's own)."""
    return robot.at_state(np.zeros_like(robot.state))


def _unreachable(name: str, group: RobotGroup, row: int) -> dict[str, Any]:
    """The ``effort_limit_unreachable`` warning of arm `name` (row `row` of `group`)."""
    maps = group.maps
    beyond = np.abs(maps.bias[row]) > group.effort_limit[row]
    moved = np.any(maps.matrix[row], axis=1)
    joints = [group.robot.robot.joint_names[j] for j in np.flatnonzero(beyond & ~moved)]
    return {
        "code": "effort_limit_unreachable",
        "message": f"arm {name!r}: joints {', '.join(joints)} exceed their effort limit "
        "whatever the load's wrench (their own dynamics)",
        "arm": name,
    }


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
