"""ProxQP called directly (proxsuite's dense API), registered as ``proxqp``.

Through qpsolvers ProxQP cannot be given its infeasibility-detection thresholds, and their
defaults (1e-4, absolute) declared feasible programs infeasible once they were normalised
(measured: a binding box problem scaled to x̃ ≈ 1–10 came back PRIMAL_INFEASIBLE after 8
iterations, and solved in 12 with the thresholds at 1e-12). Bounds are passed as rows of C.
"""

from __future__ import annotations

import time

import numpy as np
import proxsuite
from numpy.typing import NDArray

from ..tolerances import SOLVER_SETTINGS
from .quadratic_program import QuadraticProgram
from .solution import Duals, QPSolution

Array = NDArray[np.float64]

NAME = "proxqp"

PROXQP_INFINITY = 1e20
"""ProxQP's stand-in for an absent side of a row."""


class ProxqpBackend:
    """ProxQP's augmented-Lagrangian method on the dense program (no cones)."""

    name = NAME
    supports_cones = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        """Solve the QP; a raised solver error becomes ``found=False``."""
        if program.has_cones:
            return QPSolution(NAME, None, False, "cones_unsupported", 0.0)
        start = time.perf_counter()
        n = program.P.shape[0]
        rows: list[Array] = []
        lower: list[Array] = []
        upper: list[Array] = []
        n_in = 0
        if program.G is not None and program.h is not None:
            rows.append(program.G)
            lower.append(np.full(program.G.shape[0], -PROXQP_INFINITY))
            upper.append(np.asarray(program.h, float))
            n_in = program.G.shape[0]
        boxed = program.lb is not None or program.ub is not None
        if boxed:
            rows.append(np.eye(n))
            lb = np.full(n, -np.inf) if program.lb is None else program.lb
            ub = np.full(n, np.inf) if program.ub is None else program.ub
            lower.append(np.maximum(lb, -PROXQP_INFINITY))
            upper.append(np.minimum(ub, PROXQP_INFINITY))
        c = np.vstack(rows) if rows else np.zeros((0, n))
        a = program.A if program.A is not None else np.zeros((0, n))
        b = program.b if program.b is not None else np.zeros(0)
        try:
            qp = proxsuite.proxqp.dense.QP(n, a.shape[0], c.shape[0])
            qp.settings.verbose = False
            for key, value in SOLVER_SETTINGS.get(NAME, {}).items():
                setattr(qp.settings, key, value)
            qp.init(
                program.P,
                program.q,
                a,
                b,
                c,
                np.concatenate(lower) if lower else np.zeros(0),
                np.concatenate(upper) if upper else np.zeros(0),
            )
            qp.solve()
        except Exception as exc:  # noqa: BLE001 — a backend reports, never raises
            return QPSolution(
                NAME, None, False, f"raised {type(exc).__name__}", time.perf_counter() - start
            )
        elapsed = time.perf_counter() - start
        status = qp.results.info.status
        x = np.asarray(qp.results.x, dtype=float)
        found = status == proxsuite.proxqp.PROXQP_SOLVED and bool(np.all(np.isfinite(x)))
        z = np.asarray(qp.results.z, dtype=float)
        duals = Duals(
            equality=np.asarray(qp.results.y, dtype=float) if a.shape[0] else None,
            inequality=z[:n_in] if n_in else None,
            bounds=z[n_in:] if boxed else None,
        )
        return QPSolution(
            NAME,
            x if found else None,
            found,
            str(status).rsplit(".", maxsplit=1)[-1],
            elapsed,
            infeasible=status == proxsuite.proxqp.PROXQP_PRIMAL_INFEASIBLE,
            duals=duals if found else None,
        )
