"""What each real backend reports when it fails, when no x exists, and on its less common paths.

The programs are the small hand-solved ones of `test_backends`: min ½ (x − c)ᵀ P (x − c) with
P = diag(1, 2, 4), c = (1, −2, 3). A failure is a `QPSolution` that says so, never an exception:
no x, ``found=False``, no multipliers, the status ``raised <the library's exception class>`` and
the wall time of the call. Each library is made to raise by a well-shaped program it cannot
take (a q entry that is not a number, a non-convex P), found by running the library itself,
not by a stand-in. A program whose parts do not fit is refused before any library sees it.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from allocsvc.solvers import available_solvers, get_solver
from allocsvc.solvers.clarabel_ import ClarabelSession, conic_layout
from allocsvc.solvers.cross_check import cross_check
from allocsvc.solvers.quadratic_program import QuadraticProgram, SecondOrderCone
from allocsvc.solvers.solution import QPSolution
from allocsvc.tolerances import cross_check_tolerance

WEIGHTS = np.array([1.0, 2.0, 4.0])
P = np.diag(WEIGHTS)
CENTRE = np.array([1.0, -2.0, 3.0])
Q = -P @ CENTRE
TOP_ROW = np.array([[0.0, 0.0, 1.0]])
INF = np.inf

TEXT_Q = QuadraticProgram(P, np.array([Q[0], "x", Q[2]], dtype=object), G=TOP_ROW,
                          h=np.array([1.0]))  # fmt: skip
"""q of the right shape with an entry that is not a number: each library's conversion raises."""

NON_CONVEX = QuadraticProgram(-P, Q, G=TOP_ROW, h=np.array([1.0]))
"""A negative definite P: cvxpy's and OSQP's solvers cannot factor the KKT system and raise."""

INFEASIBLE = QuadraticProgram(P, Q, G=np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]),
                              h=np.array([-1.0, -1.0]))  # fmt: skip
"""x₁ ≤ −1 and x₁ ≥ 1: no x exists."""

# backend: (a program it raises on, the class name its library raises)
RAISING = {
    "clarabel": (TEXT_Q, "ProblemError"),  # qpsolvers' own check of its arguments
    "clarabel_socp": (TEXT_Q, "ValueError"),
    "cvxpy": (NON_CONVEX, "SolverError"),
    "daqp": (TEXT_Q, "ValueError"),
    "osqp": (NON_CONVEX, "OSQPException"),
    "proxqp": (TEXT_Q, "TypeError"),
}

# The backends whose library certifies infeasibility (the others only report no answer).
CERTIFIES_INFEASIBLE = {"clarabel_socp", "cvxpy", "daqp"}

# The backends that call their library directly, not through qpsolvers.
DIRECT = {"clarabel_socp", "cvxpy", "daqp", "proxqp"}


def timed(name: str, program: QuadraticProgram) -> tuple[QPSolution, float]:
    """The backend's answer and the wall time around the call [s]."""
    start = time.perf_counter()
    solution = get_solver(name).solve(program)
    return solution, time.perf_counter() - start


@pytest.mark.parametrize("name", sorted(RAISING))
def test_a_raising_library_becomes_a_failed_solution_naming_its_error(name: str) -> None:
    program, error = RAISING[name]
    solution, wall_s = timed(name, program)
    assert (solution.solver, solution.x, solution.found, solution.status) == (
        name, None, False, f"raised {error}",
    )  # fmt: skip
    assert (solution.infeasible, solution.duals, solution.certificate) == (False, None, None)
    assert isinstance(solution.solve_time_s, float)
    assert 0.0 <= solution.solve_time_s <= wall_s


def test_cvxpy_building_its_model_from_a_number_that_is_not_one_is_a_failed_solution() -> None:
    """cvxpy converts the program's numbers while its model is built, before it solves: that
    conversion's error is reported like the solve's, never raised."""
    solution, wall_s = timed("cvxpy", TEXT_Q)
    assert (solution.x, solution.found, solution.status) == (None, False, "raised ValueError")
    assert 0.0 <= solution.solve_time_s <= wall_s


@pytest.mark.parametrize("name", available_solvers())
def test_the_reported_time_of_a_solve_is_the_wall_time_of_the_call(name: str) -> None:
    solution, wall_s = timed(name, QuadraticProgram(P, Q, G=TOP_ROW, h=np.array([1.0])))
    assert solution.found
    assert isinstance(solution.solve_time_s, float)
    assert 0.0 <= solution.solve_time_s <= wall_s


