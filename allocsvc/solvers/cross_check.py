"""Cross-check: re-solve with an independent solver and compare, never silently."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..kernels.program_rows import cross_check_bound
from ..tolerances import cross_check_tolerance
from .quadratic_program import EqualityBatch, EqualityRows, QuadraticProgram
from .solve import solve_equality_batch, solve_program

Array = NDArray[np.float64]


class CrossCheck(NamedTuple):
    """Outcome of a cross-check (wire: ``cross_check``). Immutable; a named tuple, since a
    gathered group makes one per request (a frozen dataclass costs several times more).

    Attributes
    ----------
    solver
        The backend that re-solved the problem.
    max_abs_diff
        max|φ_solver − φ| [N or N m]; NaN when the solver found nothing.
    tolerance
        The absolute tolerance applied: tol(solver) · max|φ| (tol(solver) when φ = 0).
    agrees
        Whether max_abs_diff ≤ tolerance (False when the solver failed).
    """

    solver: str
    max_abs_diff: float
    tolerance: float
    agrees: bool


def cross_check(program: QuadraticProgram | EqualityRows, phi: Array, solver: str) -> CrossCheck:
    """Solve `program` with `solver` (scaled and certified) and compare its answer with `phi`.

    The tolerance is relative to the size of the answer with no absolute floor, so it means
    the same at every scale.
    """
    size = float(np.abs(phi).max()) if phi.size else 0.0  # the method: np.max costs more
    unit = size if size > 0.0 else 1.0
    solution = solve_program(program, solver, variable_scale=unit)
    if not solution.found or solution.x is None:
        diff = float("nan")
    else:
        diff = float(np.abs(solution.x - phi).max()) if phi.size else 0.0
    tolerance, agrees = cross_check_bound(diff, unit, cross_check_tolerance(solver))
    return CrossCheck(solver, diff, tolerance, agrees)


def cross_check_batch(batch: EqualityBatch, solver: str) -> list[CrossCheck]:
    """Cross-check the closed forms of many solved requests in one pass: each request's
    equality QP re-solved by `solver` (scaled and certified, `solve_equality_batch`) and
    compared with its closed-form wrenches φ (the batch's ``arm_out``).

    The same verdict as `cross_check` on each request's program and φ, for a gathered group of
    requests (a payload's batch, JSON Lines, lone requests answered together): two compiled
    calls around the backend's solves instead of two per request.
    """
    answers = solve_equality_batch(batch, solver)
    relative = cross_check_tolerance(solver)
    checks = []
    for found, unit, diff in zip(answers.found, answers.units, answers.differences, strict=True):
        tolerance, agrees = cross_check_bound(diff, unit, relative)
        checks.append(CrossCheck(solver, diff, tolerance, found and agrees))
    return checks
