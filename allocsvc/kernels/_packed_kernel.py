"""numba kernel of `allocsvc.kernels.packed` (imports numba): packed requests → φ, h, cost,
residual.

The formulas and the certification rules are in `allocsvc.kernels.packed`'s docstring; the order of
the floating-point operations for h follows `allocsvc.core.load` so both paths round alike.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from ..core.distribution import ILL_CONDITIONED_THRESHOLD, RELATIVE_RESIDUAL_THRESHOLD
from ..core.spatial import QUATERNION_NORM_TOLERANCE
from .packed import (
    ARM_COST,
    ARM_COST_FRAME,
    ARM_POSITION,
    ARM_QUATERNION,
    COST_FRAME_GRAPPLE,
    COST_FRAME_LOAD,
    COST_FRAME_TASK,
    FALLBACK_CONDITION,
    FALLBACK_INPUT,
    FALLBACK_RESIDUAL,
    LOAD_ACCELERATION,
    LOAD_ANGULAR_ACCELERATION,
    LOAD_ANGULAR_VELOCITY,
    LOAD_COM,
    LOAD_GIVEN_H,
    LOAD_GRAVITY,
    LOAD_HAS_INERTIA,
    LOAD_INERTIA,
    LOAD_MASS,
    LOAD_POSITION,
    LOAD_QUATERNION,
    LOAD_REQUIRED_WRENCH,
    LOAD_TASK_WRENCH,
    OUT_COST_ROTATION,
    OUT_LEVER,
    SOLVED,
    SPD_PIVOT_MARGIN,
    SUMMARY_COST,
    SUMMARY_REQUIRED_WRENCH,
    SUMMARY_RESIDUAL,
    SUMMARY_STATUS,
)

Array = NDArray[np.float64]


CONSTANTS = (
    float(LOAD_GIVEN_H),
    float(LOAD_HAS_INERTIA),
    float(ARM_COST_FRAME),
    float(SUMMARY_STATUS),
    float(OUT_COST_ROTATION),
    QUATERNION_NORM_TOLERANCE,
    SPD_PIVOT_MARGIN,
    ILL_CONDITIONED_THRESHOLD,
    RELATIVE_RESIDUAL_THRESHOLD,
)
"""numba freezes globals into the code it caches, and its cache is keyed on *this* file only: a
layout or tolerance changed in `allocsvc.kernels.packed` would leave stale machine code behind.
`allocsvc.kernels.packed` compares `frozen_constants()` with these once per process and
recompiles on a difference."""


@numba.njit(cache=True)
def frozen_constants() -> tuple[float, ...]:  # pragma: no cover - compiled
    """`CONSTANTS` as compiled into the cached machine code."""
    return CONSTANTS


@numba.njit(cache=True, inline="always", nogil=True)
def _rotation(q: Array, start: int, tolerance: float, out: Array) -> bool:  # pragma: no cover
    """R of the unit quaternion q[start:start + 4] = [x, y, z, w] into `out`; False if off-unit."""
    x, y, z, w = q[start], q[start + 1], q[start + 2], q[start + 3]
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not abs(norm - 1.0) <= tolerance:
        return False
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    out[0, 0] = 1 - 2 * (y * y + z * z)
    out[0, 1] = 2 * (x * y - z * w)
    out[0, 2] = 2 * (x * z + y * w)
    out[1, 0] = 2 * (x * y + z * w)
    out[1, 1] = 1 - 2 * (x * x + z * z)
    out[1, 2] = 2 * (y * z - x * w)
    out[2, 0] = 2 * (x * z - y * w)
    out[2, 1] = 2 * (y * z + x * w)
    out[2, 2] = 1 - 2 * (x * x + y * y)
    return True


@numba.njit(cache=True, inline="always", nogil=True)
def _rotated_diagonal(
    r: Array, d0: float, d1: float, d2: float, out: Array
) -> None:  # pragma: no cover - compiled
    """out = R · diag(d) · Rᵀ (3×3)."""
    for i in range(3):
        for j in range(i, 3):
            v = r[i, 0] * d0 * r[j, 0] + r[i, 1] * d1 * r[j, 1] + r[i, 2] * d2 * r[j, 2]
            out[i, j] = v
            out[j, i] = v


@numba.njit(cache=True, inline="always", nogil=True)
def _cost_rotation(
    arm: Array, rl: Array, rg: Array, out: Array
) -> None:  # pragma: no cover - compiled
    """R of the arm's cost frame in the task frame into `out` (rg: the grapple's R in L)."""
    frame = arm[ARM_COST_FRAME]
    for i in range(3):
        for j in range(3):
            if frame == COST_FRAME_GRAPPLE:
                out[i, j] = rl[i, 0] * rg[0, j] + rl[i, 1] * rg[1, j] + rl[i, 2] * rg[2, j]
            elif frame == COST_FRAME_LOAD:
                out[i, j] = rl[i, j]
            else:
                out[i, j] = 1.0 if i == j else 0.0


@numba.njit(cache=True, nogil=True)
def solve_requests(
    loads: Array, arms: Array, arm_start: NDArray[np.int64], wrenches: Array, summary: Array
) -> None:  # pragma: no cover - compiled
    """Fill `wrenches` (A, OUT_FIELDS) and `summary` (K, SUMMARY_FIELDS) (`packed.solve_packed`)."""
    quaternion_tolerance = QUATERNION_NORM_TOLERANCE
    spd_margin = SPD_PIVOT_MARGIN
    condition_threshold = ILL_CONDITIONED_THRESHOLD
    residual_threshold = RELATIVE_RESIDUAL_THRESHOLD
    rl = np.empty((3, 3))  # R_L
    rg = np.empty((3, 3))  # R of a grapple
    rc = np.empty((3, 3))  # R of a cost frame
    tmp = np.empty((3, 3))
    inertia = np.empty((3, 3))
    iw = np.empty((3, 3))
    wf = np.empty((3, 3))
    wt = np.empty((3, 3))
    m = np.empty((6, 6))
    lower = np.empty((6, 6))
    inverse = np.empty((6, 6))
    scale = np.empty(6)
    h = np.empty(6)
    y = np.empty(6)
    com = np.empty(3)
    for k in range(loads.shape[0]):
        row = loads[k]
        first, last = arm_start[k], arm_start[k + 1]
        summary[k, SUMMARY_STATUS] = FALLBACK_INPUT
        finite = True
        for j in range(row.shape[0]):
            if not math.isfinite(row[j]):
                finite = False
        for a in range(first, last):
            for j in range(arms.shape[1]):
                if not math.isfinite(arms[a, j]):
                    finite = False
        if not finite or not _rotation(row, LOAD_QUATERNION, quaternion_tolerance, rl):
            continue
        # Inertia: finite, symmetric to 1e-9 of its scale, Cholesky pivots clearly positive.
        if row[LOAD_HAS_INERTIA] != 0.0:
            big = 0.0
            for i in range(3):
                for j in range(3):
                    inertia[i, j] = row[LOAD_INERTIA + 3 * i + j]
                    big = max(big, abs(inertia[i, j]))
            asym = 0.0
            for i in range(3):
                for j in range(3):
                    asym = max(asym, abs(inertia[i, j] - inertia[j, i]))
            if big == 0.0 or asym > 1e-9 * big:
                continue
            for i in range(3):
                for j in range(i, 3):
                    v = 0.5 * (inertia[i, j] + inertia[j, i])
                    inertia[i, j] = v
                    inertia[j, i] = v
            p0 = inertia[0, 0]
            l10 = inertia[1, 0] / p0 if p0 > 0.0 else 0.0
            l20 = inertia[2, 0] / p0 if p0 > 0.0 else 0.0
            p1 = inertia[1, 1] - l10 * l10 * p0
            l21 = (inertia[2, 1] - l20 * l10 * p0) / p1 if p1 > 0.0 else 0.0
            p2 = inertia[2, 2] - l20 * l20 * p0 - l21 * l21 * p1
            margin = spd_margin * big
            if not (p0 > margin and p1 > margin and p2 > margin):
                continue
        # h (eq. 6), in the operation order of allocsvc.core.load.
        if row[LOAD_GIVEN_H] != 0.0:
            for j in range(6):
                h[j] = row[LOAD_REQUIRED_WRENCH + j]
        else:
            for i in range(3):
                for j in range(3):
                    tmp[i, j] = (
                        rl[i, 0] * inertia[0, j]
                        + rl[i, 1] * inertia[1, j]
                        + rl[i, 2] * inertia[2, j]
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
        h_big = 1.0
        for j in range(6):
            if not math.isfinite(h[j]):
                finite = False
            h_big = max(h_big, abs(h[j]))
        if not finite:
            continue
        for i in range(3):
            com[i] = (
                row[LOAD_POSITION + i]
                + rl[i, 0] * row[LOAD_COM]
                + rl[i, 1] * row[LOAD_COM + 1]
                + rl[i, 2] * row[LOAD_COM + 2]
            )
        # M = Σ B_i W_i B_iᵀ with W_i = blkdiag(Wf, Wt): [[ΣWf, ΣWf Xᵀ], [ΣX Wf, Σ(X Wf Xᵀ + Wt)]].
        for i in range(6):
            for j in range(6):
                m[i, j] = 0.0
        ok = True
        for a in range(first, last):
            arm = arms[a]
            if not _rotation(arm, ARM_QUATERNION, quaternion_tolerance, rg):
                ok = False
                break
            for j in range(6):
                if not arm[ARM_COST + j] > 0.0:
                    ok = False
            if not ok:
                break
            # Lever r_i − r_c and the cost frame's rotation, kept in the arm's output row.
            for i in range(3):
                wrenches[a, OUT_LEVER + i] = (
                    row[LOAD_POSITION + i]
                    + rl[i, 0] * arm[ARM_POSITION]
                    + rl[i, 1] * arm[ARM_POSITION + 1]
                    + rl[i, 2] * arm[ARM_POSITION + 2]
                    - com[i]
                )
            frame = arm[ARM_COST_FRAME]
            d0 = 1.0 / arm[ARM_COST]
            d1 = 1.0 / arm[ARM_COST + 1]
            d2 = 1.0 / arm[ARM_COST + 2]
            e0 = 1.0 / arm[ARM_COST + 3]
            e1 = 1.0 / arm[ARM_COST + 4]
            e2 = 1.0 / arm[ARM_COST + 5]
            _cost_rotation(arm, rl, rg, rc)
            for i in range(3):
                for j in range(3):
                    wrenches[a, OUT_COST_ROTATION + 3 * i + j] = rc[i, j]
            if frame == COST_FRAME_TASK:
                for i in range(3):
                    for j in range(3):
                        wf[i, j] = 0.0
                        wt[i, j] = 0.0
                wf[0, 0], wf[1, 1], wf[2, 2] = d0, d1, d2
                wt[0, 0], wt[1, 1], wt[2, 2] = e0, e1, e2
            else:
                _rotated_diagonal(rc, d0, d1, d2, wf)
                _rotated_diagonal(rc, e0, e1, e2, wt)
            x = wrenches[a, OUT_LEVER]
            yy = wrenches[a, OUT_LEVER + 1]
            z = wrenches[a, OUT_LEVER + 2]
            # X = skew(r): rows [0 -z y; z 0 -x; -y x 0]; XWf = X · Wf.
            for j in range(3):
                xw0 = -z * wf[1, j] + yy * wf[2, j]
                xw1 = z * wf[0, j] - x * wf[2, j]
                xw2 = -yy * wf[0, j] + x * wf[1, j]
                tmp[0, j] = xw0
                tmp[1, j] = xw1
                tmp[2, j] = xw2
            for i in range(3):
                for j in range(3):
                    m[i, j] += wf[i, j]
                    m[3 + i, j] += tmp[i, j]
            # X Wf Xᵀ = (X (X Wf)ᵀ)ᵀ; symmetric, so row i of X times column j of (X Wf)ᵀ.
            for j in range(3):
                c0, c1, c2 = tmp[j, 0], tmp[j, 1], tmp[j, 2]  # row j of X Wf = column of (XWf)ᵀ
                m[3, 3 + j] += -z * c1 + yy * c2 + wt[0, j]
                m[4, 3 + j] += z * c0 - x * c2 + wt[1, j]
                m[5, 3 + j] += -yy * c0 + x * c1 + wt[2, j]
        if not ok:
            continue
        for i in range(3):
            for j in range(3):
                m[i, 3 + j] = m[3 + j, i]
        # Jacobi scaling A = S M S, S = diag(M)^-½; Cholesky A = L Lᵀ.
        for i in range(6):
            if not m[i, i] > 0.0:
                ok = False
        if not ok:
            summary[k, SUMMARY_STATUS] = FALLBACK_CONDITION
            continue
        for i in range(6):
            scale[i] = 1.0 / math.sqrt(m[i, i])
        gershgorin = 0.0
        for i in range(6):
            total = 0.0
            for j in range(6):
                total += abs(m[i, j] * scale[i] * scale[j])
            gershgorin = max(gershgorin, total)
        for j in range(6):
            for i in range(6):
                lower[i, j] = 0.0
        for j in range(6):
            pivot = m[j, j] * scale[j] * scale[j]
            for p in range(j):
                pivot -= lower[j, p] * lower[j, p]
            if not pivot > 0.0:
                ok = False
                break
            lower[j, j] = math.sqrt(pivot)
            for i in range(j + 1, 6):
                v = m[i, j] * scale[i] * scale[j]
                for p in range(j):
                    v -= lower[i, p] * lower[j, p]
                lower[i, j] = v / lower[j, j]
        if not ok:
            summary[k, SUMMARY_STATUS] = FALLBACK_CONDITION
            continue
        # ‖L⁻¹‖_F²: forward substitution on the identity's columns.
        frobenius = 0.0
        for c in range(6):
            for i in range(6):
                if i < c:
                    inverse[i, c] = 0.0
                    continue
                v = 1.0 if i == c else 0.0
                for p in range(c, i):
                    v -= lower[i, p] * inverse[p, c]
                inverse[i, c] = v / lower[i, i]
                frobenius += inverse[i, c] * inverse[i, c]
        if not gershgorin * frobenius <= condition_threshold:
            summary[k, SUMMARY_STATUS] = FALLBACK_CONDITION
            continue
        # y = S A⁻¹ S h: L z = S h, Lᵀ u = z, y = S u.
        for i in range(6):
            v = scale[i] * h[i]
            for p in range(i):
                v -= lower[i, p] * y[p]
            y[i] = v / lower[i, i]
        for i in range(5, -1, -1):
            v = y[i]
            for p in range(i + 1, 6):
                v -= lower[p, i] * y[p]
            y[i] = v / lower[i, i]
        for i in range(6):
            y[i] *= scale[i]
        # φ_i = [Wf (y_f + y_t × r); Wt y_t]; net wrench and cost on the way.
        net0 = net1 = net2 = net3 = net4 = net5 = 0.0
        cost = 0.0
        for a in range(first, last):
            arm = arms[a]
            x = wrenches[a, OUT_LEVER]
            yy = wrenches[a, OUT_LEVER + 1]
            z = wrenches[a, OUT_LEVER + 2]
            u0 = y[0] + (y[4] * z - y[5] * yy)
            u1 = y[1] + (y[5] * x - y[3] * z)
            u2 = y[2] + (y[3] * yy - y[4] * x)
            for i in range(3):
                for j in range(3):
                    rc[i, j] = wrenches[a, OUT_COST_ROTATION + 3 * i + j]
            d0 = 1.0 / arm[ARM_COST]
            d1 = 1.0 / arm[ARM_COST + 1]
            d2 = 1.0 / arm[ARM_COST + 2]
            e0 = 1.0 / arm[ARM_COST + 3]
            e1 = 1.0 / arm[ARM_COST + 4]
            e2 = 1.0 / arm[ARM_COST + 5]
            # In the cost frame's axes: f' = Wf' (Rᵀ u), t' = Wt' (Rᵀ y_t); φ = R [f'; t'].
            fu0 = rc[0, 0] * u0 + rc[1, 0] * u1 + rc[2, 0] * u2
            fu1 = rc[0, 1] * u0 + rc[1, 1] * u1 + rc[2, 1] * u2
            fu2 = rc[0, 2] * u0 + rc[1, 2] * u1 + rc[2, 2] * u2
            tu0 = rc[0, 0] * y[3] + rc[1, 0] * y[4] + rc[2, 0] * y[5]
            tu1 = rc[0, 1] * y[3] + rc[1, 1] * y[4] + rc[2, 1] * y[5]
            tu2 = rc[0, 2] * y[3] + rc[1, 2] * y[4] + rc[2, 2] * y[5]
            fu0, fu1, fu2 = d0 * fu0, d1 * fu1, d2 * fu2
            tu0, tu1, tu2 = e0 * tu0, e1 * tu1, e2 * tu2
            cost += (
                arm[ARM_COST] * fu0 * fu0
                + arm[ARM_COST + 1] * fu1 * fu1
                + arm[ARM_COST + 2] * fu2 * fu2
                + arm[ARM_COST + 3] * tu0 * tu0
                + arm[ARM_COST + 4] * tu1 * tu1
                + arm[ARM_COST + 5] * tu2 * tu2
            )
            f0 = rc[0, 0] * fu0 + rc[0, 1] * fu1 + rc[0, 2] * fu2
            f1 = rc[1, 0] * fu0 + rc[1, 1] * fu1 + rc[1, 2] * fu2
            f2 = rc[2, 0] * fu0 + rc[2, 1] * fu1 + rc[2, 2] * fu2
            t0 = rc[0, 0] * tu0 + rc[0, 1] * tu1 + rc[0, 2] * tu2
            t1 = rc[1, 0] * tu0 + rc[1, 1] * tu1 + rc[1, 2] * tu2
            t2 = rc[2, 0] * tu0 + rc[2, 1] * tu1 + rc[2, 2] * tu2
            net0 += f0
            net1 += f1
            net2 += f2
            net3 += yy * f2 - z * f1 + t0
            net4 += z * f0 - x * f2 + t1
            net5 += x * f1 - yy * f0 + t2
            wrenches[a, 0] = f0
            wrenches[a, 1] = f1
            wrenches[a, 2] = f2
            wrenches[a, 3] = t0
            wrenches[a, 4] = t1
            wrenches[a, 5] = t2
            for j in range(6):
                if not math.isfinite(wrenches[a, j]):
                    finite = False
        residual = max(
            abs(net0 - h[0]),
            abs(net1 - h[1]),
            abs(net2 - h[2]),
            abs(net3 - h[3]),
            abs(net4 - h[4]),
            abs(net5 - h[5]),
        )
        for j in range(6):
            summary[k, SUMMARY_REQUIRED_WRENCH + j] = h[j]
        summary[k, SUMMARY_COST] = cost
        summary[k, SUMMARY_RESIDUAL] = residual
        if not (finite and math.isfinite(cost) and math.isfinite(residual)):
            summary[k, SUMMARY_STATUS] = FALLBACK_INPUT
        elif residual > residual_threshold * h_big:
            summary[k, SUMMARY_STATUS] = FALLBACK_RESIDUAL
        else:
            summary[k, SUMMARY_STATUS] = SOLVED
