"""Backends through qpsolvers: one per installed QP solver, same settings table for all."""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
import qpsolvers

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


def available() -> list[str]:
    """Names of the QP solvers qpsolvers found installed."""
    return list(qpsolvers.available_solvers)
