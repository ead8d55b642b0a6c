"""Seeded random problems: columnar arrays for the kernels, JSON requests for the wire."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def columnar(
    k: int, n: int, seed: int = 0, costs: bool = True
) -> tuple[Array, Array, Array, Array | None]:
    """K problems with n arms: grapple positions (K, n, 3), com (K, 3), h (K, 6), costs (K, n, 6).

    Grapples lie on a 0.5 m ring around the CoM (a typical multi-arm grasp), jittered; cost
    diagonals are in [0.5, 2] for forces and [5, 20] for torques.
    """
    rng = np.random.default_rng(seed)
    angle = 2 * np.pi * np.arange(n) / n
    ring = 0.5 * np.stack([np.cos(angle), np.sin(angle), np.zeros(n)], axis=1)
    com = rng.normal(scale=0.05, size=(k, 3))
    pos = com[:, None, :] + ring[None] + rng.normal(scale=0.05, size=(k, n, 3))
    h = rng.normal(size=(k, 6)) * np.array([50, 50, 120, 5, 5, 5])
    cost = None
    if costs:
        cost = np.concatenate(
            [rng.uniform(0.5, 2.0, size=(k, n, 3)), rng.uniform(5.0, 20.0, size=(k, n, 3))], axis=2
        )
    return pos, com, h, cost


def columnar_arrays(k: int, n: int, seed: int = 0, costs: bool = True) -> dict[str, Array]:
    """`columnar` as the named arrays of a columnar batch (``schemas/columnar.md``)."""
    pos, com, h, cost = columnar(k, n, seed, costs)
    arrays = {"grapple_positions": pos, "com": com, "required_wrench": h}
    if cost is not None:
        arrays["cost_diagonal"] = cost
    return arrays


def columnar_as_request(arrays: dict[str, Array], index: int) -> dict[str, Any]:
    """Problem `index` of a columnar batch as a JSON solve request: the load frame is the task
    frame (identity pose), so positions, CoM and costs carry over unchanged."""
    h = arrays["required_wrench"][index]
    arms = []
    for arm, position in enumerate(arrays["grapple_positions"][index]):
        item: dict[str, Any] = {"name": f"arm{arm}", "grapple": {"position": position.tolist()}}
        if "cost_diagonal" in arrays:
            item["cost"] = {"diagonal": arrays["cost_diagonal"][index, arm].tolist()}
        arms.append(item)
    return {
        "load": {"com": arrays["com"][index].tolist()},
        "required_wrench": {"force": h[:3].tolist(), "torque": h[3:].tolist()},
        "arms": arms,
    }


def solve_request(
    n: int = 2, seed: int = 0, index: int = 0, cross_check: bool | None = None
) -> dict[str, Any]:
    """A typical solve request: a 12 kg box, n arms on a ring, dynamics, diagonal costs."""
    rng = np.random.default_rng(seed * 1_000_003 + index)
    arms = []
    for i in range(n):
        angle = 2 * math.pi * i / n
        arms.append(
            {
                "name": f"arm{i}",
                "grapple": {"position": [0.3 * math.cos(angle), 0.3 * math.sin(angle), 0.0]},
                "cost": {"diagonal": [1.0, 1.0, 1.0, 10.0, 10.0, 10.0 + i]},
            }
        )
    request: dict[str, Any] = {
        "id": index,
        "load": {
            "mass": 12.0,
            "inertia": [[0.2, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 0.0, 0.4]],
            "com": [0.0, 0.0, 0.05],
            "pose": {
                "position": np.round(rng.normal(size=3), 4).tolist(),
                "orientation": [0.0, 0.0, 0.0, 1.0],
            },
            "twist": {"linear": [0.1, 0.0, 0.0], "angular": [0.0, 0.0, 0.2]},
            "acceleration": {
                "linear": np.round(rng.normal(size=3), 4).tolist(),
                "angular": [0.0, 0.0, 0.1],
            },
        },
        "arms": arms,
    }
    if cross_check is not None:
        request["options"] = {"cross_check": cross_check}
    return request


def with_cost_matrices(request: dict[str, Any]) -> dict[str, Any]:
    """`request` with each arm's diagonal cost stated as a full, coupled 6 × 6 matrix."""
    for arm in request["arms"]:
        diagonal = np.asarray(arm["cost"]["diagonal"], dtype=float)
        coupling = 0.05 * float(diagonal.min()) * (np.ones((6, 6)) - np.eye(6))
        arm["cost"] = {"matrix": (np.diag(diagonal) + coupling).tolist()}
    return request
