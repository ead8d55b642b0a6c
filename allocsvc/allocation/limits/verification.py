"""What counts as satisfying a limit or Bφ = h, and the check every answer passes before leaving.

A solver's word is not enough: an answer is returned only after `check_answer` has measured its
limit slacks and its residual itself. All tolerances are relative to the problem's scale
s = max(max|h|, max|φ|) [N or N m] (1 when both are zero), so they mean the same for a 1 mN
and a 1 MN task: there is no absolute floor that would make them loose for small loads.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ...kernels.limit_rows import kernel as limit_kernel
from ...kernels.limit_rows import scale_of_arrays
from ...tolerances import (
    ACTIVE_TOLERANCE,
    FAST_PATH_TOLERANCE,
    LIMIT_TOLERANCE,
    RESIDUAL_TOLERANCE,
)
from .constraints import LimitConstraints

Array = NDArray[np.float64]


def scale_of(h: Array, phi: Array | None = None) -> float:
    """s = max(max|h|, max|φ|) [N or N m]; 1 when both are zero (nothing sets a unit then).

    The one rule, `allocsvc.kernels.limit_rows.scale_of_arrays` (which the compiled checks
    inline), on the flattened arrays.
    """
    flat_h = np.ravel(np.asarray(h, dtype=float))
    flat_phi = flat_h[:0] if phi is None else np.ravel(np.asarray(phi, dtype=float))
    return float(scale_of_arrays(flat_h, flat_phi))


@dataclass(frozen=True)
class Check:
    """The measured quality of one candidate answer.

    Attributes
    ----------
    violation
        Worst limit violation max(0, −slack) [N or N m].
    residual
        max|Bφ − h| [N or N m].
    limits_ok
        violation ≤ LIMIT_TOLERANCE · s.
    residual_ok
        residual ≤ RESIDUAL_TOLERANCE · scale_of(h).
    """

    violation: float
    residual: float
    limits_ok: bool
    residual_ok: bool

    @property
    def ok(self) -> bool:
        """Both the limits and B φ = h hold within tolerance."""
        return self.limits_ok and self.residual_ok

    def describe(self) -> str:
        """A short account for messages."""
        return f"limit violation {self.violation:.3g}, residual {self.residual:.3g}"


def check_answer(
    constraints: LimitConstraints, grasp: Array, h: Array, phi: Array, target: Array | None = None
) -> Check:
    """Measure φ against the limits and against B φ = target (target defaults to h).

    Parameters
    ----------
    constraints
        The limits.
    grasp
        B, shape (6, 6n).
    h
        Required wrench [N, N m] (sets the scale).
    phi
        The candidate, shape (6n,).
    target
        The net wrench φ must produce; h unless a least-squares answer is checked.
    """
    if not np.all(np.isfinite(phi)):
        return Check(float("inf"), float("inf"), False, False)
    violation = constraints.max_violation(phi)
    goal = h if target is None else target
    residual = float(np.abs(grasp @ phi - goal).max())
    return Check(
        violation=violation,
        residual=residual,
        limits_ok=violation <= LIMIT_TOLERANCE * scale_of(h, phi),
        residual_ok=residual <= RESIDUAL_TOLERANCE * scale_of(h),
    )


class FastPath(NamedTuple):
    """The closed form's standing against the limits when it satisfies every one of them."""

    slacks: Array
    """Every slack at φ, rows then cones [N or N m] (`LimitConstraints.all_slacks`)."""
    active: tuple[tuple[str, ...], ...]
    """Per arm the limits whose slack is within ACTIVE_TOLERANCE · s."""


def fast_path(constraints: LimitConstraints, phi: Array, h: Array) -> FastPath | None:
    """The fast path's test (`allocate_with_limits`, step 1) on the closed form φ: its slacks and
    active limits when φ satisfies every limit within FAST_PATH_TOLERANCE · s (it is then the
    constrained optimum: it minimises the cost over the larger set B φ = h), None when it
    breaks one. s = `scale_of(h, φ)`.

    One compiled call over the packed rows and cones (`allocsvc.kernels.limit_rows`
    `limit_standing`: the slacks, s, the verdict and the active limits), with no
    `AllocationProblem`: the codec calls it on the request kernel's φ before building one, and
    any row block that enters `LimitConstraints` (bounds, friction, surface, effort rows) is
    checked by it. φ: float64, size 6n, task axes; h: the required wrench [N, N m].
    """
    size = constraints.arm_rows.shape[0] + constraints.cone_bounds.shape[0]
    slacks = np.empty(size)
    active = np.empty(size, dtype=np.int64)
    _, count = limit_kernel("limit_standing")(
        constraints.arm_rows,
        constraints.g,
        constraints.row_arm,
        constraints.cone_matrices,
        constraints.cone_parts,
        constraints.cone_directions,
        constraints.cone_bounds,
        constraints.cone_arm,
        np.ascontiguousarray(phi, dtype=float),
        np.ascontiguousarray(h, dtype=float),
        FAST_PATH_TOLERANCE,
        ACTIVE_TOLERANCE,
        slacks,
        active,
    )
    if count < 0:
        return None
    return FastPath(slacks, constraints.names_at(active[:count].tolist()))
