"""A robot's effort limits on the routes around the rows route, and a cone limit beside a robot
refused to a solver without cones, through the codec.

The scene of `tests/codec/test_robot_limits_behaviour.py`: two UR5s holding a 12 kg box, the
right robot's shoulder-lift effort limit lowered to 60 N m (its unconstrained share would need
≈ 69 N m). The oracles: the effort ratio the reply reports against the limit the request
states, the load's weight, the default route's answer (DAQP from the rows) for the same
optimum, and the refusal `allocate_with_limits` gives a solver that cannot take cones.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import numpy as np
import pytest

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from tests.robots.scenes import two_ur5_box

MASS_KG = 12.0
RIGHT_EFFORT_LIMIT = [150.0, 60.0, 150.0, 28.0, 28.0, 28.0]


def scene(options: dict[str, Any] | None = None) -> dict[str, Any]:
    request = copy.deepcopy(two_ur5_box(mass=MASS_KG))
    request["arms"][1]["robot"]["effort_limit"] = list(RIGHT_EFFORT_LIMIT)
    if options is not None:
        request["options"] = options
    return request


def solved(request: dict[str, Any]) -> dict[str, Any]:
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    reply: dict[str, Any] = json.loads(outcome.body)
    assert outcome.ok, reply
    return reply


@pytest.mark.parametrize(
    ("options", "method", "tolerance"),
    [({"method": "qp"}, "daqp", 1e-7), ({"cross_check": True}, "daqp", 1e-7),
     ({"solver": "clarabel"}, "clarabel", 1e-6)],
    ids=["method-qp", "cross-checked", "named-solver"],
)  # fmt: skip
def test_effort_limits_bind_on_the_general_route(
    options: dict[str, Any], method: str, tolerance: float
) -> None:
    """Options that keep the request off the rows route (`method: qp`, a cross-check, a solver
    other than DAQP) send it to `allocate` with every arm's limits: the robot's effort limit
    still binds there, at the optimum the rows route finds."""
    reference = solved(scene())
    reply = solved(scene(options))
    assert reply["status"] == "optimal" and reply["method"] == method
    assert reply["arms"][1]["effort_ratio"] == pytest.approx(1.0, abs=tolerance)
    assert reply["arms"][0]["effort_ratio"] < 1.0
    lift = sum(arm["force"][2] for arm in reply["arms"])
    assert lift == pytest.approx(MASS_KG * 9.81, rel=1e-9)
    assert reply["active_limits"][1] == {
        "name": reply["arms"][1]["name"],
        "limits": ["effort:shoulder_lift_joint:min"],
    }
    for arm, expected in zip(reply["arms"], reference["arms"], strict=True):
        for key in ("force", "torque"):
            np.testing.assert_allclose(arm[key], expected[key], rtol=0.0, atol=1e-4)


def test_a_cone_limit_beside_a_robot_is_refused_to_a_solver_without_cones() -> None:
    """The left arm may push at most 1000 N in any direction (a norm cone, far from binding),
    the robots keep their own effort limits: the closed form stands, yet DAQP named as the
    solver is refused by name, as for a request whose limits bind."""
    request = copy.deepcopy(two_ur5_box(mass=MASS_KG))
    request["arms"][0]["limits"] = {"force_norm_max": 1000.0}
    standing = solved(request)
    assert standing["status"] == "optimal" and standing["method"] == "closed_form"
    request["options"] = {"solver": "daqp"}
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    assert not outcome.ok
    error = json.loads(outcome.body)["error"]
    assert (error["code"], error["path"]) == ("invalid_request", "/options/solver")
    assert error["message"].startswith(  # then the cone solvers installed here
        "solver 'daqp' cannot take second-order cones, which these limits need (friction model "
        "cone, force_norm_max, torque_norm_max); use a cone solver ("
    )
