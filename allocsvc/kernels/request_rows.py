"""Packed solve requests: their rows and the arithmetic on them (`allocsvc.kernels.requests`).

Plain Python on float64 arrays, written as scalar loops so that numba can compile it
unchanged (`allocsvc.kernels.requests` does, lazily); without numba the same functions run
interpreted. One source, two speeds, the same operations in the same order.

The row layouts live here, beside the code that reads them: numba caches machine code per
source file, so a layout change invalidates the cache. Tolerances come in as an argument
(`PARAMETER_*` positions), never as frozen globals.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
IndexArray = NDArray[np.int64]

# Load row: one per request, task axes unless said otherwise.
LOAD_POSITION = 0  # p_L, load-frame origin in the task frame [m] (3)
LOAD_QUATERNION = 3  # q_L = [x, y, z, w], load frame in the task frame (4)
LOAD_COM = 7  # c, CoM in load coordinates [m] (3)
LOAD_VELOCITY = 10  # v_c, CoM velocity [m/s] (3): checked finite; h at the CoM needs none
LOAD_ANGULAR_VELOCITY = 13  # ω [rad/s] (3)
LOAD_ACCELERATION = 16  # a_c [m/s²] (3)
LOAD_ANGULAR_ACCELERATION = 19  # ω̇ [rad/s²] (3)
LOAD_MASS = 22  # m [kg] (1)
LOAD_INERTIA = 23  # inertia about the CoM, load axes, row-major [kg m²] (9)
LOAD_GRAVITY = 32  # g [m/s²] (3)
LOAD_TASK_WRENCH = 35  # [force; torque] the load exerts on the environment [N, N m] (6)
LOAD_REQUIRED_WRENCH = 41  # h itself when given [N, N m] (6)
LOAD_GIVEN_H = 47  # 1: h is LOAD_REQUIRED_WRENCH; 0: h from the dynamics (eq. 6)
LOAD_HAS_MASS = 48  # 1: LOAD_MASS was given (or is needed) and must be > 0
LOAD_HAS_INERTIA = 49  # 1: LOAD_INERTIA was given (or is needed) and must be SPD
LOAD_HAS_INTERNAL = 50  # 1: the arm rows carry a commanded internal wrench
LOAD_WANTS_DISTRIBUTION = 51  # 1: fill the arms' ARM_OUT_DISTRIBUTION blocks
LOAD_FIELDS = 52
LOAD_CHECKED_FIELDS = LOAD_GIVEN_H  # fields before this one are numbers of the request

# Arm row: one per arm, the arms of a request consecutive, in request order.
ARM_POSITION = 0  # grapple origin in load coordinates [m] (3)
ARM_QUATERNION = 3  # grapple frame G_i in the load frame, [x, y, z, w] (4)
ARM_COST = 7  # C_i in its cost frame's axes, [force; torque], row-major 6×6 (36)
ARM_COST_FRAME = 43  # COST_FRAME_TASK, COST_FRAME_LOAD or COST_FRAME_GRAPPLE
ARM_INTERNAL = 44  # commanded internal wrench φ_int,i (task axes) [N, N m] (6)
ARM_FIELDS = 50

COST_FRAME_TASK = 0.0
COST_FRAME_LOAD = 1.0
COST_FRAME_GRAPPLE = 2.0

# Arm output row: one per arm.
ARM_OUT_WRENCH = 0  # φ_i = [f_i; t_i], arm on load at the grapple origin, task axes (6)
ARM_OUT_LEVER = 6  # r_i − r_c, grapple origin relative to the CoM, task axes [m] (3)
ARM_OUT_GRAPPLE_ROTATION = 9  # R of the grapple frame in the task frame, row-major (9)
ARM_OUT_COST = 18  # C_i in task axes, row-major 6×6 (36)
ARM_OUT_DISTRIBUTION = 54  # D_i = C_i⁻¹ B_iᵀ M⁻¹, row-major 6×6 (36), if asked for
ARM_OUT_FIELDS = 90

# Summary row: one per request.
OUT_REQUIRED_WRENCH = 0  # h at the CoM, task axes [N, N m] (6)
OUT_COST = 6  # φᵀCφ (1)
OUT_RESIDUAL = 7  # max|B·φ − h| [N or N m] (1)
OUT_CONDITION_BOUND = 8  # an upper bound of the Jacobi-scaled M's condition number (1)
OUT_STATUS = 9  # SOLVED or a refusal code (1)
OUT_STATUS_ARM = 10  # the arm a refusal names, −1 if none (1)
OUT_STATUS_FIELD = 11  # the row field a non-finite refusal names, −1 if none (1)
OUT_LOAD_ROTATION = 12  # R_L, row-major (9)
OUT_M = 21  # M = Σ B_i C_i⁻¹ B_iᵀ, row-major 6×6 (36)
OUT_FIELDS = 57

# Status codes: what the codec maps to error codes, messages and JSON pointers.
SOLVED = 0
NON_FINITE_LOAD = 1  # a load-row number is not finite (OUT_STATUS_FIELD says which)
NON_FINITE_ARM = 2  # an arm-row number is not finite (arm and field)
LOAD_QUATERNION_NOT_UNIT = 3
ARM_QUATERNION_NOT_UNIT = 4  # (arm)
MASS_NOT_POSITIVE = 5
INERTIA_NOT_SPD = 6
COST_NOT_SPD = 7  # (arm)
REQUIRED_WRENCH_OVERFLOW = 8  # h from finite dynamics is not finite
DISTRIBUTION_SINGULAR = 9  # M not finite or not numerically positive definite
WRENCH_OVERFLOW = 10  # φ or B·φ not finite
COST_OVERFLOW = 11  # φᵀCφ not finite

# Parameter vector positions: the tolerances, filled by the caller from `allocsvc.tolerances`.
PARAMETER_QUATERNION_NORM = 0
PARAMETER_SYMMETRY = 1
PARAMETER_RESIDUAL = 2
PARAMETER_REFINEMENT_STEPS = 3
PARAMETERS = 4


def rotation_of_quaternion(q: Array, start: int, tolerance: float, out: Array) -> bool:
    """R of the unit quaternion q[start:start + 4] = [x, y, z, w] into `out`; False if off-unit.

    Normalised first, as `allocsvc.core.spatial.rotation_from_quaternion` does.
    """
    x, y, z, w = q[start], q[start + 1], q[start + 2], q[start + 3]
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not abs(norm - 1.0) <= tolerance:
        return False
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    out[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[0, 1] = 2.0 * (x * y - z * w)
    out[0, 2] = 2.0 * (x * z + y * w)
    out[1, 0] = 2.0 * (x * y + z * w)
    out[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[1, 2] = 2.0 * (y * z - x * w)
    out[2, 0] = 2.0 * (x * z - y * w)
    out[2, 1] = 2.0 * (y * z + x * w)
    out[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return True


def cholesky(a: Array, size: int, lower: Array) -> bool:
    """L with L Lᵀ = a[:size, :size] into `lower`'s lower triangle (its upper triangle is left
    as it was and never read); False if a pivot is not > 0 (not SPD)."""
    for j in range(size):
        pivot = a[j, j]
        for p in range(j):
            pivot -= lower[j, p] * lower[j, p]
        if not pivot > 0.0:
            return False
        lower[j, j] = math.sqrt(pivot)
        for i in range(j + 1, size):
            v = a[i, j]
            for p in range(j):
                v -= lower[i, p] * lower[j, p]
            lower[i, j] = v / lower[j, j]
    return True


def cholesky_solve(lower: Array, size: int, b: Array, x: Array) -> None:
    """x = (L Lᵀ)⁻¹ b for vectors of length `size` (x may be b)."""
    for i in range(size):
        v = b[i]
        for p in range(i):
            v -= lower[i, p] * x[p]
        x[i] = v / lower[i, i]
    for i in range(size - 1, -1, -1):
        v = x[i]
        for p in range(i + 1, size):
            v -= lower[p, i] * x[p]
        x[i] = v / lower[i, i]


def symmetric_is_spd(a: Array, size: int, symmetry: float, lower: Array) -> bool:
    """Finite-valued a[:size, :size] symmetric to `symmetry` of its scale and positive definite.

    On success `a` is replaced by ½(a + aᵀ) and `lower` holds its Cholesky factor — the rule of
    `allocsvc.core.cost.check_spd`.
    """
    big = 0.0
    for i in range(size):
        for j in range(size):
            big = max(big, abs(a[i, j]))
    asymmetry = 0.0
    for i in range(size):
        for j in range(size):
            asymmetry = max(asymmetry, abs(a[i, j] - a[j, i]))
    if big == 0.0 or asymmetry > symmetry * big:
        return False
    for i in range(size):
        for j in range(i + 1, size):
            v = 0.5 * (a[i, j] + a[j, i])
            a[i, j] = v
            a[j, i] = v
    return cholesky(a, size, lower)


def rotate_blocks(r: Array, source: Array, out: Array, start: int) -> None:
    """out[start:start + 36] = Q S Qᵀ row-major, Q = blkdiag(R, R): a 6 × 6 [force; torque]
    matrix stated in a frame with rotation R, in task axes.

    For R = I exactly (a cost stated in the task frame, or a frame aligned with it) every term
    but S_ij is a signed zero, so the sum is S_ij + 0.0: written so, the same bits for
    16 operations instead of 324 per block.
    """
    identity = True
    for i in range(3):
        for j in range(3):
            if r[i, j] != (1.0 if i == j else 0.0):
                identity = False
    if identity:
        for i in range(6):
            for j in range(6):
                out[start + 6 * i + j] = source[i, j] + 0.0
        return
    for bi in range(2):
        for bj in range(2):
            for i in range(3):
                for j in range(3):
                    v = 0.0
                    for p in range(3):
                        for q in range(3):
                            v += r[i, p] * source[3 * bi + p, 3 * bj + q] * r[j, q]
                    out[start + 6 * (3 * bi + i) + 3 * bj + j] = v


def apply_grasp(lever: Array, wrench: Array, out: Array) -> None:
    """out = B_i φ_i: the wrench φ_i at the grapple seen at the CoM, [f; r × f + t] (6)."""
    x, y, z = lever[0], lever[1], lever[2]
    f0, f1, f2 = wrench[0], wrench[1], wrench[2]
    out[0] = f0
    out[1] = f1
    out[2] = f2
    out[3] = y * f2 - z * f1 + wrench[3]
    out[4] = z * f0 - x * f2 + wrench[4]
    out[5] = x * f1 - y * f0 + wrench[5]


def apply_grasp_transpose(lever: Array, y: Array, out: Array) -> None:
    """out = B_iᵀ y = [y_f + y_t × r; y_t] (6)."""
    x, yy, z = lever[0], lever[1], lever[2]
    out[0] = y[0] + (y[4] * z - y[5] * yy)
    out[1] = y[1] + (y[5] * x - y[3] * z)
    out[2] = y[2] + (y[3] * yy - y[4] * x)
    out[3] = y[3]
    out[4] = y[4]
    out[5] = y[5]


def required_wrench_of(row: Array, rl: Array, inertia: Array, h: Array) -> None:
    """h (eq. 6) from the load row, in the operation order of `allocsvc.core.load`."""
    tmp = np.empty((3, 3))
    iw = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            tmp[i, j] = (
                rl[i, 0] * inertia[0, j] + rl[i, 1] * inertia[1, j] + rl[i, 2] * inertia[2, j]
            )
    for i in range(3):
        for j in range(3):
            iw[i, j] = tmp[i, 0] * rl[j, 0] + tmp[i, 1] * rl[j, 1] + tmp[i, 2] * rl[j, 2]
    w0 = row[LOAD_ANGULAR_VELOCITY]
    w1 = row[LOAD_ANGULAR_VELOCITY + 1]
    w2 = row[LOAD_ANGULAR_VELOCITY + 2]
    a0 = row[LOAD_ANGULAR_ACCELERATION]
    a1 = row[LOAD_ANGULAR_ACCELERATION + 1]
    a2 = row[LOAD_ANGULAR_ACCELERATION + 2]
    l0 = iw[0, 0] * w0 + iw[0, 1] * w1 + iw[0, 2] * w2
    l1 = iw[1, 0] * w0 + iw[1, 1] * w1 + iw[1, 2] * w2
    l2 = iw[2, 0] * w0 + iw[2, 1] * w1 + iw[2, 2] * w2
    t0 = iw[0, 0] * a0 + iw[0, 1] * a1 + iw[0, 2] * a2
    t1 = iw[1, 0] * a0 + iw[1, 1] * a1 + iw[1, 2] * a2
    t2 = iw[2, 0] * a0 + iw[2, 1] * a1 + iw[2, 2] * a2
    mass = row[LOAD_MASS]
    for j in range(3):
        h[j] = mass * row[LOAD_ACCELERATION + j]
    h[3] = t0 + w1 * l2 - w2 * l1
    h[4] = t1 + w2 * l0 - w0 * l2
    h[5] = t2 + w0 * l1 - w1 * l0
    for j in range(3):
        h[j] -= mass * row[LOAD_GRAVITY + j]
    for j in range(6):
        h[j] += row[LOAD_TASK_WRENCH + j]


def refuse(summary: Array, k: int, status: int, arm: int, field: int) -> None:
    """Mark request k refused with `status` (naming an arm and a row field, or −1)."""
    summary[k, OUT_STATUS] = status
    summary[k, OUT_STATUS_ARM] = arm
    summary[k, OUT_STATUS_FIELD] = field


def solve_requests(
    loads: Array,
    arms: Array,
    arm_start: IndexArray,
    tolerances: Array,
    arm_out: Array,
    summary: Array,
) -> None:
    """Fill `arm_out` (A, ARM_OUT_FIELDS) and `summary` (K, OUT_FIELDS) for K packed requests.

    Per request: checks (finite numbers, unit quaternions, mass > 0, SPD inertia and costs),
    h (eq. 6) unless given, the grapples and the costs in task axes, M = Σ B_i C_i⁻¹ B_iᵀ,
    its Cholesky factor after Jacobi scaling and a condition bound, φ_i = φ_int,i +
    C_i⁻¹ B_iᵀ M⁻¹ (h − Σ B_j φ_int,j) (eq. 24b) refined while the residual is large, the
    residual and the cost. A refused request's other outputs are meaningless.
    """
    quaternion_tolerance = tolerances[PARAMETER_QUATERNION_NORM]
    symmetry = tolerances[PARAMETER_SYMMETRY]
    residual_threshold = tolerances[PARAMETER_RESIDUAL]
    refinement_steps = int(tolerances[PARAMETER_REFINEMENT_STEPS])
    rl = np.empty((3, 3))
    rg = np.empty((3, 3))
    rc = np.empty((3, 3))
    inertia = np.empty((3, 3))
    inertia_lower = np.empty((3, 3))
    cost = np.empty((6, 6))
    cost_lower = np.empty((6, 6))
    weight = np.empty((6, 6))
    m = np.empty((6, 6))
    scaled = np.empty((6, 6))
    lower = np.empty((6, 6))
    inverse_lower = np.empty((6, 6))
    scale = np.empty(6)
    h = np.empty(6)
    target = np.empty(6)
    y = np.empty(6)
    column = np.empty(6)
    seen = np.empty(6)
    for k in range(loads.shape[0]):
        row = loads[k]
        first, last = arm_start[k], arm_start[k + 1]
        refuse(summary, k, SOLVED, -1, -1)
        # Checks, in the order of the request's fields.
        bad = -1
        for j in range(LOAD_CHECKED_FIELDS):
            if bad < 0 and not math.isfinite(row[j]):
                bad = j
        if bad >= 0:
            refuse(summary, k, NON_FINITE_LOAD, -1, bad)
            continue
        if not rotation_of_quaternion(row, LOAD_QUATERNION, quaternion_tolerance, rl):
            refuse(summary, k, LOAD_QUATERNION_NOT_UNIT, -1, LOAD_QUATERNION)
            continue
        if row[LOAD_HAS_MASS] != 0.0 and not row[LOAD_MASS] > 0.0:
            refuse(summary, k, MASS_NOT_POSITIVE, -1, LOAD_MASS)
            continue
        for i in range(3):
            for j in range(3):
                inertia[i, j] = row[LOAD_INERTIA + 3 * i + j]
        if row[LOAD_HAS_INERTIA] != 0.0 and not symmetric_is_spd(
            inertia, 3, symmetry, inertia_lower
        ):
            refuse(summary, k, INERTIA_NOT_SPD, -1, LOAD_INERTIA)
            continue
        refused = False
        for a in range(first, last):
            bad = -1
            for j in range(ARM_FIELDS):
                if bad < 0 and not math.isfinite(arms[a, j]):
                    bad = j
            if bad >= 0:
                refuse(summary, k, NON_FINITE_ARM, a - first, bad)
                refused = True
                break
            if not rotation_of_quaternion(arms[a], ARM_QUATERNION, quaternion_tolerance, rg):
                refuse(summary, k, ARM_QUATERNION_NOT_UNIT, a - first, ARM_QUATERNION)
                refused = True
                break
            for i in range(6):
                for j in range(6):
                    cost[i, j] = arms[a, ARM_COST + 6 * i + j]
            if not symmetric_is_spd(cost, 6, symmetry, cost_lower):
                refuse(summary, k, COST_NOT_SPD, a - first, ARM_COST)
                refused = True
                break
            # Grapple pose and lever in task axes; the cost frame's rotation.
            for i in range(3):
                for j in range(3):
                    arm_out[a, ARM_OUT_GRAPPLE_ROTATION + 3 * i + j] = (
                        rl[i, 0] * rg[0, j] + rl[i, 1] * rg[1, j] + rl[i, 2] * rg[2, j]
                    )
            frame = arms[a, ARM_COST_FRAME]
            for i in range(3):
                for j in range(3):
                    if frame == COST_FRAME_GRAPPLE:
                        rc[i, j] = arm_out[a, ARM_OUT_GRAPPLE_ROTATION + 3 * i + j]
                    elif frame == COST_FRAME_LOAD:
                        rc[i, j] = rl[i, j]
                    else:
                        rc[i, j] = 1.0 if i == j else 0.0
            # C and W = C⁻¹ in task axes: Q C Qᵀ and Q C⁻¹ Qᵀ with Q = blkdiag(R, R). W comes
            # from the factor in the cost's own frame: no second factorisation, which a cost
            # spanning many decades could fail after the rotation.
            for c in range(6):
                for j in range(6):
                    column[j] = 1.0 if j == c else 0.0
                cholesky_solve(cost_lower, 6, column, column)
                for j in range(6):
                    weight[j, c] = column[j]
            rotate_blocks(rc, cost, arm_out[a], ARM_OUT_COST)
            rotate_blocks(rc, weight, arm_out[a], ARM_OUT_DISTRIBUTION)
        if refused:
            continue
        # h (eq. 6) unless given.
        if row[LOAD_GIVEN_H] != 0.0:
            for j in range(6):
                h[j] = row[LOAD_REQUIRED_WRENCH + j]
        else:
            required_wrench_of(row, rl, inertia, h)
        finite = True
        for j in range(6):
            if not math.isfinite(h[j]):
                finite = False
        if not finite:
            refuse(summary, k, REQUIRED_WRENCH_OVERFLOW, -1, -1)
            continue
        # M = Σ B_i W_i B_iᵀ, W_i = C_i⁻¹ in task axes; X_i = W_i B_iᵀ parked in the D_i slot.
        for i in range(6):
            for j in range(6):
                m[i, j] = 0.0
        for a in range(first, last):
            lever = arm_out[a, ARM_OUT_LEVER : ARM_OUT_LEVER + 3]
            # r_i − r_c = R_L (p_G − c): the difference in load coordinates first, so a load far
            # from the task origin loses no digits of its lever arms.
            for i in range(3):
                lever[i] = (
                    rl[i, 0] * (arms[a, ARM_POSITION] - row[LOAD_COM])
                    + rl[i, 1] * (arms[a, ARM_POSITION + 1] - row[LOAD_COM + 1])
                    + rl[i, 2] * (arms[a, ARM_POSITION + 2] - row[LOAD_COM + 2])
                )
            for i in range(6):
                for j in range(6):
                    weight[i, j] = arm_out[a, ARM_OUT_DISTRIBUTION + 6 * i + j]
            # Column c of X_i = W_i (B_iᵀ e_c); then M += B_i X_i column by column.
            for c in range(6):
                for j in range(6):
                    y[j] = 1.0 if j == c else 0.0
                apply_grasp_transpose(lever, y, seen)
                for i in range(6):
                    v = 0.0
                    for j in range(6):
                        v += weight[i, j] * seen[j]
                    column[i] = v
                for j in range(6):
                    arm_out[a, ARM_OUT_DISTRIBUTION + 6 * j + c] = column[j]
                apply_grasp(lever, column, seen)
                for j in range(6):
                    m[j, c] += seen[j]
        if refused:
            continue
        ok = True
        for i in range(6):
            for j in range(6):
                if not math.isfinite(m[i, j]):
                    ok = False
        for i in range(6):
            for j in range(i + 1, 6):
                v = 0.5 * (m[i, j] + m[j, i])
                m[i, j] = v
                m[j, i] = v
        for i in range(6):
            if not m[i, i] > 0.0:
                ok = False
        if not ok:
            refuse(summary, k, DISTRIBUTION_SINGULAR, -1, -1)
            continue
        # Jacobi scaling A = S M S, S = diag(M)^-½, and A's Cholesky factor.
        for i in range(6):
            scale[i] = 1.0 / math.sqrt(m[i, i])
        gershgorin = 0.0
        for i in range(6):
            total = 0.0
            for j in range(6):
                scaled[i, j] = m[i, j] * scale[i] * scale[j]
                total += abs(scaled[i, j])
            gershgorin = max(gershgorin, total)
        if not cholesky(scaled, 6, lower):
            refuse(summary, k, DISTRIBUTION_SINGULAR, -1, -1)
            continue
        # cond(A) ≤ (max Gershgorin row sum) · ‖L⁻¹‖_F², since ‖A⁻¹‖₂ ≤ ‖L⁻¹‖_F².
        frobenius = 0.0
        for c in range(6):
            for i in range(c, 6):  # L⁻¹ is lower triangular: rows from c on
                v = 1.0 if i == c else 0.0
                for p in range(c, i):
                    v -= lower[i, p] * inverse_lower[p, c]
                inverse_lower[i, c] = v / lower[i, i]
                frobenius += inverse_lower[i, c] * inverse_lower[i, c]
        # The target B·φ_free = h − Σ B_i φ_int,i.
        for j in range(6):
            target[j] = h[j]
        if row[LOAD_HAS_INTERNAL] != 0.0:
            for a in range(first, last):
                apply_grasp(
                    arm_out[a, ARM_OUT_LEVER : ARM_OUT_LEVER + 3], arms[a, ARM_INTERNAL:], seen
                )
                for j in range(6):
                    target[j] -= seen[j]
        # φ = φ_int + X M⁻¹ target, then refinement φ += X M⁻¹ (h − B φ) while inaccurate.
        for a in range(first, last):
            for j in range(6):
                arm_out[a, ARM_OUT_WRENCH + j] = (
                    arms[a, ARM_INTERNAL + j] if row[LOAD_HAS_INTERNAL] != 0.0 else 0.0
                )
        residual = 0.0
        for step in range(refinement_steps + 1):
            for j in range(6):
                column[j] = scale[j] * target[j]
            cholesky_solve(lower, 6, column, column)
            for j in range(6):
                y[j] = scale[j] * column[j]
            for j in range(6):
                target[j] = h[j]
            size = 0.0
            for j in range(6):
                size = max(size, abs(h[j]))
            for a in range(first, last):
                for i in range(6):
                    v = 0.0
                    for j in range(6):
                        v += arm_out[a, ARM_OUT_DISTRIBUTION + 6 * i + j] * y[j]
                    arm_out[a, ARM_OUT_WRENCH + i] += v
                    size = max(size, abs(arm_out[a, ARM_OUT_WRENCH + i]))
                apply_grasp(
                    arm_out[a, ARM_OUT_LEVER : ARM_OUT_LEVER + 3],
                    arm_out[a, ARM_OUT_WRENCH : ARM_OUT_WRENCH + 6],
                    seen,
                )
                for j in range(6):
                    target[j] -= seen[j]
            residual = 0.0
            for j in range(6):
                residual = max(residual, abs(target[j]))
            if not math.isfinite(residual):
                break
            if size == 0.0:
                size = 1.0
            if step == 0 and not residual > residual_threshold * size:
                break
        finite = math.isfinite(residual)
        for a in range(first, last):
            for j in range(6):
                if not math.isfinite(arm_out[a, ARM_OUT_WRENCH + j]):
                    finite = False
        if not finite:
            refuse(summary, k, WRENCH_OVERFLOW, -1, -1)
            continue
        # Cost φᵀCφ with C in task axes.
        total_cost = 0.0
        for a in range(first, last):
            for i in range(6):
                v = 0.0
                for j in range(6):
                    v += arm_out[a, ARM_OUT_COST + 6 * i + j] * arm_out[a, ARM_OUT_WRENCH + j]
                total_cost += arm_out[a, ARM_OUT_WRENCH + i] * v
        if not math.isfinite(total_cost):
            refuse(summary, k, COST_OVERFLOW, -1, -1)
            continue
        # D_i = X_i M⁻¹ if asked for (M⁻¹ from the scaled factor, column by column).
        if row[LOAD_WANTS_DISTRIBUTION] != 0.0:
            for a in range(first, last):
                for i in range(6):
                    for j in range(6):
                        weight[i, j] = arm_out[a, ARM_OUT_DISTRIBUTION + 6 * i + j]
                for c in range(6):
                    for j in range(6):
                        column[j] = scale[j] if j == c else 0.0
                    cholesky_solve(lower, 6, column, column)
                    for j in range(6):
                        seen[j] = scale[j] * column[j]
                    for i in range(6):
                        v = 0.0
                        for j in range(6):
                            v += weight[i, j] * seen[j]
                        arm_out[a, ARM_OUT_DISTRIBUTION + 6 * i + c] = v
        for j in range(6):
            summary[k, OUT_REQUIRED_WRENCH + j] = h[j]
        summary[k, OUT_COST] = total_cost
        summary[k, OUT_RESIDUAL] = residual
        summary[k, OUT_CONDITION_BOUND] = gershgorin * frobenius
        for i in range(3):
            for j in range(3):
                summary[k, OUT_LOAD_ROTATION + 3 * i + j] = rl[i, j]
        for i in range(6):
            for j in range(6):
                summary[k, OUT_M + 6 * i + j] = m[i, j]


ENTRIES = ("solve_requests",)
"""The function `allocsvc.kernels.requests` compiles (and entries in higher layers call)."""

HELPERS = (
    "rotation_of_quaternion",
    "rotate_blocks",
    "cholesky",
    "cholesky_solve",
    "symmetric_is_spd",
    "apply_grasp",
    "apply_grasp_transpose",
    "required_wrench_of",
    "refuse",
)
"""The functions `solve_requests` calls: compiled inline beside it."""
