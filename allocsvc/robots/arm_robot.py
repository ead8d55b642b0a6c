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

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..kernels import robot_kernels
from ..kernels import robot_rows as rows
from .models import RobotModel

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
    placement
        The robot kernel's placement row with `base_in_task` and `frame_in_grapple` filled
        in, the rest zero (derived once per arm; read-only).
    state
        The robot kernel's state row: q, dq, ddq (derived; q, dq and ddq are views of it
        when made by `at_state`).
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
    placement: Array = field(init=False, repr=False, compare=False)
    state: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint_id", self.robot.joint_of_frame(self.frame_id))
        has_limit = (
            self.robot.has_effort_limit
            if self.effort_limit is self.robot.effort_limit
            else bool(np.isfinite(self.effort_limit).any())
        )
        object.__setattr__(self, "has_effort_limit", has_limit)
        base, held = self.base_in_task, self.frame_in_grapple
        placement = np.zeros(rows.PLACEMENT_FIELDS)
        placement[rows.PLACEMENT_BASE : rows.PLACEMENT_BASE + 9] = base.rotation.reshape(-1)
        placement[rows.PLACEMENT_BASE + 9 : rows.PLACEMENT_GRAPPLE] = base.translation
        placement[rows.PLACEMENT_HELD : rows.PLACEMENT_HELD + 9] = held.rotation.reshape(-1)
        placement[rows.PLACEMENT_HELD + 9 : rows.PLACEMENT_GRAVITY] = held.translation
        placement.setflags(write=False)
        object.__setattr__(self, "placement", placement)
        object.__setattr__(self, "state", np.concatenate((self.q, self.dq, self.ddq)))

    def at_state(self, state: Array) -> ArmRobot:
        """This arm's robot at the kernel's state row `state` (q, dq, ddq: nq + 2 nv),
        everything else (and what is derived from it) carried over as it is: the fields are
        copied, not checked and derived again."""
        other = object.__new__(ArmRobot)
        fields = other.__dict__
        fields.update(self.__dict__)
        nq, nv = self.robot.nq, self.robot.nv
        fields["state"] = state
        fields["q"], fields["dq"], fields["ddq"] = state[:nq], state[nq : nq + nv], state[nq + nv :]
        return other


class TorqueMaps:
    """τ_k = bias[k] + matrix[k] · φ_k for K states of one model (arms of one request, or a
    plan's samples of one arm): φ_k the arm's wrench on the load, task axes, at the grapple
    origin [N; N m]. Views of the robot kernel's output rows (`robot_terms`).

    Attributes
    ----------
    bias
        τ₀ per state, (K, nv): the torques with no load — the robot's own dynamics and
        weight [N m or N].
    matrix
        A per state, (K, nv, 6) [m or 1].
    loaded
        τ per state at the wrenches the kernel was given, (K, nv) [N m or N].
    pose_errors
        Per state how far the held frame is from where the grasp puts it, (K, 2): position
        [m] and angle [rad].
    effort_rows, effort_rhs, kept
        The effort rows per state (K, 2 nv, 6), their right-hand sides (K, 2 nv) and the
        kept joints (K, nv) (`allocsvc.kernels.robot_rows.effort_rows_into`: the first 2m
        rows of a state are its m kept joints').
    uniform
        True when every state keeps the same joints.
    limit
        The effort limits per state (K, nv) [N m or N], +inf for an unbounded joint.
    """

    __slots__ = ("_layout", "_nv", "limit", "out", "uniform")

    def __init__(self, out: Array, nv: int, uniform: bool, limit: Array) -> None:
        self.out = out
        """The kernel's output rows (K, OUT_FIELDS): every attribute is a view of them."""
        self.uniform = uniform
        self.limit = limit
        self._nv = nv
        self._layout = _layout(nv)

    def _section(self, name: int) -> Array:
        return self.out[:, self._layout[name] : self._layout[name + 1]]

    @property
    def bias(self) -> Array:
        return self._section(rows.OUT_BIAS)

    @property
    def matrix(self) -> Array:
        return self._section(rows.OUT_MATRIX).reshape(-1, self._nv, 6)

    @property
    def loaded(self) -> Array:
        return self._section(rows.OUT_TORQUES)

    @property
    def effort_rows(self) -> Array:
        return self._section(rows.OUT_ROWS).reshape(-1, 2 * self._nv, 6)

    @property
    def effort_rhs(self) -> Array:
        return self._section(rows.OUT_RHS)

    @property
    def kept(self) -> NDArray[np.bool_]:
        return self._section(rows.OUT_KEPT) != 0.0

    @property
    def pose_errors(self) -> Array:
        return self._section(rows.OUT_POSE_ERROR)

    @property
    def ratios(self) -> Array:
        """The effort ratio at the wrenches the kernel was given, (K,): NO_RATIO for a robot
        with no finite effort limit."""
        return self.out[:, self._layout[rows.OUT_RATIO]]

    @property
    def checks(self) -> Array:
        """Per state (K, 4): the pose errors (position, angle), the effort ratio at the
        kernel's wrench and how many joints exceed their limit whatever the wrench."""
        at = self._layout[rows.OUT_POSE_ERROR]
        return self.out[:, at : at + 4]

    def torques(self, wrenches_on_load: Array) -> Array:
        """τ per state (K, nv) for the wrenches φ_k (K, 6), task axes, at the grapple, in one
        kernel call (`allocsvc.kernels.robot_rows.torques_at`)."""
        return self.torques_and_ratios(wrenches_on_load)[0]

    def torques_and_ratios(self, wrenches_on_load: Array) -> tuple[Array, Array]:
        """τ per state (K, nv) and the effort ratio per state (K; NO_RATIO without a finite
        limit) for the wrenches φ_k (K, 6), task axes, at the grapple: one kernel call
        (`allocsvc.kernels.robot_rows.torques_at`)."""
        return torques_and_ratios(self.out, self._nv, self.limit, wrenches_on_load)


