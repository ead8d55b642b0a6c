"""`solve_program` never raises for a program it cannot scale or solve: the failure is a
solution that says so, with the wall time of the call."""

from __future__ import annotations

import time

import numpy as np
import pytest

from allocsvc.solvers import available_solvers
from allocsvc.solvers.quadratic_program import QuadraticProgram
from allocsvc.solvers.solve import solve_program

P = np.diag([1.0, 2.0, 4.0])
Q = -P @ np.array([1.0, -2.0, 3.0])
TEXT_Q = QuadraticProgram(P, np.array([Q[0], "x", Q[2]], dtype=object),
                          G=np.array([[0.0, 0.0, 1.0]]), h=np.array([1.0]))  # fmt: skip
"""q of the right shape with an entry that is not a number: scaling it raises TypeError."""


@pytest.mark.parametrize("solver", available_solvers())
def test_a_program_that_raises_is_a_failed_solve_with_the_call_s_time(solver: str) -> None:
    start = time.perf_counter()
    solution = solve_program(TEXT_Q, solver)
    wall_s = time.perf_counter() - start
    assert solution.x is None and (solution.solver, solution.found) == (solver, False)
    assert solution.status == "raised TypeError"
    assert solution.duals is None and solution.certificate is None
    assert isinstance(solution.solve_time_s, float) and 0.0 <= solution.solve_time_s <= wall_s
