"""Requests of every form for the property tests, and what the tests do to them.

Every form: 1–4 arms, costs as a weight, a diagonal or a full matrix, stated in the task, load
or grapple frame, h given or from the dynamics, with or without a commanded internal wrench.
The transformations (a rigid motion of the whole scene, a uniform cost factor, a cost re-stated
in another frame) are written here with scipy's rotations, independently of the code under test.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext

from ..random_problems import random_request

Array = NDArray[np.float64]
COST_KINDS = ("weight", "diagonal", "matrix")
COST_FRAMES = ("task", "load", "grapple")
LIBRARY = OperationContext(single=True, cross_check_single=False)


def request_of_form(
    seed: int, n_arms: int, kind: str, frame: str, given_h: bool, internal: bool
) -> dict[str, Any]:
    """A seeded request of one form (`tests.random_problems.random_request` plus the options)."""
    rng = np.random.default_rng(seed)
    request = random_request(rng, n_arms, kind, frame)
    if given_h:
        request["required_wrench"] = {
            "force": (rng.normal(size=3) * 50).tolist(),
            "torque": (rng.normal(size=3) * 5).tolist(),
        }
    if internal:
        request["internal_wrench"] = (rng.normal(size=6 * n_arms) * 10).tolist()
    return request


def call(operation: str, request: dict[str, Any]) -> dict[str, Any]:
    """The reply body of one request through the codec (no cross-check): must succeed."""
    outcome = handle_payload(operation, json.dumps(request).encode(), LIBRARY)
    body: dict[str, Any] = json.loads(outcome.body)
    assert outcome.ok and "error" not in body, body
    return body


def wrenches(body: dict[str, Any]) -> Array:
    """φ (n, 6) of a solve reply."""
    return np.array([arm["force"] + arm["torque"] for arm in body["arms"]], dtype=float)


def rotation_of(quaternion: list[float] | None) -> Array:
    """R of an [x, y, z, w] quaternion (identity if omitted)."""
    if quaternion is None:
        return np.eye(3)
    return np.asarray(Rotation.from_quat(quaternion).as_matrix())


def blockdiag(rotation: Array) -> Array:
    """Q = blkdiag(R, R): how a [force; torque] vector turns."""
    q = np.zeros((6, 6))
    q[:3, :3] = q[3:, 3:] = rotation
    return q


def cost_matrix(arm: dict[str, Any]) -> Array:
    """The arm's 6 × 6 cost in its own frame."""
    cost = arm.get("cost", {"weight": 1.0})
    if "weight" in cost:
        return float(cost["weight"]) * np.eye(6)
    if "diagonal" in cost:
        return np.diag(np.asarray(cost["diagonal"], dtype=float))
    return np.asarray(cost["matrix"], dtype=float)


def symmetric(matrix: Array) -> Array:
    """½(M + Mᵀ): a rotated symmetric matrix, its round-off asymmetry removed."""
    return 0.5 * (matrix + matrix.T)


def frame_rotation(request: dict[str, Any], arm: dict[str, Any], frame: str) -> Array:
    """R_F in task axes of the task, load or grapple frame of `arm`."""
    load = rotation_of(request["load"].get("pose", {}).get("orientation"))
    if frame == "task":
        return np.eye(3)
    if frame == "load":
        return load
    return load @ rotation_of(arm["grapple"].get("orientation"))


def _turn(vector: list[float], rotation: Array) -> list[float]:
    return (rotation @ np.asarray(vector, dtype=float)).tolist()


def _turn_wrench(wrench: dict[str, Any] | None, rotation: Array) -> dict[str, Any] | None:
    if wrench is None:
        return None
    return {key: _turn(wrench.get(key, [0.0] * 3), rotation) for key in ("force", "torque")}


def moved_scene(request: dict[str, Any], rotation: Array, offset: Array) -> dict[str, Any]:
    """The same scene seen from a task frame moved by x' = R x + p: load pose, twist,
    acceleration, gravity, task wrench, h, the internal wrench and task-frame costs all move;
    grapples (in the load frame) and costs in the load or grapple frame do not."""
    moved = copy.deepcopy(request)
    load = moved["load"]
    pose = load.setdefault("pose", {"position": [0.0] * 3})
    pose["position"] = (rotation @ np.asarray(pose["position"]) + offset).tolist()
    turned = Rotation.from_matrix(rotation) * Rotation.from_matrix(
        rotation_of(pose.get("orientation"))
    )
    pose["orientation"] = turned.as_quat().tolist()
    for key in ("twist", "acceleration"):
        if key in load:
            load[key] = {part: _turn(load[key][part], rotation) for part in ("linear", "angular")}
    moved["gravity"] = _turn(request.get("gravity", [0.0, 0.0, -9.81]), rotation)
    for key in ("task_wrench", "required_wrench"):
        if key in moved:
            moved[key] = _turn_wrench(moved[key], rotation)
    if moved.get("internal_wrench") is not None:
        internal = np.asarray(moved["internal_wrench"], dtype=float).reshape(-1, 6)
        moved["internal_wrench"] = (internal @ blockdiag(rotation).T).ravel().tolist()
    for arm in moved["arms"]:
        if arm.get("cost_frame", "task") == "task":
            q = blockdiag(rotation)
            arm["cost"] = {"matrix": symmetric(q @ cost_matrix(arm) @ q.T).tolist()}
    return moved


def scaled_costs(request: dict[str, Any], factor: float) -> dict[str, Any]:
    """Every arm's cost × `factor` (weight, diagonal or matrix alike)."""
    scaled = copy.deepcopy(request)
    for arm in scaled["arms"]:
        cost = arm.setdefault("cost", {"weight": 1.0})
        kind, value = next(iter(cost.items()))
        cost[kind] = (factor * np.asarray(value, dtype=float)).tolist()
    return scaled


def restated_costs(request: dict[str, Any], frames: list[str]) -> dict[str, Any]:
    """Each arm's cost re-stated in frames[i]: C^F' = Q'ᵀ Q C^F Qᵀ Q', the same task-frame cost."""
    restated = copy.deepcopy(request)
    for arm, frame in zip(restated["arms"], frames, strict=True):
        q_from = blockdiag(frame_rotation(request, arm, arm.get("cost_frame", "task")))
        q_to = blockdiag(frame_rotation(request, arm, frame))
        in_task = q_from @ cost_matrix(arm) @ q_from.T
        arm["cost"] = {"matrix": symmetric(q_to.T @ in_task @ q_to).tolist()}
        arm["cost_frame"] = frame
    return restated