def torques_and_ratios(
    out: Array, nv: int, limit: Array, wrenches_on_load: Array
) -> tuple[Array, Array]:
    """`TorqueMaps.torques_and_ratios` of the robot kernel's output rows `out` (K states of a
    model of nv velocities, effort limits (K, nv)), for a caller that holds the rows without a
    `TorqueMaps`."""
    count = out.shape[0]
    torques = np.empty((count, nv))
    ratios = np.empty(count)
    robot_kernels.kernel("torques_at", states=count)(
        out,
        np.ascontiguousarray(wrenches_on_load, dtype=float),
        np.ascontiguousarray(limit),
        torques,
        ratios,
    )
    return torques, ratios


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


def placement_rows(
    arms: Sequence[ArmRobot],
    grapple_rows: Array,
    gravity_in_task: Array,
    wrenches_on_load: Array | None = None,
) -> Array:
    """The robot kernel's placement rows (K, PLACEMENT_FIELDS) of one state per arm.

    Parameters
    ----------
    grapple_rows
        Each arm's grapple frame G_i in the task frame as a pose row (K, 12): R row-major,
        then the origin r_i [m].
    gravity_in_task
        g, task axes [m/s²].
    wrenches_on_load
        φ_i per arm (K, 6) [N; N m], for the torques the kernel computes beside the map;
        zero when not given.
    """
    placements = np.array([arm.placement for arm in arms])
    placements[:, rows.PLACEMENT_GRAPPLE : rows.PLACEMENT_HELD] = grapple_rows
    placements[:, rows.PLACEMENT_GRAVITY : rows.PLACEMENT_WRENCH] = gravity_in_task
    if wrenches_on_load is not None:
        placements[:, rows.PLACEMENT_WRENCH :] = wrenches_on_load
    return placements


def robot_maps(arm: ArmRobot, state: Array, placements: Array, effort_limit: Array) -> TorqueMaps:
    """τ₀, A, τ at the placements' wrenches, the pose error and the effort rows at K states of
    `arm`'s model holding `arm`'s frame: one call of the robot kernel
    (`allocsvc.kernels.robot_rows.robot_terms`).

    Parameters
    ----------
    state
        (K, nq + 2 nv): q, dq, ddq per state, C-contiguous.
    placements
        (K, PLACEMENT_FIELDS): per state the base, grapple and held-frame poses, gravity and
        the arm's wrench (`placement_rows`).
    effort_limit
        (K, nv) [N m or N], +inf for an unbounded joint.
    """
    count, nv = effort_limit.shape
    out = np.empty((count, _layout(nv)[rows.OUT_FIELDS]))
    uniform = robot_kernels.kernel("robot_terms", states=count)(
        *arm.robot.kernel_frame(arm.frame_id), state, placements, effort_limit, out
    )
    return TorqueMaps(out, nv, bool(uniform), effort_limit)


