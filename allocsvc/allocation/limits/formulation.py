"""The constrained allocation as solver programs (QP or SOCP), plus its least-squares relatives.

Three programs, all on φ = col_i(f_i, t_i) in task axes at the grapple origins:

1. *Allocation* — min (φ − φ_int)ᵀ C (φ − φ_int)  s.t.  B φ = h,  limits.
   As ½φᵀPφ + qᵀφ: P = 2C, q = −2Cφ_int. A QP when every limit is linear (boxes, pyramids,
   normal and torsion bounds), an SOCP with an exact friction cone or a norm bound.
2. *Closest achievable wrench* (stage 1 of least squares) — over z = [φ; s]:
   min s  s.t.  ‖B φ − h‖₂ ≤ s,  limits.  A linear objective with one extra cone, so an interior-
   point solver meets its tolerance on ‖Bφ − h‖ itself, not on its square. For linear limits
   the QP form min ‖Bφ − h‖² (singular P = 2BᵀB) goes to DAQP instead, which solves it exactly.
3. *Cheapest among the closest* (stage 2) — min (φ − φ_int)ᵀC(φ − φ_int)  s.t.  limits,
   |B φ − w₁| ≤ δ componentwise, with w₁ = Bφ₁ from stage 1. The projection w* of h onto the
   achievable set B(limits) is unique, so stage 2 is well posed; δ absorbs stage 1's round-off
   (a zero-width band could be empty by 1e-10).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from ...solvers.quadratic_program import QuadraticProgram, SecondOrderCone
from .constraints import LimitConstraints

Array = NDArray[np.float64]


def allocation_program(
    grasp: Array, cost: Array, constraints: LimitConstraints
) -> QuadraticProgram:
    """Program 1 with h = 0 and φ_int = 0: a template; `with_request` fills in h and φ_int.

    Parameters
    ----------
    grasp
        B, shape (6, 6n).
    cost
        C in task axes, shape (6n, 6n), SPD.
    constraints
        The limits as rows and cones.
    """
    size = cost.shape[0]
    return QuadraticProgram(
        P=2.0 * cost,
        q=np.zeros(size),
        A=grasp,
        b=np.zeros(6),
        G=constraints.G if constraints.has_linear else None,
        h=constraints.g if constraints.has_linear else None,
        cones=constraints.cones,
    )


def linear_cost(cost: Array, internal_wrench: Array | None) -> Array:
    """q = −2 C φ_int (zero without a commanded squeeze)."""
    if internal_wrench is None:
        return np.zeros(cost.shape[0])
    return np.asarray(-2.0 * cost @ internal_wrench, dtype=float)


def with_request(template: QuadraticProgram, h: Array, q: Array) -> QuadraticProgram:
    """The template with this request's right-hand side h [N, N m] and linear cost q."""
    return replace(template, b=np.asarray(h, float), q=q)


def closest_wrench_program(
    grasp: Array, constraints: LimitConstraints, h: Array
) -> QuadraticProgram:
    """Program 2 over z = [φ; s] (size 6n + 1): min s s.t. ‖Bφ − h‖ ≤ s and the limits."""
    size = grasp.shape[1]

    def pad(matrix: Array) -> Array:
        return np.hstack([matrix, np.zeros((matrix.shape[0], 1))])

    cones = [
        SecondOrderCone(pad(c.matrix), c.offset, np.append(c.direction, 0.0), c.bound)
        for c in constraints.cones
    ]
    e_s = np.zeros(size + 1)
    e_s[-1] = 1.0
    cones.append(SecondOrderCone(pad(grasp), -np.asarray(h, float), e_s, 0.0))
    return QuadraticProgram(
        P=np.zeros((size + 1, size + 1)),
        q=e_s,
        G=pad(constraints.G) if constraints.has_linear else None,
        h=constraints.g if constraints.has_linear else None,
        cones=tuple(cones),
    )


def closest_wrench_qp(grasp: Array, constraints: LimitConstraints, h: Array) -> QuadraticProgram:
    """Program 2 as a QP for linear limits: min ‖Bφ − h‖² s.t. G φ ≤ g.

    P = 2BᵀB is singular (rank 6); an active-set solver with proximal iterations (DAQP) solves
    it exactly, which pins the closest wrench w* = Bφ down to round-off — the SOCP form only
    to ≈ √(2‖h − w*‖·gap) along the boundary of the achievable set.
    """
    return QuadraticProgram(
        P=2.0 * grasp.T @ grasp,
        q=-2.0 * grasp.T @ np.asarray(h, float),
        G=constraints.G if constraints.has_linear else None,
        h=constraints.g if constraints.has_linear else None,
    )


def cheapest_closest_program(
    template: QuadraticProgram, q: Array, grasp: Array, target: Array, band: float
) -> QuadraticProgram:
    """Program 3: the allocation template without B φ = h, with |B φ − target| ≤ band instead.

    Parameters
    ----------
    template
        Program 1's template (P, limits).
    q
        Linear cost −2Cφ_int.
    grasp
        B, shape (6, 6n).
    target
        w₁ = B φ₁, the closest achievable net wrench [N, N m], shape (6,).
    band
        δ > 0 [N or N m].
    """
    rows = [grasp, -grasp]
    rhs = [target + band, -(target - band)]
    if template.G is not None and template.h is not None:
        rows.insert(0, template.G)
        rhs.insert(0, template.h)
    return QuadraticProgram(
        P=template.P,
        q=q,
        G=np.vstack(rows),
        h=np.concatenate(rhs),
        cones=template.cones,
    )