@pytest.mark.parametrize("name", [n for n in available_solvers() if n != "proxqp"])
def test_an_infeasible_program_has_no_answer_and_no_multipliers(name: str) -> None:
    """ProxQP is left out: it reports no infeasibility here, only its iteration limit, slowly.
    The qpsolvers routes pass on whatever multipliers their solver left; the others give none."""
    solution = get_solver(name).solve(INFEASIBLE)
    assert (solution.solver, solution.x, solution.found) == (name, None, False)
    if name in DIRECT:
        assert solution.duals is None
    assert solution.infeasible == (name in CERTIFIES_INFEASIBLE)


@pytest.mark.parametrize("name", ["clarabel", "highs", "osqp", "quadprog"])
def test_the_qpsolvers_backends_say_solved_or_not_found(name: str) -> None:
    if name not in available_solvers():
        pytest.skip(f"{name} is not installed")
    assert get_solver(name).solve(QuadraticProgram(P, Q)).status == "solved"
    assert get_solver(name).solve(INFEASIBLE).status == "not_found"


def test_the_library_status_words_are_reported_as_the_library_says() -> None:
    assert get_solver("clarabel_socp").solve(INFEASIBLE).status == "PrimalInfeasible"
    assert get_solver("daqp").solve(INFEASIBLE).status == "exitflag -1"
    assert get_solver("cvxpy").solve(INFEASIBLE).status == "infeasible"
    assert get_solver("proxqp").solve(QuadraticProgram(P, Q)).status == "PROXQP_SOLVED"


def test_clarabel_solves_an_unconstrained_program() -> None:
    """No constraint rows at all: Clarabel gets an empty A, and x = c."""
    solution = get_solver("clarabel_socp").solve(QuadraticProgram(P, Q))
    assert solution.found
    np.testing.assert_allclose(solution.x, CENTRE, rtol=0, atol=1e-7)
    assert solution.duals is not None
    assert (solution.duals.equality, solution.duals.inequality, solution.duals.bounds) == (
        None, None, None,
    )  # fmt: skip


@pytest.mark.parametrize("name", available_solvers())
def test_an_equality_beside_an_inequality_keeps_each_multiplier_in_its_place(name: str) -> None:
    """x₁ + x₂ = ½ and x₃ ≤ 1: x₃ = 1 with z = 4 · (3 − 1) = 8; (x₁ − 1) + y = 0 and
    2 (x₂ + 2) + y = 0 with x₁ + x₂ = ½ give y = −1, x = (2, −3/2, 1) (y of either sign)."""
    program = QuadraticProgram(
        P, Q, A=np.array([[1.0, 1.0, 0.0]]), b=np.array([0.5]), G=TOP_ROW, h=np.array([1.0])
    )
    solution = get_solver(name).solve(program)
    assert solution.found
    np.testing.assert_allclose(solution.x, [2.0, -1.5, 1.0], rtol=0, atol=1e-6)
    duals = solution.duals
    assert duals is not None and duals.equality is not None and duals.inequality is not None
    np.testing.assert_allclose(np.abs(duals.equality), [1.0], rtol=0, atol=1e-5)
    np.testing.assert_allclose(duals.inequality, [8.0], rtol=0, atol=1e-5)


def test_an_empty_equality_block_has_no_equality_multipliers() -> None:
    """A with no rows is the same program as no A: Clarabel's answer and multipliers agree."""
    program = QuadraticProgram(
        P, Q, A=np.zeros((0, 3)), b=np.zeros(0), G=TOP_ROW, h=np.array([1.0])
    )
    solution = get_solver("clarabel_socp").solve(program)
    assert solution.found and solution.duals is not None
    np.testing.assert_allclose(solution.x, [1.0, -2.0, 1.0], rtol=0, atol=1e-6)
    assert solution.duals.equality is None
    np.testing.assert_allclose(solution.duals.inequality, [8.0], rtol=0, atol=1e-5)


def test_a_clarabel_session_follows_new_right_hand_sides_and_costs() -> None:
    """One session, three programs of the same structure: each answer is its own hand answer
    (x₃ = min(3, h) without a shift of c; with c moved to (0, 0, 0), x = (0, 0, min(0, h)))."""
    session = ClarabelSession(QuadraticProgram(P, Q, G=TOP_ROW, h=np.array([1.0])))
    assert session.size == 3
    for q, h, expected in (
        (Q, 1.0, [1.0, -2.0, 1.0]),
        (Q, 2.0, [1.0, -2.0, 2.0]),
        (np.zeros(3), -1.0, [0.0, 0.0, -1.0]),
        (Q, 1.0, [1.0, -2.0, 1.0]),
    ):
        solution = session.solve(QuadraticProgram(P, q, G=TOP_ROW, h=np.array([h])))
        assert (solution.solver, solution.found) == ("clarabel_socp", True)
        np.testing.assert_allclose(solution.x, expected, rtol=0, atol=1e-6)


