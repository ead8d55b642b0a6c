"""Solver backends, one module each, in a registry filled in import-guarded blocks.

A solver that is not installed is simply not available; naming it raises `SolverNotFound` with
an install hint. Every backend returns the same `QPSolution`.
"""

from __future__ import annotations

import importlib.util

from ..errors import SolverNotFound
from ..tolerances import cross_check_tolerance
from .backend import Backend
from .quadratic_program import QuadraticProgram, SecondOrderCone, equality_qp
from .solution import QPSolution

SOLVERS: dict[str, Backend] = {}

try:
    from . import qpsolvers_

    for _name in qpsolvers_.available():
        SOLVERS[_name] = qpsolvers_.QpsolversBackend(_name)
except ImportError:  # pragma: no cover — qpsolvers is a dependency, but stay importable
    pass

try:
    # DAQP direct (same solver, without qpsolvers' conversions: ≈ 4× less time per call).
    from .daqp_ import DaqpBackend

    SOLVERS["daqp"] = DaqpBackend()
except ImportError:  # pragma: no cover — daqp is a dependency
    pass

try:
    # ProxQP direct: its infeasibility thresholds cannot be set through qpsolvers.
    from .proxqp_ import ProxqpBackend

    SOLVERS["proxqp"] = ProxqpBackend()
except ImportError:  # pragma: no cover — proxsuite comes with qpsolvers[proxqp]
    pass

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
]
