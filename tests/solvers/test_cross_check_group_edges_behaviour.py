"""Two edges of the group cross-check: a request its backend does not answer, and one with
nothing to carry.

The group's programs are solved one after the other into one workspace; a request whose solve
finds nothing must come out as "found nothing" (NaN, not agreeing) whatever that workspace holds
where its answer would go, while the requests around it keep the check they get alone. A
request whose φ is 0 sets no unit: its tolerance is the solver's own.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from allocsvc import solvers
from allocsvc.solvers.cross_check import cross_check_batch
from allocsvc.solvers.daqp_ import DaqpBackend
from allocsvc.tolerances import cross_check_tolerance

from .test_cross_check_batch import _alone, _batch, _requests, _run

Array = NDArray[np.float64]

UNANSWERED_VARIABLES = 12
"""The stand-in finds nothing for programs of this size: the two-arm request."""


class DaqpGivingUpOnTwoArms(DaqpBackend):
    """DAQP, except that its equality route finds nothing for a two-arm request."""

    name = "daqp_giving_up"
    solve_equality_batch = None  # type: ignore[assignment]  # each request to solve_equalities

    def solve_equalities(
        self, p: Array, q: Array, a: Array, b: Array, definite: bool | None = None
    ) -> tuple[Array | None, Array | None, str]:
        if p.shape[0] == UNANSWERED_VARIABLES:
            return None, None, "gave up"
        return super().solve_equalities(p, q, a, b, definite)


def test_an_unanswered_request_is_not_judged_on_a_previous_answer(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    solved, arm_start = _run(_requests(0, 3))  # 1, 2 and 3 arms
    group = _batch(solved, arm_start, [0, 1, 2])
    assert all(check.agrees for check in cross_check_batch(group, "daqp"))  # fills the workspace
    monkeypatch.setitem(solvers.SOLVERS, "daqp_giving_up", DaqpGivingUpOnTwoArms())
    for _ in range(2):
        first, unanswered, last = cross_check_batch(group, "daqp_giving_up")
        assert first == _alone(solved, arm_start, 0, "daqp_giving_up") and first.agrees
        assert last == _alone(solved, arm_start, 2, "daqp_giving_up") and last.agrees
        alone = _alone(solved, arm_start, 1, "daqp_giving_up")
        assert (unanswered.solver, unanswered.agrees, alone.agrees) == (
            "daqp_giving_up", False, False,
        )  # fmt: skip
        assert math.isnan(unanswered.max_abs_diff) and math.isnan(alone.max_abs_diff)
        assert unanswered.tolerance == alone.tolerance


class DaqpOneByOne(DaqpBackend):
    """DAQP without its whole-group route: each request of a group through solve_equalities."""

    name = "daqp_one_by_one"
    solve_equality_batch = None  # type: ignore[assignment]


@pytest.mark.parametrize("route", ["daqp", "daqp_one_by_one"])
def test_a_request_with_nothing_to_carry_is_checked_on_the_unit_scale_in_a_group(
    route: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """h = 0 and no squeeze: φ = 0, whose size sets no unit, so the tolerance is the solver's
    own (unit 1), as for the request alone, between two ordinary requests; by the whole-group
    route and request by request."""
    monkeypatch.setitem(solvers.SOLVERS, "daqp_one_by_one", DaqpOneByOne())
    ordinary = _requests(5, 2)
    idle = {
        "load": {},
        "required_wrench": {"force": [0.0, 0.0, 0.0], "torque": [0.0, 0.0, 0.0]},
        "arms": ordinary[0]["arms"],
    }
    solved, arm_start = _run([ordinary[0], idle, ordinary[1]])
    checks = cross_check_batch(_batch(solved, arm_start, [0, 1, 2]), route)
    assert checks == [_alone(solved, arm_start, position, route) for position in range(3)]
    assert checks[1].max_abs_diff == 0.0 and checks[1].agrees
    assert checks[1].tolerance == cross_check_tolerance(route)
