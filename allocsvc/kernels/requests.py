"""Whole solve requests as float rows, solved in one pass: the kernel every solve request uses.

The codec (`allocsvc.codec.solve`) packs the numbers of many requests at once — one load row
per request, one arm row per arm, the layouts in `allocsvc.kernels.request_rows` — and
this module runs, per request: the checks a request must pass (finite numbers, unit
quaternions, mass > 0, SPD inertia and costs), h (eq. 6), the grapples and the costs in task
axes (weight, diagonal or full matrix, stated in the task, load or grapple frame), M = Σ B_i
C_i⁻¹ B_iᵀ, its Cholesky factor after Jacobi scaling with a bound of its condition number, φ
(eq. 24b, with a commanded internal wrench, refined while the residual is large), the residual,
the cost and, on request, the distribution D. Each request comes back with a status code
(`SOLVED` or the reason it is refused, naming the arm and the field); the codec turns codes
into errors with JSON pointers, so nothing is decoded twice.

Kernel technology: numba (the reasons are in `allocsvc.kernels.batched`), compiled from the
same source that runs interpreted without it. Compiling takes seconds once per machine (the
machine code is cached on disk), loading it a fraction of a second per process (`allocsvc bench`
reports both); until the compiled kernel is
ready in a process the interpreted one answers small requests (the same operations in the same
order), so a one-shot CLI call or a service that has just started never waits for numba.
"""

from __future__ import annotations

import logging
import marshal
import threading
import time
from collections.abc import Callable, Sequence
from itertools import accumulate
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..tolerances import (
    QUATERNION_NORM_TOLERANCE,
    REFINEMENT_STEPS,
    RELATIVE_RESIDUAL_THRESHOLD,
    SYMMETRY_TOLERANCE,
)
from . import limit_rows, programs, request_bytes, robot_kernels
from . import request_rows as arithmetic
from .batched import HAVE_NUMBA
from .programs import compile_entry

LOG = logging.getLogger("allocsvc")

Array = NDArray[np.float64]
Kernel = Callable[..., Any]

COMPILE_MIN_REQUESTS = 64
"""A batch this large waits for the compiled kernel (loading it costs a fraction of a second,
and the interpreted one is slow per request: figures in docs/performance.md). Smaller ones use
the interpreted kernel until it is ready."""

PARAMETERS: Array = np.zeros(arithmetic.PARAMETERS)
PARAMETERS[arithmetic.PARAMETER_QUATERNION_NORM] = QUATERNION_NORM_TOLERANCE
PARAMETERS[arithmetic.PARAMETER_SYMMETRY] = SYMMETRY_TOLERANCE
PARAMETERS[arithmetic.PARAMETER_RESIDUAL] = RELATIVE_RESIDUAL_THRESHOLD
PARAMETERS[arithmetic.PARAMETER_REFINEMENT_STEPS] = REFINEMENT_STEPS
PARAMETERS.flags.writeable = False

_compiled: Kernel | None = None
_compiled_pack: Kernel | None = None
_ready = threading.Event()
_failed = threading.Event()
_compiling = threading.Lock()


def _compile() -> Kernel:
    """The compiled `solve_requests`; the program kernels (`programs`), the robot kernel
    (`robot_kernels`) and the limit kernels (`limit_rows`) are compiled with it."""
    kernel = compile_entry(arithmetic, "solve_requests")
    programs.install()  # a failure there leaves the interpreted program kernels serving
    robot_kernels.install()  # and there the interpreted robot kernel
    limit_rows.install()  # and there the interpreted limit kernels
    return kernel


def warm_up() -> float:
    """Compile (or load from numba's cache) the kernel, blocking; seconds (0 without numba)."""
    global _compiled, _compiled_pack  # noqa: PLW0603 - one kernel per process
    start = time.perf_counter()
    if not HAVE_NUMBA:
        return 0.0
    with _compiling:
        if not _ready.is_set() and not _failed.is_set():
            try:
                kernel = _compile()
                loads, arms, arm_start = _trivial_request()
                _run(kernel, loads, arms, arm_start)
                # base: the row layouts it writes are request_rows' (in the cache key).
                pack = compile_entry(request_bytes, "pack_requests", base=arithmetic)
                _pack(pack, [_TRIVIAL_REQUEST_BYTES], [1])
            except Exception:  # a broken numba install: the interpreted kernel answers
                LOG.exception("compiling the request kernel failed; the interpreted one serves")
                _failed.set()
            else:
                _compiled = kernel
                _compiled_pack = pack
                _ready.set()
    return time.perf_counter() - start


def ready() -> bool:
    """True once the compiled kernel serves in this process."""
    return _ready.is_set()


def start_warm_up() -> threading.Thread | None:
    """`warm_up` in a background thread (a service calls this at start); None if not needed.

    Join the thread before the process exits: interpreter shutdown in the middle of a compile
    is not safe.
    """
    if not HAVE_NUMBA or _ready.is_set() or _failed.is_set() or _compiling.locked():
        return None
    thread = threading.Thread(target=warm_up, name="allocsvc-warm-up", daemon=True)
    thread.start()
    return thread


