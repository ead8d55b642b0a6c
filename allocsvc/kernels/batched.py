"""Batched closed-form force distribution for diagonal costs (eq. 24b), K problems at once.

Inputs are columnar (docs/design.md §4): grapple positions r_i (K, n, 3) and CoM r_c (K, 3) in task
coordinates [m], required wrenches h (K, 6) [N, N m] at the CoM in task axes, and optionally the
cost diagonals (K, n, 6) in task axes (identity when omitted). Output: φ (K, n, 6) — the wrench
each arm applies to the load at its grapple origin, task axes — and residual max|B·φ − h| (K,).

The math: W_i = C_i⁻¹ = diag(Wf_i, Wt_i), X_i = X(r_i − r_c), and

    M = Σ B_i W_i B_iᵀ = [[A, G], [Gᵀ, E]],   A = Σ Wf_i (diagonal),   G = Σ Wf_i X_iᵀ,
                                               E = Σ (X_i Wf_i X_iᵀ + Wt_i).

M y = h is solved through the 3×3 Schur complement S = E − Gᵀ A⁻¹ G (SPD, LDLᵀ without square
roots): S y_t = h_t − Gᵀ A⁻¹ h_f, y_f = A⁻¹ (h_f − G y_t). Then φ_i = W_i B_iᵀ y (eq. 24b), i.e.
f_i = Wf_i (y_f + y_t × (r_i − r_c)), t_i = Wt_i y_t. About 60 n + 80 flops and three divisions
per problem, no 6×6 factorisation and no temporaries.

Kernel technology — why numba. The kernel is a short scalar loop per problem; the work is
memory- and latency-bound, not BLAS-shaped. Measured on the 2-core target (docs/performance.md,
`allocsvc bench`):

- plain batched numpy (stacked 6×6 `np.linalg.solve`, einsum) reaches ≈ 0.5 M problems/s: the
  per-call overhead of gufuncs on 6×6 stacks and the (K, n, 6, 6) temporaries dominate;
- structure-exploiting numpy (this module's `solve_batch_numpy`: the same Schur formulas on
  struct-of-arrays columns) reaches a few M/s — every formula line is a full pass over memory;
- a compiled per-problem loop keeps everything in registers and makes one pass: numba with
  ``parallel=True`` (``prange`` over the 2 cores) and ``cache=True`` gives tens of M/s.

numba is a PyPI wheel (no compiler, no build step in CI), where a Rust/C extension would need one
for every platform for at best the same loop. Its cost is JIT compile time on the first call of a
fresh cache (seconds) and, in every new process, a fraction of a second to import numba and load the
cached machine code (``cache=True`` keeps it beside `allocsvc.kernels._kernels`, or in numba's user
cache dir when that is read-only); `allocsvc bench` reports both figures. So numba is imported
lazily (this module needs only numpy), and a process that solves one batch and exits (the CLI:
``engine="auto-process"``) uses the numpy fallback below `NUMBA_MIN_PROBLEMS_PER_PROCESS` problems,
where it finishes first. When numba is missing, or ``ALLOCSVC_NO_NUMBA=1`` is set, everything falls
back to `solve_batch_numpy`, which agrees with the kernel to 1e-12 relative (tests/perf; in practice
bit for bit: the same formulas in the same order).
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

PARALLEL_MIN_PROBLEMS = 2048
"""Below this many problems the serial kernel wins: starting the worker threads costs more than
they save (docs/performance.md)."""

DEFAULT_CHUNK = 1 << 18
"""Problems per chunk when a caller streams a batch (progress bars, bounded peak memory)."""

NUMPY_CHUNK = 1 << 13
"""Problems per chunk of the numpy fallback: its ≈ (40 + 9n) temporary columns and transposed
blocks stay in cache (n = 2, measured: 2¹² ≈ 4 % and 2¹⁴ ≈ 80 % slower)."""

HAVE_NUMBA = not os.environ.get("ALLOCSVC_NO_NUMBA") and (
    importlib.util.find_spec("numba") is not None
)
"""numba is installed and not disabled by ``ALLOCSVC_NO_NUMBA=1``; it is imported lazily."""

NUMBA_MIN_PROBLEMS_PER_PROCESS = 5_000_000
"""Below this many problems a *fresh process* is done sooner with the numpy fallback.

