"""Whole solve requests packed as float rows, solved in one compiled pass (the JSON fast lane).

The reference path decodes a request into `AllocationProblem` (pin poses, 6×6 cost blocks, an
SPD check by Cholesky) and solves eq. 19b/24b with stacked numpy calls: ≈ 300 µs of per-call
overhead for a 2-arm request, where the arithmetic is ≈ 1 µs. This module takes the *numbers*
of many requests at once — one load row per request, one arm row per arm — and runs, per
request, in one compiled loop: the rotations from the quaternions, the required wrench h
(eq. 6), the grapples and the costs in task axes, M = Σ B_i C_i⁻¹ B_iᵀ, its Cholesky
factorisation after Jacobi scaling, φ_i = C_i⁻¹ B_iᵀ M⁻¹ h (eq. 24b), the residual
max|B·φ − h| and the cost φᵀCφ.

It only answers what it can *certify* equal to the reference path's answer; everything else
gets a non-zero status and goes to the reference path, which then answers or refuses exactly as
it always does:

- a quaternion whose norm is off by more than `spatial.QUATERNION_NORM_TOLERANCE`, an
  inertia that is not clearly symmetric positive definite, a non-finite input, h or output
  (`FALLBACK_INPUT`);
- a scaled condition number that *may* exceed `distribution.ILL_CONDITIONED_THRESHOLD`
  (`FALLBACK_CONDITION`): the bound used, (max Gershgorin row sum of the scaled M) · ‖L⁻¹‖_F²,
  is ≥ the true condition number (‖A⁻¹‖₂ ≤ ‖L⁻¹‖₂² ≤ ‖L⁻¹‖_F²), so a request under it cannot
  carry the reference's ``ill_conditioned`` warning;
- a relative residual above `distribution.RELATIVE_RESIDUAL_THRESHOLD` (`FALLBACK_RESIDUAL`): the
  reference
  refines such answers iteratively and may warn.

Costs are diagonal in their cost frame (``weight`` or ``diagonal`` on the wire; a full
``matrix`` never reaches this module), so in task axes C_i⁻¹ = blkdiag(R W_f Rᵀ, R W_t Rᵀ) with
R the cost frame's rotation: M has no force-torque coupling inside an arm's weight.

Kernel technology: numba, like `allocsvc.kernels.batched` (the reasons are in its docstring).
Without numba (or with ``ALLOCSVC_NO_NUMBA=1``) `available` is False and every request takes the
reference path — slower, never different.
"""

from __future__ import annotations

import threading
import time

import numpy as np
from numpy.typing import NDArray

from .batched import HAVE_NUMBA

Array = NDArray[np.float64]

# Load row: one per request, task axes unless said otherwise.
LOAD_POSITION = 0  # p_L, load-frame origin in the task frame [m] (3)
LOAD_QUATERNION = 3  # q_L = [x, y, z, w], load frame in the task frame (4)
LOAD_COM = 7  # c, CoM in load coordinates [m] (3)
LOAD_VELOCITY = 10  # v_c, CoM velocity [m/s] (3): checked finite, not needed by h at the CoM
LOAD_ANGULAR_VELOCITY = 13  # ω [rad/s] (3)
LOAD_ACCELERATION = 16  # a_c [m/s²] (3)
LOAD_ANGULAR_ACCELERATION = 19  # ω̇ [rad/s²] (3)
LOAD_MASS = 22  # m [kg] (1)
LOAD_INERTIA = 23  # inertia about the CoM, load axes, row-major [kg m²] (9)
LOAD_GRAVITY = 32  # g [m/s²] (3)
LOAD_TASK_WRENCH = 35  # [force; torque] the load exerts on the environment [N, N m] (6)
LOAD_REQUIRED_WRENCH = 41  # h itself when given [N, N m] (6)
LOAD_GIVEN_H = 47  # 1.0: h is LOAD_REQUIRED_WRENCH; 0.0: h from the dynamics (eq. 6)
LOAD_HAS_INERTIA = 48  # 1.0: LOAD_INERTIA was given and must be SPD
LOAD_FIELDS = 49

# Arm row: one per arm, arms of a request consecutive, in request order.
ARM_POSITION = 0  # grapple origin in load coordinates [m] (3)
ARM_QUATERNION = 3  # grapple frame G_i in the load frame, [x, y, z, w] (4)
ARM_COST = 7  # diag(C_i) in the cost frame's axes, [force; torque] (6)
ARM_COST_FRAME = 13  # COST_FRAME_TASK, COST_FRAME_LOAD or COST_FRAME_GRAPPLE
ARM_FIELDS = 14

COST_FRAME_TASK = 0.0
COST_FRAME_LOAD = 1.0
COST_FRAME_GRAPPLE = 2.0

