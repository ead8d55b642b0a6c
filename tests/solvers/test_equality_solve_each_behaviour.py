"""The group cross-check through a backend's own `solve_equalities` (`solve_equality_batch`'s
route for a backend with an equality solve but no batch or one-call route of its own): a
backend that raises on one request, one that hands back an answer of the wrong size, and one
that gives no multipliers, in one group; each request's status and answer its own.

The backend is DAQP's own equality solve, wrapped: the real solver answers the requests the
wrapper does not spoil.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from allocsvc import solvers
from allocsvc.solvers.daqp_ import DaqpBackend
from allocsvc.solvers.solve import solve_equality_batch

from .test_cross_check_batch import _alone, _batch, _requests, _run


class Spoiling:
    """DAQP's equality solve, spoiled per call by its order: the first raises, the second
    answers with one variable too many, the rest answer without multipliers."""

    name = "spoiling"
    supports_cones = False

    def __init__(self) -> None:
        self.calls = 0
        self._daqp = DaqpBackend()

    def solve_equalities(
        self, p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray, definite: Any = None
    ) -> tuple[Any, Any, str]:
        self.calls += 1
        if self.calls == 1:
            raise ValueError("spoilt")
        x, _, status = self._daqp.solve_equalities(p, q, a, b, definite=definite)
        if self.calls == 2:
            assert x is not None
            return np.append(x, 0.0), None, status
        return x, None, status

    def solve(self, program: Any) -> Any:
        return self._daqp.solve(program)


def test_each_request_of_a_group_gets_its_own_status(monkeypatch: pytest.MonkeyPatch) -> None:
    """Four requests: the first's solve raised, the second's answer has the wrong size, the
    third and fourth are answered without multipliers (re-fitted, certified) and measured
    against their own closed forms as the request alone is, to the bit (the measures of a
    request after an unanswered one are its own, not left unwritten)."""
    monkeypatch.setitem(solvers.SOLVERS, "spoiling", Spoiling())
    solved, arm_start = _run(_requests(1, 4))
    answers = solve_equality_batch(_batch(solved, arm_start, [0, 1, 2, 3]), "spoiling")
    assert answers.found == [False, False, True, True]
    assert answers.statuses[:2] == ["raised ValueError", "malformed answer"]
    assert np.isnan(answers.differences[:2]).all()
    for r in (2, 3):
        expected = _alone(solved, arm_start, r)
        assert answers.differences[r] == expected.max_abs_diff > 0.0
        assert answers.differences[r] <= expected.tolerance


@pytest.mark.parametrize("solver", ["clarabel", "daqp"])
def test_a_zero_answer_is_cross_checked_at_the_relative_tolerance_itself(solver: str) -> None:
    """h = 0 and no internal wrench: the closed form is φ = 0, whose size is 0, so the
    tolerance's unit is 1 (not the size) on the one-by-one route (Clarabel: no equality solve
    of its own) and on the batch route (DAQP); the solvers find φ = 0 too."""
    from allocsvc.solvers.cross_check import cross_check_batch
    from allocsvc.tolerances import cross_check_tolerance

    requests = _requests(2, 3)
    for request in requests:
        request["required_wrench"] = {"force": [0, 0, 0], "torque": [0, 0, 0]}
        request.pop("internal_wrench", None)
    solved, arm_start = _run(requests)
    assert not solved.arm_out[:, :6].any()
    checks = cross_check_batch(_batch(solved, arm_start, [0, 1, 2]), solver)
    assert [(c.tolerance, c.agrees) for c in checks] == [(cross_check_tolerance(solver), True)] * 3
    assert all(c.max_abs_diff <= cross_check_tolerance(solver) for c in checks)