def torque_map(
    arm: ArmRobot,
    grapple_in_task: pin.SE3,
    gravity_in_task: Array,
    state: tuple[Array, Array, Array] | None = None,
) -> TorqueMap:
    """τ₀ and A_i of `arm`, the grapple frame G_i given in the task frame (its origin r_i is
    where φ_i acts) and g in task axes [m/s²]; at `state` (q, dq, ddq) in place of the arm's
    own when given."""
    if state is not None:
        arm = arm.at_state(np.concatenate([np.asarray(part, dtype=float) for part in state]))
    return TorqueMap(_one_state(arm, grapple_in_task, gravity_in_task, None))


def joint_torques(
    arm: ArmRobot, grapple_in_task: pin.SE3, gravity_in_task: Array, wrench_on_load: Array
) -> Array:
    """τ (nv) of `arm` at its own state for the wrench φ_i [N; N m] its hand applies to the
    load at G_i's origin (task axes): one kernel call."""
    shape, torques = _arm_out(arm.robot.nv)
    out = np.empty(shape)
    _arm_terms(arm, grapple_in_task, gravity_in_task, wrench_on_load, out)
    return out[0, torques]


def _one_state(
    arm: ArmRobot, grapple_in_task: pin.SE3, gravity_in_task: Array, wrench: Array | None
) -> TorqueMaps:
    """The kernel's terms of `arm` at its own state, as `TorqueMaps` of one state."""
    out = np.empty(_arm_out(arm.robot.nv)[0])
    uniform = _arm_terms(arm, grapple_in_task, gravity_in_task, wrench, out)
    return TorqueMaps(out, arm.robot.nv, uniform, arm.effort_limit[None])


def _arm_terms(
    arm: ArmRobot,
    grapple_in_task: pin.SE3,
    gravity_in_task: Array,
    wrench: Array | None,
    out: Array,
) -> bool:
    """The kernel's output row (`out`: 1 × OUT_FIELDS, `_arm_out`) of `arm` at its own state:
    one `arm_terms` call (its mount's placement row with the grapple, gravity and wrench
    filled in by the kernel); True when the row's kept joints are uniform (one state: always)."""
    robot = arm.robot
    uniform = robot_kernels.kernel("arm_terms")(
        *robot.kernel_frame(arm.frame_id), arm.state, arm.placement,
        np.ascontiguousarray(grapple_in_task.homogeneous), np.asarray(gravity_in_task, dtype=float),
        _NO_WRENCH if wrench is None else np.asarray(wrench, dtype=float), arm.effort_limit, out,
    )  # fmt: skip
    return bool(uniform)


@lru_cache(maxsize=64)
def _layout(nv: int) -> tuple[int, ...]:
    """`robot_rows.out_layout(nv)`, kept per nv."""
    return rows.out_layout(nv)


@lru_cache(maxsize=64)
def _arm_out(nv: int) -> tuple[tuple[int, int], slice]:
    """One arm's output row shape (1, OUT_FIELDS) and where it holds τ at the row's wrench
    (`OUT_TORQUES`), kept per nv: one lookup per `joint_torques` call."""
    layout = _layout(nv)
    torques = slice(layout[rows.OUT_TORQUES], layout[rows.OUT_TORQUES + 1])
    return (1, layout[rows.OUT_FIELDS]), torques


_NO_WRENCH = np.zeros(6)
_NO_WRENCH.setflags(write=False)


def torque_maps(
    arm: ArmRobot,
    path: tuple[Array, Array, Array],
    grapple_positions_in_task: Array,
    gravity_in_task: Array,
) -> TorqueMaps:
    """τ₀, A_i and the effort rows of `arm` at K states (a plan's samples) in one kernel call.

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
    state = np.concatenate((q, dq, ddq), axis=1)
    return robot_maps(arm, state, placements, np.broadcast_to(arm.effort_limit, dq.shape).copy())


def effort_ratio(torques: Array, effort_limit: Array) -> float | None:
    """max_j |τ_j| / limit_j over the joints with a finite limit; None if there is none."""
    return effort_ratios(np.asarray(torques, dtype=float)[None], effort_limit)[0]


def effort_ratios(torques: Array, effort_limit: Array) -> list[float | None]:
    """`effort_ratio` of each row of a (K, nv) torque array against the limits (nv), in one
    kernel call (`allocsvc.kernels.robot_rows.effort_ratio_of`, the one formula)."""
    count = len(torques)
    ratios = np.empty(count)
    robot_kernels.kernel("effort_ratios_of", states=count)(
        np.ascontiguousarray(torques, dtype=float),
        np.array(np.broadcast_to(effort_limit, torques.shape), dtype=float, order="C"),
        ratios,
    )
    return [None if ratio == rows.NO_RATIO else ratio for ratio in ratios.tolist()]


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
