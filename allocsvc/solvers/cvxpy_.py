"""An independent formulation in cvxpy: the same program stated as a modelling problem.

cvxpy is imported on first use: it takes ≈ 0.8 s to import, which every CLI call and service
start would otherwise pay even when no cross-check ever names cvxpy.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .quadratic_program import QuadraticProgram
from .solution import QPSolution


@dataclass
class CvxpyBackend:
    """cvxpy with its default conic solver; takes cones as well as QPs."""

    name: str = "cvxpy"
    supports_cones: bool = True

    def solve(self, program: QuadraticProgram) -> QPSolution:
        """Build and solve in cvxpy (rebuilt per call: a cross-check, not a hot path)."""
        import cvxpy as cp

        x = cp.Variable(program.P.shape[0])
        # ½xᵀPx with P = 2C: psd_wrap skips cvxpy's own eigenvalue test, P is SPD by construction.
        objective = 0.5 * cp.quad_form(x, cp.psd_wrap(program.P)) + program.q @ x
        constraints = []
        if program.A is not None and program.b is not None:
            constraints.append(program.A @ x == program.b)
        if program.G is not None and program.h is not None:
            constraints.append(program.G @ x <= program.h)
        if program.lb is not None:
            constraints.append(x >= program.lb)
        if program.ub is not None:
            constraints.append(x <= program.ub)
        for cone in program.cones:
            constraints.append(
                cp.SOC(cone.direction @ x + cone.bound, cone.matrix @ x + cone.offset)
            )
        problem = cp.Problem(cp.Minimize(objective), constraints)
        start = time.perf_counter()
        try:
            problem.solve()
        except Exception as exc:  # noqa: BLE001 — report, never raise
            return QPSolution(
                self.name,
                None,
                False,
                f"raised {type(exc).__name__}",
                time.perf_counter() - start,
            )
        elapsed = time.perf_counter() - start
        status = str(problem.status)
        value = x.value
        found = status == cp.OPTIMAL and value is not None and bool(np.all(np.isfinite(value)))
        return QPSolution(
            self.name,
            np.asarray(value) if found else None,
            found,
            status,
            elapsed,
            infeasible=status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE),
        )
