"""Edges of the group cross-check and of `solve_program`'s general route: an empty group, a
group of one request (its workspace is kept per thread), groups of two of different sizes one
after the other, a backend that raises outside its own guard, and one that reports no answer
but leaves an x behind."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from allocsvc import solvers
from allocsvc.solvers.cross_check import cross_check_batch
from allocsvc.solvers.quadratic_program import QuadraticProgram
from allocsvc.solvers.solution import QPSolution
from allocsvc.solvers.solve import solve_program

from ..reliability.test_solver_faults import RaisingBackend
from .test_cross_check_batch import _alone, _batch, _requests, _run


def test_an_empty_group_has_no_checks() -> None:
    solved, arm_start = _run(_requests(3, 2))
    assert cross_check_batch(_batch(solved, arm_start, []), "daqp") == []


@pytest.mark.parametrize("repeat", range(2))
def test_a_group_of_one_gets_the_check_of_its_request_alone(repeat: int) -> None:
    """Twice, so the second call reuses the first one's kept workspace."""
    solved, arm_start = _run(_requests(4 + repeat, 3))
    for position in range(3):
        (check,) = cross_check_batch(_batch(solved, arm_start, [position]), "daqp")
        assert check.agrees and check == _alone(solved, arm_start, position)


def test_groups_of_two_of_different_sizes_each_get_their_own_checks() -> None:
    """Pairs with the same first request and a second of another size, one after the other."""
    solved, arm_start = _run(_requests(0, 4))  # 1, 2, 3 and 4 arms
    for pair in ([0, 1], [0, 2], [0, 3], [1, 3]):
        checks = cross_check_batch(_batch(solved, arm_start, pair), "daqp")
        assert checks == [_alone(solved, arm_start, position) for position in pair]
        assert all(check.agrees for check in checks)


@dataclass
class LeftoverBackend:
    """Reports no answer but leaves its last iterate as x."""

    name: str = "leftover"
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        return QPSolution(self.name, np.ones(program.P.shape[0]), False, "max_iter", 0.5)


BOXED = QuadraticProgram(np.eye(2), np.array([-1.0, 1.0]), ub=np.array([0.5, 0.5]))


def test_a_backend_raising_is_a_failed_solve(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(solvers.SOLVERS, "raising", RaisingBackend())
    solution = solve_program(BOXED, "raising")
    assert (solution.solver, solution.x, solution.found, solution.status) == (
        "raising", None, False, "raised RuntimeError",
    )  # fmt: skip


def test_an_iterate_left_by_a_failed_backend_is_not_an_answer(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(solvers.SOLVERS, "leftover", LeftoverBackend())
    solution = solve_program(BOXED, "leftover")
    assert (solution.solver, solution.x, solution.found, solution.status) == (
        "leftover", None, False, "max_iter",
    )  # fmt: skip
    assert solution.duals is None
