"""Requests with robot arms whose geometry agrees (FK(q) at the grapple), and the tests' oracle
for joint torques: Pinocchio's ``rnea`` called with the external forces directly.

The oracle shares nothing with `allocsvc.robots.arm_robot` but the URDF: it builds its own
model from the file, puts gravity on that model in base axes and hands the load's wrench on the
hand (−φ_i, at the grapple origin, task axes) to ``rnea`` as a spatial force in the local frame
of the joint that carries the held frame.
"""

from __future__ import annotations

import runpy
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from allocsvc.robots.models import REGISTRY, robots_directory

Array = NDArray[np.float64]


ONE_JOINT_URDF = (
    '<robot name="turntable"><link name="a"/><link name="b"><inertial><origin xyz="0.1 0 0"/>'
    '<mass value="2"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>'
    '</inertial></link><joint name="yaw" type="revolute"><parent link="a"/><child link="b"/>'
    '<axis xyz="0 0 1"/><limit effort="1000" velocity="1" lower="-3" upper="3"/></joint></robot>'
)
"""One revolute joint about the base's z axis at the base origin (Pinocchio hands such a
robot's 6 × 1 Jacobian over as a vector)."""


def pose_object(placement: pin.SE3) -> dict[str, list[float]]:
    """A pin.SE3 as the wire's {position, orientation [x, y, z, w]}."""
    quaternion = pin.Quaternion(placement.rotation)
    return {
        "position": placement.translation.tolist(),
        "orientation": [quaternion.x, quaternion.y, quaternion.z, quaternion.w],
    }


def oracle_model(name: str) -> pin.Model:
    """A fresh Pinocchio model of registry model `name`, from the URDF file."""
    return pin.buildModelFromUrdf(str(robots_directory() / REGISTRY[name].urdf))


def frame_in_base(name: str, q: Array, frame: str | None = None) -> pin.SE3:
    """FK of the held frame (default: the registry's) in the model's root frame."""
    model = oracle_model(name)
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
    return data.oMf[model.getFrameId(frame or REGISTRY[name].default_frame)].copy()


def base_holding(
    name: str, q: Array, grapple_in_task: pin.SE3, frame_in_grapple: pin.SE3 | None = None
) -> pin.SE3:
    """The base pose for which the robot at q holds its frame exactly where the grasp puts it."""
    held = grapple_in_task * (frame_in_grapple or pin.SE3.Identity())
    return held * frame_in_base(name, q).inverse()


arms_holding = runpy.run_path(
    str(Path(__file__).resolve().parents[2] / "examples" / "two_ur5_carry.py")
)["arms_holding"]
"""The worked example's two-UR5 arms (examples/two_ur5_carry.py): the one definition of them."""


def two_ur5_box(
    mass: float = 12.0,
    com: tuple[float, float, float] = (0.0, 0.0, 0.0),
    effort_limit: list[float | None] | None = None,
    acceleration: tuple[float, ...] = (0.0, 0.0, 0.0),
) -> dict[str, Any]:
    """The worked example's two UR5s (`arms_holding`: grapples from above at y = ±0.25 m, tool z
    down, bases where the carrying posture holds tool0 at the grapples) around a box at 0.8 m.
    """
    load = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.8]))
    arms = arms_holding(load)
    if effort_limit is not None:
        for arm in arms:
            arm["robot"]["effort_limit"] = effort_limit
    return {
        "load": {
            "mass": mass,
            "inertia": [[0.2, 0, 0], [0, 0.3, 0], [0, 0, 0.4]],
            "com": list(com),
            "pose": pose_object(load),
            "acceleration": {"linear": list(acceleration), "angular": [0, 0, 0]},
        },
        "arms": arms,
    }


def rnea_with_fext(
    name: str,
    q: Array,
    dq: Array,
    ddq: Array,
    base_in_task: pin.SE3,
    gravity_in_task: Array,
    grapple_origin_in_task: Array,
    wrench_on_load: Array,
    frame: str | None = None,
) -> Array:
    """τ by ``pin.rnea(model, data, q, dq, ddq, fext)``: the load's wrench on the hand is
    −φ_i at the grapple origin (task axes), given to the joint that carries the held frame as
    a spatial force in that joint's local frame."""
    model = oracle_model(name)
    data = model.createData()
    model.gravity = pin.Motion(base_in_task.rotation.T @ np.asarray(gravity_in_task), np.zeros(3))
    pin.forwardKinematics(model, data, q)
    joint = model.frames[model.getFrameId(frame or REGISTRY[name].default_frame)].parentJoint
    force_task = -np.asarray(wrench_on_load[:3], dtype=float)
    torque_task = -np.asarray(wrench_on_load[3:], dtype=float)
    # About the task origin, then into base axes and about the base origin, then into the joint.
    at_task_origin = pin.Force(
        force_task, torque_task + np.cross(grapple_origin_in_task, force_task)
    )
    in_base = base_in_task.actInv(at_task_origin)
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[joint] = data.oMi[joint].actInv(in_base)
    return np.asarray(pin.rnea(model, data, q, dq, ddq, fext), dtype=float).copy()


def arm_pose(arm: dict[str, Any], key: str) -> pin.SE3:
    """A pose field of a request arm (``grapple``) or of its robot (``base``) as pin.SE3."""
    obj = arm["grapple"] if key == "grapple" else arm["robot"].get(key, {})
    x, y, z, w = obj.get("orientation", (0, 0, 0, 1))
    return pin.SE3(
        pin.Quaternion(w, x, y, z).normalized().matrix(),
        np.array(obj.get("position", (0, 0, 0)), dtype=float),
    )


def grapple_in_task(request: dict[str, Any], arm: dict[str, Any]) -> pin.SE3:
    """L · G_i from the request's fields."""
    load = request["load"].get("pose", {})
    x, y, z, w = load.get("orientation", (0, 0, 0, 1))
    placement = pin.SE3(
        pin.Quaternion(w, x, y, z).normalized().matrix(),
        np.array(load.get("position", (0, 0, 0)), dtype=float),
    )
    return placement * arm_pose(arm, "grapple")
