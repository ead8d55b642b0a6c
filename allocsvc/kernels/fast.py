"""In-process fast paths for one problem: arrays in, φ out, at the cost of a compiled call.

- `solve_one`: one problem with diagonal costs (eq. 24b through the 3×3 Schur complement), the
  same compiled per-problem routine as `allocsvc.kernels.batched` (its docstring says why numba),
  from `allocsvc.kernels._kernels` (this module imports numba when it is installed).
  No 6n × 6n matrix is formed; a call costs the numba dispatch and little math besides.
- `CachedDistribution`: same geometry and costs, new h (control loops): D (eq. 19b / 24b) is
  computed once by the reference numpy code, then every φ = D·h is one compiled 6n × 6 product.

Both take float64 arrays; other inputs are converted (a cost per array, on top). Without
numba they fall back to numpy (`solve_batch_numpy` for K = 1, `np.dot` for D·h) and agree with
the compiled paths to 1e-12 relative.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.distribution import distribution_blocks
from ..core.grasp import grasp_blocks
from .batched import HAVE_NUMBA, solve_batch_numpy

Array = NDArray[np.float64]

if HAVE_NUMBA:
    from ._kernels import matvec as _matvec
    from ._kernels import matvec_into as _matvec_into
    from ._kernels import one as _one
    from ._kernels import one_into as _one_into

_ONES: dict[int, Array] = {}
"""Stand-in cost arrays (n, 6) for identity costs: never read, they keep one compiled signature."""


_F64 = np.dtype(np.float64)


def _f64(value: Any) -> Array:
    # Identity checks (≈ 60 ns in all) instead of dtype equality (≈ 60 ns each).
    if type(value) is np.ndarray and value.dtype is _F64 and value.flags.c_contiguous:
        return value
    return np.ascontiguousarray(value, dtype=np.float64)


def _ones(n: int) -> Array:
    ones = _ONES.get(n)
    if ones is None:
        ones = _ONES[n] = np.ones((n, 6))
    return ones


def solve_one(
    grapple_positions: ArrayLike,
    com: ArrayLike,
    required_wrench: ArrayLike,
    cost_diagonal: ArrayLike | None = None,
) -> Array:
    """Optimal wrenches φ_i of one problem with diagonal costs (eq. 24b).

    Parameters
    ----------
    grapple_positions
        r_i, task frame [m], shape (n, 3).
    com
        r_c, task frame [m], shape (3,).
    required_wrench
        h = [force [N]; torque [N m]] at the CoM, task axes, shape (6,).
    cost_diagonal
        diag(C_i) in task axes, shape (n, 6), entries > 0 (not checked here: this is the hot
        path); None means C_i = I.

    Returns
    -------
    Array
        φ, shape (n, 6): arm on load at grapple origin, task axes [N, N m].
    """
    pos = _f64(grapple_positions)
    if not HAVE_NUMBA:
        return solve_one_with_residual(pos, com, required_wrench, cost_diagonal)[0]
    if cost_diagonal is None:
        return _one(pos, _f64(com), _f64(required_wrench), _ones(pos.shape[0]), False)  # type: ignore[no-any-return]
    return _one(pos, _f64(com), _f64(required_wrench), _f64(cost_diagonal), True)  # type: ignore[no-any-return]


def solve_one_with_residual(
    grapple_positions: ArrayLike,
    com: ArrayLike,
    required_wrench: ArrayLike,
    cost_diagonal: ArrayLike | None = None,
    out: Array | None = None,
) -> tuple[Array, float]:
    """`solve_one` plus the residual max|B·φ − h|, optionally into a preallocated `out` (n, 6)."""
    pos = _f64(grapple_positions)
    n = pos.shape[0]
    if out is None:
        out = np.empty((n, 6))
    if not HAVE_NUMBA:
        cost = None if cost_diagonal is None else _f64(cost_diagonal)[None]
        wrenches, residual = solve_batch_numpy(
            pos[None], _f64(com)[None], _f64(required_wrench)[None], cost
        )
        out[...] = wrenches[0]
        return out, float(residual[0])
    has_cost = cost_diagonal is not None
    cost_arg = _f64(cost_diagonal) if has_cost else _ones(n)
    value = _one_into(pos, _f64(com), _f64(required_wrench), cost_arg, has_cost, out)
    return out, float(value)


class CachedDistribution:
    """D for a fixed geometry and cost, so that each new h costs one 6n × 6 product.

    Parameters
    ----------
    grapple_positions
        r_i, task frame [m], shape (n, 3).
    com
        r_c, task frame [m], shape (3,).
    cost
        None (C_i = I), diagonals (n, 6), or full SPD blocks (n, 6, 6), task axes.

    Attributes
    ----------
    distribution
        D (eq. 19b / 24b), shape (6n, 6), C-contiguous; B·D = I.
    """

    def __init__(
        self, grapple_positions: ArrayLike, com: ArrayLike, cost: ArrayLike | None = None
    ) -> None:
        pos = _f64(grapple_positions)
        n = pos.shape[0]
        if cost is None:
            blocks = np.broadcast_to(np.eye(6), (n, 6, 6))
        else:
            c = _f64(cost)
            if c.shape == (n, 6):
                blocks = np.zeros((n, 6, 6))
                blocks[:, np.arange(6), np.arange(6)] = c
            elif c.shape == (n, 6, 6):
                blocks = c
            else:
                raise ValueError(f"cost must have shape (n, 6) or (n, 6, 6), not {c.shape}")
        d = distribution_blocks(grasp_blocks(pos, _f64(com)), blocks)
        self.n_arms = n
        self.distribution: Array = np.ascontiguousarray(d.reshape(6 * n, 6))

    def solve(self, required_wrench: ArrayLike, out: Array | None = None) -> Array:
        """φ = D·h, shape (n, 6) [N, N m]; into `out` (6n,) or (n, 6) if given (no allocation)."""
        h = _f64(required_wrench)
        if HAVE_NUMBA:
            if out is None:
                return _matvec(self.distribution, h)  # type: ignore[no-any-return]
            _matvec_into(self.distribution, h, out.reshape(-1))
            return out
        if out is None:
            return np.dot(self.distribution, h).reshape(self.n_arms, 6)
        np.dot(self.distribution, h, out=out.reshape(-1))
        return out


def warm_up() -> float:
    """Compile (or load from cache) the fast paths' kernels; seconds taken."""
    start = time.perf_counter()
    pos = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    com, h = np.zeros(3), np.ones(6)
    solve_one(pos, com, h)
    solve_one(pos, com, h, np.ones((2, 6)))
    solve_one_with_residual(pos, com, h)
    cached = CachedDistribution(pos, com)
    cached.solve(h)
    cached.solve(h, np.empty((2, 6)))
    return time.perf_counter() - start
