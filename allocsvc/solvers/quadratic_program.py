"""The QP equivalent of an allocation problem, in a solver-agnostic form.

    minimise ½ xᵀ P x + qᵀ x   subject to   A x = b,  G x ≤ h,  lb ≤ x ≤ ub,
                                             ‖(x_{cone[1:]})‖ ≤ x_{cone[0]}  (second-order cones)

For the unconstrained allocation (eq. 12–14) P = 2C, q = −2C·φ_int, A = B, b = h: its minimiser
is the closed form φ = D·h + (I − D·B)·φ_int, which is what every cross-check compares.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.problem import AllocationProblem
from ..errors import InvalidRequest
from ..kernels.programs import kernel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SecondOrderCone:
    """‖M·x + c‖₂ ≤ aᵀ·x + d, in the form solvers take it (one cone, any dimension)."""

    matrix: Array
    offset: Array
    direction: Array
    bound: float


@dataclass(frozen=True)
class QuadraticProgram:
    """Dense QP/SOCP data; optional parts are None when absent.

    Raises
    ------
    InvalidRequest
        At construction, when a part's shape does not fit the others (P n × n; q, lb, ub of n;
        A m × n with b of m; G k × n with h of k; each cone's matrix r × n, offset r, direction
        n), or one half of a pair (A, b) or (G, h) is given without the other: a solver would
        cut or pad the mismatched part silently and answer another program.
    """

    P: Array
    q: Array
    A: Array | None = None
    b: Array | None = None
    G: Array | None = None
    h: Array | None = None
    lb: Array | None = None
    ub: Array | None = None
    cones: tuple[SecondOrderCone, ...] = field(default=())

    def __post_init__(self) -> None:
        """Refuse parts whose shapes do not fit (see the class docstring)."""
        shape = _shape(self.P)
        if len(shape) != 2 or shape[0] != shape[1]:
            raise InvalidRequest(f"QuadraticProgram: P must be square, not of shape {shape}")
        n = shape[0]
        for name in ("q", "lb", "ub"):
            part = getattr(self, name)
            if (part is not None or name == "q") and _shape(part) != (n,):
                raise InvalidRequest(
                    f"QuadraticProgram: {name} must have shape ({n},) for P of shape {shape}, "
                    f"not {_shape(part)}"
                )
        _check_rows("A", self.A, "b", self.b, n)
        _check_rows("G", self.G, "h", self.h, n)
        for k, cone in enumerate(self.cones):
            rows = _shape(cone.matrix)
            if len(rows) != 2 or rows[1] != n or _shape(cone.offset) != rows[:1]:
                raise InvalidRequest(
                    f"QuadraticProgram: cone {k} needs a matrix of r × {n} and an offset of r, "
                    f"not {rows} and {_shape(cone.offset)}"
                )
            if _shape(cone.direction) != (n,):
                raise InvalidRequest(
                    f"QuadraticProgram: cone {k}'s direction must have shape ({n},), "
                    f"not {_shape(cone.direction)}"
                )

    @property
    def has_cones(self) -> bool:
        """True if the program has second-order cone constraints (a QP solver cannot take it)."""
        return bool(self.cones)

    @property
    def has_inequalities(self) -> bool:
        """True if the program has linear inequalities or bounds."""
        return self.G is not None or self.lb is not None or self.ub is not None


def _shape(part: ArrayLike) -> tuple[int, ...]:
    """An array's shape (its attribute: this runs for every program built), or a list's."""
    return part.shape if isinstance(part, np.ndarray) else np.shape(part)


def _check_rows(
    matrix_name: str, matrix: Array | None, rhs_name: str, rhs: Array | None, n: int
) -> None:
    """Refuse a row block `matrix` (m × n) whose right-hand side `rhs` is not of m, or one of
    the two without the other."""
    if matrix is None and rhs is None:
        return
    if matrix is None or rhs is None:
        given, missing = (rhs_name, matrix_name) if matrix is None else (matrix_name, rhs_name)
        raise InvalidRequest(f"QuadraticProgram: {given} is given without {missing}")
    rows = _shape(matrix)
    if len(rows) != 2 or rows[1] != n or _shape(rhs) != rows[:1]:
        raise InvalidRequest(
            f"QuadraticProgram: {matrix_name} of shape {rows} and {rhs_name} of shape "
            f"{_shape(rhs)} do not fit {n} variables (m × {n} and m)"
        )


def equality_qp(problem: AllocationProblem) -> QuadraticProgram:
    """The QP min φᵀCφ s.t. B·φ = h (shifted by the commanded squeeze φ_int when given)."""
    cost = problem.cost
    p = 2.0 * cost
    q = np.zeros(cost.shape[0])
    if problem.internal_wrench is not None:
        q = -2.0 * cost @ problem.internal_wrench
    return QuadraticProgram(P=p, q=q, A=problem.grasp, b=np.asarray(problem.required_wrench))


class EqualityRows(NamedTuple):
    """The equality QP of one solved request as the request kernel left it: P = 2C,
    q = −2C·φ_int, A = B, b = h (task axes), not yet built (`program` builds it).

    `solve_program` takes this shape whole: for a backend with ``solve_equalities`` (DAQP) one
    compiled call builds and scales the program (`program_rows.scaled_equality_program_of_rows`),
    with the same operations, so the same bits, as building it and then scaling it.
    """

    arms: Array
    """The request kernel's arm rows (`allocsvc.kernels.request_rows`)."""
    arm_out: Array
    """Its per-arm outputs."""
    first: int
    """The request's first arm row."""
    last: int
    """One past its last arm row."""
    has_internal: bool
    """True when the request commands an internal wrench φ_int."""
    required_wrench: Array
    """h [N, N m], C-contiguous float64 (6)."""

    @property
    def variables(self) -> int:
        """6n."""
        return 6 * (self.last - self.first)

    def program(self) -> QuadraticProgram:
        """The program as dense arrays (`program_rows.equality_program_of_rows`)."""
        n = self.variables
        p, q, a = np.empty((n, n)), np.empty(n), np.empty((6, n))
        kernel("equality_program_of_rows", variables=n)(
            self.arms, self.arm_out, self.first, self.last, self.has_internal, p, q, a
        )
        return QuadraticProgram(P=p, q=q, A=a, b=self.required_wrench.copy())


class EqualityBatch(NamedTuple):
    """The equality QPs of several requests of one request-kernel run, as its rows: the
    requests `positions` (the cross-check of a gathered group,
    `allocsvc.solvers.cross_check.cross_check_batch`). Request k owns arm rows
    arm_start[k]:arm_start[k + 1]; P = 2C, q = −2C·φ_int, A = B, b = h as for `EqualityRows`,
    and its closed form φ (the kernel's wrenches) is what a solver's answer is compared with."""

    loads: Array
    """The request kernel's load rows (`allocsvc.kernels.request_rows`)."""
    arms: Array
    """Its arm rows."""
    arm_out: Array
    """Its per-arm outputs (costs and levers in task axes, φ)."""
    summary: Array
    """Its summary rows (h)."""
    arm_start: NDArray[np.int64]
    """Its request offsets into the arm rows (K + 1)."""
    positions: NDArray[np.int64]
    """The requests of the batch (R)."""
