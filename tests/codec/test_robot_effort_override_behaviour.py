"""A robot's ``effort_limit`` override through the codec: any number > 0 (or null) is taken as
stated, anything else is refused at its entry."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.codec.solve import problem_of
from tests.robots.scenes import two_ur5_box

pytestmark = pytest.mark.fast


def test_an_effort_limit_below_one_newton_metre_is_taken_as_stated() -> None:
    request = copy.deepcopy(two_ur5_box(mass=1.0))
    request["arms"][1]["robot"]["effort_limit"] = [150.0, 60.0, None, 28.0, 28.0, 0.5]
    problem, _ = problem_of(request)
    assert problem.limits is not None and problem.limits[1].effort is not None
    np.testing.assert_array_equal(
        problem.limits[1].effort.limit, [150.0, 60.0, math.inf, 28.0, 28.0, 0.5]
    )


@pytest.mark.parametrize("value", [0.0, -1.0])
def test_an_effort_limit_not_above_zero_is_refused_at_its_entry(value: float) -> None:
    request = copy.deepcopy(two_ur5_box(mass=1.0))
    request["arms"][1]["robot"]["effort_limit"] = [150.0, 60.0, 150.0, 28.0, value, 28.0]
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    assert not outcome.ok
    assert json.loads(outcome.body)["error"] == {
        "code": "invalid_request",
        "message": "effort limits must be numbers > 0 or null",
        "path": "/arms/1/robot/effort_limit/4",
    }
