"""Solver backends, one module each, in a registry filled in import-guarded blocks.

A solver that is not installed is simply not available; naming it raises `SolverNotFound` with
an install hint. Every backend returns the same `QPSolution`. The libraries that are slow to
import (qpsolvers and the solvers it loads, ProxQP, cvxpy, scipy.sparse) are found with
``importlib.util.find_spec`` here and imported on their first solve: a process that never
calls them never pays for them.
"""

from __future__ import annotations

import importlib.util

from ..errors import SolverNotFound
from ..tolerances import cross_check_tolerance
from . import qpsolvers_  # imports qpsolvers on its first solve, not here
from .backend import Backend, ImportedOnFirstSolve
from .quadratic_program import QuadraticProgram, SecondOrderCone, equality_qp
from .solution import QPSolution

SOLVERS: dict[str, Backend] = {}

for _name in qpsolvers_.available():
    SOLVERS[_name] = qpsolvers_.QpsolversBackend(_name)

try:
    # DAQP direct (same solver, without qpsolvers' conversions: ≈ 4× less time per call).
    from .daqp_ import DaqpBackend

    SOLVERS["daqp"] = DaqpBackend()
except ImportError:  # pragma: no cover — daqp is a dependency
    pass

if importlib.util.find_spec("proxsuite") is not None:
    # ProxQP direct: its infeasibility thresholds cannot be set through qpsolvers. Its module
    # imports proxsuite, which is slow to import: on the first solve only.
    SOLVERS["proxqp"] = ImportedOnFirstSolve(
        "proxqp", False, f"{__name__}.proxqp_", "ProxqpBackend"
    )

try:
    # Clarabel direct, cones included; "clarabel" above stays the qpsolvers route (QPs only).
    from .clarabel_ import ClarabelBackend

    SOLVERS["clarabel_socp"] = ClarabelBackend()
except ImportError:  # pragma: no cover — clarabel is a dependency
    pass

if importlib.util.find_spec("cvxpy") is not None:  # imported lazily, on first solve
    from .cvxpy_ import CvxpyBackend

    SOLVERS["cvxpy"] = CvxpyBackend()

CROSS_CHECK_PREFERENCE: tuple[str, ...] = ("daqp", "quadprog", "proxqp", "piqp", "clarabel")
"""Fastest exact QP solvers first (measured on the 2-arm equality QP, see benchmarks)."""


def available_solvers() -> list[str]:
    """Registry names of every backend installed, sorted."""
    return sorted(SOLVERS)


def import_libraries() -> None:
    """Import the libraries that the default limit paths import on their first solve
    (scipy.sparse, for Clarabel's cones): a service calls this at start, in the background.

    The package itself imports none of the backends' heavy dependencies (qpsolvers, scipy,
    proxsuite, cvxpy), so that a process that never solves a limited problem never pays for
    them.
    """
    if "clarabel_socp" in SOLVERS:
        from .clarabel_ import import_libraries as import_clarabel_libraries

        import_clarabel_libraries()


def get_solver(name: str) -> Backend:
    """The backend called `name`.

    Raises
    ------
    SolverNotFound
        If no such backend is installed.
    """
    try:
        return SOLVERS[name]
    except KeyError:
        raise SolverNotFound(
            f"solver {name!r} is not available; installed: {', '.join(available_solvers())} "
            f"(pip install qpsolvers[{name}] may add it)",
            "/options/solver",
        ) from None


def default_cross_check_solver() -> str | None:
    """The fastest exact solver installed, used for cross-checks by default."""
    for name in CROSS_CHECK_PREFERENCE:  # a loop, not next(generator): asked per request
        if name in SOLVERS:
            return name
    return None


__all__ = [
    "SOLVERS",
    "Backend",
    "QPSolution",
    "QuadraticProgram",
    "SecondOrderCone",
    "available_solvers",
    "cross_check_tolerance",
    "default_cross_check_solver",
    "equality_qp",
    "get_solver",
    "import_libraries",
]
