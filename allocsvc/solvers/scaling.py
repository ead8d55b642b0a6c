"""Normalisation of a program before any solver sees it, and the way back.

A solver's tolerances are absolute numbers (DAQP's primal tolerance, Clarabel's gap and
feasibility tolerances, OSQP's eps): stated on a problem whose costs are 1e8 or whose forces are
1e6 N they mean something else than on a unit problem, and answers drift (measured: the exact
friction cone was 24 % off in cost at cost weight 1e8, and DAQP found nothing at weight 1e12).
So every program is restated in units where its data are of order one:

    x = s · x̃                        (variable scale s [N or N m], from the caller's hint)
    objective / (s² · p)             (p = max|P|; by s · max|q| when P = 0)
    each row of A, G, each cone / r  (r = the row's largest entry)

Every factor is rounded to a power of two, so the restatement itself is exact in floating
point: a problem scaled by 2^k gives bit for bit the same answer, and any other factor the
same answer up to the solver's own (now scale-free) accuracy. The matrices of the scaled
program depend only on the original matrices, never on s: a solver session set up for one
scaled program (the stream cache's) stays valid when only h, φ_int and with them s change.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..kernels.program_rows import power_of_two
from ..kernels.programs import bounds_of, kernel, rows_of
from .quadratic_program import QuadraticProgram, SecondOrderCone

Array = NDArray[np.float64]


def _row_scales(matrix: Array) -> Array:
    """Power-of-two scale of each row's largest entry (1 for a zero or non-finite row)."""
    largest = np.abs(matrix).max(axis=1) if matrix.shape[1] else np.zeros(matrix.shape[0])
    return np.array([power_of_two(float(value)) for value in largest])


@dataclass(frozen=True)
class ProgramScaling:
    """How a program was restated (see the module docstring): what maps its answer back.

    Attributes
    ----------
    variable
        s: x = s · x̃ [units of x].
    """

    variable: float

    def primal(self, x_scaled: Array) -> Array:
        """x = s · x̃ in the original units."""
        return np.asarray(x_scaled, dtype=float) * self.variable


def default_variable_scale(program: QuadraticProgram) -> float:
    """A magnitude of x from the program's own data, for callers without a better hint.

    The largest right-hand side relative to its row (equalities, inequalities, cone offsets and
    bounds, finite ones only) and, when P ≠ 0, max|q| / max|P|; 1 when all are zero. Callers
    that know the size of the answer (the allocation knows h and the closed form) pass that
    instead: a generous bound of 1e4 N on a 10 N task would otherwise set s too large.
    """
    candidates: list[float] = []
    if program.A is not None and program.b is not None and program.A.shape[0]:
        candidates.append(float(np.max(np.abs(program.b) / _row_scales(program.A))))
    if program.G is not None and program.h is not None and program.G.shape[0]:
        candidates.append(float(np.max(np.abs(program.h) / _row_scales(program.G))))
    for bound in (program.lb, program.ub):
        if bound is not None:
            finite = np.abs(bound[np.isfinite(bound)])
            if finite.size:
                candidates.append(float(finite.max()))
    for cone in program.cones:
        r = _cone_scale(cone)
        candidates.append(float(max(np.abs(cone.offset).max(initial=0.0), abs(cone.bound))) / r)
    p_max = float(np.abs(program.P).max()) if program.P.size else 0.0
    if p_max > 0.0:
        candidates.append(float(np.abs(program.q).max(initial=0.0)) / p_max)
    finite_candidates = [c for c in candidates if math.isfinite(c) and c > 0.0]
    return power_of_two(max(finite_candidates)) if finite_candidates else 1.0


def scale_program(
    program: QuadraticProgram, variable_scale: float | None = None
) -> tuple[QuadraticProgram, ProgramScaling]:
    """The program restated in scale-free units, and the scaling that maps its answer back.

    Parameters
    ----------
    program
        The program in its own units.
    variable_scale
        A magnitude of the answer x (rounded to a power of two here); None: derived from the
        program (`default_variable_scale`).
    """
    s = (
        power_of_two(variable_scale)
        if variable_scale is not None and variable_scale > 0.0
        else default_variable_scale(program)
    )
    p = np.ascontiguousarray(program.P, dtype=float)
    n = p.shape[0]
    a, b = rows_of(program.A, program.b, n)
    g, h = rows_of(program.G, program.h, n)
    lower, upper = bounds_of(program.lb, program.ub, n)
    out = [np.empty_like(part) for part in (p, program.q, a, b, g, h, lower, upper)]
    kernel("scale_program_arrays", variables=n)(
        p, np.ascontiguousarray(program.q, dtype=float), a, b, g, h, lower, upper, s, *out
    )
    out_p, out_q, out_a, out_b, out_g, out_h, out_lower, out_upper = out
    has_a = program.A is not None and program.b is not None
    has_g = program.G is not None and program.h is not None
    scaled = QuadraticProgram(
        P=out_p,
        q=out_q,
        A=out_a if has_a else program.A,
        b=out_b if has_a else program.b,
        G=out_g if has_g else program.G,
        h=out_h if has_g else program.h,
        lb=None if program.lb is None else out_lower,
        ub=None if program.ub is None else out_upper,
        cones=tuple(_scaled_cone(cone, s) for cone in program.cones),
    )
    return scaled, ProgramScaling(variable=s)


def _cone_scale(cone: SecondOrderCone) -> float:
    """Power-of-two scale of a cone's largest coefficient (its rows scale together)."""
    return power_of_two(float(max(np.abs(cone.matrix).max(), np.abs(cone.direction).max())))


def _scaled_cone(cone: SecondOrderCone, s: float) -> SecondOrderCone:
    r = _cone_scale(cone)
    return SecondOrderCone(
        matrix=cone.matrix / r,
        offset=cone.offset / (r * s),
        direction=cone.direction / r,
        bound=cone.bound / (r * s),
    )


def variable_scale_at(program: QuadraticProgram, guess: Array) -> float | None:
    """The s that makes the scaled quadratic term ½ x̃ᵀP̃x̃ equal to 1 at `guess`.

    `guess` is a point of the answer's expected size (for an allocation: the unconstrained
    optimum, which costs no more than the constrained one). Interior-point solvers stop on an
    absolute gap when the objective is below 1 and on a relative one above it; scaled so, the
    objective is at least of order one and the gap tolerance is relative. Measured on the
    seeded cone problems of the tests (36 problems, 2–8 arms): cost within 5e-11 of the
    reference, against 5e-8 with s = max|h|. None when the quadratic term vanishes there.
    """
    p_max = float(np.abs(program.P).max()) if program.P.size else 0.0
    guess = np.asarray(guess, dtype=float)
    size = float(np.abs(guess).max(initial=0.0))
    if not (p_max > 0.0 and math.isfinite(p_max) and 0.0 < size < math.inf):
        return None
    unit = guess / size  # the quadratic form of the unit vector: no overflow for any size
    quadratic = 0.5 * float(unit @ program.P @ unit)
    if not (quadratic > 0.0 and math.isfinite(quadratic)):
        return None
    return size * math.sqrt(quadratic / power_of_two(p_max))
