"""Closed-form optimal force distribution φ* = D·h (eq. 19b) and its block form (eq. 24b)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import SolverFailed
from .problem import AllocationProblem

Array = NDArray[np.float64]

ILL_CONDITIONED_THRESHOLD = 1e10
"""Condition number of the Jacobi-scaled M = B C⁻¹ Bᵀ above which a reply carries a warning.

Jacobi scaling (M → S M S with S = diag(M)^-½) makes the figure independent of units and of the
size of lever arms, so it measures the geometry and the cost ratios, not the choice of metres.
"""

RELATIVE_RESIDUAL_THRESHOLD = 1e-9
"""max|B·φ − h| / max(1, max|h|) above which the answer is flagged as inaccurate."""


REFINEMENT_STEPS = 2
"""Iterative-refinement steps applied when the first residual is too large."""


@dataclass(frozen=True)
class Diagnostic:
    """A warning attached to an answer (wire: ``warnings[]``)."""

    code: str
    message: str
    condition_number: float | None = None


@dataclass(frozen=True)
class ClosedFormAllocation:
    """The closed-form answer.

    Attributes
    ----------
    wrenches
        φ_i = [f_i; t_i] per arm, applied by arm i to the load at grapple origin i, task axes,
        shape (n, 6) [N], [N m].
    distribution_blocks
        D_i, shape (n, 6, 6); D = col_i(D_i) is the 6n × 6 right inverse of B.
    cost
        φᵀCφ.
    residual
        max|B·φ − h| [N or N m].
    condition_number
        Condition number of the Jacobi-scaled M = Σ B_i C_i⁻¹ B_iᵀ.
    """

    wrenches: Array
    distribution_blocks: Array
    cost: float
    residual: float
    condition_number: float
    diagnostics: tuple[Diagnostic, ...] = field(default=())

    @property
    def phi(self) -> Array:
        """φ stacked, shape (6n,)."""
        return self.wrenches.reshape(-1)

    @property
    def distribution(self) -> Array:
        """D, shape (6n, 6)."""
        return self.distribution_blocks.reshape(-1, 6)


def distribution_matrix(grasp: ArrayLike, cost: ArrayLike) -> Array:
    """D = C⁻¹ Bᵀ (B C⁻¹ Bᵀ)⁻¹ for any SPD 6n × 6n cost C (eq. 19b), shape (6n, 6).

    The OCR of the paper shows "B⁻¹" for Bᵀ; DESIGN.md §2 gives the corrected form.
    """
    b = np.asarray(grasp, dtype=float)
    c = np.asarray(cost, dtype=float)
    cinv_bt = np.linalg.solve(c, b.T)
    return np.asarray(np.linalg.solve((b @ cinv_bt).T, cinv_bt.T).T, dtype=float)


def distribution_blocks(grasp_blocks: ArrayLike, cost_blocks: ArrayLike) -> Array:
    """D_i = C_i⁻¹ B_iᵀ M⁻¹ with M = Σ_j B_j C_j⁻¹ B_jᵀ (eq. 24b), shape (n, 6, 6).

    n independent 6 × 6 solves plus one 6 × 6 inverse: the cheap form for block-diagonal C.
    """
    blocks, _ = _blocks_and_m(np.asarray(grasp_blocks, float), np.asarray(cost_blocks, float))
    return blocks


def _blocks_and_m(grasp_blocks: Array, cost_blocks: Array) -> tuple[Array, Array]:
    try:
        with np.errstate(all="ignore"):
            cinv_bt = np.linalg.solve(cost_blocks, np.swapaxes(grasp_blocks, 1, 2))
            m = np.einsum("nij,njk->ik", grasp_blocks, cinv_bt)
            m = 0.5 * (m + m.T)
            # D_i = X_i M⁻¹ <=> M D_iᵀ = X_iᵀ (M symmetric): one factorisation, n right-hand sides.
            d_blocks = np.swapaxes(np.linalg.solve(m, np.swapaxes(cinv_bt, 1, 2)), 1, 2)
    except np.linalg.LinAlgError:
        raise SolverFailed(
            "closed form: M = B C^-1 B^T is numerically singular (costs or lever arms out of "
            "floating-point range)"
        ) from None
    if not np.all(np.isfinite(d_blocks)):
        raise SolverFailed(
            "closed form: the distribution D is not finite (costs or lever arms out of "
            "floating-point range)"
        )
    return d_blocks, m


def scaled_condition_number(m: Array) -> float:
    """Condition number of S·M·S with S = diag(M)^-½ (see `ILL_CONDITIONED_THRESHOLD`)."""
    s = 1.0 / np.sqrt(np.diag(m))
    eig = np.linalg.eigvalsh(m * s[:, None] * s[None, :])
    return float(eig[-1] / eig[0]) if eig[0] > 0 else float("inf")


def solve_closed_form(problem: AllocationProblem) -> ClosedFormAllocation:
    """Optimal φ for B·φ = h, min φᵀCφ (eq. 19b/24b), plus a commanded squeeze if given.

    With an internal wrench φ_int the answer is φ = φ_int + D·(h − B·φ_int)
    = D·h + (I − D·B)·φ_int: the same net wrench h plus the part of φ_int in null B.
    """
    b_blocks = problem.grasp_blocks
    d_blocks, m = _blocks_and_m(b_blocks, problem.cost_blocks)
    h = problem.required_wrench
    if problem.internal_wrench is None:
        wrenches = d_blocks @ h
    else:
        squeeze = problem.internal_wrench.reshape(-1, 6)
        wrenches = squeeze + d_blocks @ (h - np.einsum("nij,nj->i", b_blocks, squeeze))
    net = np.einsum("nij,nj->i", b_blocks, wrenches)
    if not (np.all(np.isfinite(wrenches)) and np.all(np.isfinite(net))):
        raise SolverFailed("closed form: wrenches overflow the floating-point range")
    residual = float(np.max(np.abs(net - h)))
    if residual > RELATIVE_RESIDUAL_THRESHOLD * max(1.0, float(np.max(np.abs(h)))):
        # Ill-conditioned M: iterative refinement φ ← φ + D·(h − B·φ) recovers digits lost in
        # the solve; stays in h + null B since B·D = I up to the same round-off.
        for _ in range(REFINEMENT_STEPS):
            wrenches = wrenches + d_blocks @ (h - net)
            net = np.einsum("nij,nj->i", b_blocks, wrenches)
            residual = float(np.max(np.abs(net - h)))
    cost = float(np.einsum("ni,nij,nj->", wrenches, problem.cost_blocks, wrenches))
    cond = scaled_condition_number(m)
    return ClosedFormAllocation(
        wrenches=wrenches,
        distribution_blocks=d_blocks,
        cost=cost,
        residual=residual,
        condition_number=cond,
        diagnostics=accuracy_diagnostics(residual, h, cond),
    )


def accuracy_diagnostics(
    residual: float, h: Array, condition_number: float
) -> tuple[Diagnostic, ...]:
    """Warnings owed to an answer: ill-conditioning, or a residual too large for its h."""
    relative = residual / max(1.0, float(np.max(np.abs(h))))
    if condition_number > ILL_CONDITIONED_THRESHOLD or relative > RELATIVE_RESIDUAL_THRESHOLD:
        return (
            Diagnostic(
                "ill_conditioned",
                f"M = B C^-1 B^T is ill-conditioned (scaled condition number "
                f"{condition_number:.3g}); relative residual {relative:.3g}",
                condition_number,
            ),
        )
    return ()
