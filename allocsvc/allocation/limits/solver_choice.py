"""Which solver answers a limited problem: the fastest exact one, or the one the request names.

Ranked per solve on the random problems of benchmarks/limits.py (2 cores, n = 2 … 8; figures
in docs/performance.md): for boxes and pyramids daqp, then quadprog, piqp, proxqp, clarabel,
osqp, highs and cvxpy; for exact cones and norm bounds only conic solvers apply: clarabel_socp,
then cvxpy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...errors import InvalidRequest
from ...solvers import SOLVERS, get_solver
from ...solvers.quadratic_program import QuadraticProgram
from ...solvers.solution import QPSolution
from ...solvers.solve import solve_program

if TYPE_CHECKING:
    from .stream_cache import PreparedProblem

QP_PREFERENCE: tuple[str, ...] = (
    "daqp",
    "quadprog",
    "piqp",
    "proxqp",
    "clarabel_socp",
    "clarabel",
    "osqp",
    "cvxpy",
)
"""Linear limits only (boxes, pyramids, normal and torsion bounds): fastest exact first.

highs (slowest, and it prints to stdout) and scs (≈ 1e-4 accurate) are left out of the automatic
chain; a request may still name them.
"""

CONE_PREFERENCE: tuple[str, ...] = ("clarabel_socp", "cvxpy")
"""Exact friction cones or norm bounds: the solvers that take second-order cones."""

CONE_LIMITS = "friction model cone, force_norm_max, torque_norm_max"


def solver_chain(
    needs_cones: bool, requested: str | None, path: str = "/options/solver"
) -> list[str]:
    """The solvers to try, in order: [requested] if one is named, else the preference chain.

    Raises
    ------
    SolverNotFound
        If `requested` is not installed.
    InvalidRequest
        If `requested` cannot take second-order cones and the problem has them, or if no
        installed solver can take the problem; the path names `path`.
    """
    if requested is not None:
        backend = get_solver(requested)
        if needs_cones and not backend.supports_cones:
            cone_solvers = ", ".join(s for s in CONE_PREFERENCE if s in SOLVERS) or "none"
            raise InvalidRequest(
                f"solver {requested!r} cannot take second-order cones, which these limits need "
                f"({CONE_LIMITS}); use a cone solver ({cone_solvers}) or a friction pyramid",
                path,
            )
        return [requested]
    preference = CONE_PREFERENCE if needs_cones else QP_PREFERENCE
    chain = [name for name in preference if name in SOLVERS]
    if not chain:
        raise InvalidRequest(
            "no installed solver can take this problem "
            f"({'second-order cones' if needs_cones else 'a QP'})",
            path,
        )
    return chain


def conic_chain() -> list[str]:
    """Cone-capable solvers installed, fastest first (the least-squares stages need them)."""
    return [name for name in CONE_PREFERENCE if name in SOLVERS]


def cross_check_solver(needs_cones: bool, primary: str, requested: str | None) -> str:
    """The solver for a cross-check: `requested`, else the fastest able one that is not `primary`.

    Raises
    ------
    InvalidRequest
        If `requested` cannot take the problem, or no second solver is installed.
    """
    if requested is not None:
        return solver_chain(needs_cones, requested, "/options/cross_check_solver")[0]
    for name in solver_chain(needs_cones, None, "/options/cross_check"):
        if name != primary:
            return name
    raise InvalidRequest(
        f"no second solver besides {primary!r} is installed for the cross-check",
        "/options/cross_check",
    )


def solve_safely(
    prepared: PreparedProblem,
    kind: str,
    solver: str,
    program: QuadraticProgram,
    variable_scale: float | None = None,
) -> QPSolution:
    """Solve with the cached session of `solver` if it has one, else its registry backend.

    Through `solve_program`: the program is scaled before the solver sees it (sessions are set
    up on scaled programs, whose matrices do not depend on h) and the answer is certified.
    Never raises for a solver's fault: an exception, an answer of the wrong shape, with
    non-finite entries or without a certificate comes back as a failed `QPSolution`.

    Parameters
    ----------
    variable_scale
        Expected magnitude of the answer [N or N m] (see `solve_program`).
    """

    def run(scaled: QuadraticProgram) -> QPSolution:
        solution = prepared.solve(kind, solver, scaled)
        return get_solver(solver).solve(scaled) if solution is None else solution

    return solve_program(program, solver, variable_scale=variable_scale, run=run)
