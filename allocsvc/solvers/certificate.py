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
    x = np.asarray(x, dtype=float)
    bounded = _has_bounds(program)
    if (program.G is not None or program.cones or bounded) and duals is None:
        return _uncertifiable(tolerance)
    duals = duals or Duals()
    px = program.P @ x
    gradient = px + program.q
    violation = 0.0
    gap = 0.0
    if program.G is not None and program.h is not None and program.G.shape[0]:
        if duals.inequality is None or duals.inequality.shape != (program.G.shape[0],):
            return _uncertifiable(tolerance)
        z = np.maximum(duals.inequality, 0.0)
        slack = program.h - program.G @ x
        violation = max(violation, -float(slack.min(initial=0.0)))
        gradient = gradient + program.G.T @ z
        gap += float(z @ np.maximum(slack, 0.0))
    if bounded:
        if duals.bounds is None or duals.bounds.shape != x.shape:
            return _uncertifiable(tolerance)
        upper = np.inf * np.ones_like(x) if program.ub is None else program.ub
        lower = -np.inf * np.ones_like(x) if program.lb is None else program.lb
        z_upper = np.where(np.isfinite(upper), np.maximum(duals.bounds, 0.0), 0.0)
        z_lower = np.where(np.isfinite(lower), np.maximum(-duals.bounds, 0.0), 0.0)
        finite_upper = np.where(np.isfinite(upper), upper, x)
        finite_lower = np.where(np.isfinite(lower), lower, x)
        violation = max(
            violation,
            float(np.max(x - finite_upper, initial=0.0)),
            float(np.max(finite_lower - x, initial=0.0)),
        )
        gradient = gradient + z_upper - z_lower
        gap += float(z_upper @ np.maximum(finite_upper - x, 0.0))
        gap += float(z_lower @ np.maximum(x - finite_lower, 0.0))
    if program.cones:
        if len(duals.cones) != len(program.cones):
            return _uncertifiable(tolerance)
        for cone, multiplier in zip(program.cones, duals.cones, strict=True):
            if multiplier.shape != (cone.matrix.shape[0] + 1,):
                return _uncertifiable(tolerance)
            u = project_onto_cone(np.asarray(multiplier, dtype=float))
            t = float(cone.direction @ x + cone.bound)
            v = cone.matrix @ x + cone.offset
            violation = max(violation, float(np.linalg.norm(v)) - t)
            gradient = gradient - (cone.direction * u[0] + cone.matrix.T @ u[1:])
            gap += float(u[0] * t + u[1:] @ v)
    gradient_scale = max(1.0, _largest(px), _largest(program.q))
    if program.A is not None and program.b is not None and program.A.shape[0]:
        violation = max(violation, _largest(program.A @ x - program.b))
        gradient = _with_equality_multipliers(
            program.A, gradient, duals.equality, tolerance * gradient_scale
        )
    objective = float(0.5 * x @ px + program.q @ x)
    return Certificate(
        primal_infeasibility=violation / max(1.0, _largest(x)),
        stationarity=_largest(gradient) / gradient_scale,
        gap=abs(gap) / max(1.0, abs(objective)),
        tolerance=tolerance,
    )


def _largest(vector: Array) -> float:
    """max|v| (0 for an empty v); ndarray methods, not np.max: this runs on every solve."""
    return float(np.abs(vector).max()) if vector.size else 0.0


def _with_equality_multipliers(a: Array, gradient: Array, y: Array | None, enough: float) -> Array:
    """The stationarity residual after Aᵀy: with the backend's y if that leaves at most
    `enough`, else with y re-fitted by least squares (y is free; a backend may use the other
    sign)."""
    if y is not None and y.shape == (a.shape[0],):
        residual = gradient + a.T @ y
        if _largest(residual) <= enough:
            return residual
    fitted, *_ = np.linalg.lstsq(a.T, -gradient, rcond=None)
    return gradient + a.T @ fitted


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
    gradient = program.P @ x + program.q
    if not columns:
        return None
    matrix = np.column_stack(columns)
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
