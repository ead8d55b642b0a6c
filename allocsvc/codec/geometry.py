"""Decoding of what solve and decompose share: load, poses, wrenches, arms and their costs."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..core.cost import check_spd, cost_in_task
from ..core.grasp import grasp_blocks
from ..core.load import RigidLoad
from ..core.spatial import rotation_from_quaternion
from ..errors import InvalidRequest

Array = NDArray[np.float64]

IDENTITY_QUATERNION = (0.0, 0.0, 0.0, 1.0)


def vector(values: Any, path: str, size: int | None = None) -> Array:
    """A finite float vector from a JSON array (shape already checked by the schema).

    An integer beyond float64's range (a Python caller's, say ``10**400``) is refused as not
    finite, as its float would be."""
    try:
        array = np.asarray(values, dtype=float)
    except OverflowError:
        raise InvalidRequest("numbers must be finite", path) from None
    if size is not None and array.shape != (size,):
        raise InvalidRequest(f"must be an array of {size} numbers", path)
    # A finite sum means every entry is finite (inf or NaN anywhere makes the sum non-finite);
    # only when it is not is the exact per-entry test run (a sum can overflow on finite input).
    if not math.isfinite(float(np.add.reduce(array, axis=None))) and not bool(
        np.isfinite(array).all()
    ):
        raise InvalidRequest("numbers must be finite", path)
    return array


def decode_pose(pose: dict[str, Any] | None, path: str) -> pin.SE3:
    """A ``{position, orientation}`` object as a pin.SE3 (identity for what is omitted)."""
    pose = pose or {}
    position = vector(pose.get("position", (0.0, 0.0, 0.0)), path + "/position", 3)
    orientation = vector(pose.get("orientation", IDENTITY_QUATERNION), path + "/orientation", 4)
    try:
        rotation = rotation_from_quaternion(orientation)
    except InvalidRequest as error:
        raise error.at(path + "/orientation") from None
    return pin.SE3(rotation, position)


def decode_pair(obj: dict[str, Any] | None, first: str, second: str, path: str) -> Array:
    """A ``{force, torque}`` or ``{linear, angular}`` object as a 6-vector (zeros if omitted)."""
    obj = obj or {}
    out = np.zeros(6)
    out[:3] = vector(obj.get(first, (0.0, 0.0, 0.0)), f"{path}/{first}", 3)
    out[3:] = vector(obj.get(second, (0.0, 0.0, 0.0)), f"{path}/{second}", 3)
    return out


def decode_wrench(obj: dict[str, Any] | None, path: str) -> Array:
    """A ``{force [N], torque [N m]}`` object as [force; torque]."""
    return decode_pair(obj, "force", "torque", path)


def encode_wrench(wrench: Array) -> dict[str, list[float]]:
    """[force; torque] as ``{force, torque}``."""
    return {"force": wrench[:3].tolist(), "torque": wrench[3:].tolist()}


def decode_load(load: dict[str, Any], path: str, need_dynamics: bool) -> RigidLoad:
    """The ``load`` object; mass and inertia only matter (and are checked) with `need_dynamics`."""
    transform = decode_pose(load.get("pose"), path + "/pose")
    com = vector(load.get("com", (0.0, 0.0, 0.0)), path + "/com", 3)
    twist = decode_pair(load.get("twist"), "linear", "angular", path + "/twist")
    acceleration = decode_pair(
        load.get("acceleration"), "linear", "angular", path + "/acceleration"
    )
    mass = 1.0
    inertia = np.eye(3)
    if need_dynamics or "mass" in load:
        mass = float(load["mass"])
        if not (np.isfinite(mass) and mass > 0.0):
            raise InvalidRequest("mass must be a finite number > 0 [kg]", path + "/mass")
    if need_dynamics or "inertia" in load:
        inertia = spd_at(load["inertia"], "inertia about the CoM", path + "/inertia")
    return RigidLoad(
        mass=mass,
        inertia_in_load=inertia,
        com_in_load=com,
        transform_load_to_task=transform,
        com_velocity_in_task=twist[:3],
        angular_velocity_in_task=twist[3:],
        com_acceleration_in_task=acceleration[:3],
        angular_acceleration_in_task=acceleration[3:],
    )


@dataclass(frozen=True)
class Geometry:
    """Arms on a load, in task axes: what B, C and the cost frames need."""

    load: RigidLoad
    arm_names: tuple[str, ...]
    transforms_grapple_to_task: tuple[pin.SE3, ...]
    grasp_blocks: Array
    cost_blocks: Array


def decode_cost(cost: dict[str, Any] | None, path: str) -> Array:
    """The 6×6 cost matrix of one arm in its own cost frame (identity when omitted)."""
    if cost is None:
        return np.eye(6)
    if "weight" in cost:
        weight = float(cost["weight"])
        if not (np.isfinite(weight) and weight > 0.0):
            raise InvalidRequest("weight must be a finite number > 0", path + "/weight")
        return weight * np.eye(6)
    if "diagonal" in cost:
        diagonal = vector(cost["diagonal"], path + "/diagonal", 6)
        if not np.all(diagonal > 0.0):
            raise InvalidRequest("every diagonal entry must be > 0", path + "/diagonal")
        return np.diag(diagonal)
    matrix = np.asarray(cost["matrix"], dtype=float)
    if matrix.shape != (6, 6):
        raise InvalidRequest("matrix must be 6 rows of 6 numbers", path + "/matrix")
    return spd_at(matrix, "cost matrix", path + "/matrix")


def spd_at(matrix: Any, what: str, path: str) -> Array:
    """`check_spd` of the matrix at `path`, its refusal pointing there."""
    try:
        return check_spd(np.asarray(matrix, dtype=float), what)
    except InvalidRequest as error:
        raise error.at(path) from None


def decode_geometry(request: dict[str, Any], need_dynamics: bool) -> Geometry:
    """Load, arms, grapples and per-arm task-frame costs of a solve or decompose request."""
    load = decode_load(request["load"], "/load", need_dynamics)
    transform_load = load.transform_load_to_task
    names: list[str] = []
    transforms: list[pin.SE3] = []
    costs: list[Array] = []
    for index, arm in enumerate(request["arms"]):
        path = f"/arms/{index}"
        name = arm["name"]
        if name in names:
            raise InvalidRequest(f"arm name {name!r} is used twice", path + "/name")
        names.append(name)
        transform_grapple_to_task = transform_load * decode_pose(
            arm.get("grapple"), path + "/grapple"
        )
        transforms.append(transform_grapple_to_task)
        cost = decode_cost(arm.get("cost"), path + "/cost")
        frame = arm.get("cost_frame", "task")
        if frame == "load":
            cost = cost_in_task(cost, transform_load.rotation)
        elif frame == "grapple":
            cost = cost_in_task(cost, transform_grapple_to_task.rotation)
        costs.append(cost)
    positions = np.array([t.translation for t in transforms], dtype=float).reshape(-1, 3)
    return Geometry(
        load=load,
        arm_names=tuple(names),
        transforms_grapple_to_task=tuple(transforms),
        grasp_blocks=grasp_blocks(positions, load.com_in_task),
        cost_blocks=np.stack(costs),
    )
