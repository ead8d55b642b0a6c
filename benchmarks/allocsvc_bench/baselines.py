"""The straightforward implementations each fast path is compared with (same inputs, same φ)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from allocsvc.core.distribution import distribution_matrix
from allocsvc.core.grasp import grasp_matrix

Array = NDArray[np.float64]


def single_numpy_19b(pos: Array, com: Array, h: Array, cost: Array | None) -> Array:
    """φ = C⁻¹Bᵀ(BC⁻¹Bᵀ)⁻¹ h with full matrices (eq. 19b), shape (n, 6)."""
    b = grasp_matrix(pos, com)
    c = np.diag(cost.reshape(-1)) if cost is not None else np.eye(b.shape[1])
    return (distribution_matrix(b, c) @ h).reshape(-1, 6)


def batched_numpy_plain(pos: Array, com: Array, h: Array, cost: Array | None) -> Array:
    """Eq. 24b on stacks: B_i (K, n, 6, 6), M = Σ B_i W_i B_iᵀ, one stacked 6×6 solve, φ (K, n, 6).

    What one writes first in numpy: no structure exploited beyond the block-diagonal C.
    """
    k, n = pos.shape[:2]
    lever = pos - com[:, None, :]
    blocks = np.zeros((k, n, 6, 6))
    eye = np.arange(6)
    blocks[:, :, eye, eye] = 1.0
    x, y, z = lever[..., 0], lever[..., 1], lever[..., 2]
    blocks[..., 3, 1], blocks[..., 3, 2] = -z, y
    blocks[..., 4, 0], blocks[..., 4, 2] = z, -x
    blocks[..., 5, 0], blocks[..., 5, 1] = -y, x
    w = np.ones((k, n, 6)) if cost is None else 1.0 / cost
    wbt = w[..., :, None] * np.swapaxes(blocks, -1, -2)  # W_i B_iᵀ, (K, n, 6, 6)
    m = np.einsum("knij,knjl->kil", blocks, wbt)
    y_ = np.linalg.solve(m, h[..., None])[..., 0]
    return np.einsum("knij,kj->kni", wbt, y_)


def cvxpy_problem(n: int) -> tuple[Any, Any, Any, tuple[Any, Any]]:
    """A DPP-parameterised cvxpy problem min φᵀCφ s.t. Bφ = h (B, C diagonal, h parameters)."""
    import cvxpy as cp

    phi = cp.Variable(6 * n)
    b = cp.Parameter((6, 6 * n))
    w = cp.Parameter(6 * n, nonneg=True)  # sqrt of the cost diagonal
    h = cp.Parameter(6)
    problem = cp.Problem(cp.Minimize(cp.sum_squares(cp.multiply(w, phi))), [b @ phi == h])
    return problem, phi, b, (w, h)
