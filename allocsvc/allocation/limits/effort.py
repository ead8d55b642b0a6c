"""Joint effort limits as linear rows on an arm's wrench.

A robot's joint torques are affine in the wrench φ_i its hand applies to the load:
τ = τ₀ + A φ_i (`allocsvc.robots.torque_map`). The bound −limit ≤ τ ≤ limit is then two rows
per joint with a finite limit,

    A_j φ_i ≤ limit_j − τ₀_j       (``effort:<joint>:max``)
    −A_j φ_i ≤ limit_j + τ₀_j      (``effort:<joint>:min``)

each divided by ‖A_j‖, so that a row's slack is in newtons like the other limits' and the
tolerances mean the same. A joint the hand's wrench cannot move (A_j = 0, a gripper finger,
say) gives no row: nothing the allocation chooses changes its torque.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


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
    """

    bias: Array
    matrix: Array
    limit: Array
    joint_names: tuple[str, ...]

    _rows: tuple[Array, Array, tuple[str, ...]] | None = field(
        default=None, init=False, repr=False, compare=False
    )

    def rows(self) -> tuple[Array, Array, tuple[str, ...]]:
        """(rows on φ_i (m × 6), right-hand sides (m), names): the normalised rows above.

        Computed once per instance (the fast path and the solver both ask for them) and
        returned read-only."""
        if self._rows is None:
            object.__setattr__(self, "_rows", self._compute_rows())
        assert self._rows is not None
        return self._rows

    def _compute_rows(self) -> tuple[Array, Array, tuple[str, ...]]:
        norms = np.sqrt((self.matrix * self.matrix).sum(axis=1))
        kept = (self.limit < np.inf) & (norms > 0.0)
        if kept.all():  # the usual arm: every joint bounded and moved by the hand's wrench
            keep: Sequence[int] = range(len(norms))
            matrix, limit, bias, scale = self.matrix, self.limit, self.bias, norms
        else:
            keep = np.flatnonzero(kept).tolist()
            matrix, limit, bias, scale = (
                self.matrix[keep],
                self.limit[keep],
                self.bias[keep],
                norms[keep],
            )
        # Both halves over one stacked scale: (−a)/s is −(a/s) exactly, so the rows are the
        # same bits as dividing each half on its own.
        scale_twice = np.concatenate((scale, scale))
        rows = np.concatenate((matrix, -matrix)) / scale_twice[:, None]
        rhs = np.concatenate((limit - bias, limit + bias)) / scale_twice
        rows.setflags(write=False)
        rhs.setflags(write=False)
        return rows, rhs, _row_names(self.joint_names, tuple(keep))

    def fingerprint(self) -> bytes:
        """Bytes that identify these limits exactly (a cache key component)."""
        return b"|".join((self.bias.tobytes(), self.matrix.tobytes(), self.limit.tobytes()))


@lru_cache(maxsize=256)
def _row_names(joint_names: tuple[str, ...], keep: tuple[int, ...]) -> tuple[str, ...]:
    """The rows' labels: every kept joint's ``:max`` row, then its ``:min`` row (a robot's
    kept joints rarely change between requests, so the strings are built once)."""
    return tuple(f"effort:{joint_names[j]}:max" for j in keep) + tuple(
        f"effort:{joint_names[j]}:min" for j in keep
    )
