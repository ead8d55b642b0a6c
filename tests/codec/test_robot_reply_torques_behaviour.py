"""A robot reply's joint torques and effort ratios at the closed form: the robot kernel's run at
the kernel's φ (`RobotArms.annotate` with ``at_closed_form``) gives the same bits as computing
them again at the reply's wrenches (`TorqueMaps.torques_and_ratios`, one `torques_at` call).

Both are `loaded_torques` and `effort_ratio_of` on the same τ₀, A and limits, with φ either the
kernel's output row or the reply's numbers written from it (a float's JSON round trip is exact),
so the reply cannot depend on which of the two computes them. The scene: the worked example's two
UR5s holding a 12 kg box, their effort limits enforced (standing at the closed form) or not (no
solver needed).
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from allocsvc.codec import robot as robot_codec
from allocsvc.codec.solve import decode_request, solve_items
from allocsvc.kernels import request_rows as kernel
from allocsvc.kernels.requests import solve_packed
from tests.robots.scenes import two_ur5_box


@pytest.mark.parametrize("enforce", [True, False])
def test_torques_at_the_closed_form_are_the_torques_at_the_replys_wrenches(
    enforce: bool,
) -> None:
    item = two_ur5_box(acceleration=(0.4, -0.3, 1.5))
    for arm in item["arms"]:
        arm["robot"]["enforce_effort_limit"] = enforce
    [reply] = solve_items([item], False, 16)
    assert isinstance(reply, dict) and reply["status"] == "optimal", reply
    assert ("active_limits" in reply) is enforce
    entry, load_row, arm_rows = decode_request(0, item, False, 16)
    assert entry.robots is not None and entry.needs_solver is enforce
    loads = np.array(load_row, dtype=float).reshape(1, kernel.LOAD_FIELDS)
    arms = np.array(arm_rows, dtype=float).reshape(-1, kernel.ARM_FIELDS)
    arm_out, summary = solve_packed(loads, arms, np.array([0, 2], dtype=np.int64))
    gravity = loads[0, kernel.LOAD_GRAVITY : kernel.LOAD_GRAVITY + 3]
    robots = robot_codec.RobotArms(entry.robots, arms, arm_out, loads[0], summary[0], gravity)
    again = copy.deepcopy(reply)
    for arm in again["arms"]:
        del arm["joint_torques"], arm["effort_ratio"]
    again["warnings"] = []
    robots.annotate(again, entry.names, at_closed_form=False)
    assert json.dumps(again["arms"]) == json.dumps(reply["arms"])
    torques = [arm["joint_torques"] for arm in reply["arms"]]
    assert all(len(tau) == 6 and any(t != 0.0 for t in tau) for tau in torques)
