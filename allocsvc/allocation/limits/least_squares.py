"""The closest achievable net wrench: infeasibility certificate and least-squares answers.

Stage 1 finds min ‖Bφ − h‖ over the limits (program 2 of `formulation`: exactly, by DAQP on
the QP form, for linear limits; by an interior-point solver on the SOCP form with cones); its
value decides feasibility — a remainder above `RESIDUAL_TOLERANCE` means no φ satisfies
B φ = h and the limits. Stage 2 then picks, among the φ that reach the closest wrench
w₁ = Bφ₁, the cheapest (program 3). The remainder h − Bφ is what the arms cannot deliver — what
control-allocation users (QCAT, PX4) call the unallocated wrench.

A stage-1 answer is checked against the limits but its optimality is the solver's word, so the
caller does not use a solver for it that has just claimed success with a wrong answer.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ...solvers import SOLVERS
from ...tolerances import RESIDUAL_TOLERANCE
from .formulation import cheapest_closest_program, closest_wrench_program, closest_wrench_qp
from .solver_choice import solve_safely
from .stream_cache import PreparedProblem
from .verification import check_answer, scale_of

Array = NDArray[np.float64]

EXACT_STAGE1 = "daqp"
"""The solver that takes stage 1 in its QP form (singular P) for linear limits."""

BAND = 1e-8
"""Half-width δ of stage 2's band |Bφ − w₁| ≤ δ, relative to max(1, max|h|), after an
interior-point stage 1: its answer is accurate to ≈ 1e-10 relative, so a zero-width band could
be empty; 1e-8 is well inside the 1e-7 residual tolerance, and moves the reported remainder by
at most that."""

EXACT_BAND = 1e-12
"""The band after DAQP's exact stage 1: round-off only, so the remainder stays exact."""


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


def stage1_solvers(prepared: PreparedProblem, conic_solvers: Sequence[str]) -> list[str]:
    """Stage-1 solvers in order: DAQP on the QP form first when the limits are linear (exact),
    then the conic solvers on the SOCP form."""
    qp = [] if prepared.needs_cones or "daqp" not in SOLVERS else [EXACT_STAGE1]
    return qp + list(conic_solvers)


def closest_wrench(
    prepared: PreparedProblem,
    h: Array,
    q: Array,
    stage1: Sequence[str],
    stage2: Sequence[str],
    unit: float | None = None,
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
    stage1
        Solvers for stage 1, tried in order (see `stage1_solvers`): ``daqp`` solves the QP form
        (linear limits only), any other name the SOCP form, so it must take cones.
    stage2
        Solvers for stage 2 (cones only if the limits have them), tried in order.
    unit
        The variable scale of the programs [N or N m]; None: derived from each program.
    """
    constraints = prepared.constraints
    grasp = prepared.grasp
    size = grasp.shape[1]
    attempts: list[str] = []
    phi1: Array | None = None
    used: str | None = None
    for name in stage1:
        if name == EXACT_STAGE1 and not prepared.needs_cones:
            program = closest_wrench_qp(grasp, constraints, h)
            solution = solve_safely(prepared, "closest_qp", name, program, unit)
        else:
            program = closest_wrench_program(grasp, constraints, h)
            solution = solve_safely(prepared, "closest_socp", name, program, unit)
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
    band = (EXACT_BAND if used == EXACT_STAGE1 else BAND) * scale_of(h)
    program2 = cheapest_closest_program(prepared.template, q, grasp, target, band)
    for name in stage2:
        solution = solve_safely(prepared, "cheapest", name, program2, unit)
        if solution.x is not None:
            check = check_answer(constraints, grasp, h, solution.x, target=target)
            if check.ok:
                return ClosestWrench(
                    h - grasp @ solution.x, solution.x, used, name, True, False, tuple(attempts)
                )
        attempts.append(f"{name} (stage 2): {solution.status}")
    return ClosestWrench(h - target, phi1, used, used, False, False, tuple(attempts))
