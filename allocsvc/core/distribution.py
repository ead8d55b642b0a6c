"""Closed-form optimal force distribution φ* = D·h (eq. 19b) and its block form (eq. 24b)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import OutOfRange
from ..tolerances import ILL_CONDITIONED_THRESHOLD, REFINEMENT_STEPS, RELATIVE_RESIDUAL_THRESHOLD
from .problem import AllocationProblem

Array = NDArray[np.float64]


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

    The OCR of the paper shows "B⁻¹" for Bᵀ; docs/design.md §2 gives the corrected form.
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
        raise OutOfRange(
            "M = B C^-1 B^T is numerically singular: the lever arms or the costs are out of "
            "floating-point range",
            "distribution",
        ) from None
    if not (np.all(np.isfinite(d_blocks)) and np.all(np.isfinite(m))):
        raise OutOfRange(
            "the distribution D is not finite: the lever arms or the costs are out of "
            "floating-point range",
            "distribution",
        )
    return d_blocks, m


def scaled_condition_number(m: Array) -> float:
    """Condition number of S·M·S with S = diag(M)^-½ (see `ILL_CONDITIONED_THRESHOLD`).

    Raises
    ------
    OutOfRange
        If M is not finite, or numerically singular (the scaled matrix has an eigenvalue at or
        below round-off of the largest): then D = C⁻¹BᵀM⁻¹ has no correct digit to offer.
    """
    diagonal = np.diag(m)
    if not (np.all(np.isfinite(m)) and np.all(diagonal > 0.0)):
        raise OutOfRange(
            "M = B C^-1 B^T is not finite: the lever arms or the costs are out of "
            "floating-point range",
            "distribution",
        )
    s = 1.0 / np.sqrt(diagonal)
    try:
        eig = np.linalg.eigvalsh(m * s[:, None] * s[None, :])
    except np.linalg.LinAlgError:
        eig = np.zeros(1)
    if not (np.all(np.isfinite(eig)) and eig[0] > eig[-1] * np.finfo(float).eps):
        raise OutOfRange(
            "M = B C^-1 B^T is numerically singular: the lever arms or the costs span more "
            "than floating-point precision",
            "distribution",
        )
    return float(eig[-1] / eig[0])


def wrench_scale(h: Array, phi: Array | None = None) -> float:
    """max(max|h|, max|φ|) [N or N m], 1 when both are zero: the unit relative residuals use.

    No absolute floor: a residual of 1e-10 N is round-off on a 10 N task and a 100 % error on
    a 1e-10 N one.
    """
    scale = float(np.max(np.abs(h), initial=0.0))
    if phi is not None:
        scale = max(scale, float(np.max(np.abs(phi), initial=0.0)))
    return scale if scale > 0.0 else 1.0


def finite_cost(cost: float) -> float:
    """`cost` if finite.

    Raises
    ------
    OutOfRange
        If φᵀCφ overflows (the wrenches are finite but their cost is not representable).
    """
    if not math.isfinite(cost):  # math, not numpy: a ufunc on one float sets up an array call
        raise OutOfRange(
            "the cost phi^T C phi overflows the floating-point range: the required wrench and "
            "the costs are too large together; state them in other units",
            "cost",
        )
    return float(cost)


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
        raise OutOfRange("the wrenches overflow the floating-point range", "wrenches")
    residual = float(np.max(np.abs(net - h)))
    if residual > RELATIVE_RESIDUAL_THRESHOLD * wrench_scale(h, wrenches):
        # Ill-conditioned M: iterative refinement φ ← φ + D·(h − B·φ) recovers digits lost in
        # the solve; stays in h + null B since B·D = I up to the same round-off.
        for _ in range(REFINEMENT_STEPS):
            wrenches = wrenches + d_blocks @ (h - net)
            net = np.einsum("nij,nj->i", b_blocks, wrenches)
            residual = float(np.max(np.abs(net - h)))
    cost = finite_cost(float(np.einsum("ni,nij,nj->", wrenches, problem.cost_blocks, wrenches)))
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
    relative = residual / wrench_scale(h)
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
