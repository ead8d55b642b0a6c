"""`solve_program`'s answers when a backend fails or answers in the wrong shape, on each route.

A program of equalities only goes to DAQP's ``solve_equalities`` from arrays; every other
program (or any program given a ``run``) goes through the backend's ``solve``. On both routes
a failure is a `QPSolution` naming the solver, with no x, ``found=False``, a status that says
why and the wall time spent. A real solver fails on a real program here (DAQP on
contradictory equalities); only a malformed answer, which no
installed solver gives, comes from a stand-in backend.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pytest

from allocsvc import solvers
from allocsvc.solvers import get_solver
from allocsvc.solvers.quadratic_program import QuadraticProgram
from allocsvc.solvers.solution import QPSolution
from allocsvc.solvers.solve import solve_program

WEIGHTS = np.array([1.0, 2.0, 4.0])
P = np.diag(WEIGHTS)
CENTRE = np.array([1.0, -2.0, 3.0])
Q = -P @ CENTRE

SUM_IS_HALF = QuadraticProgram(P, Q, A=np.ones((1, 3)), b=np.array([0.5]))
"""1ᵀx = ½: x = c + P⁻¹1 · (½ − 1ᵀc) / (1ᵀP⁻¹1)."""
SUM_IS_HALF_X = CENTRE + (0.5 - CENTRE.sum()) / (1.0 / WEIGHTS).sum() / WEIGHTS

CONTRADICTORY = QuadraticProgram(P, Q, A=np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]),
                                 b=np.array([0.0, 1.0]))  # fmt: skip
"""x₁ = 0 and x₁ = 1."""


def timed(program: QuadraticProgram, solver: str, **options: object) -> tuple[QPSolution, float]:
    start = time.perf_counter()
    solution = solve_program(program, solver, **options)  # type: ignore[arg-type]
    return solution, time.perf_counter() - start


def assert_failed(solution: QPSolution, solver: str, status: str, wall_s: float) -> None:
    assert (solution.solver, solution.x, solution.found, solution.status) == (
        solver, None, False, status,
    )  # fmt: skip
    assert isinstance(solution.solve_time_s, float)
    assert 0.0 <= solution.solve_time_s <= wall_s


@pytest.mark.parametrize("variable_scale", [None, 4.0])
def test_the_equality_route_names_its_solver_and_its_time(variable_scale: float | None) -> None:
    solution, wall_s = timed(SUM_IS_HALF, "daqp", variable_scale=variable_scale)
    assert (solution.solver, solution.found) == ("daqp", True)
    np.testing.assert_allclose(solution.x, SUM_IS_HALF_X, rtol=0, atol=1e-9)
    assert 0.0 <= solution.solve_time_s <= wall_s


def test_contradictory_equalities_are_a_failed_solve_with_daqps_status() -> None:
    solution, wall_s = timed(CONTRADICTORY, "daqp", variable_scale=1.0)
    assert solution.status.startswith("exitflag -")
    assert_failed(solution, "daqp", solution.status, wall_s)


def test_a_given_run_solves_an_equality_program_instead_of_the_equality_route() -> None:
    """``run`` is what solves the scaled program: given one, DAQP's route is not taken."""
    solution = solve_program(SUM_IS_HALF, "daqp", run=get_solver("clarabel_socp").solve)
    assert (solution.solver, solution.found) == ("clarabel_socp", True)
    np.testing.assert_allclose(solution.x, SUM_IS_HALF_X, rtol=0, atol=1e-6)


@dataclass
class ShortAnswerBackend:
    """Claims success with one entry too few, on both of DAQP's routes."""

    name: str = "short_answer"
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        return QPSolution(self.name, np.zeros(program.P.shape[0] - 1), True, "solved", 0.0)

    def solve_equalities(
        self, p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, str]:
        return np.zeros(p.shape[0] - 1), np.zeros(a.shape[0]), "solved"


@pytest.fixture
def short_answer(monkeypatch: pytest.MonkeyPatch) -> str:
    monkeypatch.setitem(solvers.SOLVERS, "short_answer", ShortAnswerBackend())
    return "short_answer"


@pytest.mark.parametrize(
    "program",
    [SUM_IS_HALF, QuadraticProgram(P, Q, G=np.ones((1, 3)), h=np.array([0.5]))],
    ids=["equality route", "general route"],
)
def test_an_answer_of_the_wrong_length_is_malformed(
    short_answer: str, program: QuadraticProgram
) -> None:
    solution, wall_s = timed(program, short_answer, variable_scale=1.0)
    assert_failed(solution, short_answer, "malformed answer", wall_s)
    assert solution.certificate is None


@dataclass
class WrongAnswerBackend:
    """Claims success, in a given time, with an answer off the equality (x = 0, 1ᵀx ≠ ½)."""

    name: str = "wrong_answer"
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        return QPSolution(self.name, np.zeros(program.P.shape[0]), True, "solved", 0.25)


def test_an_answer_that_fails_its_certificate_is_not_found(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The general route (an inequality beside the equality): the backend's claim is not
    taken; its status, the certificate's reason and its reported time are."""
    monkeypatch.setitem(solvers.SOLVERS, "wrong_answer", WrongAnswerBackend())
    program = QuadraticProgram(
        P, Q, A=np.ones((1, 3)), b=np.array([0.5]), G=np.ones((1, 3)), h=np.array([10.0])
    )
    solution = solve_program(program, "wrong_answer", variable_scale=1.0)
    assert (solution.solver, solution.x, solution.found) == ("wrong_answer", None, False)
    assert solution.status.startswith("solved, but ")
    assert solution.solve_time_s == 0.25
    assert solution.certificate is not None and not solution.certificate.ok
