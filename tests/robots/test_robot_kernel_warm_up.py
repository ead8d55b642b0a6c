"""The robot kernel's warm-up compiles the signatures the real calls have.

numba types a read-only array apart from a writable one. A model's tree and held frames and a
mount's placement row are read-only (shared between requests), so a warm-up run on writable
arrays compiles a signature no real call uses, and the first real request of every process
compiles (or loads from numba's cache) its own in the middle of being answered. These tests run
the real paths — lone solve requests with robots, slack and binding, and the library's
`joint_torques`, `torque_map`, `torque_maps`, `effort_ratios` and the IK's `follow_frame` —
and check that none of them adds a signature to what `robot_kernels.install` left.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.allocation.limits.effort import stacked_effort_rows
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.codec.robot import decode_robot
from allocsvc.kernels import robot_kernels, robot_rows
from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.robots import arm_robot
from allocsvc.robots.ik import follow_frame

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "two_ur5_carry.json"


def _request(binding: bool) -> dict[str, Any]:
    """The worked example's two UR5s under the box, without its trajectory; `binding`: the
    first arm's effort limits far below its torques (the closed form breaks them)."""
    request = json.loads(EXAMPLE.read_text())
    del request["trajectory"]
    request["load"]["pose"] = {"position": [0.0, 0.0, 0.8]}
    if binding:
        request["arms"][0]["robot"]["effort_limit"] = [60.0] * 6
    return request


def _signatures() -> dict[str, tuple[Any, ...]]:
    return {
        name: tuple(robot_kernels.kernel(name, compiled=True).signatures)  # type: ignore[attr-defined]
        for name in robot_rows.ENTRIES
    }


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is off or missing: nothing compiles")
def test_real_robot_calls_add_no_signature_to_the_warm_up_s() -> None:
    robot_kernels.install()
    warmed = _signatures()
    assert all(warmed.values()), warmed  # the warm-up ran every entry
    context = OperationContext()
    for binding in (False, True):
        reply = handle_payload("solve", json.dumps(_request(binding)).encode(), context)
        assert reply.ok and json.loads(reply.body)["arms"][0]["joint_torques"], reply.body
    request = _request(False)
    arm = decode_robot(copy.deepcopy(request["arms"][0]["robot"]), "/arms/0/robot")
    grapple, gravity = pin.SE3.Identity(), np.array([0.0, 0.0, -9.81])
    arm_robot.joint_torques(arm, grapple, gravity, np.array([0.0, 0.0, 50.0, 0.0, 1.0, 0.0]))
    arm_robot.torque_map(arm, grapple, gravity)
    count = robot_kernels.COMPILE_MIN_STATES
    path = (np.tile(arm.q, (count, 1)), np.zeros((count, 6)), np.zeros((count, 6)))
    maps = arm_robot.torque_maps(arm, path, np.zeros((count, 3)), gravity)
    arm_robot.effort_ratios(maps.loaded, arm.effort_limit)
    arm_robot.effort_ratios(maps.loaded[:1], arm.effort_limit)  # one state: a broadcast limit
    for states in (1, count):  # one state's limit broadcast is a read-only view
        stacked_effort_rows(
            np.zeros((states, arm.robot.nv)),
            np.ones((states, arm.robot.nv, 6)),
            np.asarray(arm.effort_limit, dtype=float),
            tuple(f"j{j}" for j in range(arm.robot.nv)),
        )
    model = arm.robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, arm.q)
    held = pin.updateFramePlacement(model, data, arm.frame_id)  # the IK's start, held
    follow_frame(arm, [held, held], np.zeros((2, 6)), np.array([0.0, 0.05]))
    assert _signatures() == warmed
