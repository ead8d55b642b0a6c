"""Arm limits on arms that also carry a robot model, through the codec as a client's request
goes: the closed form's standing against the packed rows (`LimitRowBuilder.standing`), which
such requests take (their effort rows join the arms' limits in one builder).

The scene: the worked example's two UR5s holding a 12 kg box (`tests.robots.scenes`), each
joint well within its effort limit. The oracle is the unlimited closed form's own lift and the
load's weight: a bound set exactly at the closed form's lift holds with no margin (active), and
a bound below it moves the rest of the weight to the other arm.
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


def solve(request: dict[str, Any]) -> dict[str, Any]:
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    assert outcome.ok, outcome.body
    reply: dict[str, Any] = json.loads(outcome.body)
    return reply


def free_reply() -> tuple[dict[str, Any], dict[str, Any]]:
    request = two_ur5_box(mass=MASS_KG)
    reply = solve(request)
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    return request, reply


def test_a_bound_at_the_closed_form_s_lift_is_named_active_with_robots() -> None:
    """Both sides of the left arm's task-z force bound at the closed form's own lift, the
    right arm's force norm bound at its force's norm (a cone, named from the cone section of
    the packed rows) and a slack torque norm bound: the closed form stands, the left bound is
    active on both sides, the right force norm is and its torque norm is not, and the
    wrenches are the unlimited ones."""
    request, free = free_reply()
    limited = copy.deepcopy(request)
    lift = free["arms"][0]["force"][2]
    limited["arms"][0]["limits"] = {
        "frame": "task", "force_min": [None, None, lift], "force_max": [None, None, lift],
    }  # fmt: skip
    force = float(np.linalg.norm(free["arms"][1]["force"]))
    limited["arms"][1]["limits"] = {"force_norm_max": force, "torque_norm_max": 5.0}
    reply = solve(limited)
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    assert reply["active_limits"] == [
        {"name": free["arms"][0]["name"], "limits": ["force_max.z", "force_min.z"]},
        {"name": free["arms"][1]["name"], "limits": ["force_norm_max"]},
    ]
    assert [a["force"] for a in reply["arms"]] == [a["force"] for a in free["arms"]]
    assert [a["torque"] for a in reply["arms"]] == [a["torque"] for a in free["arms"]]


def test_a_bound_below_the_closed_form_s_lift_moves_the_weight_with_robots() -> None:
    """The left arm may lift at most 40 N: the closed form breaks that, the solver's answer
    lifts exactly 40 N with the left arm and the rest of the weight with the right, names the
    bound active, and keeps every joint within its effort limit."""
    request, free = free_reply()
    assert free["arms"][0]["force"][2] > 45.0
    limited = copy.deepcopy(request)
    limited["arms"][0]["limits"] = {"frame": "task", "force_max": [None, None, 40.0]}
    reply = solve(limited)
    assert reply["status"] == "optimal" and reply["method"] != "closed_form"
    left, right = (np.array(a["force"]) for a in reply["arms"])
    assert left[2] == pytest.approx(40.0, abs=1e-7)
    assert left[2] + right[2] == pytest.approx(MASS_KG * 9.81, rel=1e-9)
    assert reply["active_limits"][0]["limits"] == ["force_max.z"]
    assert reply["active_limits"][1]["limits"] == []
    assert all(0.0 < arm["effort_ratio"] < 1.0 for arm in reply["arms"])