# Arm output row: one per arm.
OUT_WRENCH = 0  # φ_i = [f_i; t_i], arm on load at the grapple origin, task axes [N, N m] (6)
OUT_LEVER = 6  # r_i − r_c, grapple origin relative to the CoM, task axes [m] (3)
OUT_COST_ROTATION = 9  # R of the arm's cost frame in the task frame, row-major (9)
OUT_FIELDS = 18

# Summary row: one per request (outputs).
SUMMARY_REQUIRED_WRENCH = 0  # h at the CoM, task axes [N, N m] (6)
SUMMARY_COST = 6  # φᵀCφ (1)
SUMMARY_RESIDUAL = 7  # max|B·φ − h| [N or N m] (1)
SUMMARY_STATUS = 8  # SOLVED or a FALLBACK_* code, as a float (1)
SUMMARY_FIELDS = 9

SOLVED = 0
"""Status of a request answered here."""
FALLBACK_INPUT = 1
"""Status: an input the reference path must judge (quaternion, inertia, non-finite numbers)."""
FALLBACK_CONDITION = 2
"""Status: the scaled condition number may exceed `ILL_CONDITIONED_THRESHOLD`."""
FALLBACK_RESIDUAL = 3
"""Status: the relative residual exceeds `RELATIVE_RESIDUAL_THRESHOLD`."""

SPD_PIVOT_MARGIN = 1e-12
"""An inertia is certified SPD only if every Cholesky pivot exceeds this · max|I| [—]."""

available: bool = HAVE_NUMBA
"""The compiled lane can run (numba installed and not disabled)."""


_checked_kernel = None


def _kernel():  # type: ignore[no-untyped-def]
    """The compiled kernel, recompiled once if its cached code froze outdated constants."""
    global _checked_kernel  # noqa: PLW0603 - one check per process
    if _checked_kernel is None:
        from . import _packed_kernel as module

        if module.frozen_constants() != module.CONSTANTS:
            module.frozen_constants.recompile()
            module.solve_requests.recompile()
        _checked_kernel = module.solve_requests
    return _checked_kernel


_warm = threading.Event()
_warming = threading.Lock()


def warm_up() -> float:
    """Compile (or load from numba's cache) the packed kernel, blocking; seconds taken.

    Compiling takes ≈ 6 s once per machine (then cached on disk), loading ≈ 0.6 s per process.
    """
    start = time.perf_counter()
    with _warming:
        if not _warm.is_set():
            loads = np.zeros((1, LOAD_FIELDS))
            loads[0, LOAD_QUATERNION + 3] = 1.0
            loads[0, LOAD_GIVEN_H] = 1.0
            arms = np.zeros((1, ARM_FIELDS))
            arms[0, ARM_QUATERNION + 3] = 1.0
            arms[0, ARM_COST : ARM_COST + 6] = 1.0
            _solve(loads, arms, np.array([0, 1], dtype=np.int64))
            _warm.set()
    return time.perf_counter() - start


def start_warm_up() -> threading.Thread | None:
    """`warm_up` in a background thread (a service calls this at start); None if not needed.

    Join the thread before the process exits: interpreter shutdown in the middle of a compile
    is not safe.
    """
    if not available or _warm.is_set() or _warming.locked():
        return None
    thread = threading.Thread(target=warm_up, name="allocsvc-warm-up", daemon=True)
    thread.start()
    return thread


def ready() -> bool:
    """True once the kernel is compiled or loaded in this process (never blocks)."""
    return _warm.is_set()


def warming() -> bool:
    """True while a `warm_up` runs (e.g. the service's background one)."""
    return _warming.locked()


def solve_packed(loads: Array, arms: Array, arm_start: NDArray[np.int64]) -> tuple[Array, Array]:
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

    Returns
    -------
    arm_outputs
        (A, OUT_FIELDS) per arm: φ_i = [f_i; t_i] (arm on load at grapple origin, task axes
        [N, N m]), the lever r_i − r_c [m] and the cost frame's rotation (task axes).
    summary
        (K, SUMMARY_FIELDS) per request: h, cost, residual and status (`SOLVED`, or a
        FALLBACK_* code: that request's other outputs are then meaningless).
    """
    if not available:
        raise RuntimeError("the packed kernel needs numba (not installed or disabled)")
    if not _warm.is_set():
        warm_up()
    return _solve(loads, arms, arm_start)


def _solve(loads: Array, arms: Array, arm_start: NDArray[np.int64]) -> tuple[Array, Array]:
    wrenches = np.empty((arms.shape[0], OUT_FIELDS))
    summary = np.empty((loads.shape[0], SUMMARY_FIELDS))
    _kernel()(loads, arms, arm_start, wrenches, summary)
    return wrenches, summary
