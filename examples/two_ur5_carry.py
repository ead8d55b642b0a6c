"""Two UR5s carry a 20 kg box that one UR5 could not lift alone, and the plan shows where their
wrists saturate.

The box's centre of mass sits 0.278 m ahead of the grasp line, so each hand must also hold a
torque; its second wrist joint (28 N m in the URDF) takes most of it. The plan lifts the box
0.1 m, moves it 0.2 m forward and pitches it by 0.6 rad in 3 s; each sample's allocation keeps
every joint within its effort limit, and the wrists run at their limit for part of the way.

Run: ``python examples/two_ur5_carry.py`` (prints the story), or
``python examples/two_ur5_carry.py --request`` (prints the plan request, the content of
examples/two_ur5_carry.json, for ``allocsvc plan examples/two_ur5_carry.json --plot FILE``).
"""

from __future__ import annotations

import json
import sys
from typing import Any

import numpy as np
import pinocchio as pin

from allocsvc.codec.operations import OperationContext, plan_operation, solve_operation
from allocsvc.robots import base_holding, named_model

CARRYING_POSTURE = [0.0, -1.2, 1.6, -1.9, -1.57, 0.0]
"""UR5 joint angles with the tool pointing down, elbow up [rad]."""


def pose(placement: pin.SE3) -> dict[str, list[float]]:
    """A pin.SE3 as {position, orientation [x, y, z, w]}, rounded for a readable file."""
    quaternion = pin.Quaternion(placement.rotation)
    return {
        "position": [round(float(v), 9) for v in placement.translation],
        "orientation": [
            round(float(v), 12) for v in (quaternion.x, quaternion.y, quaternion.z, quaternion.w)
        ],
    }


def arms_holding(load_in_task: pin.SE3) -> list[dict[str, Any]]:
    """The two arms of this scene (also the robot bench's and the tests'): UR5s grasp the box
    from above at y = ±0.25 m in the load frame, each base placed so that the carrying posture
    holds its tool exactly at the grapple when the load is at `load_in_task`."""
    ur5 = named_model("ur5")
    arms = []
    for name, side, yaw in (("left", 1.0, 0.0), ("right", -1.0, np.pi)):
        grapple = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0.0, yaw), np.array([0.0, 0.25 * side, 0.0]))
        base = base_holding(ur5, np.array(CARRYING_POSTURE), "tool0", load_in_task * grapple)
        arms.append(
            {
                "name": name,
                "grapple": pose(grapple),
                "robot": {"model": "ur5", "q": list(CARRYING_POSTURE), "base": pose(base)},
            }
        )
    return arms


def plan_request() -> dict[str, Any]:
    """The plan: the box starts at 0.8 m height, held by `arms_holding`."""
    arms = arms_holding(pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.8])))
    pitch = -0.6
    return {
        "id": "two-ur5-carry",
        "trajectory": {
            "waypoints": [
                {"t": 0.0, "pose": {"position": [0.0, 0.0, 0.8]}},
                {
                    "t": 3.0,
                    "pose": {
                        "position": [0.2, 0.0, 0.9],
                        "orientation": [
                            0.0,
                            float(np.sin(pitch / 2)),
                            0.0,
                            float(np.cos(pitch / 2)),
                        ],
                    },
                },
            ],
            "rate": 20.0,
        },
        "load": {
            "mass": 20.0,
            "inertia": [[0.4, 0, 0], [0, 0.3, 0], [0, 0, 0.5]],
            "com": [0.278, 0.0, 0.05],
        },
        "arms": arms,
    }


def one_arm_alone(request: dict[str, Any]) -> tuple[str, float]:
    """Solve the box held by the left UR5 alone: its status with effort limits, and its effort
    ratio if the limits were ignored."""
    load = {**request["load"], "pose": {"position": [0.0, 0.0, 0.8]}}
    alone = {"load": load, "arms": [request["arms"][0]]}
    status = solve_operation(alone, OperationContext())["status"]
    unlimited = json.loads(json.dumps(alone))
    unlimited["arms"][0]["robot"]["enforce_effort_limit"] = False
    ratio = solve_operation(unlimited, OperationContext())["arms"][0]["effort_ratio"]
    return status, float(ratio)


def main() -> None:
    request = plan_request()
    status, ratio = one_arm_alone(request)
    print(f"one UR5 alone: {status} (without its limits it would need {ratio:.2f}x its effort)")
    reply = plan_operation(request, OperationContext())
    print(f"two UR5s: plan {reply['status']}, feasible {reply['feasibility']['feasible']}")
    print("   t [s]  effort ratio left / right  active limits (left)")
    samples = reply["load"]["samples"]
    left, right = reply["arms"]
    for k in range(0, len(samples), 6):
        active = ", ".join(left["samples"][k]["active_limits"]) or "-"
        print(
            f"{samples[k]['t']:8.2f}  {left['samples'][k]['effort_ratio']:8.3f} / "
            f"{right['samples'][k]['effort_ratio']:.3f}    {active}"
        )
    saturated = [
        samples[k]["t"]
        for k in range(len(samples))
        if any(name.startswith("effort:wrist") for name in left["samples"][k]["active_limits"])
    ]
    if saturated:
        print(
            f"the left wrist is at its limit from t = {saturated[0]:.2f} s to {saturated[-1]:.2f} s"
        )


if __name__ == "__main__":
    if sys.argv[1:] == ["--request"]:
        print(json.dumps(plan_request(), indent=1))
    else:
        main()
