"""A robot state whose joint torques overflow float64 (huge joint velocities: RNEA's Coriolis
terms go to infinity) is refused as bad input naming the robot, not answered ``solver_failed``
after every solver choked on infinite effort rows."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "two_ur5_carry.json"


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # numpy's overflow, the point of the test
def test_an_enforcing_robot_whose_torques_overflow_is_refused_with_its_pointer() -> None:
    scene = json.loads(EXAMPLE.read_text())
    request = {"id": "overflow", "load": scene["load"], "arms": copy.deepcopy(scene["arms"])}
    context = OperationContext()
    fine = json.loads(handle_payload("solve", json.dumps(request).encode(), context).body)
    assert fine["status"] == "optimal"
    request["arms"][1]["robot"]["dq"] = [1e308] * 6
    outcome = handle_payload("solve", json.dumps(request).encode(), context)
    error = json.loads(outcome.body)["error"]
    assert not outcome.ok
    assert error["code"] == "invalid_request" and error["path"] == "/arms/1/robot"
    assert "not finite" in error["message"]
