"""The optimality certificate every solver answer passes before it is called a solution.

A backend's word "solved" is not enough (measured: Clarabel reported ``Solved`` on a friction
problem whose cost was 24 % above the optimum). For a convex program, a primal point x and
multipliers (y, z, u) prove x optimal when

- x is feasible:        A x = b, G x ≤ h, lb ≤ x ≤ ub, (aᵀx + d, M x + c) ∈ SOC;
- the duals are:        z ≥ 0, signed bounds on the side that is active, u ∈ SOC;
- stationarity holds:   P x + q + Aᵀ y + Gᵀ z + z_bounds − Σ (a u₀ + Mᵀ u₁) = 0;
- the gap closes:       zᵀ(h − G x) + bound terms + Σ uᵀ(aᵀx + d, M x + c) = 0,

since then the Lagrangian bound meets f(x). Here each of the four is *measured* on the scaled
program (data of order one, see `scaling`), with the backend's multipliers projected onto their
cones first (so dual feasibility is exact) and y re-fitted by least squares (its sign convention
varies between backends and it is free anyway). An answer is certified when the primal
infeasibility, the stationarity residual and the gap are each within the backend's tolerance
(`tolerances.CERTIFICATE_TOLERANCE`).

When the backend's own multipliers miss (DAQP's proximal iterations on a singular P leave them
≈ 1e-7 off while x is exact), a program without cones gets a second chance: multipliers
re-fitted by non-negative least squares on the rows active at x. Any multipliers that pass are
a proof; where they come from does not matter.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..kernels import program_rows
from ..kernels.programs import bounds_of, kernel, rows_of
from .quadratic_program import QuadraticProgram
from .solution import Certificate, Duals

Array = NDArray[np.float64]


def project_onto_cone(u: Array) -> Array:
    """The Euclidean projection of u = (t, v) onto the second-order cone ‖v‖ ≤ t."""
    t, v = float(u[0]), u[1:]
    norm = float(np.linalg.norm(v))
    if norm <= t:
        return u
    if norm <= -t:
        return np.zeros_like(u)
    return 0.5 * (t + norm) * np.concatenate([[1.0], v / norm])


def _uncertifiable(tolerance: float) -> Certificate:
    nan = float("nan")
    return Certificate(nan, nan, nan, tolerance)


def certify(
    program: QuadraticProgram, x: Array, duals: Duals | None, tolerance: float
) -> Certificate:
    """Measure the KKT conditions of `program` at x with the backend's multipliers.

    Parameters
    ----------
    program
        The (scaled) program.
    x
        The (scaled) primal answer.
    duals
        The backend's multipliers; None is enough only for a program with no constraint but
        equalities (their multipliers are re-fitted).
    tolerance
        Relative bound for each measure.
    """
    x = np.ascontiguousarray(x, dtype=float)
    n = x.shape[0]
    bounded = _has_bounds(program)
    if (program.G is not None or program.cones or bounded) and duals is None:
        return _uncertifiable(tolerance)
    duals = duals or Duals()
    a, b = rows_of(program.A, program.b, n)
    g, h = rows_of(program.G, program.h, n)
    z = _EMPTY
    if g.shape[0]:
        if duals.inequality is None or duals.inequality.shape != (g.shape[0],):
            return _uncertifiable(tolerance)
        z = np.ascontiguousarray(duals.inequality, dtype=float)
    lower, upper = bounds_of(program.lb, program.ub, n)
    z_bounds = _EMPTY
    if bounded:
        if duals.bounds is None or duals.bounds.shape != x.shape:
            return _uncertifiable(tolerance)
        z_bounds = np.ascontiguousarray(duals.bounds, dtype=float)
    cone_terms = _cone_terms(program, x, duals, n)
    if cone_terms is None:
        return _uncertifiable(tolerance)
    y = _EMPTY
    if duals.equality is not None and a.shape[0] and duals.equality.shape == (a.shape[0],):
        y = np.ascontiguousarray(duals.equality, dtype=float)
    p = np.ascontiguousarray(program.P, dtype=float)
    q = np.ascontiguousarray(program.q, dtype=float)
    return _measure(p, q, a, b, g, h, lower, upper, x, y, z, z_bounds, cone_terms, tolerance)


def certify_arrays(
    p: Array, q: Array, a: Array, b: Array, x: Array, y: Array, tolerance: float
) -> Certificate:
    """`certify` for a program with equalities only, from C-contiguous arrays (y: the
    backend's multipliers of A, or empty)."""
    none, empty, cone_terms = absent_parts(p.shape[0])
    y = y if y.shape == (a.shape[0],) else _EMPTY
    return _measure(
        p, q, a, b, none, empty, empty, empty, x, y, empty, empty, cone_terms, tolerance
    )


def _measure(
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
) -> Certificate:
    """The certificate from the program kernel's measures (y re-fitted when the backend's
    does not fit)."""
    n = x.shape[0]
    gradient = np.empty(n)
    measures = np.empty(program_rows.MEASURES)
    # numba compiles a read-only array as another signature: a backend's read-only answer is
    # copied, so the one signature the warm-up compiles serves every backend.
    x, y, z = (part if part.flags.writeable else part.copy() for part in (x, y, z))
    kernel("certificate_measures", variables=n)(
        p, q, a, b, g, h, lower, upper, x, y, z, z_bounds, cone_terms, tolerance, gradient, measures
    )
    if measures[program_rows.MEASURE_FINITE] != 1.0:
        return _uncertifiable(tolerance)
    stationarity = float(measures[program_rows.MEASURE_STATIONARITY])
    if measures[program_rows.MEASURE_NEEDS_FIT] != 0.0:
        # y is free and backends differ in its sign: the least-squares y.
        fitted, *_ = np.linalg.lstsq(a.T, -gradient, rcond=None)
        stationarity = _largest(gradient + a.T @ fitted) / float(
            measures[program_rows.MEASURE_GRADIENT_SCALE]
        )
    return Certificate(
        primal_infeasibility=float(measures[program_rows.MEASURE_PRIMAL]),
        stationarity=stationarity,
        gap=float(measures[program_rows.MEASURE_GAP]),
        tolerance=tolerance,
    )


_ABSENT: dict[int, tuple[Array, Array, Array]] = {}


def absent_parts(n: int) -> tuple[Array, Array, Array]:
    """Stand-ins for what a program of n variables lacks, as the program kernels take them: no
    rows (0 × n), an empty vector, zero cone terms (n + 2). Shared, so never written (the
    kernels only read them; flagging them read-only would give numba another signature)."""
    parts = _ABSENT.get(n)
    if parts is None:
        parts = (np.zeros((0, n)), np.zeros(0), np.zeros(n + 2))
        _ABSENT[n] = parts
    return parts


_EMPTY = np.zeros(0)  # zero-size: nothing writes it (not read-only: numba types those apart)


def _cone_terms(program: QuadraticProgram, x: Array, duals: Duals, n: int) -> Array | None:
    """What the cones add to the measures: stationarity (n), violation, complementarity; None
    when the backend's cone multipliers do not match the cones."""
    terms = np.zeros(n + 2)
    if not program.cones:
        return terms
    if len(duals.cones) != len(program.cones):
        return None
    violation = 0.0
    for cone, multiplier in zip(program.cones, duals.cones, strict=True):
        if multiplier.shape != (cone.matrix.shape[0] + 1,):
            return None
        u = project_onto_cone(np.asarray(multiplier, dtype=float))
        t = float(cone.direction @ x + cone.bound)
        v = cone.matrix @ x + cone.offset
        violation = max(violation, float(np.linalg.norm(v)) - t)
        terms[:n] -= cone.direction * u[0] + cone.matrix.T @ u[1:]
        terms[n + 1] += float(u[0] * t + u[1:] @ v)
    terms[n] = violation
    return terms


def _largest(vector: Array) -> float:
    """max|v| (0 for an empty v)."""
    return float(np.abs(vector).max()) if vector.size else 0.0


def certify_with_refit(
    program: QuadraticProgram, x: Array, duals: Duals | None, tolerance: float
) -> Certificate:
    """`certify` with the backend's multipliers, then (no cones) with re-fitted ones."""
    certificate = certify(program, x, duals, tolerance)
    if certificate.ok or program.has_cones:
        return certificate
    refitted = refit_duals(program, np.asarray(x, dtype=float), tolerance)
    if refitted is None:
        return certificate
    second = certify(program, x, refitted, tolerance)
    return second if second.ok else certificate


def refit_duals(program: QuadraticProgram, x: Array, tolerance: float) -> Duals | None:
    """Multipliers for the rows active at x (slack ≤ tolerance), by non-negative least squares.

    Minimises ‖P x + q + Aᵀ y + G_activeᵀ z + bound terms‖ over z ≥ 0 (y free, as y⁺ − y⁻).
    With no equality and nothing active the only multipliers KKT allows are zeros: they are
    returned, so that an interior optimum (P x + q = 0) is certified and any other point is not.
    None when the least-squares fit fails.
    """
    from scipy.optimize import nnls

    n = x.shape[0]
    columns: list[Array] = []
    kinds: list[tuple[str, int]] = []
    if program.A is not None and program.A.shape[0]:
        for row in range(program.A.shape[0]):
            columns += [program.A[row], -program.A[row]]
            kinds += [("y+", row), ("y-", row)]
    if program.G is not None and program.h is not None:
        slack = program.h - program.G @ x
        for active_row in np.flatnonzero(slack <= tolerance * max(1.0, float(np.abs(x).max()))):
            columns.append(program.G[active_row])
            kinds.append(("z", int(active_row)))
    eye = np.eye(n)
    for side, bound, sign in (("ub", program.ub, 1.0), ("lb", program.lb, -1.0)):
        if bound is None:
            continue
        active = np.isfinite(bound) & (
            np.abs(bound - x) <= tolerance * max(1.0, float(np.abs(x).max()))
        )
        for active_index in np.flatnonzero(active):
            columns.append(sign * eye[active_index])
            kinds.append((side, int(active_index)))
    weights: Array = np.zeros(0)
    if columns:
        matrix = np.column_stack(columns)
        gradient = program.P @ x + program.q
        try:
            weights, _ = nnls(matrix, -gradient, maxiter=50 * matrix.shape[1])
        except (RuntimeError, ValueError):
            return None
    equality = np.zeros(0 if program.A is None else program.A.shape[0])
    inequality = None if program.G is None else np.zeros(program.G.shape[0])
    bounds = None if program.lb is None and program.ub is None else np.zeros(n)
    for (kind, index), weight in zip(kinds, weights, strict=True):
        if kind == "y+":
            equality[index] += weight
        elif kind == "y-":
            equality[index] -= weight
        elif kind == "z" and inequality is not None:
            inequality[index] = weight
        elif bounds is not None:
            bounds[index] += weight if kind == "ub" else -weight
    return Duals(equality=equality if equality.size else None, inequality=inequality, bounds=bounds)


def _has_bounds(program: QuadraticProgram) -> bool:
    return any(
        bound is not None and bool(np.any(np.isfinite(bound))) for bound in (program.lb, program.ub)
    )