def test_a_clarabel_session_reports_a_program_of_another_structure_as_failed() -> None:
    session = ClarabelSession(QuadraticProgram(P, Q, G=TOP_ROW, h=np.array([1.0])))
    two_rows = QuadraticProgram(P, Q, G=np.vstack([TOP_ROW, TOP_ROW]), h=np.array([1.0, 2.0]))
    start = time.perf_counter()
    solution = session.solve(two_rows)
    wall_s = time.perf_counter() - start
    assert (solution.solver, solution.x, solution.found, solution.status) == (
        "clarabel_socp", None, False, "raised Exception",
    )  # fmt: skip
    assert 0.0 <= solution.solve_time_s <= wall_s


def test_a_zero_answer_is_cross_checked_on_the_unit_scale() -> None:
    """B·φ = 0 with no squeeze has φ = 0: the solver's answer agrees, within the tolerance at
    scale 1, as the wire's ``cross_check`` documents (a zero scale would divide by zero)."""
    program = QuadraticProgram(P, np.zeros(3), A=np.array([[1.0, 1.0, 0.0]]), b=np.zeros(1))
    check = cross_check(program, np.zeros(3), "daqp")
    assert check.agrees
    assert check.max_abs_diff <= check.tolerance == cross_check_tolerance("daqp")


def test_clarabels_layout_stacks_each_row_block_in_its_cone() -> None:
    """A x + s = b, s ∈ K, written out by hand for one row of each kind: the equality in the
    zero cone first, then G, the finite lower bound (−e₂) and upper bound (e₁) in one
    nonnegative cone, then the cone's rows −[aᵀ; M] with rhs [d; c]."""
    cone = SecondOrderCone(np.eye(3)[:2], np.array([0.5, -0.5]), np.array([0.0, 0.0, 1.0]), 2.0)
    program = QuadraticProgram(
        P, Q, A=np.array([[1.0, 1.0, 1.0]]), b=np.array([0.5]), G=TOP_ROW, h=np.array([1.0]),
        lb=np.array([-INF, -1.0, -INF]), ub=np.array([0.5, INF, INF]), cones=(cone,),
    )  # fmt: skip
    layout = conic_layout(program)
    expected_a = [
        [1.0, 1.0, 1.0],
        [0.0, 0.0, 1.0],
        [0.0, -1.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 0.0, -1.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
    ]
    np.testing.assert_array_equal(layout.A.toarray(), expected_a)
    np.testing.assert_array_equal(layout.b, [0.5, 1.0, 1.0, 0.5, 2.0, 0.5, -0.5])
    assert [repr(c) for c in layout.cones] == [
        "ZeroConeT(1)", "NonnegativeConeT(3)", "SecondOrderConeT(3)",
    ]  # fmt: skip
    assert layout.n_equalities == 1
    np.testing.assert_array_equal(layout.P.toarray(), np.diag(WEIGHTS))  # upper triangle
    np.testing.assert_array_equal(layout.q, Q)


@pytest.mark.parametrize(
    "program",
    [QuadraticProgram(P, Q), QuadraticProgram(P, Q, A=np.zeros((0, 3)), b=np.zeros(0))],
    ids=["no rows", "an equality block of no rows"],
)
def test_clarabels_layout_of_a_program_without_rows_is_empty(program: QuadraticProgram) -> None:
    layout = conic_layout(program)
    assert layout.A.shape == (0, 3) and layout.b.shape == (0,)
    assert (layout.cones, layout.n_equalities) == ([], 0)


@pytest.mark.parametrize("name", ["clarabel_socp", "daqp", "proxqp", "cvxpy"])
def test_integer_data_is_solved_as_the_same_numbers_in_float(name: str) -> None:
    """A caller's integer arrays (P = diag(1, 2, 4), h, bounds) give the float program's
    answer: x₃ ≤ 1 binds, x₂ ≥ −1 binds, x₁ ≤ 2 does not: x = (1, −1, 1)."""
    integer = QuadraticProgram(
        np.diag([1, 2, 4]), np.array([-1, 4, -12]), G=np.array([[0, 0, 1]]), h=np.array([1]),
        lb=np.array([-5, -1, -5]), ub=np.array([2, 5, 5]),
    )  # fmt: skip
    solution = get_solver(name).solve(integer)
    assert solution.found
    np.testing.assert_allclose(solution.x, [1.0, -1.0, 1.0], rtol=0, atol=1e-6)
