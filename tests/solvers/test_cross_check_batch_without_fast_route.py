"""The cross-check of a gathered group with a backend that has no equality route of its own
(ProxQP: no ``solve_equalities``): each request is solved through `solve_program` on its own
rows, and gets the check `cross_check` gives that request alone."""

from __future__ import annotations

import math

import numpy as np
import pytest

from allocsvc.codec import solve as solve_codec
from allocsvc.kernels import request_rows as rows
from allocsvc.solvers import get_solver
from allocsvc.solvers.cross_check import cross_check, cross_check_batch

from .test_cross_check_batch import _batch, _requests, _run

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
        first, last = int(arm_start[position]), int(arm_start[position + 1])
        phi = solved.arm_out[first:last, rows.ARM_OUT_WRENCH : rows.ARM_OUT_WRENCH + 6]
        alone = cross_check(
            solve_codec.equality_program(solved, position, first, last),
            np.ascontiguousarray(phi).reshape(-1),
            SOLVER,
        )
        assert check.agrees and alone.agrees
        assert check.solver == alone.solver == SOLVER
        assert not math.isnan(check.max_abs_diff)
        assert check.tolerance == pytest.approx(alone.tolerance, rel=1e-15)
        assert check.max_abs_diff == pytest.approx(alone.max_abs_diff, rel=0, abs=alone.tolerance)
