"""The closest achievable net wrench: infeasibility certificate and least-squares answers.

Stage 1 finds min ‖Bφ − h‖₂ over the limits (program 2 of `formulation`); its value decides
feasibility — a remainder above `RESIDUAL_TOLERANCE` means no φ satisfies B φ = h and the limits,
whatever any single solver said. Stage 2 then picks, among the φ that reach the closest wrench
w₁ = Bφ₁, the cheapest (program 3). The remainder h − Bφ is what the arms cannot deliver — what
control-allocation users (QCAT, PX4) call the unallocated wrench.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..solvers import get_solver
from ..solvers.quadratic_program import QuadraticProgram
from ..solvers.solution import QPSolution
from .formulation import cheapest_closest_program, closest_wrench_program
from .stream_cache import PreparedProblem
from .verification import RESIDUAL_TOLERANCE, check_answer, scale_of

Array = NDArray[np.float64]

BAND = 1e-8
"""Half-width δ of stage 2's band |Bφ − w₁| ≤ δ, relative to max(1, max|h|): stage 1's answer is
accurate to ≈ 1e-10 relative, so a zero-width band could be empty by round-off; 1e-8 is well
inside the 1e-7 residual tolerance, and moves the reported remainder by at most that."""


@dataclass(frozen=True)
class ClosestWrench:
    """Outcome of the least-squares stages.

    Attributes
    ----------
    remainder
        h − Bφ at the closest achievable net wrench [N, N m], shape (6,); None if the limits
        themselves admit no φ (then nothing is achievable).
    phi
        A φ within the limits reaching it, shape (6n,): stage 2's (cheapest) when that
        succeeded, else stage 1's; None with `remainder`.
    solver
        The backend of stage 1 (which decided the remainder).
    phi_solver
        The backend that produced `phi` (stage 2's, or stage 1's).
    cheapest
        True if `phi` comes from stage 2 (cost minimised), False if from stage 1.
    limits_empty
        True if a solver certified that the limits alone admit no φ.
    attempts
        "solver: status" of every failed attempt, for messages.
    """

    remainder: Array | None
    phi: Array | None
    solver: str | None
    phi_solver: str | None
    cheapest: bool
    limits_empty: bool
    attempts: tuple[str, ...]

    def feasible(self, h: Array) -> bool:
        """True if the remainder is within the residual tolerance (B φ = h is achievable)."""
        return self.remainder is not None and float(
            np.max(np.abs(self.remainder))
        ) <= RESIDUAL_TOLERANCE * scale_of(h)


def _solve(
    prepared: PreparedProblem, kind: str, solver: str, program: QuadraticProgram
) -> QPSolution:
    cached = prepared.solve(kind, solver, program)
    return cached if cached is not None else get_solver(solver).solve(program)


def closest_wrench(
    prepared: PreparedProblem,
    h: Array,
    q: Array,
    conic_solvers: Sequence[str],
    stage2_solvers: Sequence[str],
) -> ClosestWrench:
    """Stages 1 and 2 for required wrench h [N, N m] and linear cost q = −2Cφ_int.

    Parameters
    ----------
    prepared
        The cached geometry, costs and limits.
    h
        Required wrench at the CoM, task axes.
    q
        Linear cost of the allocation program.
    conic_solvers
        Solvers for stage 1 (it always has a cone), tried in order.
    stage2_solvers
        Solvers for stage 2 (cones only if the limits have them), tried in order.
    """
    constraints = prepared.constraints
    grasp = prepared.grasp
    size = grasp.shape[1]
    stage1 = closest_wrench_program(grasp, constraints, h)
    attempts: list[str] = []
    phi1: Array | None = None
    used: str | None = None
    for name in conic_solvers:
        solution = _solve(prepared, "closest", name, stage1)
        if solution.infeasible:
            attempts.append(f"{name}: {solution.status}")
            return ClosestWrench(None, None, name, None, False, True, tuple(attempts))
        if solution.x is not None:
            candidate = solution.x[:size]
            if check_answer(constraints, grasp, h, candidate).limits_ok:
                phi1, used = candidate, name
                break
        attempts.append(f"{name}: {solution.status}")
    if phi1 is None:
        return ClosestWrench(None, None, None, None, False, False, tuple(attempts))
    target = grasp @ phi1
    band = BAND * scale_of(h)
    stage2 = cheapest_closest_program(prepared.template, q, grasp, target, band)
    for name in stage2_solvers:
        solution = _solve(prepared, "cheapest", name, stage2)
        if solution.x is not None:
            check = check_answer(constraints, grasp, h, solution.x, target=target)
            if check.ok:
                return ClosestWrench(
                    h - grasp @ solution.x, solution.x, used, name, True, False, tuple(attempts)
                )
        attempts.append(f"{name} (stage 2): {solution.status}")
    return ClosestWrench(h - target, phi1, used, used, False, False, tuple(attempts))