Importing numba and loading the cached kernels costs a fraction of a second per process (more
on a loaded machine), against a small cost per problem of the CLI's numpy fallback, forked
over both cores (`allocsvc.cli.columnar`); figures in docs/performance.md.
End to end (`allocsvc solve IN.npz`, n = 2, 2 cores) numpy was faster at 4·10⁶ problems and
numba at 8·10⁶: `engine="auto-process"` (the CLI's) picks numpy below this crossover.
"""


def kernels() -> Any:
    """The compiled kernels' module (`allocsvc.kernels._kernels`), imported on first use."""
    from . import _kernels

    return _kernels


# --------------------------------------------------------------------------------------------
# Pure-numpy fallback: the same formulas on struct-of-arrays columns, chunked.
# --------------------------------------------------------------------------------------------


def _numpy_chunk(pos: Array, com: Array, h: Array, cost: Array | None, out: Array) -> Array:
    """Eq. 24b via the Schur form for a chunk; writes `out` (k, n, 6), returns residual (k,).

    The kernel's formulas line by line, on columns of length k (one Python loop over the arms),
    so every operation is a long 1-D ufunc call instead of a reduction over a tiny axis. The
    columns are rows of transposed copies — levers (3n, k), weights (6n, k), h (6, k), φ
    (6n, k) — made and undone in one pass each: read in place, every column of a (k, n, 6)
    array is a stride-96-byte pass over the whole chunk (≈ 15 % slower in all).
    """
    k, n = pos.shape[:2]
    lever_rows = (pos - com[:, None, :]).reshape(k, 3 * n).T.copy()
    levers = [tuple(lever_rows[3 * i : 3 * i + 3]) for i in range(n)]
    one = np.ones(k)
    if cost is None:
        weights = [(one,) * 6] * n
    else:
        weight_rows = (1.0 / cost).reshape(k, 6 * n).T.copy()
        weights = [tuple(weight_rows[6 * i : 6 * i + 6]) for i in range(n)]
    h0, h1, h2, h3, h4, h5 = h.T.copy()
    a0 = a1 = a2 = g01 = g02 = g10 = g12 = g20 = g21 = 0.0 * one
    e00 = e11 = e22 = e01 = e02 = e12 = 0.0 * one
    for (x, y, z), (w0, w1, w2, u0, u1, u2) in zip(levers, weights, strict=True):
        a0, a1, a2 = a0 + w0, a1 + w1, a2 + w2
        g01, g02 = g01 + w0 * z, g02 - w0 * y
        g10, g12 = g10 - w1 * z, g12 + w1 * x
        g20, g21 = g20 + w2 * y, g21 - w2 * x
        e00 = e00 + (w1 * z * z + w2 * y * y + u0)
        e11 = e11 + (w0 * z * z + w2 * x * x + u1)
        e22 = e22 + (w0 * y * y + w1 * x * x + u2)
        e01, e02, e12 = e01 - w2 * x * y, e02 - w1 * x * z, e12 - w0 * y * z
    ia0, ia1, ia2 = 1.0 / a0, 1.0 / a1, 1.0 / a2
    s00 = e00 - g10 * g10 * ia1 - g20 * g20 * ia2
    s11 = e11 - g01 * g01 * ia0 - g21 * g21 * ia2
    s22 = e22 - g02 * g02 * ia0 - g12 * g12 * ia1
    s01 = e01 - g20 * g21 * ia2
    s02 = e02 - g10 * g12 * ia1
    s12 = e12 - g01 * g02 * ia0
    hf0, hf1, hf2 = h0 * ia0, h1 * ia1, h2 * ia2
    r0 = h3 - g10 * hf1 - g20 * hf2
    r1 = h4 - g01 * hf0 - g21 * hf2
    r2 = h5 - g02 * hf0 - g12 * hf1
    l10, l20 = s01 / s00, s02 / s00
    d1 = s11 - l10 * s01
    l21 = (s12 - l20 * s01) / d1
    d2 = s22 - l20 * s02 - l21 * l21 * d1
    z1 = r1 - l10 * r0
    yt2 = (r2 - l20 * r0 - l21 * z1) / d2
    yt1 = z1 / d1 - l21 * yt2
    yt0 = r0 / s00 - l10 * yt1 - l20 * yt2
    yf0 = (h0 - g01 * yt1 - g02 * yt2) * ia0
    yf1 = (h1 - g10 * yt0 - g12 * yt2) * ia1
    yf2 = (h2 - g20 * yt0 - g21 * yt1) * ia2
    nf0, nf1, nf2 = -h0, -h1, -h2
    nt0, nt1, nt2 = -h3, -h4, -h5
    phi_rows = np.empty((6 * n, k))
    for i, ((x, y, z), (w0, w1, w2, u0, u1, u2)) in enumerate(zip(levers, weights, strict=True)):
        f0 = w0 * (yf0 + yt1 * z - yt2 * y)
        f1 = w1 * (yf1 + yt2 * x - yt0 * z)
        f2 = w2 * (yf2 + yt0 * y - yt1 * x)
        t0, t1, t2 = u0 * yt0, u1 * yt1, u2 * yt2
        for j, value in enumerate((f0, f1, f2, t0, t1, t2)):
            phi_rows[6 * i + j] = value
        nf0, nf1, nf2 = nf0 + f0, nf1 + f1, nf2 + f2
        nt0 = nt0 + (t0 + y * f2 - z * f1)
        nt1 = nt1 + (t1 + z * f0 - x * f2)
        nt2 = nt2 + (t2 + x * f1 - y * f0)
    out.reshape(k, 6 * n)[...] = phi_rows.T
    return np.asarray(
        np.maximum.reduce([np.abs(v) for v in (nf0, nf1, nf2, nt0, nt1, nt2)]), dtype=float
    )


# --------------------------------------------------------------------------------------------
# Public API.
# --------------------------------------------------------------------------------------------


def check_batch(
    grapple_positions: ArrayLike,
    com: ArrayLike,
    required_wrench: ArrayLike,
    cost_diagonal: ArrayLike | None = None,
    *,
    check_costs: bool = True,
) -> tuple[Array, Array, Array, Array | None]:
    """The four arrays as C-contiguous float64 with consistent shapes.

    Copies only what is not already float64 and C-contiguous, so a conforming input costs no
    extra memory. With ``check_costs=False`` the cost entries are not checked (one pass over the
    costs spared): for a caller that solves the batch in
    slices through `solve_batch`, which checks each slice.

    Raises
    ------
    ValueError
        Naming the array whose shape is wrong, or the cost diagonal if an entry is not > 0.
    """
    pos = np.ascontiguousarray(grapple_positions, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[2] != 3 or pos.shape[1] < 1:
        raise ValueError(
            f"grapple_positions must have shape (K, n, 3) with n >= 1, not {pos.shape}"
        )
    k, n = pos.shape[:2]
    c = np.ascontiguousarray(com, dtype=np.float64)
    if c.shape != (k, 3):
        raise ValueError(f"com must have shape (K, 3) = ({k}, 3), not {c.shape}")
    h = np.ascontiguousarray(required_wrench, dtype=np.float64)
    if h.shape != (k, 6):
        raise ValueError(f"required_wrench must have shape (K, 6) = ({k}, 6), not {h.shape}")
    cost = None
    if cost_diagonal is not None:
        cost = np.ascontiguousarray(cost_diagonal, dtype=np.float64)
        if cost.shape != (k, n, 6):
            raise ValueError(
                f"cost_diagonal must have shape (K, n, 6) = ({k}, {n}, 6), not {cost.shape}"
            )
        # min() is one pass without a boolean temporary; a NaN makes it NaN, hence not > 0.
        if check_costs and cost.size and not cost.min() > 0.0:
            raise ValueError("cost_diagonal entries must all be > 0 (finite, positive weights)")
    return pos, c, h, cost


def _outputs(k: int, n: int, out: Array | None, residual: Array | None) -> tuple[Array, Array]:
    if out is None:
        out = np.empty((k, n, 6))
    elif out.shape != (k, n, 6) or out.dtype != np.float64 or not out.flags.c_contiguous:
        raise ValueError(f"out must be a C-contiguous float64 array of shape ({k}, {n}, 6)")
    if residual is None:
        residual = np.empty(k)
    elif residual.shape != (k,) or residual.dtype != np.float64:
        raise ValueError(f"residual must be a float64 array of shape ({k},)")
    return out, residual


def solve_batch_numpy(
    grapple_positions: ArrayLike,
    com: ArrayLike,
    required_wrench: ArrayLike,
    cost_diagonal: ArrayLike | None = None,
    *,
    out: Array | None = None,
    residual: Array | None = None,
) -> tuple[Array, Array]:
    """Pure-numpy batched closed form (the fallback); same contract as `solve_batch`."""
    pos, c, h, cost = check_batch(grapple_positions, com, required_wrench, cost_diagonal)
    k, n = pos.shape[:2]
    out, residual = _outputs(k, n, out, residual)
    _solve_numpy(pos, c, h, cost, out, residual)
    return out, residual


def _solve_numpy(
    pos: Array, com: Array, h: Array, cost: Array | None, out: Array, residual: Array
) -> None:
    """The numpy fallback on arrays `check_batch` has passed, chunk by chunk, into the outputs."""
    for start in range(0, pos.shape[0], NUMPY_CHUNK):
        part = slice(start, min(pos.shape[0], start + NUMPY_CHUNK))
        residual[part] = _numpy_chunk(
            pos[part], com[part], h[part], None if cost is None else cost[part], out[part]
        )


def solve_batch(
    grapple_positions: ArrayLike,
    com: ArrayLike,
    required_wrench: ArrayLike,
    cost_diagonal: ArrayLike | None = None,
    *,
    out: Array | None = None,
    residual: Array | None = None,
    chunk: int | None = None,
    progress: Callable[[int], None] | None = None,
    parallel: bool = True,
    engine: str = "auto",
) -> tuple[Array, Array]:
    """Optimal wrenches of K independent problems with diagonal costs (eq. 24b).

    Parameters
    ----------
    grapple_positions
        r_i, task frame [m], shape (K, n, 3).
    com
        r_c, task frame [m], shape (K, 3).
    required_wrench
        h = [force [N]; torque [N m]] at the CoM, task axes, shape (K, 6).
    cost_diagonal
        diag(C_i) in task axes, shape (K, n, 6), entries > 0; None means C_i = I.
    out, residual
        Optional preallocated outputs (K, n, 6) and (K,), float64, C-contiguous.
    chunk
        Solve in chunks of this many problems (calling `progress` after each); the kernel
        itself needs no temporaries, so chunks only bound the latency between progress calls.
    progress
        Called with the number of problems finished in each chunk.
    parallel
        Use both cores (numba ``prange``) for batches of at least `PARALLEL_MIN_PROBLEMS`.
    engine
        ``auto`` (numba when installed), ``numba``, ``numpy`` (the fallback), or
        ``auto-process`` (numpy below `NUMBA_MIN_PROBLEMS_PER_PROCESS` problems, for a process
        that solves one batch and exits, where numba's start-up would dominate).

    Returns
    -------
    wrenches, residual
        φ (K, n, 6), arm on load at grapple origin, task axes [N, N m]; max|B·φ − h| (K,).

    Raises
    ------
    ValueError
        On a wrong shape (naming the array) or a non-positive cost entry.
    """
    pos, c, h, cost = check_batch(grapple_positions, com, required_wrench, cost_diagonal)
    k, n = pos.shape[:2]
    out, residual = _outputs(k, n, out, residual)
    step = max(1, k if chunk is None else int(chunk))
    if not uses_numba(engine, k):
        for start in range(0, max(k, 1), step):
            part = slice(start, min(k, start + step))
            _solve_numpy(
                pos[part],
                c[part],
                h[part],
                None if cost is None else cost[part],
                out[part],
                residual[part],
            )
            if progress is not None:
                progress(part.stop - part.start)
        return out, residual
    if k == 0:
        return out, residual  # an empty array is typed as contiguous: another signature
    has_cost = cost is not None
    # Without costs a zero-stride stand-in keeps the kernel's signature; it is never read.
    cost_arg = _read_only(cost) if cost is not None else _dummy_cost(k)
    pos, c, h = _read_only(pos), _read_only(c), _read_only(h)
    compiled = kernels()
    for start in range(0, max(k, 1), step):
        stop = min(k, start + step)
        part = slice(start, stop)
        kernel = (
            compiled.batch_parallel
            if parallel and stop - start >= PARALLEL_MIN_PROBLEMS
            else compiled.batch_serial
        )
        kernel(pos[part], c[part], h[part], cost_arg[part], has_cost, out[part], residual[part])
        if progress is not None:
            progress(stop - start)
    return out, residual


def uses_numba(engine: str, k: int) -> bool:
    """Whether `solve_batch` runs the numba kernel for `engine` and a batch of `k` problems.

    Raises
    ------
    ValueError
        For an unknown engine, or ``numba`` when numba is not available.
    """
    if engine not in ("auto", "numba", "numpy", "auto-process"):
        raise ValueError(f"unknown engine {engine!r}")
    if engine == "numba" and not HAVE_NUMBA:
        raise ValueError("engine 'numba' asked for, but numba is not available")
    return HAVE_NUMBA and (
        engine in ("auto", "numba")
        or (engine == "auto-process" and k >= NUMBA_MIN_PROBLEMS_PER_PROCESS)
    )


def _read_only(array: Array) -> Array:
    """`array` as a read-only view (no copy).

    numba compiles a read-only array as another signature than a writable one. The kernels
    only read their inputs, so they always get read-only ones: the caller's own arrays and a
    received payload's views (read-only) then call the one signature the warm-up compiled,
    instead of a first call of a new mix compiling in the middle of a request."""
    if not array.flags.writeable:
        return array
    view = array.view()
    view.flags.writeable = False
    return view


_DUMMY_COST_ROW = np.ones(6)


def _dummy_cost(k: int) -> Array:
    """A (K, 2, 6) zero-stride read-only array standing in for an omitted cost (never read).

    Two rows of stride 0, so that numba types it as non-contiguous (layout ``A``) at every K —
    one row made it contiguous at K = 1 and non-contiguous above, two signatures."""
    return np.lib.stride_tricks.as_strided(
        _DUMMY_COST_ROW, shape=(k, 2, 6), strides=(0, 0, 8), writeable=False
    )


def warm_up() -> float:
    """Compile (or load from cache) every kernel signature used by `solve_batch`; seconds taken."""
    import time

    start = time.perf_counter()
    if HAVE_NUMBA:
        pos = np.zeros((PARALLEL_MIN_PROBLEMS, 2, 3))
        pos[:, 0, 0] = 1.0
        com = np.zeros((PARALLEL_MIN_PROBLEMS, 3))
        h = np.zeros((PARALLEL_MIN_PROBLEMS, 6))
        cost = np.ones((PARALLEL_MIN_PROBLEMS, 2, 6))
        for c_arg in (cost, None):  # serial and parallel, with and without costs
            solve_batch(pos[:1], com[:1], h[:1], None if c_arg is None else c_arg[:1])
            solve_batch(pos, com, h, c_arg)
    return time.perf_counter() - start
