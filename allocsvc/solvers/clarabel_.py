"""Clarabel called directly: second-order cones natively, and a persistent setup for streams.

Registered as ``clarabel_socp``. The name ``clarabel`` stays the qpsolvers route (QPs only) so
that existing callers keep their behaviour; this backend is the one that takes cones.

Clarabel's standard form is  min ½xᵀPx + qᵀx  s.t.  A x + s = b,  s ∈ K.  A `QuadraticProgram`
maps to it row block by row block:

- A x = b            → zero cone,          rows A, rhs b;
- G x ≤ h            → nonnegative cone,   rows G, rhs h;
- lb ≤ x ≤ ub        → nonnegative cone,   rows −I / I (finite entries only);
- ‖M x + c‖ ≤ aᵀx + d → second-order cone, rows −[aᵀ; M], rhs [d; c] (s = (aᵀx + d, Mx + c)).

P is passed upper-triangular in CSC form, as Clarabel expects.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import clarabel
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from scipy import sparse

from ..tolerances import SOLVER_SETTINGS
from .quadratic_program import QuadraticProgram
from .solution import Duals, QPSolution

Array = NDArray[np.float64]

NAME = "clarabel_socp"

_FOUND = {"Solved", "AlmostSolved"}
_INFEASIBLE = {"PrimalInfeasible", "AlmostPrimalInfeasible"}


def _csc(dense: Array, upper: bool = False) -> sparse.csc_matrix:
    """Dense → CSC without scipy's generic conversion (≈ 10× faster at these sizes).

    Entries that are exactly zero are not stored; the stream cache never changes P or A, so
    the sparsity pattern never needs to admit new entries. scipy.sparse is imported here, on
    the first cone program, not with the package (`import_libraries`).
    """
    from scipy import sparse

    mask = dense != 0.0
    if upper:
        mask &= np.triu(np.ones(dense.shape, dtype=bool))
    columns = mask.T
    indptr = np.zeros(dense.shape[1] + 1, dtype=np.int64)
    np.cumsum(columns.sum(axis=1), out=indptr[1:])
    rows = np.nonzero(columns)[1]
    return sparse.csc_matrix((dense.T[columns], rows, indptr), shape=dense.shape)


def import_libraries() -> None:
    """Import what the first solve would (scipy.sparse): a service calls this at start, in the
    background, so that its first cone request does not wait for the import."""
    from scipy import sparse  # noqa: F401


def _settings() -> clarabel.DefaultSettings:
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    # Data updates (the stream cache changes b and q in place) need presolve off and
    # structural zeros kept; presolve only drops infinite rows, which we never pass.
    settings.presolve_enable = False
    settings.input_sparse_dropzeros = False
    for key, value in SOLVER_SETTINGS.get(NAME, {}).items():
        setattr(settings, key, value)
    return settings


@dataclass(frozen=True)
class ConicLayout:
    """The program in Clarabel's form: A x + s = b, s ∈ cones."""

    P: sparse.csc_matrix
    q: Array
    A: sparse.csc_matrix
    b: Array
    cones: list[object]
    n_equalities: int


def conic_rhs(program: QuadraticProgram) -> Array:
    """Clarabel's b for `program`, in `conic_layout`'s row order (vectors only: cheap)."""
    parts: list[Array] = []
    if program.A is not None and program.b is not None and program.A.shape[0] > 0:
        parts.append(np.asarray(program.b, float))
    if program.G is not None and program.h is not None:
        parts.append(np.asarray(program.h, float))
    if program.lb is not None:
        parts.append(-program.lb[np.isfinite(program.lb)])
    if program.ub is not None:
        parts.append(program.ub[np.isfinite(program.ub)])
    for cone in program.cones:
        parts.append(np.concatenate([[cone.bound], cone.offset]))
    return np.concatenate(parts) if parts else np.zeros(0)


def conic_layout(program: QuadraticProgram) -> ConicLayout:
    """Stack the program's constraints into Clarabel's (A, b, cones); equalities come first."""
    n = program.P.shape[0]
    blocks: list[Array] = []
    cones: list[object] = []
    n_eq = 0
    if program.A is not None and program.b is not None and program.A.shape[0] > 0:
        blocks.append(program.A)
        n_eq = program.A.shape[0]
        cones.append(clarabel.ZeroConeT(n_eq))
    linear_rows: list[Array] = []
    if program.G is not None and program.h is not None:
        linear_rows.append(program.G)
    eye = np.eye(n)
    if program.lb is not None:
        linear_rows.append(-eye[np.isfinite(program.lb)])
    if program.ub is not None:
        linear_rows.append(eye[np.isfinite(program.ub)])
    n_linear = sum(rows.shape[0] for rows in linear_rows)
    if n_linear:
        blocks.append(np.vstack(linear_rows))
        cones.append(clarabel.NonnegativeConeT(n_linear))
    for cone in program.cones:
        blocks.append(-np.vstack([cone.direction[None, :], cone.matrix]))
        cones.append(clarabel.SecondOrderConeT(cone.matrix.shape[0] + 1))
    a = np.vstack(blocks) if blocks else np.zeros((0, n))
    return ConicLayout(
        P=_csc(np.asarray(program.P, float), upper=True),
        q=np.asarray(program.q, float),
        A=_csc(a),
        b=conic_rhs(program),
        cones=cones,
        n_equalities=n_eq,
    )