def solve_packed(
    loads: Array, arms: Array, arm_start: NDArray[np.int64], *, compiled: bool | None = None
) -> tuple[Array, Array]:
    """Solve K packed requests.

    Parameters
    ----------
    loads
        (K, LOAD_FIELDS) load rows, C-contiguous float64.
    arms
        (A, ARM_FIELDS) arm rows, C-contiguous float64; request k owns rows
        arm_start[k]:arm_start[k + 1].
    arm_start
        (K + 1,) int64 offsets into `arms`, arm_start[0] = 0, arm_start[K] = A.
    compiled
        True: the compiled kernel (waits for it; interpreted without numba); False: the
        interpreted one; None: compiled when ready or when K ≥ `COMPILE_MIN_REQUESTS`.

    Returns
    -------
    arm_outputs
        (A, ARM_OUT_FIELDS): φ_i, lever, grapple rotation, C_i in task axes, D_i if asked for.
    summary
        (K, OUT_FIELDS): h, cost, residual, condition bound, status (arm, field), R_L, M.
    """
    if compiled is None:
        compiled = _ready.is_set() or loads.shape[0] >= COMPILE_MIN_REQUESTS
    if compiled and HAVE_NUMBA and not _failed.is_set():
        if not _ready.is_set():
            warm_up()
        if _compiled is not None:
            return _run(_compiled, loads, arms, arm_start)
    with np.errstate(all="ignore"):  # overflow is a status code, as in the compiled kernel
        return _run(arithmetic.solve_requests, loads, arms, arm_start)


class PackedRequests(NamedTuple):
    """Requests packed from their marshal bytes (`pack_requests`): the request kernel's rows."""

    loads: Array
    """(K, LOAD_FIELDS) load rows; row k is garbage unless plain[k] is `PLAIN_YES`."""
    arms: Array
    """(A, ARM_FIELDS) arm rows, request k's at arm_start[k]:arm_start[k + 1]."""
    arm_start: NDArray[np.int64]
    cost_kinds: NDArray[np.int64]
    """Per arm `request_bytes.COST_IDENTITY`, `_DIAGONAL`, `_MATRIX` or `_WEIGHT`."""
    plain: NDArray[np.int64]
    """Per request `request_bytes.PLAIN_YES` (packed) or `PLAIN_NO` (the general decoder's)."""
    taken: int


def pack_requests(
    requests: Sequence[bytes], arm_counts: Sequence[int], *, compiled: bool | None = None
) -> PackedRequests | None:
    """Check plain solve requests against the schema and pack their rows, from their marshal
    bytes (``marshal.dumps(request, 2)``; `allocsvc.kernels.request_bytes`), in one call.

    Parameters
    ----------
    requests
        Each request's marshal bytes (b"" for one not to pack).
    arm_counts
        Each request's number of arms, its ``arms`` list's length (0: not to pack).
    compiled
        True: the compiled pass (waits for it); False: the interpreted one (the same source;
        tests); None: the compiled one if it is ready, else None is returned (the interpreted
        pass is slower per request than the general decoder it would save).
    """
    if compiled is None:
        if not _ready.is_set() or _compiled_pack is None:
            return None
        compiled = True
    if compiled and HAVE_NUMBA and not _failed.is_set():
        if not _ready.is_set():
            warm_up()
        if _compiled_pack is not None:
            return _pack(_compiled_pack, requests, arm_counts)
    return _pack(request_bytes.pack_requests, requests, arm_counts)


def _pack(kernel: Kernel, requests: Sequence[bytes], arm_counts: Sequence[int]) -> PackedRequests:
    count = len(requests)
    if count == 1:  # a lone request: no join, no running sums
        buffer = np.frombuffer(requests[0] or b"\0", dtype=np.uint8)
        starts = np.array((0, len(requests[0])), dtype=np.int64)
        arm_start = np.array((0, arm_counts[0]), dtype=np.int64)
    else:
        buffer = np.frombuffer(b"".join(requests) or b"\0", dtype=np.uint8)
        starts = np.fromiter(
            accumulate(map(len, requests), initial=0), dtype=np.int64, count=count + 1
        )
        arm_start = np.fromiter(accumulate(arm_counts, initial=0), dtype=np.int64, count=count + 1)
    total_arms = int(arm_start[-1])
    loads = np.empty((count, arithmetic.LOAD_FIELDS))
    arms = np.empty((total_arms, arithmetic.ARM_FIELDS))
    kinds = np.empty(total_arms, dtype=np.int64)
    plain = np.empty(count, dtype=np.int64)
    taken = kernel(buffer, starts, arm_start, loads, arms, kinds, plain)
    return PackedRequests(loads, arms, arm_start, kinds, plain, int(taken))


_TRIVIAL_REQUEST_BYTES = marshal.dumps(
    {"load": {}, "required_wrench": {}, "arms": [{"name": "a", "grapple": {}}]}, 2
)


def _run(
    kernel: Kernel, loads: Array, arms: Array, arm_start: NDArray[np.int64]
) -> tuple[Array, Array]:
    arm_out = np.empty((arms.shape[0], arithmetic.ARM_OUT_FIELDS))
    summary = np.empty((loads.shape[0], arithmetic.OUT_FIELDS))
    kernel(loads, arms, arm_start, PARAMETERS, arm_out, summary)
    return arm_out, summary


def _trivial_request() -> tuple[Array, Array, NDArray[np.int64]]:
    """One 1-arm request with h given (compiles the kernel for its one signature)."""
    loads = np.zeros((1, arithmetic.LOAD_FIELDS))
    loads[0, arithmetic.LOAD_QUATERNION + 3] = 1.0
    loads[0, arithmetic.LOAD_GIVEN_H] = 1.0
    arms = np.zeros((1, arithmetic.ARM_FIELDS))
    arms[0, arithmetic.ARM_QUATERNION + 3] = 1.0
    arms[0, arithmetic.ARM_COST : arithmetic.ARM_COST + 36 : 7] = 1.0
    return loads, arms, np.array([0, 1], dtype=np.int64)
