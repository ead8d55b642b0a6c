"""The numpy fallback on every core, for a process that solves one batch and exits.

The numpy fallback of `allocsvc.kernels.batched` (``engine="numpy"``, and ``auto-process``
below `NUMBA_MIN_PROBLEMS_PER_PROCESS`: numba's start-up costs more than it saves there) makes
≈ 150 short ufunc calls per chunk. Two threads barely help: every call hands the GIL over, which
costs about as much as the call. ``allocsvc solve IN.npz`` solves one batch and exits, so it
forks instead: one worker process per core solves its slice into shared memory, checking its
slice's costs on the way (`solve_numpy_forked`; K = 10⁶, n = 2 on the 2-core target: 0.30 s →
0.17–0.21 s, threads 0.21 s). The library never forks: its callers may hold threads and locks
(the service does). Only the CLI's columnar command (`allocsvc.cli.columnar`) uses this module.
"""

from __future__ import annotations

import mmap
import os
from collections.abc import Callable

import numpy as np

from ..codec.npz import usable_cores

FORK_MIN_PROBLEMS = 100_000
"""Problems per worker process at least: enough work that the fork and the worker's first
touches of the inputs and outputs are a small part of it (figures in docs/performance.md)."""


def numpy_workers(k: int) -> int:
    """Processes the numpy fallback runs in for `k` problems: one per core, at least
    `FORK_MIN_PROBLEMS` problems each; 1 without ``os.fork``."""
    return max(1, min(usable_cores(), k // FORK_MIN_PROBLEMS)) if hasattr(os, "fork") else 1


def solve_numpy_forked(
    pos: np.ndarray,
    com: np.ndarray,
    h: np.ndarray,
    cost: np.ndarray | None,
    progress: Callable[[int], None] | None,
) -> tuple[np.ndarray, np.ndarray]:
    """The numpy fallback on every core: one forked worker process per slice of the batch.

    The outputs live in shared anonymous memory; each child solves its slice into it and exits
    with ``os._exit`` (no cleanup, no buffered output flushed twice), the parent solves the
    first slice (reporting `progress` for it, then for the others as they are done). Each
    slice's costs are checked where it is solved (`solve_batch`). A child that fails — a cost
    entry not > 0 in its slice, out of memory, killed — or could not be forked has its slice
    solved here, which raises the input's error if there is one. Without ``os.fork`` (Windows)
    or below `FORK_MIN_PROBLEMS` per worker, one process does it all.

    Raises
    ------
    ValueError
        If a cost entry is not > 0.
    """
    from ..kernels.batched import DEFAULT_CHUNK, solve_batch

    k, n = pos.shape[:2]
    workers = numpy_workers(k)
    if workers < 2:
        return solve_batch(
            pos, com, h, cost, chunk=DEFAULT_CHUNK, progress=progress, engine="numpy"
        )
    wrenches, residual = shared_empty((k, n, 6)), shared_empty((k,))
    bounds = [k * i // workers for i in range(workers + 1)]

    def solve_part(i: int, report: Callable[[int], None] | None = None) -> None:
        part = slice(bounds[i], bounds[i + 1])
        solve_batch(
            pos[part],
            com[part],
            h[part],
            None if cost is None else cost[part],
            out=wrenches[part],
            residual=residual[part],
            chunk=DEFAULT_CHUNK,
            progress=report,
            engine="numpy",
        )

    children: dict[int, int] = {}  # pid: slice
    try:
        for i in range(1, workers):
            try:
                pid = fork_process()
            except OSError:  # no process to spare: the slices left are solved here
                break
            if pid == 0:  # the child: its slice, then out without any cleanup
                code = 1
                try:
                    solve_part(i)
                    code = 0
                finally:
                    os._exit(code)
            children[pid] = i
        solve_part(0, progress)
    finally:
        solved = {i for pid, i in children.items() if os.waitpid(pid, 0)[1] == 0}
    for i in range(1, workers):
        if i not in solved:
            solve_part(i)
        if progress is not None:
            progress(bounds[i + 1] - bounds[i])
    return wrenches, residual


def fork_process() -> int:
    """``os.fork()`` after ``gc.freeze()``, without Python ≥ 3.12's warning about threads.

    Freezing before a fork is what the `gc` docs advise (collections in the child do not write
    to the parent's objects, so their pages stay shared); here it also spares this process's
    exit a full collection over every object of numpy and the core.
    The only other threads are idle (OpenBLAS's pool, tqdm's monitor); the child runs numpy
    ufuncs on its own slice and leaves through ``os._exit``, taking no lock they may hold.
    """
    import gc
    import warnings

    gc.freeze()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return os.fork()


def shared_empty(shape: tuple[int, ...]) -> np.ndarray:
    """A float64 array of `shape` in anonymous shared memory (zeroed, 4 KiB pages).

    Shared, so forked workers can write it. And not `np.empty`: numpy asks for transparent huge
    pages on large arrays, and on the target (THP ``defrag=madvise``) faulting those in stalls on
    memory compaction — 384 MB took 0.5–0.9 s of system time there, 0.2 s in 4 KiB pages.
    """
    count = int(np.prod(shape))
    return np.frombuffer(mmap.mmap(-1, max(8 * count, 1)), np.float64, count).reshape(shape)