def conic_duals(program: QuadraticProgram, z: Array) -> Duals:
    """Clarabel's z (one per row of `conic_layout`'s A) in the common convention.

    Clarabel's stationarity is P x + q + Aᵀ z = 0 with z in the dual cones: the zero-cone rows
    give y, the nonnegative rows G's z and the bounds (−I rows for lb, I rows for ub), and each
    cone's rows −[aᵀ; M] its u directly.
    """
    n = program.P.shape[0]
    k = 0
    equality = inequality = bounds = None
    if program.A is not None and program.b is not None and program.A.shape[0] > 0:
        equality = z[: program.A.shape[0]]
        k = program.A.shape[0]
    if program.G is not None and program.h is not None:
        inequality = z[k : k + program.G.shape[0]]
        k += program.G.shape[0]
    if program.lb is not None or program.ub is not None:
        bounds = np.zeros(n)
        if program.lb is not None:
            finite = np.isfinite(program.lb)
            bounds[finite] -= z[k : k + int(finite.sum())]
            k += int(finite.sum())
        if program.ub is not None:
            finite = np.isfinite(program.ub)
            bounds[finite] += z[k : k + int(finite.sum())]
            k += int(finite.sum())
    cones = []
    for cone in program.cones:
        size = cone.matrix.shape[0] + 1
        cones.append(z[k : k + size])
        k += size
    return Duals(equality=equality, inequality=inequality, bounds=bounds, cones=tuple(cones))


def _solution(program: QuadraticProgram, result: object, elapsed: float) -> QPSolution:
    status = str(getattr(result, "status", "Unsolved"))
    x = np.asarray(getattr(result, "x", []), dtype=float)
    found = status in _FOUND and x.size > 0 and bool(np.all(np.isfinite(x)))
    z = np.asarray(getattr(result, "z", []), dtype=float)
    return QPSolution(
        NAME,
        x if found else None,
        found,
        status,
        elapsed,
        infeasible=status in _INFEASIBLE,
        duals=conic_duals(program, z) if found else None,
    )


class ClarabelSession:
    """A Clarabel solver kept alive for one program structure; only q and b change.

    Clarabel refactors the KKT matrix numerically on every solve but keeps its symbolic
    analysis, equilibration and allocations: that is the saving for a stream of problems with
    the same geometry and limits and a new h. Not thread-safe: the stream cache hands one
    session to one thread at a time.
    """

    def __init__(self, program: QuadraticProgram) -> None:
        layout = conic_layout(program)
        self.size = program.P.shape[0]
        self._solver = clarabel.DefaultSolver(
            layout.P, layout.q, layout.A, layout.b, layout.cones, _settings()
        )
        self._q = layout.q
        self._b = layout.b

    def solve(self, program: QuadraticProgram) -> QPSolution:
        """Solve `program`, which must have the structure (P, A, G, cones) of the first one.

        Only q and the right-hand sides are read from it; the caller (the stream cache, keyed
        on the bytes of the matrices) guarantees the rest is unchanged.
        """
        start = time.perf_counter()
        try:
            q = np.asarray(program.q, float)
            b = conic_rhs(program)
            # Clarabel rejects an explicit None: pass only what changed.
            data: dict[str, Array] = {}
            if not np.array_equal(q, self._q):
                data["q"] = q
            if not np.array_equal(b, self._b):
                data["b"] = b
            if data:
                self._solver.update(**data)
                self._q, self._b = q, b
            result = self._solver.solve()
        except Exception as exc:  # noqa: BLE001 — a backend reports, never raises
            return QPSolution(
                NAME, None, False, f"raised {type(exc).__name__}", time.perf_counter() - start
            )
        return _solution(program, result, time.perf_counter() - start)


@dataclass
class ClarabelBackend:
    """Clarabel's interior-point method on the program as stated, cones included."""

    name: str = NAME
    supports_cones: bool = True

    def solve(self, program: QuadraticProgram) -> QPSolution:
        """Build a fresh solver and solve (the stream cache keeps sessions instead)."""
        start = time.perf_counter()
        try:
            layout = conic_layout(program)
            solver = clarabel.DefaultSolver(
                layout.P, layout.q, layout.A, layout.b, layout.cones, _settings()
            )
            result = solver.solve()
        except Exception as exc:  # noqa: BLE001 — a backend must never take the service down
            return QPSolution(
                self.name, None, False, f"raised {type(exc).__name__}", time.perf_counter() - start
            )
        return _solution(program, result, time.perf_counter() - start)
