"""numba-compiled kernels of `allocsvc.kernels.batched` and `allocsvc.kernels.fast` (imports numba).

One routine solves one problem (eq. 24b through the 3×3 Schur complement; the math is in the
docstring of `allocsvc.kernels.batched`); the batch loops and the single-problem entry points call
it. Every function is compiled lazily on first call and cached on disk (``cache=True``).
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@numba.njit(cache=True, inline="always", nogil=True)
def solve_kernel(
    pos: Array, com: Array, h: Array, cost: Array, has_cost: bool, out: Array
) -> float:  # pragma: no cover - compiled
    """φ of one problem into `out` (n, 6); returns max|B·φ − h|.  Eq. 24b via the Schur form."""
    n = pos.shape[0]
    cx, cy, cz = com[0], com[1], com[2]
    a0 = a1 = a2 = 0.0
    # G = Σ Wf Xᵀ: only its six off-diagonal entries are non-zero.
    g01 = g02 = g10 = g12 = g20 = g21 = 0.0
    e00 = e11 = e22 = e01 = e02 = e12 = 0.0
    for i in range(n):
        x = pos[i, 0] - cx
        y = pos[i, 1] - cy
        z = pos[i, 2] - cz
        if has_cost:
            # W_i = C_i⁻¹, parked in `out` (overwritten by φ_i below): 6n divisions, not 12n.
            w0 = out[i, 0] = 1.0 / cost[i, 0]
            w1 = out[i, 1] = 1.0 / cost[i, 1]
            w2 = out[i, 2] = 1.0 / cost[i, 2]
            u0 = out[i, 3] = 1.0 / cost[i, 3]
            u1 = out[i, 4] = 1.0 / cost[i, 4]
            u2 = out[i, 5] = 1.0 / cost[i, 5]
        else:
            w0 = w1 = w2 = u0 = u1 = u2 = 1.0
        a0 += w0
        a1 += w1
        a2 += w2
        g01 += w0 * z
        g02 -= w0 * y
        g10 -= w1 * z
        g12 += w1 * x
        g20 += w2 * y
        g21 -= w2 * x
        e00 += w1 * z * z + w2 * y * y + u0
        e11 += w0 * z * z + w2 * x * x + u1
        e22 += w0 * y * y + w1 * x * x + u2
        e01 -= w2 * x * y
        e02 -= w1 * x * z
        e12 -= w0 * y * z
    ia0 = 1.0 / a0
    ia1 = 1.0 / a1
    ia2 = 1.0 / a2
    # S = E − Gᵀ A⁻¹ G, (Gᵀ A⁻¹ G)_jk = Σ_m G_mj G_mk / a_m.
    s00 = e00 - g10 * g10 * ia1 - g20 * g20 * ia2
    s11 = e11 - g01 * g01 * ia0 - g21 * g21 * ia2
    s22 = e22 - g02 * g02 * ia0 - g12 * g12 * ia1
    s01 = e01 - g20 * g21 * ia2
    s02 = e02 - g10 * g12 * ia1
    s12 = e12 - g01 * g02 * ia0
    hf0 = h[0] * ia0
    hf1 = h[1] * ia1
    hf2 = h[2] * ia2
    r0 = h[3] - g10 * hf1 - g20 * hf2
    r1 = h[4] - g01 * hf0 - g21 * hf2
    r2 = h[5] - g02 * hf0 - g12 * hf1
    # LDLᵀ of the 3×3 SPD S, then forward, diagonal and backward substitution.
    d0 = s00
    l10 = s01 / d0
    l20 = s02 / d0
    d1 = s11 - l10 * s01
    l21 = (s12 - l20 * s01) / d1
    d2 = s22 - l20 * s02 - l21 * l21 * d1
    z1 = r1 - l10 * r0
    z2 = r2 - l20 * r0 - l21 * z1
    yt2 = z2 / d2
    yt1 = z1 / d1 - l21 * yt2
    yt0 = r0 / d0 - l10 * yt1 - l20 * yt2
    yf0 = (h[0] - g01 * yt1 - g02 * yt2) * ia0
    yf1 = (h[1] - g10 * yt0 - g12 * yt2) * ia1
    yf2 = (h[2] - g20 * yt0 - g21 * yt1) * ia2
    nf0 = -h[0]
    nf1 = -h[1]
    nf2 = -h[2]
    nt0 = -h[3]
    nt1 = -h[4]
    nt2 = -h[5]
    for i in range(n):
        x = pos[i, 0] - cx
        y = pos[i, 1] - cy
        z = pos[i, 2] - cz
        if has_cost:
            w0 = out[i, 0]
            w1 = out[i, 1]
            w2 = out[i, 2]
            u0 = out[i, 3]
            u1 = out[i, 4]
            u2 = out[i, 5]
        else:
            w0 = w1 = w2 = u0 = u1 = u2 = 1.0
        # f_i = Wf (y_f + y_t × l_i), t_i = Wt y_t.
        f0 = w0 * (yf0 + yt1 * z - yt2 * y)
        f1 = w1 * (yf1 + yt2 * x - yt0 * z)
        f2 = w2 * (yf2 + yt0 * y - yt1 * x)
        t0 = u0 * yt0
        t1 = u1 * yt1
        t2 = u2 * yt2
        out[i, 0] = f0
        out[i, 1] = f1
        out[i, 2] = f2
        out[i, 3] = t0
        out[i, 4] = t1
        out[i, 5] = t2
        nf0 += f0
        nf1 += f1
        nf2 += f2
        nt0 += t0 + y * f2 - z * f1
        nt1 += t1 + z * f0 - x * f2
        nt2 += t2 + x * f1 - y * f0
    return max(abs(nf0), abs(nf1), abs(nf2), abs(nt0), abs(nt1), abs(nt2))


@numba.njit(cache=True, nogil=True)
def batch_serial(
    pos: Array, com: Array, h: Array, cost: Array, has_cost: bool, out: Array, residual: Array
) -> None:  # pragma: no cover - compiled
    """Every problem of the batch, one after the other."""
    for k in range(pos.shape[0]):
        residual[k] = solve_kernel(pos[k], com[k], h[k], cost[k], has_cost, out[k])


@numba.njit(cache=True, nogil=True, parallel=True)
def batch_parallel(
    pos: Array, com: Array, h: Array, cost: Array, has_cost: bool, out: Array, residual: Array
) -> None:  # pragma: no cover - compiled
    """Every problem of the batch, ``prange`` over the cores."""
    for k in numba.prange(pos.shape[0]):
        residual[k] = solve_kernel(pos[k], com[k], h[k], cost[k], has_cost, out[k])


@numba.njit(cache=True, nogil=True)
def one(pos: Array, com: Array, h: Array, cost: Array, has_cost: bool) -> Array:
    """φ (n, 6) of one problem, freshly allocated."""
    out = np.empty((pos.shape[0], 6))
    solve_kernel(pos, com, h, cost, has_cost, out)
    return out


@numba.njit(cache=True, nogil=True)
def one_into(pos: Array, com: Array, h: Array, cost: Array, has_cost: bool, out: Array) -> float:
    """φ of one problem into `out` (n, 6); returns the residual."""
    return solve_kernel(pos, com, h, cost, has_cost, out)  # type: ignore[no-any-return]


@numba.njit(cache=True, nogil=True)
def matvec_into(d: Array, h: Array, out: Array) -> None:
    """out = D·h for D (6n, 6)."""
    for i in range(d.shape[0]):
        s = 0.0
        for j in range(6):
            s += d[i, j] * h[j]
        out[i] = s


@numba.njit(cache=True, nogil=True)
def matvec(d: Array, h: Array) -> Array:
    """D·h as (n, 6) directly: a reshape in Python would cost as much as the product."""
    n = d.shape[0] // 6
    out = np.empty((n, 6))
    for i in range(n):
        for j in range(6):
            row = 6 * i + j
            s = 0.0
            for m in range(6):
                s += d[row, m] * h[m]
            out[i, j] = s
    return out
