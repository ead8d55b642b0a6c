"""An arm's robot in one request, and the joint torques the load's wrench costs it.

Frames: the task frame R; the robot's root (Pinocchio's universe) frame ``base`` with pose
``base_in_task`` in R; the model frame F that the hand holds (``frame``), rigidly at
``frame_in_grapple`` in the grapple frame G_i. φ_i = [f_i; t_i] is the wrench the arm applies
TO THE LOAD at the grapple origin r_i, task axes; the load applies −φ_i to the robot there.

Joint torques (RNEA with the external wrench on the joint that carries F):

    τ_i = RNEA(q, dq, ddq; g_base, f_ext = −φ_i at r_i) = τ₀ + A_i φ_i,
    τ₀ = RNEA(q, dq, ddq; g_base),   A_i = J_iᵀ · diag(R_baseᵀ, R_baseᵀ),

with J_i the Jacobian of the point r_i moving with that joint, [linear; angular] rows in base
axes: J_i = [J_v − X(r_i − o_F)·J_ω; J_ω] from F's world-aligned Jacobian at its origin o_F.
The arm's own weight is in τ₀ through g_base = R_baseᵀ g. From the joint's Jacobian J_O in the
base frame (at the base origin, `pin.WORLD`) and d_i = r_i − p_base (task axes),

    A_iᵀ = diag(R_b, R_b) J_i = [R_b J_O,v − [d_i]× R_b J_O,ω;  R_b J_O,ω],

one motion action matrix applied to J_O (`task_point_jacobian`); a plan's samples get their
maps in one pass per arm (`torque_maps`), the Jacobians left by the IK reused.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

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
    task_in_base
        The task frame in the root frame, base_in_task⁻¹ (derived once per arm).
    joint_id
        Pinocchio's index of the joint that carries F (derived).
    has_effort_limit
        True if any joint has a finite effort limit (derived).
    rotation_base_to_task, base_position_in_task
        R_b (3 × 3) and p_base (3) of `base_in_task` as arrays (derived).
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
    task_in_base: pin.SE3 = field(init=False, repr=False, compare=False)
    joint_id: int = field(init=False, repr=False, compare=False)
    has_effort_limit: bool = field(init=False, repr=False, compare=False)
    rotation_base_to_task: Array = field(init=False, repr=False, compare=False)
    base_position_in_task: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "task_in_base", self.base_in_task.inverse())
        object.__setattr__(self, "joint_id", self.robot.joint_of_frame(self.frame_id))
        has_limit = (
            self.robot.has_effort_limit
            if self.effort_limit is self.robot.effort_limit
            else bool(np.isfinite(self.effort_limit).any())
        )
        object.__setattr__(self, "has_effort_limit", has_limit)
        object.__setattr__(self, "rotation_base_to_task", self.base_in_task.rotation)
        object.__setattr__(self, "base_position_in_task", self.base_in_task.translation)


@dataclass(frozen=True)
class TorqueMap:
    """τ = bias + matrix · φ for one arm: φ the arm's wrench on the load, task axes.

    Attributes
    ----------
    bias
        τ₀ (nv): the torques with no load — the robot's own dynamics and weight [N m or N].
    matrix
        A (nv × 6): the torques per unit of φ = [f [N]; t about the grapple origin [N m]].
    hand_in_task
        base · FK(q) · F: where the robot's held frame is [m, rotation].
    """

    bias: Array
    matrix: Array
    hand_in_task: pin.SE3

    def torques(self, wrench_on_load: Array) -> Array:
        """τ for the arm wrench φ_i = [f; t] (task axes, at the grapple origin)."""
        return np.asarray(self.bias + self.matrix @ wrench_on_load, dtype=float)


@dataclass(frozen=True)
class TorqueMaps:
    """τ_k = bias[k] + matrix[k] · φ_k for K states of one arm (a plan's samples).

    Attributes
    ----------
    bias
        τ₀ per state, (K, nv) [N m or N].
    matrix
        A per state, (K, nv, 6) [m or 1].
    """

    bias: Array
    matrix: Array

    def torques(self, wrenches_on_load: Array) -> Array:
        """τ per state (K, nv) for the arm's wrenches φ_k (K, 6), task axes, at the grapple."""
        product = self.matrix @ np.asarray(wrenches_on_load, dtype=float)[:, :, None]
        return np.asarray(self.bias + product[:, :, 0], dtype=float)


class _Workspace(threading.local):
    """Per thread, model copies (their gravity is set per request) and their data, the most
    recently used `WORKSPACE_CAPACITY` of them: requests may carry ever new URDF texts, and a
    copy of a model that left the text cache must not stay behind in every thread."""

    def __init__(self) -> None:
        self.by_key: OrderedDict[str, tuple[pin.Model, pin.Data]] = OrderedDict()
        self.gravity: dict[str, bytes] = {}


WORKSPACE_CAPACITY = URDF_CACHE_CAPACITY + len(REGISTRY)
"""Model copies kept per thread: as many as the parsed models the process keeps."""

_WORKSPACE = _Workspace()


def workspace(robot: RobotModel) -> tuple[pin.Model, pin.Data]:
    """This thread's copy of `robot`'s model and a data for it (the shared model stays as
    loaded: Pinocchio reads gravity from the model, and requests differ in gravity)."""
    by_key = _WORKSPACE.by_key
    entry = by_key.get(robot.key)
    if entry is None:
        model = pin.Model(robot.model)
        entry = (model, model.createData())
        by_key[robot.key] = entry
        while len(by_key) > WORKSPACE_CAPACITY:
            evicted, _ = by_key.popitem(last=False)
            _WORKSPACE.gravity.pop(evicted, None)  # the next copy starts from the URDF's gravity
    else:
        by_key.move_to_end(robot.key)
    return entry


def _set_gravity(robot: RobotModel, model: pin.Model, gravity_in_base: Array) -> None:
    """model.gravity = g in base axes, skipped when it already is (setting it is the costlier)."""
    key = gravity_in_base.tobytes()
    if _WORKSPACE.gravity.get(robot.key) != key:
        model.gravity.linear = gravity_in_base
        _WORKSPACE.gravity[robot.key] = key


def frame_jacobian(jacobian: Array) -> Array:
    """A Jacobian from Pinocchio as 6 × nv (eigenpy hands a one-joint robot's 6 × 1 matrix
    over as a vector of 6)."""
    return np.asarray(jacobian, dtype=float).reshape(6, -1)


def task_point_jacobian(
    joint_jacobian_in_base: Array, rotation_base_to_task: Array, lever_in_task: Array
) -> Array:
    """A_i = J_iᵀ (nv × 6), the module docstring's formula.

    [R_b J_O,v − [d]× R_b J_O,ω; R_b J_O,ω] is the motion action matrix of the pose (R_b, −d)
    applied to J_O: one Pinocchio product (``toActionMatrix``) and one matrix product, far
    cheaper than the same as a dozen separate small array operations (docs/performance.md).

    Parameters
    ----------
    joint_jacobian_in_base
        J_O of the joint that carries the held frame, 6 × nv: [linear; angular] rows in base
        axes, linear at the base origin (Pinocchio's ``WORLD``) [m or 1].
    rotation_base_to_task
        R_b (3 × 3).
    lever_in_task
        d = r_i − p_base (3) [m].
    """
    action = pin.SE3(rotation_base_to_task, -lever_in_task).toActionMatrix()
    return np.asarray((action @ joint_jacobian_in_base).T, dtype=float)


def arm_kinematics(
    arm: ArmRobot, gravity_in_task: Array, state: tuple[Array, Array, Array] | None = None
) -> tuple[Array, Array, pin.SE3]:
    """One state's Pinocchio pass for `arm`: (τ₀ (nv), J_O (6 × nv), F's pose in the task
    frame), the inputs of `task_point_jacobian` (module docstring).

    Parameters
    ----------
    gravity_in_task
        g, task axes [m/s²].
    state
        (q, dq, ddq) in place of the arm's own.
    """
    q, dq, ddq = (arm.q, arm.dq, arm.ddq) if state is None else state
    model, data = workspace(arm.robot)
    _set_gravity(arm.robot, model, gravity_in_task @ arm.rotation_base_to_task)  # R_bᵀ g
    bias = pin.rnea(model, data, q, dq, ddq).copy()
    # rnea works in joint-local frames and leaves data.oMi alone: one pass of forward
    # kinematics with the joint Jacobians serves both F's placement and A_i.
    pin.computeJointJacobians(model, data, q)
    jacobian = frame_jacobian(pin.getJointJacobian(model, data, arm.joint_id, pin.WORLD))
    hand_in_task = arm.base_in_task * pin.updateFramePlacement(model, data, arm.frame_id)
    return bias, jacobian, hand_in_task


def torque_map(
    arm: ArmRobot,
    grapple_in_task: pin.SE3,
    gravity_in_task: Array,
    state: tuple[Array, Array, Array] | None = None,
) -> TorqueMap:
    """τ₀ and A_i of `arm` (module docstring), with the grapple frame G_i in the task frame.

    Parameters
    ----------
    grapple_in_task
        Pose of G_i in the task frame: its origin r_i is where φ_i acts.
    gravity_in_task
        g, task axes [m/s²].
    state
        (q, dq, ddq) in place of the arm's own.
    """
    bias, jacobian, hand_in_task = arm_kinematics(arm, gravity_in_task, state)
    lever = grapple_in_task.translation - arm.base_position_in_task
    matrix = task_point_jacobian(jacobian, arm.rotation_base_to_task, lever)
    return TorqueMap(bias, matrix, hand_in_task)


def torque_maps(
    arm: ArmRobot,
    path: tuple[Array, Array, Array],
    grapple_positions_in_task: Array,
    gravity_in_task: Array,
    joint_jacobians_in_base: Array | None = None,
) -> TorqueMaps:
    """`torque_map` at K states of `arm` in one pass: one RNEA and one `task_point_jacobian`
    per state in one workspace, into preallocated arrays.

    Parameters
    ----------
    path
        (q (K, nq), dq (K, nv), ddq (K, nv)).
    grapple_positions_in_task
        r_i per state, (K, 3) [m].
    gravity_in_task
        g, task axes [m/s²].
    joint_jacobians_in_base
        J_O per state (K, 6, nv) when already known (the IK leaves them at its q); else
        computed here.
    """
    q, dq, ddq = path
    model, data = workspace(arm.robot)
    _set_gravity(arm.robot, model, gravity_in_task @ arm.rotation_base_to_task)  # R_bᵀ g
    count, nv = dq.shape
    bias = np.empty((count, nv))
    matrix = np.empty((count, nv, 6))
    levers = np.asarray(grapple_positions_in_task, dtype=float) - arm.base_position_in_task
    rotation = arm.rotation_base_to_task
    for k in range(count):
        bias[k] = pin.rnea(model, data, q[k], dq[k], ddq[k])
        if joint_jacobians_in_base is None:
            pin.computeJointJacobians(model, data, q[k])
            jacobian = frame_jacobian(pin.getJointJacobian(model, data, arm.joint_id, pin.WORLD))
        else:
            jacobian = joint_jacobians_in_base[k]
        matrix[k] = task_point_jacobian(jacobian, rotation, levers[k])
    return TorqueMaps(bias, matrix)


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


@dataclass(frozen=True)
class PoseError:
    """How far the robot's held frame is from where the grasp puts it."""

    position: float
    """‖p_FK − p_grasp‖ [m]."""
    angle: float
    """Angle of R_FKᵀ R_grasp [rad]."""


def pose_error(hand_in_task: pin.SE3, expected_in_task: pin.SE3) -> PoseError:
    """The distance between two poses (translation [m], rotation angle [rad])."""
    # ‖v‖ as sqrt(v·v), what np.linalg.norm computes for a vector, without its dispatch.
    offset = hand_in_task.translation - expected_in_task.translation
    rotation_vector = pin.log3(hand_in_task.rotation.T @ expected_in_task.rotation)
    return PoseError(math.sqrt(offset.dot(offset)), math.sqrt(rotation_vector.dot(rotation_vector)))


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
