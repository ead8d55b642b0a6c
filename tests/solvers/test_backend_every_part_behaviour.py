"""Each backend on a program with every kind of row at once, quietly, timed, and when it stops.

min ½ (x − c)ᵀ P (x − c), P = diag(1, 2, 4), c = (1, −2, 3), with one equality 1ᵀx = ½, two
inequalities (x₃ ≤ 1 binding, x₁ ≤ 10 slack) and bounds on every variable (x₂ ≥ −1 binding),
solved by hand: x = (½, −1, 1); stationarity P (x − c) + y·1 + Gᵀz + z_bounds = 0 with
P (x − c) = (−½, 2, −8) gives y = ½, z = (7.5, 0), z_bounds = (0, −2.5, 0) in `Duals`'
convention. A backend that stacks bounds, equalities and inequalities in one vector (DAQP's λ)
must hand each part its own slice.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

from allocsvc.solvers import available_solvers, get_solver
from allocsvc.solvers.clarabel_ import ClarabelSession
from allocsvc.solvers.quadratic_program import QuadraticProgram

WEIGHTS = np.array([1.0, 2.0, 4.0])
P = np.diag(WEIGHTS)
CENTRE = np.array([1.0, -2.0, 3.0])
Q = -P @ CENTRE
EVERY_PART = QuadraticProgram(
    P, Q, A=np.ones((1, 3)), b=np.array([0.5]),
    G=np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]), h=np.array([1.0, 10.0]),
    lb=np.array([-5.0, -1.0, -5.0]), ub=np.array([5.0, 5.0, 5.0]),
)  # fmt: skip
X = [0.5, -1.0, 1.0]
Z = [7.5, 0.0]
Z_BOUNDS = [0.0, -2.5, 0.0]
INFEASIBLE = QuadraticProgram(P, Q, G=np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]),
                              h=np.array([-1.0, -1.0]))  # fmt: skip
"""x₁ ≤ −1 and x₁ ≥ 1."""


@pytest.mark.parametrize("name", available_solvers())
def test_each_backend_hands_every_part_its_own_multipliers(name: str) -> None:
    solution = get_solver(name).solve(EVERY_PART)
    assert (solution.solver, solution.found) == (name, True)
    np.testing.assert_allclose(solution.x, X, rtol=0, atol=1e-6)
    duals = solution.duals
    assert duals is not None and duals.equality is not None
    assert duals.inequality is not None and duals.bounds is not None
    np.testing.assert_allclose(np.abs(duals.equality), [0.5], rtol=0, atol=1e-5)
    np.testing.assert_allclose(duals.inequality, Z, rtol=0, atol=1e-5)
    np.testing.assert_allclose(duals.bounds, Z_BOUNDS, rtol=0, atol=1e-5)


@pytest.mark.parametrize("name", available_solvers())
def test_each_backend_solves_without_printing(name: str, capfd: pytest.CaptureFixture[str]) -> None:
    """A service's solves write nothing to stdout or stderr (the libraries' C and C++ code
    prints there when told to be verbose). Not under mutmut: its progress line writes to the
    same stdout while the tests run."""
    if os.environ.get("MUTANT_UNDER_TEST"):
        pytest.skip("mutmut's progress line shares stdout")
    capfd.readouterr()
    assert get_solver(name).solve(EVERY_PART).found
    assert capfd.readouterr() == ("", "")


def test_a_clarabel_session_reports_the_wall_time_of_its_solve() -> None:
    session = ClarabelSession(EVERY_PART)
    for _ in range(2):  # the first solve, then one with a new q
        start = time.perf_counter()
        solution = session.solve(EVERY_PART)
        wall_s = time.perf_counter() - start
        assert solution.found
        np.testing.assert_allclose(solution.x, X, rtol=0, atol=1e-6)
        assert 0.0 <= solution.solve_time_s <= wall_s


def test_cvxpy_gives_no_x_for_an_infeasible_program() -> None:
    """x is None itself, not numpy's wrapping of None (which compares equal to None)."""
    solution = get_solver("cvxpy").solve(INFEASIBLE)
    assert solution.x is None and not solution.found


def test_cvxpy_cut_at_its_iteration_limit_has_not_found(monkeypatch: pytest.MonkeyPatch) -> None:
    """cvxpy's solver cut at one iteration (``max_iter=1``, the real library run) ends with
    status ``user_limit`` and an iterate in x.value: not an answer."""
    import cvxpy as cp

    solve = cp.Problem.solve

    def one_iteration(self: cp.Problem, *args: object, **kwargs: object) -> object:
        return solve(self, *args, max_iter=1, **kwargs)

    monkeypatch.setattr(cp.Problem, "solve", one_iteration)
    with pytest.warns(UserWarning, match="inaccurate"):
        solution = get_solver("cvxpy").solve(EVERY_PART)
    assert solution.x is None and (solution.found, solution.status) == (False, "user_limit")
    assert solution.duals is None
