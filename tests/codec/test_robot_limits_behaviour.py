"""A robot's effort limits beside another arm's own limits, through the codec: the effort rows
of an arm that states no ``limits`` still bind, and `problem_of` carries them.

The scene: the worked example's two UR5s holding a 12 kg box (`tests.robots.scenes`). The left
arm may lift at most 40 N (its own limits), so the right arm must lift the rest; with the right
arm's shoulder-lift effort limit lowered to 60 N m its unconstrained share would need ≈ 69 N m
there. The oracle: the load's weight, the bound, and the effort ratio the reply reports
against the limit the request states.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import numpy as np
import pytest

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.codec.solve import problem_of
from tests.robots.scenes import two_ur5_box

MASS_KG = 12.0
RIGHT_EFFORT_LIMIT = [150.0, 60.0, 150.0, 28.0, 28.0, 28.0]


def scene() -> dict[str, Any]:
    request = copy.deepcopy(two_ur5_box(mass=MASS_KG))
    request["arms"][0]["limits"] = {"frame": "task", "force_max": [None, None, 40.0]}
    request["arms"][1]["robot"]["effort_limit"] = list(RIGHT_EFFORT_LIMIT)
    return request


def test_an_arm_without_limits_keeps_its_robots_effort_limit() -> None:
    outcome = handle_payload("solve", json.dumps(scene()).encode(), OperationContext())
    reply = json.loads(outcome.body)
    assert outcome.ok and reply["status"] == "optimal", reply
    left, right = (np.array(arm["force"]) for arm in reply["arms"])
    assert left[2] == pytest.approx(40.0, abs=1e-7)
    assert left[2] + right[2] == pytest.approx(MASS_KG * 9.81, rel=1e-9)
    assert reply["arms"][1]["effort_ratio"] == pytest.approx(1.0, abs=1e-7)
    assert reply["active_limits"] == [
        {"name": reply["arms"][0]["name"], "limits": ["force_max.z"]},
        {"name": reply["arms"][1]["name"], "limits": ["effort:shoulder_lift_joint:min"]},
    ]


def test_the_problem_of_a_robot_request_carries_each_arms_effort_limits() -> None:
    request = scene()
    problem, options = problem_of(request)
    assert options.method == "auto"
    assert problem.limits is not None and len(problem.limits) == 2
    right = problem.limits[1]
    assert right.effort is not None
    np.testing.assert_array_equal(right.effort.limit, RIGHT_EFFORT_LIMIT)
    left = problem.limits[0]  # the arm's own bound, beside its robot's effort limits
    assert left is not None and left.force_max is not None and left.effort is not None
    assert float(left.force_max[2]) == 40.0
    np.testing.assert_allclose(problem.required_wrench[:3], [0.0, 0.0, MASS_KG * 9.81],
                               rtol=1e-12, atol=1e-9)  # fmt: skip


@pytest.mark.parametrize("solver", [None, "daqp"])
def test_effort_limits_alone_bind_and_take_a_solver_without_cones(
    solver: str | None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No arm states limits, the right robot's shoulder limit is 60 N m: the effort rows alone
    bind (a linear program, which DAQP takes). The robot codec is imported at the first robot
    request of a process: here from scratch."""
    from allocsvc.codec import solve as codec_solve

    monkeypatch.setattr(codec_solve, "_ROBOT_CODEC", [])
    request = scene()
    del request["arms"][0]["limits"]
    if solver is not None:
        request["options"] = {"solver": solver}
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    reply = json.loads(outcome.body)
    assert outcome.ok and reply["status"] == "optimal", reply
    assert reply["method"] == "daqp"
    assert max(arm["effort_ratio"] for arm in reply["arms"]) == pytest.approx(1.0, abs=1e-7)
    lift = sum(arm["force"][2] for arm in reply["arms"])
    assert lift == pytest.approx(MASS_KG * 9.81, rel=1e-9)
