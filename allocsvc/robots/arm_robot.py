"""An arm's robot in one request, and the joint torques the load's wrench costs it.

Frames: the task frame R; the robot's root (Pinocchio's universe) frame ``base`` with pose
``base_in_task`` in R; the model frame F that the hand holds (``frame``), rigidly at
``frame_in_grapple`` in the grapple frame G_i. φ_i = [f_i; t_i] is the wrench the arm applies
TO THE LOAD at the grapple origin r_i, task axes; the load applies −φ_i to the robot there.

Joint torques (RNEA with the external wrench on the joint that carries F) are affine in φ_i,

    τ_i = RNEA(q, dq, ddq; g_base, f_ext = −φ_i at r_i) = τ₀ + A_i φ_i,

with τ₀ the robot's own dynamics and weight (g_base = R_bᵀ g) and A_i the transposed Jacobian
of the point r_i in task axes. The robot kernel (`allocsvc.kernels.robot_rows`, whose
docstring derives A_i) computes τ₀, A_i and the held frame's pose error for many states of one
model in one compiled call: the arms of one model in a request, or a plan's samples of one arm
(`torque_maps`).
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..kernels import robot_kernels
from ..kernels import robot_rows as rows
from .models import REGISTRY, URDF_CACHE_CAPACITY, RobotModel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ArmRobot:
    """The robot of one arm in one request.

    Attributes
    ----------
    robot
        The model.
    frame
        Name of the model frame F held at the grapple.
    frame_id
        Pinocchio's index of F.
    frame_in_grapple
        Pose of F in the grapple frame G_i.
    base_in_task
        Pose of the model's root frame in the task frame.
    q, dq, ddq
        Configuration (nq), velocity and acceleration (nv) [rad, m; per s; per s²].
    effort_limit
        |τ_j| bounds (nv) [N m or N], +inf for unbounded joints.
    enforce_effort_limit
        True: |τ_j| ≤ limit_j constrains the allocation.
    joint_id
        Pinocchio's index of the joint that carries F (derived).
    has_effort_limit
        True if any joint has a finite effort limit (derived).
    pose_rows
        `base_in_task` and `frame_in_grapple` as the robot kernel's pose rows, 24 numbers
        (derived once per arm: the kernel's placement row takes them as they are).
    """

    robot: RobotModel
    frame: str
    frame_id: int
    frame_in_grapple: pin.SE3
    base_in_task: pin.SE3
    q: Array
    dq: Array
    ddq: Array
    effort_limit: Array
    enforce_effort_limit: bool = True
    joint_id: int = field(init=False, repr=False, compare=False)
    has_effort_limit: bool = field(init=False, repr=False, compare=False)
    pose_rows: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint_id", self.robot.joint_of_frame(self.frame_id))
        has_limit = (
            self.robot.has_effort_limit
            if self.effort_limit is self.robot.effort_limit
            else bool(np.isfinite(self.effort_limit).any())
        )
        object.__setattr__(self, "has_effort_limit", has_limit)
        base, held = self.base_in_task, self.frame_in_grapple
        object.__setattr__(
            self,
            "pose_rows",
            np.concatenate(
                (
                    base.rotation.reshape(-1),
                    base.translation,
                    held.rotation.reshape(-1),
                    held.translation,
                )
            ),
        )

    def at_state(self, q: Array, dq: Array, ddq: Array) -> ArmRobot:
        """This arm's robot at state (q, dq, ddq), everything else (and what is derived from
        it) carried over as it is: the fields are copied, not checked and derived again."""
        other = object.__new__(ArmRobot)
        fields = other.__dict__
        fields.update(self.__dict__)
        fields["q"], fields["dq"], fields["ddq"] = q, dq, ddq
        return other


@dataclass(frozen=True)
class TorqueMaps:
    """τ_k = bias[k] + matrix[k] · φ_k for K states of one model (arms of one request, or a
    plan's samples of one arm): φ_k the arm's wrench on the load, task axes, at the grapple
    origin [N; N m].

    Attributes
    ----------
    bias
        τ₀ per state, (K, nv): the torques with no load — the robot's own dynamics and
        weight [N m or N].
    matrix
        A per state, (K, nv, 6) [m or 1].
    pose_errors
        Per state how far the held frame is from where the grasp puts it, (K, 2): position
        [m] and angle [rad] (`allocsvc.kernels.robot_rows.POSE_ERROR_*`).
    """

    bias: Array
    matrix: Array
    pose_errors: Array

    def torques(self, wrenches_on_load: Array) -> Array:
        """τ per state (K, nv) for the wrenches φ_k (K, 6), task axes, at the grapple: one
        matrix product over every state."""
        product = self.matrix @ np.asarray(wrenches_on_load, dtype=float)[:, :, None]
        return np.asarray(self.bias + product[:, :, 0], dtype=float)


@dataclass(frozen=True)
class TorqueMap:
    """τ = bias + matrix · φ for one arm at one state (`TorqueMaps` with K = 1).

    Attributes
    ----------
    maps
        The one state's `TorqueMaps`.
    """

    maps: TorqueMaps

    @property
    def bias(self) -> Array:
        """τ₀ (nv) [N m or N]."""
        return self.maps.bias[0]

    @property
    def matrix(self) -> Array:
        """A (nv × 6) [m or 1]."""
        return self.maps.matrix[0]

    @property
    def pose_error(self) -> tuple[float, float]:
        """(position [m], angle [rad]) of the held frame from where the grasp puts it."""
        position, angle = self.maps.pose_errors[0].tolist()
        return position, angle

    def torques(self, wrench_on_load: Array) -> Array:
        """τ (nv) for the arm wrench φ_i = [f; t] (task axes, at the grapple origin)."""
        return self.maps.torques(np.asarray(wrench_on_load, dtype=float)[None])[0]


class _Workspace(threading.local):
    """Per thread, model copies and their data (the IK's kinematics), the most recently used
    `WORKSPACE_CAPACITY` of them: requests may carry ever new URDF texts, and a copy of a
    model that left the text cache must not stay behind in every thread."""

    def __init__(self) -> None:
        self.by_key: OrderedDict[str, tuple[pin.Model, pin.Data]] = OrderedDict()


WORKSPACE_CAPACITY = URDF_CACHE_CAPACITY + len(REGISTRY)
"""Model copies kept per thread: as many as the parsed models the process keeps."""

_WORKSPACE = _Workspace()


def workspace(robot: RobotModel) -> tuple[pin.Model, pin.Data]:
    """This thread's copy of `robot`'s model and a data for it (the shared model stays as
    loaded, and Pinocchio's data is not shared between threads)."""
    by_key = _WORKSPACE.by_key
    entry = by_key.get(robot.key)
    if entry is None:
        model = pin.Model(robot.model)
        entry = (model, model.createData())
        by_key[robot.key] = entry
        while len(by_key) > WORKSPACE_CAPACITY:
            by_key.popitem(last=False)
    else:
        by_key.move_to_end(robot.key)
    return entry


def frame_jacobian(jacobian: Array) -> Array:
    """A Jacobian from Pinocchio as 6 × nv (eigenpy hands a one-joint robot's 6 × 1 matrix
    over as a vector of 6)."""
    return np.asarray(jacobian, dtype=float).reshape(6, -1)


def placement_rows(arms: list[ArmRobot], grapple_rows: Array, gravity_in_task: Array) -> Array:
    """The robot kernel's placement rows (K, PLACEMENT_FIELDS) of one state per arm.

    Parameters
    ----------
    grapple_rows
        Each arm's grapple frame G_i in the task frame as a pose row (K, 12): R row-major,
        then the origin r_i [m].
    gravity_in_task
        g, task axes [m/s²].
    """
    placements = np.empty((len(arms), rows.PLACEMENT_FIELDS))
    for k, arm in enumerate(arms):
        placements[k, rows.PLACEMENT_BASE : rows.PLACEMENT_GRAPPLE] = arm.pose_rows[:12]
        placements[k, rows.PLACEMENT_HELD : rows.PLACEMENT_GRAVITY] = arm.pose_rows[12:]
    placements[:, rows.PLACEMENT_GRAPPLE : rows.PLACEMENT_HELD] = grapple_rows
    placements[:, rows.PLACEMENT_GRAVITY :] = gravity_in_task
    return placements


def robot_maps(arm: ArmRobot, q: Array, dq: Array, ddq: Array, placements: Array) -> TorqueMaps:
    """τ₀, A and the pose error at K states of `arm`'s model holding `arm`'s frame, in one
    call of the robot kernel (`allocsvc.kernels.robot_rows.robot_maps`).

    Parameters
    ----------
    q, dq, ddq
        (K, nq), (K, nv), (K, nv), C-contiguous.
    placements
        (K, PLACEMENT_FIELDS): per state the base, grapple and held-frame poses and gravity
        (`placement_rows`).
    """
    count, nv = dq.shape
    bias = np.empty((count, nv))
    matrix = np.empty((count, nv, 6))
    pose_errors = np.empty((count, rows.POSE_ERRORS))
    joint, held = arm.robot.held_frame(arm.frame_id)
    tree = arm.robot.tree
    robot_kernels.kernel("robot_maps", states=count)(
        tree.joints, tree.bodies, joint, held, q, dq, ddq, placements, bias, matrix, pose_errors
    )
    return TorqueMaps(bias, matrix, pose_errors)


def torque_map(
    arm: ArmRobot,
    grapple_in_task: pin.SE3,
    gravity_in_task: Array,
) -> TorqueMap:
    """τ₀ and A_i of `arm` at its own state, the grapple frame G_i given in the task frame
    (its origin r_i is where φ_i acts) and g in task axes [m/s²]."""
    grapple_row = np.concatenate(
        (grapple_in_task.rotation.reshape(-1), grapple_in_task.translation)
    )
    maps = robot_maps(
        arm,
        arm.q[None],
        arm.dq[None],
        arm.ddq[None],
        placement_rows([arm], grapple_row[None], gravity_in_task),
    )
    return TorqueMap(maps)


def torque_maps(
    arm: ArmRobot,
    path: tuple[Array, Array, Array],
    grapple_positions_in_task: Array,
    gravity_in_task: Array,
) -> TorqueMaps:
    """τ₀ and A_i of `arm` at K states (a plan's samples) in one kernel call.

    Parameters
    ----------
    path
        (q (K, nq), dq (K, nv), ddq (K, nv)).
    grapple_positions_in_task
        r_i per state, (K, 3) [m]. Only the origins are given (the torques need no more), so
        the pose errors are measured against task-aligned grapples: the IK reports the
        tracking along a plan.
    gravity_in_task
        g, task axes [m/s²].
    """
    q, dq, ddq = path
    count = len(dq)
    grapple_rows = np.zeros((count, rows.POSE_FIELDS))
    grapple_rows[:, 0:9:4] = 1.0
    grapple_rows[:, rows.POSE_TRANSLATION :] = grapple_positions_in_task
    placements = placement_rows([arm] * count, grapple_rows, gravity_in_task)
    return robot_maps(
        arm,
        np.ascontiguousarray(q, dtype=float),
        np.ascontiguousarray(dq, dtype=float),
        np.ascontiguousarray(ddq, dtype=float),
        placements,
    )


def effort_ratio(torques: Array, effort_limit: Array) -> float | None:
    """max_j |τ_j| / limit_j over the joints with a finite limit; None if there is none."""
    ratio = _effort_ratio_over_last_axis(torques, effort_limit)
    return None if ratio is None else float(ratio)


def effort_ratios(torques: Array, effort_limit: Array) -> list[float | None]:
    """`effort_ratio` of each row of a (K, nv) torque array, in one vectorised pass."""
    ratios = _effort_ratio_over_last_axis(torques, effort_limit)
    return [None] * len(torques) if ratios is None else list(ratios.tolist())


def _effort_ratio_over_last_axis(torques: Array, effort_limit: Array) -> Array | None:
    """max over the last axis of |τ| / limit on the finitely limited joints (ndarray methods,
    not the slower `np.max` wrapper); None when no joint has a finite limit."""
    finite = np.isfinite(effort_limit)
    if not finite.any():
        return None
    return np.asarray((np.abs(torques[..., finite]) / effort_limit[finite]).max(axis=-1))


def base_holding(robot: RobotModel, q: Array, frame: str, frame_in_task: pin.SE3) -> pin.SE3:
    """The base pose (root frame in the task frame) for which `robot` at configuration `q`
    holds `frame` exactly at `frame_in_task`: frame_in_task · FK(q)⁻¹.

    Where to mount an arm so that a chosen posture grasps the load (examples, simulations).
    """
    model = pin.Model(robot.model)
    data = model.createData()
    frame_id = robot.frame_id(frame)
    pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
    return frame_in_task * pin.updateFramePlacement(model, data, frame_id).inverse()
