"""Dense QP arithmetic on float64 arrays: the scaling and the optimality measures of a program.

`allocsvc.solvers.scaling` and `allocsvc.solvers.certificate` state what is computed and
why; this module is how, for the parts of a program that are arrays (P, q, A, b, G, h and the
bounds; second-order cones stay with their callers). Like `allocsvc.kernels.request_rows`,
plain Python written as scalar loops, compiled by numba unchanged (`allocsvc.kernels.programs`)
and run interpreted without it: one source, the same operations in the same order, the same
bits. A program of a few dozen variables then costs a few microseconds to scale and to
certify, against tens of microseconds for the same work as numpy calls on tiny matrices.

Absent parts are passed as empty arrays (A, G with zero rows) or infinite bounds.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .request_rows import (
    ARM_INTERNAL,
    ARM_OUT_COST,
    ARM_OUT_LEVER,
    ARM_OUT_WRENCH,
    LOAD_HAS_INTERNAL,
    OUT_REQUIRED_WRENCH,
    apply_grasp,
    cholesky,
)

Array = NDArray[np.float64]
IndexArray = NDArray[np.int64]

# The measures `certificate_measures` writes into its `out` vector.
MEASURE_PRIMAL = 0  # largest violation / max(1, max|x|)
MEASURE_STATIONARITY = 1  # max|∇L| / gradient scale (only when MEASURE_NEEDS_FIT is 0)
MEASURE_GAP = 2  # |complementarity| / max(1, |f(x)|)
MEASURE_NEEDS_FIT = 3  # 1: the backend's y leaves too much; the caller re-fits y
MEASURE_GRADIENT_SCALE = 4  # max(1, max|P x|, max|q|)
MEASURE_FINITE = 5  # 1 if x and every measure are finite (0: not certifiable)
MEASURES = 6

SQRT_HALF = math.sqrt(0.5)


def power_of_two(value: float) -> float:
    """The power of two nearest to |value| (in log scale); 1 for 0, inf or NaN."""
    if not math.isfinite(value) or value == 0.0:
        return 1.0
    mantissa, exponent = math.frexp(abs(value))  # |value| = mantissa · 2^exponent, ½ ≤ m < 1
    if mantissa < SQRT_HALF:
        exponent -= 1
    return math.ldexp(1.0, exponent)


def largest_entry(matrix: Array) -> float:
    """max|a_ij| of a 2-D array (0 when empty; NaN propagates as inf would not)."""
    big = 0.0
    for i in range(matrix.shape[0]):
        for j in range(matrix.shape[1]):
            v = abs(matrix[i, j])
            if not v <= big:
                big = v
    return big


def largest_of(vector: Array) -> float:
    """max|v_i| of a 1-D array (0 when empty)."""
    big = 0.0
    for i in range(vector.shape[0]):
        v = abs(vector[i])
        if not v <= big:
            big = v
    return big


def scale_rows(matrix: Array, rhs: Array, s: float, out_matrix: Array, out_rhs: Array) -> None:
    """Each row divided by the power of two nearest its largest entry; rhs also by s."""
    for i in range(matrix.shape[0]):
        big = 0.0
        for j in range(matrix.shape[1]):
            v = abs(matrix[i, j])
            if not v <= big:
                big = v
        inverse = 1.0 / power_of_two(big) if big > 0.0 and math.isfinite(big) else 1.0
        for j in range(matrix.shape[1]):
            out_matrix[i, j] = matrix[i, j] * inverse
        out_rhs[i] = rhs[i] * (inverse * (1.0 / s))


def scale_program_arrays(
    p: Array,
    q: Array,
    a: Array,
    b: Array,
    g: Array,
    h: Array,
    lower: Array,
    upper: Array,
    s: float,
    out_p: Array,
    out_q: Array,
    out_a: Array,
    out_b: Array,
    out_g: Array,
    out_h: Array,
    out_lower: Array,
    out_upper: Array,
) -> None:
    """The array parts of a program restated in scale-free units (`allocsvc.solvers.scaling`).

    x = s · x̃; the objective divided by s² · pow2(max|P|) (by s · pow2(max|q|) when P = 0);
    each row of A and G, with its right-hand side, by pow2 of its largest entry; the bounds by
    s. Every factor is a power of two, so the restatement is exact.
    """
    n = p.shape[0]
    p_max = largest_entry(p)
    if p_max > 0.0 and math.isfinite(p_max):
        inverse = 1.0 / power_of_two(p_max)
        for i in range(n):
            for j in range(n):
                out_p[i, j] = p[i, j] * inverse
        factor = 1.0 / (s * power_of_two(p_max))
    else:
        for i in range(n):
            for j in range(n):
                out_p[i, j] = p[i, j]
        factor = 1.0 / power_of_two(largest_of(q))
    for i in range(n):
        out_q[i] = q[i] * factor
    scale_rows(a, b, s, out_a, out_b)
    scale_rows(g, h, s, out_g, out_h)
    inverse_s = 1.0 / s
    for i in range(lower.shape[0]):
        out_lower[i] = lower[i] * inverse_s
        out_upper[i] = upper[i] * inverse_s


def certificate_measures(
    p: Array,
    q: Array,
    a: Array,
    b: Array,
    g: Array,
    h: Array,
    lower: Array,
    upper: Array,
    x: Array,
    y: Array,
    z: Array,
    z_bounds: Array,
    cone_terms: Array,
    tolerance: float,
    gradient: Array,
    out: Array,
) -> None:
    """The KKT measures of a program at x (`allocsvc.solvers.certificate.certify`).

    Parameters
    ----------
    y, z, z_bounds
        The backend's multipliers of A (empty: none given), G (projected onto z ≥ 0 here) and
        the bounds (signed: > 0 on an upper bound, < 0 on a lower one; read only where a bound
        is finite).
    cone_terms
        What the second-order cones add, measured by the caller: the stationarity vector
        (n), then the violation and the complementarity (n + 2 entries).
    gradient
        Out (n): P x + q + Gᵀz + bound terms + cone terms + Aᵀy, or without Aᵀy when the
        backend's y does not fit (`out[MEASURE_NEEDS_FIT]` = 1: the caller fits y itself).
    out
        Out (`MEASURES`): the measures, by the `MEASURE_*` positions.
    """
    n = x.shape[0]
    finite = True
    for i in range(n):
        if not math.isfinite(x[i]):
            finite = False
    px_max = 0.0
    objective = 0.0
    for i in range(n):
        v = 0.0
        for j in range(n):
            v += p[i, j] * x[j]
        px_max = max(px_max, abs(v))
        objective += 0.5 * x[i] * v + q[i] * x[i]
        gradient[i] = v + q[i]
    violation = 0.0
    gap = 0.0
    for r in range(g.shape[0]):
        gx = 0.0
        for j in range(n):
            gx += g[r, j] * x[j]
        slack = h[r] - gx
        zr = max(z[r], 0.0)
        violation = max(violation, -min(slack, 0.0))
        for j in range(n):
            gradient[j] += g[r, j] * zr
        gap += zr * max(slack, 0.0)
    for i in range(lower.shape[0]):
        if math.isfinite(upper[i]):
            zu = max(z_bounds[i], 0.0)
            violation = max(violation, x[i] - upper[i])
            gradient[i] += zu
            gap += zu * max(upper[i] - x[i], 0.0)
        if math.isfinite(lower[i]):
            zl = max(-z_bounds[i], 0.0)
            violation = max(violation, lower[i] - x[i])
            gradient[i] -= zl
            gap += zl * max(x[i] - lower[i], 0.0)
    for i in range(n):
        gradient[i] += cone_terms[i]
    violation = max(violation, float(cone_terms[n]))
    gap += cone_terms[n + 1]
    gradient_scale = max(1.0, px_max, largest_of(q))
    for r in range(a.shape[0]):
        ax = 0.0
        for j in range(n):
            ax += a[r, j] * x[j]
        violation = max(violation, abs(ax - b[r]))
    needs_fit = 0.0
    if a.shape[0] > 0:
        needs_fit = 1.0
        if y.shape[0] == a.shape[0]:
            worst = 0.0
            for j in range(n):
                v = gradient[j]
                for r in range(a.shape[0]):
                    v += a[r, j] * y[r]
                worst = max(worst, abs(v))
            if worst <= tolerance * gradient_scale:
                needs_fit = 0.0
                for j in range(n):
                    for r in range(a.shape[0]):
                        gradient[j] += a[r, j] * y[r]
    for i in range(n):
        if not math.isfinite(gradient[i]):
            finite = False
    if not (math.isfinite(violation) and math.isfinite(gap) and math.isfinite(objective)):
        finite = False
    out[MEASURE_PRIMAL] = violation / max(1.0, largest_of(x))
    out[MEASURE_STATIONARITY] = largest_of(gradient) / gradient_scale
    out[MEASURE_GAP] = abs(gap) / max(1.0, abs(objective))
    out[MEASURE_NEEDS_FIT] = needs_fit
    out[MEASURE_GRADIENT_SCALE] = gradient_scale
    out[MEASURE_FINITE] = 1.0 if finite else 0.0


def equality_program_of_rows(
    arms: Array,
    arm_out: Array,
    first: int,
    last: int,
    has_internal: bool,
    p: Array,
    q: Array,
    a: Array,
) -> None:
    """The equality QP of a solved request from the request kernel's rows (task axes).

    min ½ φᵀPφ + qᵀφ s.t. Aφ = h with P = 2C (C = blkdiag(C_i), the costs in task axes),
    q = −2C·φ_int and A = B = [B_1 … B_n] (eq. 9–11, the kernel's own B_i·e_j); b = h is the
    kernel's h. Its minimiser is the closed form φ = D·h + (I − D·B)·φ_int (eq. 12–19).
    """
    n = 6 * (last - first)
    for i in range(n):
        q[i] = 0.0
        for j in range(n):
            p[i, j] = 0.0
    unit = np.zeros(6)
    column = np.empty(6)
    for k in range(last - first):
        arm = first + k
        for i in range(6):
            for j in range(6):
                p[6 * k + i, 6 * k + j] = 2.0 * arm_out[arm, ARM_OUT_COST + 6 * i + j]
        if has_internal:
            for i in range(6):
                v = 0.0
                for j in range(6):
                    v += arm_out[arm, ARM_OUT_COST + 6 * i + j] * arms[arm, ARM_INTERNAL + j]
                q[6 * k + i] = -2.0 * v
        for j in range(6):
            unit[j] = 1.0
            apply_grasp(arm_out[arm, ARM_OUT_LEVER : ARM_OUT_LEVER + 3], unit, column)
            unit[j] = 0.0
            for i in range(6):
                a[i, 6 * k + j] = column[i]


def scaled_equality_program_of_rows(
    arms: Array,
    arm_out: Array,
    first: int,
    last: int,
    has_internal: bool,
    b: Array,
    s: float,
    p: Array,
    q: Array,
    a: Array,
    out_p: Array,
    out_q: Array,
    out_a: Array,
    out_b: Array,
) -> None:
    """`equality_program_of_rows` (into p, q, a; b = h is given) and then
    `scale_program_arrays` with variable scale s (into out_*): the cross-check's program ready
    for a backend in one call, the same operations as the two calls in turn."""
    equality_program_of_rows(arms, arm_out, first, last, has_internal, p, q, a)
    n = p.shape[0]
    none = np.zeros((0, n))
    empty = np.zeros(0)
    scale_program_arrays(
        p, q, a, b, none, empty, empty, empty, s, out_p, out_q, out_a, out_b, none, empty, empty,
        empty,
    )  # fmt: skip


def positive_definite(p: Array, lower: Array) -> bool:
    """True if the Cholesky factorisation of p succeeds (every pivot > 0); L into `lower`."""
    return cholesky(p, p.shape[0], lower)


# The cross-check batch's workspace: one flat float64 buffer, its sections at the offsets
# layout[SECTION_*] (int64; per request its vector and matrix starts follow from
# layout[SECTIONS] on, two entries a request). n_r = 6 · (arms of request r). The sections from
# SECTION_UNIT on hold a few numbers a request and come last, so one read gets every verdict.
SECTION_P = 0  # P̃ of each request, n_r × n_r row-major, from its matrix start
SECTION_P_SCRATCH = 1  # P before scaling, then the Cholesky factor of P̃ (same layout)
SECTION_A = 2  # Ã, 6 × n_r row-major, from 6 · its vector start
SECTION_A_SCRATCH = 3  # A before scaling
SECTION_Q = 4  # q̃ (n_r), from its vector start
SECTION_Q_SCRATCH = 5  # q before scaling
SECTION_B = 6  # b̃ (6 a request)
SECTION_X = 7  # the backend's x̃ (n_r), written by the caller
SECTION_Y = 8  # its multipliers of Ã (6 a request), written by the caller
SECTION_GRADIENT = 9  # scratch of `certificate_measures` (n_r)
SECTION_UNIT = 10  # max|φ| over its closed-form wrenches, 1 for φ = 0 (1 a request)
SECTION_SCALE = 11  # s = power_of_two(unit) (1 a request)
SECTION_DEFINITE = 12  # 1 when P̃ has a Cholesky factor (1 a request)
SECTION_HAS_Y = 13  # 1 when the caller wrote y (1 a request)
SECTION_ANSWERED = 14  # 1 when the caller wrote x (1 a request)
SECTION_MEASURES = 15  # the certificate's measures (MEASURES a request)
SECTION_DIFFERENCE = 16  # max|s·x̃ − φ| (1 a request; NaN when not answered)
SECTION_EXITFLAG = 17  # the backend's exit flag, when it has one (1 a request)
SECTIONS = 18


def equality_batch_programs(
    arms: Array,
    arm_out: Array,
    loads: Array,
    summary: Array,
    arm_start: IndexArray,
    positions: IndexArray,
    layout: IndexArray,
    work: Array,
) -> None:
    """The cross-check's equality QPs of the requests `positions` of one request-kernel run,
    built and scaled in one call, into the sections of `work` (layout above).

    Request k = positions[r] owns arm rows arm_start[k]:arm_start[k + 1]; its program is
    `scaled_equality_program_of_rows` of those rows with h from its summary row and the
    variable scale s = power_of_two(unit), unit = max|φ| over its closed-form wrenches (1 when
    φ = 0): the same operations as the call for one request. P̃'s Cholesky verdict is kept
    for the backend (DAQP's settings).
    """
    for r in range(positions.shape[0]):
        k = positions[r]
        first, last = arm_start[k], arm_start[k + 1]
        n = 6 * (last - first)
        v0 = layout[SECTIONS + 2 * r]
        m0 = layout[SECTIONS + 2 * r + 1]
        size = 0.0
        for arm in range(first, last):
            for j in range(6):
                size = max(size, abs(arm_out[arm, ARM_OUT_WRENCH + j]))
        unit = size if size > 0.0 else 1.0
        s = power_of_two(unit)
        work[layout[SECTION_UNIT] + r] = unit
        work[layout[SECTION_SCALE] + r] = s
        work[layout[SECTION_ANSWERED] + r] = 0.0  # until the caller writes an answer
        work[layout[SECTION_HAS_Y] + r] = 0.0
        p = work[layout[SECTION_P] + m0 : layout[SECTION_P] + m0 + n * n].reshape((n, n))
        scratch = work[layout[SECTION_P_SCRATCH] + m0 : layout[SECTION_P_SCRATCH] + m0 + n * n]
        scratch_p = scratch.reshape((n, n))
        a = work[layout[SECTION_A] + 6 * v0 : layout[SECTION_A] + 6 * v0 + 6 * n]
        scratch_a = work[
            layout[SECTION_A_SCRATCH] + 6 * v0 : layout[SECTION_A_SCRATCH] + 6 * v0 + 6 * n
        ]
        scaled_equality_program_of_rows(
            arms, arm_out, first, last, loads[k, LOAD_HAS_INTERNAL] != 0.0,
            summary[k, OUT_REQUIRED_WRENCH : OUT_REQUIRED_WRENCH + 6], s, scratch_p,
            work[layout[SECTION_Q_SCRATCH] + v0 : layout[SECTION_Q_SCRATCH] + v0 + n],
            scratch_a.reshape((6, n)), p, work[layout[SECTION_Q] + v0 : layout[SECTION_Q] + v0 + n],
            a.reshape((6, n)), work[layout[SECTION_B] + 6 * r : layout[SECTION_B] + 6 * r + 6],
        )  # fmt: skip
        work[layout[SECTION_DEFINITE] + r] = 1.0 if cholesky(p, n, scratch_p) else 0.0


def equality_batch_verdicts(
    arm_out: Array,
    arm_start: IndexArray,
    positions: IndexArray,
    layout: IndexArray,
    work: Array,
    tolerance: float,
) -> None:
    """For each request the caller answered (its x̃, and y when it has one, in `work`): the
    certificate measures of its scaled equality QP at x̃ (`certificate_measures`) and
    max|s·x̃ − φ| against its closed form φ in `arm_out` (the cross-check's comparison).
    Layout as `equality_batch_programs`; a request not answered gets a NaN difference."""
    empty = np.zeros(0)
    for r in range(positions.shape[0]):
        if work[layout[SECTION_ANSWERED] + r] == 0.0:
            work[layout[SECTION_DIFFERENCE] + r] = math.nan
            continue
        k = positions[r]
        first, last = arm_start[k], arm_start[k + 1]
        n = 6 * (last - first)
        v0 = layout[SECTIONS + 2 * r]
        m0 = layout[SECTIONS + 2 * r + 1]
        x = work[layout[SECTION_X] + v0 : layout[SECTION_X] + v0 + n]
        y_length = 6 if work[layout[SECTION_HAS_Y] + r] != 0.0 else 0  # 0: no multipliers
        y = work[layout[SECTION_Y] + 6 * r : layout[SECTION_Y] + 6 * r + y_length]
        measures = layout[SECTION_MEASURES] + MEASURES * r
        certificate_measures(
            work[layout[SECTION_P] + m0 : layout[SECTION_P] + m0 + n * n].reshape((n, n)),
            work[layout[SECTION_Q] + v0 : layout[SECTION_Q] + v0 + n],
            work[layout[SECTION_A] + 6 * v0 : layout[SECTION_A] + 6 * v0 + 6 * n].reshape((6, n)),
            work[layout[SECTION_B] + 6 * r : layout[SECTION_B] + 6 * r + 6],
            np.zeros((0, n)), empty, empty, empty, x, y, empty, empty, np.zeros(n + 2),
            tolerance, work[layout[SECTION_GRADIENT] + v0 : layout[SECTION_GRADIENT] + v0 + n],
            work[measures : measures + MEASURES],
        )  # fmt: skip
        worst = 0.0
        s = work[layout[SECTION_SCALE] + r]
        for arm in range(first, last):
            for j in range(6):
                gap = abs(x[6 * (arm - first) + j] * s - arm_out[arm, ARM_OUT_WRENCH + j])
                if gap > worst or math.isnan(gap):
                    worst = gap
        work[layout[SECTION_DIFFERENCE] + r] = worst


def certificate_holds(primal: float, stationarity: float, gap: float, tolerance: float) -> bool:
    """True if a certificate with these measures (each relative) is within `tolerance`: the one
    rule of `allocsvc.solvers.solution.Certificate.holds` and of the compiled cross-check's
    verdicts (`equality_batch_decisions`). NaN never holds."""
    return primal <= tolerance and stationarity <= tolerance and gap <= tolerance


def cross_check_bound(difference: float, unit: float, relative: float) -> tuple[float, bool]:
    """The cross-check's absolute tolerance relative · unit (unit = max|φ|, 1 for φ = 0) and
    whether the solver's distance `difference` to the closed form is within it (NaN is not):
    the one rule of `allocsvc.solvers.cross_check` and of `equality_batch_decisions`."""
    tolerance = relative * unit
    return tolerance, difference <= tolerance


VERDICT_DECIDED = 0  # 1: certified, so the three below stand; 0: left to the caller
VERDICT_DIFFERENCE = 1  # max|s·x̃ − φ| [N or N m]
VERDICT_BOUND = 2  # relative · unit [N or N m]
VERDICT_AGREES = 3  # 1 if the difference is within the tolerance
VERDICTS = 4


def equality_batch_decisions(
    layout: IndexArray,
    work: Array,
    count: int,
    certificate_tolerance: float,
    relative: float,
    verdicts: Array,
) -> None:
    """Each request's cross-check verdict from `equality_batch_verdicts`' measures, into
    `verdicts` (count, VERDICTS): decided when its answer is certified as it stands (answered,
    finite, the backend's y fits, `certificate_holds`), with the tolerance and the comparison
    of `cross_check_bound`. An undecided one (no answer, a y to re-fit, a failed certificate) is
    left to the caller, whose general route says why."""
    for r in range(count):
        measures = layout[SECTION_MEASURES] + MEASURES * r
        decided = (
            work[layout[SECTION_ANSWERED] + r] == 1.0
            and work[measures + MEASURE_FINITE] == 1.0
            and work[measures + MEASURE_NEEDS_FIT] == 0.0
            and certificate_holds(
                work[measures + MEASURE_PRIMAL],
                work[measures + MEASURE_STATIONARITY],
                work[measures + MEASURE_GAP],
                certificate_tolerance,
            )
        )
        difference = work[layout[SECTION_DIFFERENCE] + r]
        tolerance, agrees = cross_check_bound(difference, work[layout[SECTION_UNIT] + r], relative)
        verdicts[r, VERDICT_DECIDED] = 1.0 if decided else 0.0
        verdicts[r, VERDICT_DIFFERENCE] = difference
        verdicts[r, VERDICT_BOUND] = tolerance
        verdicts[r, VERDICT_AGREES] = 1.0 if agrees else 0.0


def limit_slacks(
    rows: Array,
    rhs: Array,
    row_arm: NDArray[np.int64],
    cone_matrices: Array,
    cone_parts: NDArray[np.int64],
    cone_directions: Array,
    cone_bounds: Array,
    cone_arm: NDArray[np.int64],
    phi: Array,
    out: Array,
) -> float:
    """The slack of every packed limit row and cone at φ, into `out`; returns the smallest.

    Row r acts on arm a = row_arm[r] only: out[r] = rhs[r] − rows[r]·φ[6a : 6a + 6].
    Cone c (arm a, part p = 0 for the force, 3 for the torque):
    out[m + c] = directions[c]·f_a + bounds[c] − ‖matrices[c]·φ[6a + p : 6a + p + 3]‖
    (a 2-row cone has a zero third row). The smallest slack is inf when there is none, NaN
    when one is NaN.
    `allocsvc.allocation.limits.constraints.LimitConstraints` states what the rows mean.
    """
    smallest = math.inf
    m = rows.shape[0]
    for r in range(m):
        start = 6 * row_arm[r]
        total = 0.0
        for j in range(6):
            total += rows[r, j] * phi[start + j]
        slack = rhs[r] - total
        out[r] = slack
        if slack < smallest or math.isnan(slack):  # a NaN stays
            smallest = slack
    for c in range(cone_bounds.shape[0]):
        force = 6 * cone_arm[c]
        part = force + cone_parts[c]
        squares = 0.0
        for i in range(3):
            inside = 0.0
            for j in range(3):
                inside += cone_matrices[c, i, j] * phi[part + j]
            squares += inside * inside
        along = 0.0
        for j in range(3):
            along += cone_directions[c, j] * phi[force + j]
        slack = along + cone_bounds[c] - math.sqrt(squares)
        out[m + c] = slack
        if slack < smallest or math.isnan(slack):  # a NaN stays
            smallest = slack
    return smallest


ENTRIES = (
    "scale_program_arrays",
    "certificate_measures",
    "equality_program_of_rows",
    "positive_definite",
    "limit_slacks",
    "scaled_equality_program_of_rows",
    "equality_batch_programs",
    "equality_batch_verdicts",
)
"""The functions `allocsvc.kernels.programs` compiles, each with `HELPERS` inline."""

HELPERS = (
    "certificate_holds",
    "cross_check_bound",
    "equality_batch_decisions",
    "scaled_equality_program_of_rows",
    "certificate_measures",
    "equality_program_of_rows",
    "scale_program_arrays",
    "power_of_two",
    "largest_entry",
    "largest_of",
    "scale_rows",
    "apply_grasp",
    "cholesky",
)
"""The functions the entries call."""
