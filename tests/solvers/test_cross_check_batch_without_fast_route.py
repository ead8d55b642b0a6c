"""The cross-check of a gathered group with a backend that has no equality route of its own
(ProxQP: no ``solve_equalities``): each request is solved through `solve_program` on its own
rows, and gets the check `cross_check` gives that request alone."""

from __future__ import annotations

import math

import pytest

from allocsvc.solvers import get_solver
from allocsvc.solvers.cross_check import cross_check_batch

from .test_cross_check_batch import _alone, _batch, _requests, _run

SOLVER = "proxqp"


def test_proxqp_has_no_equality_route() -> None:
    assert getattr(get_solver(SOLVER), "solve_equalities", None) is None


@pytest.mark.parametrize("seed", [0, 1])
def test_each_request_of_the_group_gets_its_own_cross_check(seed: int) -> None:
    """Requests of 1–4 arms, every other one with a commanded squeeze; a subset of positions."""
    solved, arm_start = _run(_requests(seed, 5))
    positions = [0, 1, 3, 4] if seed else list(range(5))
    checks = cross_check_batch(_batch(solved, arm_start, positions), SOLVER)
    assert len(checks) == len(positions)
    for position, check in zip(positions, checks, strict=True):
        alone = _alone(solved, arm_start, position, SOLVER)
        assert check.agrees and alone.agrees
        assert check.solver == alone.solver == SOLVER
        assert not math.isnan(check.max_abs_diff)
        assert check.tolerance == pytest.approx(alone.tolerance, rel=1e-15)
        assert check.max_abs_diff == pytest.approx(alone.max_abs_diff, rel=0, abs=alone.tolerance)
