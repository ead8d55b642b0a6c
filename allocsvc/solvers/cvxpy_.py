"""An independent formulation in cvxpy: the same program stated as a modelling problem.

cvxpy is imported on first use: its import is slow, and every CLI call and service start would
otherwise pay it even when no cross-check ever names cvxpy.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .quadratic_program import QuadraticProgram
from .solution import Duals, QPSolution


@dataclass
class CvxpyBackend:
    """cvxpy with its default conic solver; takes cones as well as QPs."""

    name: str = "cvxpy"
    supports_cones: bool = True

    def solve(self, program: QuadraticProgram) -> QPSolution:
        """Build and solve in cvxpy (rebuilt per call: a cross-check, not a hot path)."""
        import cvxpy as cp

        x = cp.Variable(program.P.shape[0])
        start = time.perf_counter()
        try:  # building the model converts the program's numbers: a bad one raises here too
            # ½xᵀPx with P = 2C: psd_wrap skips cvxpy's own eigenvalue test (P is SPD by
            # construction).
            objective = 0.5 * cp.quad_form(x, cp.psd_wrap(program.P)) + program.q @ x
            constraints = []
            equality = inequality = lower = upper = None
            if program.A is not None and program.b is not None:
                equality = program.A @ x == program.b
                constraints.append(equality)
            if program.G is not None and program.h is not None:
                inequality = program.G @ x <= program.h
                constraints.append(inequality)
            # Infinite bounds are left out: cvxpy would carry them as rows of ±inf.
            if program.lb is not None and np.any(np.isfinite(program.lb)):
                finite = np.isfinite(program.lb)
                lower = (finite, x[finite] >= program.lb[finite])
                constraints.append(lower[1])
            if program.ub is not None and np.any(np.isfinite(program.ub)):
                finite = np.isfinite(program.ub)
                upper = (finite, x[finite] <= program.ub[finite])
                constraints.append(upper[1])
            cones = [
                cp.SOC(cone.direction @ x + cone.bound, cone.matrix @ x + cone.offset)
                for cone in program.cones
            ]
            constraints.extend(cones)
            problem = cp.Problem(cp.Minimize(objective), constraints)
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
        duals = None
        if found:
            bounds = None
            if lower is not None or upper is not None:
                bounds = np.zeros(program.P.shape[0])
                if lower is not None:
                    bounds[lower[0]] -= np.asarray(lower[1].dual_value, dtype=float)
                if upper is not None:
                    bounds[upper[0]] += np.asarray(upper[1].dual_value, dtype=float)
            duals = Duals(
                equality=None if equality is None else _flat(equality.dual_value),
                inequality=None if inequality is None else _flat(inequality.dual_value),
                bounds=bounds,
                cones=tuple(
                    np.concatenate([_flat(part) for part in cone.dual_value]) for cone in cones
                ),
            )
        return QPSolution(
            self.name,
            np.asarray(value) if found else None,
            found,
            status,
            elapsed,
            infeasible=status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE),
            duals=duals,
        )


def _flat(value: object) -> np.ndarray:
    return np.asarray(value, dtype=float).reshape(-1)
