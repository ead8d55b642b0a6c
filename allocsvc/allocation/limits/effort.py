"""Joint effort limits as linear rows on an arm's wrench.

A robot's joint torques are affine in the wrench φ_i its hand applies to the load:
τ = τ₀ + A φ_i (`allocsvc.robots.robot_maps`). The bound −limit ≤ τ ≤ limit is then two rows
per joint with a finite limit,

    A_j φ_i ≤ limit_j − τ₀_j       (``effort:<joint>:max``)
    −A_j φ_i ≤ limit_j + τ₀_j      (``effort:<joint>:min``)

each divided by ‖A_j‖, so that a row's slack is in newtons like the other limits' and the
tolerances mean the same. A joint the hand's wrench cannot move (A_j = 0, a gripper finger,
say) gives no row: nothing the allocation chooses changes its torque. The rows of K states
come from one call of the robot kernel (`allocsvc.kernels.robot_rows.effort_rows`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...kernels import robot_kernels

Array = NDArray[np.float64]


def frozen_copy(values: ArrayLike) -> Array:
    """A read-only float64 copy of `values`: limits hold these, since what they compute once
    (their rows, a fingerprint that keys the stream cache) must not change under them."""
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class EffortLimits:
    """|τ_j| ≤ limit_j with τ = bias + matrix · φ_i (φ_i in task axes, at the grapple origin).

    Attributes
    ----------
    bias
        τ₀ (nv) [N m or N].
    matrix
        A (nv × 6) [m or 1].
    limit
        Bounds (nv), +inf for an unbounded joint [N m or N].
    joint_names
        One per velocity coordinate: the rows' labels name them.

    The arrays are held as read-only float64 copies of what was given: the rows are computed
    once, and an arm's limits key the stream cache by these arrays' bytes, so an array edited
    in place later would leave both serving the old limits.
    """

    bias: Array
    matrix: Array
    limit: Array
    joint_names: tuple[str, ...]

    _rows: tuple[Array, Array, tuple[str, ...]] | None = field(
        default=None, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        for name in ("bias", "matrix", "limit"):
            object.__setattr__(self, name, frozen_copy(getattr(self, name)))

    def rows(self) -> tuple[Array, Array, tuple[str, ...]]:
        """(rows on φ_i (m × 6), right-hand sides (m), names): the normalised rows above.

        Computed once per instance (the fast path and the solver both ask for them) and
        returned read-only."""
        if self._rows is None:
            object.__setattr__(self, "_rows", self._compute_rows())
        assert self._rows is not None
        return self._rows

    def _compute_rows(self) -> tuple[Array, Array, tuple[str, ...]]:
        stacked = stacked_effort_rows(
            self.bias[None], self.matrix[None], self.limit, self.joint_names, uniform=False
        )
        assert stacked is not None  # one state: always uniform
        rows, rhs, names = stacked
        rows, rhs = rows[0], rhs[0]
        rows.setflags(write=False)
        rhs.setflags(write=False)
        return rows, rhs, names

    def fingerprint(self) -> bytes:
        """Bytes that identify these limits exactly (a cache key component)."""
        return b"|".join((self.bias.tobytes(), self.matrix.tobytes(), self.limit.tobytes()))


def stacked_effort_rows(
    bias: Array, matrix: Array, limit: Array, joint_names: tuple[str, ...], uniform: bool = True
) -> tuple[Array, Array, tuple[str, ...]] | None:
    """The normalised rows of the module docstring at K states of one arm at once.

    Parameters
    ----------
    bias, matrix
        τ₀ (K, nv) and A (K, nv, 6) per state.
    limit
        Bounds (nv), or per state (K, nv); +inf for an unbounded joint.
    joint_names
        One per velocity coordinate (the same for every state: one robot, or arms of one model).
    uniform
        Check that every state keeps the same joints (a joint the hand's wrench moves at one
        state and not at another, through a singularity, makes the blocks differ in size).

    Returns
    -------
    rows (K, 2m, 6), rhs (K, 2m) and the m kept joints' row names; None when the kept joints
    differ between states (then each state's `EffortLimits` builds its own).
    """
    count, nv = bias.shape
    limits = np.broadcast_to(limit, (count, nv)) if limit.ndim == 1 else limit
    rows = np.empty((count, 12 * nv))
    rhs = np.empty((count, 2 * nv))
    kept = np.empty((count, nv))
    same = robot_kernels.kernel("effort_rows", states=count)(
        np.ascontiguousarray(bias, dtype=float),
        np.ascontiguousarray(matrix, dtype=float).reshape(count, 6 * nv),
        np.array(limits, dtype=float, order="C"),  # a copy: a broadcast view is read-only
        rows,
        rhs,
        kept,
    )
    if uniform and not same:
        return None
    return packed_effort_rows(rows.reshape(count, 2 * nv, 6), rhs, kept[0] != 0.0, joint_names)


def packed_effort_rows(
    rows: Array, rhs: Array, kept: NDArray[np.bool_], joint_names: tuple[str, ...]
) -> tuple[Array, Array, tuple[str, ...]]:
    """The robot kernel's effort rows of K states that keep the same joints `kept` (nv) as
    (rows (K, 2m, 6), rhs (K, 2m), the m kept joints' row names)."""
    nv = kept.shape[0]
    if kept.all():  # the usual arm: every joint bounded and moved by the hand's wrench
        return rows, rhs, effort_row_names(joint_names, tuple(range(nv)))
    keep = tuple(np.flatnonzero(kept).tolist())
    return rows[:, : 2 * len(keep)], rhs[:, : 2 * len(keep)], effort_row_names(joint_names, keep)


def effort_limits_along(
    bias: Array,
    matrix: Array,
    limit: Array,
    joint_names: tuple[str, ...],
    stacked: tuple[Array, Array, tuple[str, ...]] | None = None,
) -> list[EffortLimits]:
    """`EffortLimits` at each of K states (a plan's samples of one arm, or a solve's arms of one
    model; `limit` (nv) or (K, nv)), their rows made in one `stacked_effort_rows` pass when
    every state keeps the same joints, or given as `stacked` (`packed_effort_rows` of the robot
    kernel's output, which made them beside the torque maps)."""
    limits = [limit] * len(bias) if limit.ndim == 1 else list(limit)
    efforts = [EffortLimits(bias[k], matrix[k], limits[k], joint_names) for k in range(len(bias))]
    if stacked is None:
        stacked = stacked_effort_rows(bias, matrix, limit, joint_names)
    if stacked is not None:
        rows, rhs, names = stacked
        rows.setflags(write=False)
        rhs.setflags(write=False)
        for k, effort in enumerate(efforts):
            object.__setattr__(effort, "_rows", (rows[k], rhs[k], names))
    return efforts


@lru_cache(maxsize=256)
def effort_row_names(joint_names: tuple[str, ...], keep: tuple[int, ...]) -> tuple[str, ...]:
    """The rows' labels: every kept joint's ``:max`` row, then its ``:min`` row (a robot's
    kept joints rarely change between requests, so the strings are built once)."""
    return tuple(f"effort:{joint_names[j]}:max" for j in keep) + tuple(
        f"effort:{joint_names[j]}:min" for j in keep
    )
