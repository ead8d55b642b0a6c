"""Every installed solver against the closed form, on seeded random problems.

Tolerances live in `allocsvc.tolerances` (one place, with the reasons); this test is
what measures that each solver meets its own.
"""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.allocation import SolveOptions, allocate
from allocsvc.codec.solve import problem_of
from allocsvc.core import solve_closed_form
from allocsvc.solvers import available_solvers, equality_qp, get_solver
from allocsvc.solvers.cross_check import cross_check
from allocsvc.tolerances import cross_check_tolerance

from ..random_problems import random_problem, random_request

REQUIRED_SOLVERS = {
    "clarabel",
    "osqp",
    "proxqp",
    "daqp",
    "quadprog",
    "piqp",
    "scs",
    "highs",
    "cvxpy",
}
CASES = [(seed, n) for seed, n in zip(range(10), (1, 2, 3, 4, 6, 8, 10, 12, 16, 2), strict=True)]


def test_the_solvers_the_project_promises_are_installed() -> None:
    assert REQUIRED_SOLVERS <= set(available_solvers())


@pytest.mark.parametrize("solver", available_solvers())
@pytest.mark.parametrize(("seed", "n_arms"), CASES)
@pytest.mark.parametrize("diagonal", [False, True])
def test_solver_matches_closed_form(solver: str, seed: int, n_arms: int, diagonal: bool) -> None:
    problem = random_problem(np.random.default_rng(seed), n_arms, diagonal=diagonal)
    phi = solve_closed_form(problem).phi
    solution = get_solver(solver).solve(equality_qp(problem))
    assert solution.found and solution.x is not None, solution.status
    tolerance = cross_check_tolerance(solver) * max(1.0, float(np.max(np.abs(phi))))
    assert np.max(np.abs(solution.x - phi)) <= tolerance


@pytest.mark.parametrize("solver", ["daqp", "clarabel", "cvxpy"])
@pytest.mark.parametrize("cost_frame", ["task", "load", "grapple"])
@pytest.mark.parametrize("cost_kind", ["diagonal", "matrix"])
def test_every_cost_frame_through_the_codec(solver: str, cost_frame: str, cost_kind: str) -> None:
    """Requests with every cost frame: method qp with a cross-check against the closed form."""
    rng = np.random.default_rng(hash((cost_frame, cost_kind)) % 2**32)
    for n_arms in (1, 3, 7):
        problem, _ = problem_of(random_request(rng, n_arms, cost_kind, cost_frame))
        result = allocate(problem, SolveOptions(method="qp", solver=solver, cross_check=True))
        assert result.status == "optimal"
        assert result.cross_check is not None and result.cross_check.agrees
        assert result.residual is not None and result.residual < 1e-6


def test_cross_check_reports_disagreement() -> None:
    """A wrong φ is never silently accepted: agrees is False and the difference is reported."""
    problem = random_problem(np.random.default_rng(0), 2)
    wrong = solve_closed_form(problem).phi + 1e-3
    check = cross_check(equality_qp(problem), wrong, "daqp")
    assert not check.agrees
    assert check.max_abs_diff == pytest.approx(1e-3, rel=1e-6)


def test_internal_wrench_qp_equals_closed_form() -> None:
    """The squeeze QP min (φ − φ_int)ᵀC(φ − φ_int), B·φ = h has the closed-form minimiser."""
    rng = np.random.default_rng(5)
    base = random_problem(rng, 3)
    from allocsvc.core.problem import AllocationProblem

    problem = AllocationProblem(
        base.grasp_blocks,
        base.cost_blocks,
        base.required_wrench,
        base.arm_names,
        internal_wrench=rng.normal(size=18) * 10,
    )
    solution = get_solver("quadprog").solve(equality_qp(problem))
    assert solution.x is not None
    np.testing.assert_allclose(solution.x, solve_closed_form(problem).phi, atol=1e-8)


def test_unknown_solver_names_what_is_installed() -> None:
    from allocsvc.errors import SolverNotFound

    with pytest.raises(SolverNotFound) as info:
        get_solver("gurobi-imaginary")
    assert info.value.path == "/options/solver"
    assert "daqp" in info.value.message
