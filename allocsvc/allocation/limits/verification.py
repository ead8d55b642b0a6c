"""What counts as satisfying a limit or Bφ = h, and the check every answer passes before leaving.

A solver's word is not enough: an answer is returned only after `check_answer` has measured its
limit slacks and its residual itself. All tolerances are relative to the problem's scale
s = max(max|h|, max|φ|) [N or N m] (1 when both are zero), so they mean the same for a 1 mN
and a 1 MN task: there is no absolute floor that would make them loose for small loads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .constraints import LimitConstraints

Array = NDArray[np.float64]

LIMIT_TOLERANCE = 1e-7
"""Largest limit violation an answer may have, relative to s.

Active-set solvers (daqp, quadprog) meet limits to ≈ 1e-14 s; Clarabel at tol 1e-10 to ≈ 1e-11 s
(measured on the random problems of tests/limits). 1e-7 leaves three decades of margin and is
what the tests check cone and bound margins against.
"""

RESIDUAL_TOLERANCE = 1e-7
"""Largest max|Bφ − h| an answer may have, relative to max(1, max|h|) — also the infeasibility
threshold: when the closest achievable net wrench misses h by more than this, the problem is
infeasible. The same number on both sides, so "feasible" and "answerable" coincide."""

ACTIVE_TOLERANCE = 1e-6
"""A limit whose slack is at most this (relative to s) is reported active.

Interior-point answers leave active slacks at ≈ 1e-9 s; inactive limits that close are rare and
harmless to report (they are active to within a micro-newton per newton).
"""

FAST_PATH_TOLERANCE = 1e-10
"""The closed form φ* is taken as the constrained optimum when no limit is violated by more than
this (relative to s): φ* is exact to round-off, so a violation below any solver's accuracy is
round-off of a limit that φ* touches, and φ* is then more accurate than a solver's answer."""

POLISH_THRESHOLD = 1e-12
"""Residuals above this (relative) are polished by φ ← φ + D(h − Bφ) before the check."""


def scale_of(h: Array, phi: Array | None = None) -> float:
    """s = max(max|h|, max|φ|) [N or N m]; 1 when both are zero (nothing sets a unit then)."""
    # ndarray.max() rather than np.max(): this runs several times per request.
    s = float(np.abs(h).max()) if h.size else 0.0
    if phi is not None and phi.size:
        s = max(s, float(np.abs(phi).max()))
    return s if s > 0.0 else 1.0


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
