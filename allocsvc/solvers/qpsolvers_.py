"""Backends through qpsolvers: one per installed QP solver, same settings table for all.

qpsolvers imports every solver it finds, and scipy.sparse with them, which is slow (the
figures: docs/performance.md). So it is imported on the first solve through it, and the
solvers it would find are told from `SOLVER_MODULES` without importing them (`available`).
"""

from __future__ import annotations

import importlib.util
import time
import warnings
from dataclasses import dataclass

import numpy as np

from ..tolerances import SOLVER_SETTINGS
from .quadratic_program import QuadraticProgram
from .solution import Duals, QPSolution


@dataclass
class QpsolversBackend:
    """A QP solver reached through `qpsolvers.solve_problem` (no cones)."""

    name: str
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        """Solve the QP; a raised solver error becomes ``found=False``."""
        if program.has_cones:
            return QPSolution(self.name, None, False, "cones_unsupported", 0.0)
        try:
            import qpsolvers  # the first solve imports it; later ones find it in sys.modules
        except Exception as exc:  # noqa: BLE001 — found by find_spec, but does not import
            return QPSolution(self.name, None, False, f"raised {type(exc).__name__}", 0.0)
        if self.name not in qpsolvers.available_solvers:
            return QPSolution(self.name, None, False, "not_loaded_by_qpsolvers", 0.0)
        problem = qpsolvers.Problem(
            program.P,
            program.q,
            program.G,
            program.h,
            program.A,
            program.b,
            program.lb,
            program.ub,
        )
        start = time.perf_counter()
        try:
            with warnings.catch_warnings():
                # qpsolvers warns when it converts dense matrices for sparse solvers.
                warnings.simplefilter("ignore")
                solution = qpsolvers.solve_problem(
                    problem, solver=self.name, **SOLVER_SETTINGS.get(self.name, {})
                )
        except Exception as exc:  # noqa: BLE001 — a backend must never take the service down
            return QPSolution(
                self.name,
                None,
                False,
                f"raised {type(exc).__name__}",
                time.perf_counter() - start,
            )
        elapsed = time.perf_counter() - start
        x = solution.x
        found = bool(solution.found) and x is not None and bool(np.all(np.isfinite(x)))
        status = "solved" if found else "not_found"
        duals = Duals(
            equality=_vector(solution.y),
            inequality=_vector(solution.z),
            bounds=_vector(solution.z_box),
        )
        return QPSolution(
            self.name, np.asarray(x) if found else None, found, status, elapsed, duals=duals
        )


def _vector(value: object) -> np.ndarray | None:
    """qpsolvers' multipliers as a float vector (None when the backend gave none)."""
    if value is None:
        return None
    array = np.asarray(value, dtype=float).reshape(-1)
    return array if array.size else None


SOLVER_MODULES: dict[str, tuple[str, ...]] = {
    "clarabel": ("clarabel",),
    "copt": ("coptpy",),
    "cvxopt": ("cvxopt",),
    "daqp": ("daqp",),
    "ecos": ("ecos",),
    "gurobi": ("gurobipy",),
    "highs": ("highspy",),
    "hpipm": ("hpipm_python",),
    "jaxopt_osqp": ("jax", "jaxopt"),
    "kvxopt": ("kvxopt",),
    "mosek": ("mosek", "cvxopt"),
    "nppro": ("nppro",),
    "osqp": ("osqp",),
    "pdhcg": ("pdhcg",),
    "piqp": ("piqp",),
    "proxqp": ("proxsuite",),
    "pyqpmad": ("pyqpmad",),
    "qpalm": ("qpalm",),
    "qpax": ("qpax",),
    "qpoases": ("qpoases",),
    "qpswift": ("qpSWIFT",),
    "qtqp": ("qtqp",),
    "quadprog": ("quadprog",),
    "scs": ("scs",),
    "sip": ("sip_qp_python",),
}
"""qpsolvers' solver names → the modules its backend for that solver imports (qpsolvers 4.x's
``qpsolvers/solvers/*_.py``). A test holds `available` to ``qpsolvers.available_solvers``; a
module found here that qpsolvers still cannot use (a version it does not support) gives that
solver's solves ``found=False``, with the reason as their status."""


def available() -> list[str]:
    """Names of the QP solvers qpsolvers would find installed, told without importing any."""
    if importlib.util.find_spec("qpsolvers") is None:
        return []
    return [
        name
        for name, modules in SOLVER_MODULES.items()
        if all(_installed(module) for module in modules)
    ]


def _installed(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # a broken package: qpsolvers would skip it too
        return False
