"""The robot cases of the shared vectors (schemas/vectors/robots.json), from the tests' oracle.

The wrenches are derived by hand (two UR5s hold a box symmetrically: each lifts half its weight,
no torque), the joint torques are Pinocchio's ``rnea`` with the external forces
(`tests.robots.scenes.rnea_with_fext`) and the effort ratios follow from those and the URDF's
limits. ``python3 -m tests.robots.robot_vectors`` rewrites the file.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np

from .scenes import ONE_JOINT_URDF, arm_pose, grapple_in_task, rnea_with_fext, two_ur5_box

VECTOR_FILE = Path(__file__).resolve().parents[2] / "schemas" / "vectors" / "robots.json"
TOLERANCE = 1e-8
"""[N, N m] Absolute: the oracle and the service agree to ≈ 1e-12 on these torques (< 200 N m)."""
GRAVITY = 9.81
UR5_EFFORT_LIMIT = np.array([150.0, 150.0, 150.0, 28.0, 28.0, 28.0])
"""[N m] ur5_robot.urdf's effort limits."""


def symmetric_lift(mass: float) -> list[np.ndarray]:
    """Each arm's wrench on the load when two mirror-image grasps hold a box by its centre of
    mass: half the weight up, no torque (the minimum-norm split of h = [0, 0, m g; 0])."""
    return [np.array([0.0, 0.0, mass * GRAVITY / 2, 0.0, 0.0, 0.0])] * 2


def expected_arms(request: dict[str, Any], wrenches: list[np.ndarray]) -> list[dict[str, Any]]:
    """The reply's arms: name, wrench, joint torques (oracle) and effort ratio."""
    arms = []
    for arm, wrench in zip(request["arms"], wrenches, strict=True):
        robot = arm["robot"]
        torques = rnea_with_fext(
            robot["model"],
            np.array(robot["q"], dtype=float),
            np.zeros(6),
            np.zeros(6),
            arm_pose(arm, "base"),
            np.array([0.0, 0.0, -GRAVITY]),
            grapple_in_task(request, arm).translation,
            wrench,
        )
        arms.append(
            {
                "name": arm["name"],
                "force": wrench[:3].tolist(),
                "torque": wrench[3:].tolist(),
                "joint_torques": torques.tolist(),
                "effort_ratio": float((np.abs(torques) / UR5_EFFORT_LIMIT).max()),
            }
        )
    return arms


def _lift_case(mass: float, enforce: bool, description: str) -> dict[str, Any]:
    request = two_ur5_box(mass=mass)
    request["load"].pop("acceleration")
    if not enforce:
        for arm in request["arms"]:
            arm["robot"]["enforce_effort_limit"] = False
    return {
        "description": description,
        "request": request,
        "tolerance": TOLERANCE,
        "expect": {
            "reply": {
                "status": "optimal",
                "method": "closed_form",
                "arms": expected_arms(request, symmetric_lift(mass)),
            }
        },
    }


def cases() -> list[dict[str, Any]]:
    """Every case of the file."""
    unknown = two_ur5_box()
    unknown["arms"][1]["robot"]["model"] = "no_such_robot"
    bad_inertia = two_ur5_box()
    bad_inertia["arms"][1]["robot"] = {
        "urdf": ONE_JOINT_URDF.replace('ixx="0.01"', 'ixx="abc"'),
        "frame": "b",
        "q": [0.0],
    }
    too_short = copy.deepcopy(two_ur5_box())
    too_short["arms"][0]["robot"]["q"] = [0.0] * 5
    return [
        _lift_case(
            12.0,
            True,
            "Two UR5s (registry model ur5, tool0 at the grapples: each base is where the "
            "posture (0, -1.2, 1.6, -1.9, -1.57, 0) rad holds tool0 at its grapple) hold a "
            "12 kg box from above at y = +-0.25 m, the CoM at the load origin. By symmetry each "
            "arm lifts half the weight, 58.86 N up, no torque; the effort limits stay slack, so "
            "the closed form answers. joint_torques: Pinocchio's rnea(q, 0, 0) with gravity in "
            "base axes and the load's wrench -phi_i on tool0's joint (the arm's own weight "
            "included); effort_ratio = max_j |tau_j| / limit_j with the URDF's limits "
            "(150, 150, 150, 28, 28, 28) N m.",
        ),
        _lift_case(
            60.0,
            False,
            "The same scene with a 60 kg box and enforce_effort_limit false: each arm lifts "
            "294.3 N, the closed form answers and effort_ratio above 1 reports the joint past "
            "its limit (rnea as in the 12 kg case).",
        ),
        {
            "description": "A robot model the registry does not have (code check): "
            "invalid_request at /arms/1/robot/model.",
            "request": unknown,
            "expect": {"error": "invalid_request"},
        },
        {
            "description": 'URDF text whose link inertia (ixx="abc") does not parse (code check): '
            "invalid_request naming the link and the attribute, never a robot without that "
            "link's mass.",
            "request": bad_inertia,
            "expect": {"error": "invalid_request"},
        },
        {
            "description": "q of 5 numbers for a UR5, nq = 6 (code check): invalid_request at "
            "/arms/0/robot/q.",
            "request": too_short,
            "expect": {"error": "invalid_request"},
        },
    ]


def vector_file() -> dict[str, Any]:
    """The file's content."""
    return {
        "description": "allocsvc/solve with robot models (docs/robots.md): joint torques and "
        "effort ratios in the reply, bad robots refused. Needs a service with the "
        "example-robot-data models (info's robots).",
        "key": "solve",
        "cases": cases(),
    }


if __name__ == "__main__":
    VECTOR_FILE.write_text(json.dumps(vector_file(), indent=2) + "\n", encoding="utf-8")
