"""Arms with robot models through a real service in another process."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from allocsvc.client import Client
from allocsvc.errors import InvalidRequest
from tests.robots.scenes import two_ur5_box

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_info_lists_the_robot_registry(client: Client) -> None:
    robots = {robot["name"]: robot for robot in client.info()["robots"]}
    assert {"ur5", "ur10", "panda", "kinova"} <= set(robots)
    assert robots["ur5"]["effort_limit"] == [150, 150, 150, 28, 28, 28]


def test_a_robot_solve_over_the_wire_is_cross_checked_and_has_joint_torques(
    client: Client,
) -> None:
    from allocsvc.codec.operations import OperationContext, solve_operation

    request = two_ur5_box(mass=40.0, com=(0.0, 0.15, 0.0))
    reply = client.solve(request)
    assert reply["status"] == "optimal" and reply["cross_check"]["agrees"] is True
    local = solve_operation(request, OperationContext())
    for remote_arm, local_arm in zip(reply["arms"], local["arms"], strict=True):
        tau = np.array(remote_arm["joint_torques"])
        assert np.allclose(tau, local_arm["joint_torques"], rtol=1e-9, atol=1e-9)
        assert remote_arm["effort_ratio"] <= 1.0 + 1e-6
    assert any(a["limits"] for a in reply["active_limits"])


def test_a_bad_robot_is_a_structured_error(client: Client) -> None:
    request = two_ur5_box()
    request["arms"][1]["robot"]["model"] = "no_such_robot"
    with pytest.raises(InvalidRequest) as caught:
        client.solve(request)
    assert caught.value.path == "/arms/1/robot/model"


def test_the_worked_example_plans_over_the_wire(client: Client) -> None:
    request = json.loads((EXAMPLES / "two_ur5_carry.json").read_text(encoding="utf-8"))
    reply = client.plan(request, timeout=120.0)
    assert reply["feasibility"]["feasible"] is True
    assert reply["arms"][0]["robot"]["model"] == "ur5"
    assert max(s["effort_ratio"] for s in reply["arms"][0]["samples"]) == pytest.approx(1.0)
