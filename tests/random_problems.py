"""Seeded random problems and requests for property tests (numpy default_rng, fixed seeds)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.core.spatial import quaternion_from_rotation, rotation_from_rpy

Array = NDArray[np.float64]


def random_spd(rng: np.random.Generator, size: int, spread: float = 1.0) -> Array:
    """A well-conditioned random SPD matrix (eigenvalues in [0.5, 0.5 + 2·spread])."""
    q, _ = np.linalg.qr(rng.normal(size=(size, size)))
    return np.asarray(q @ np.diag(rng.uniform(0.5, 0.5 + 2 * spread, size)) @ q.T)


def random_rotation(rng: np.random.Generator) -> Array:
    """A random rotation matrix."""
    return rotation_from_rpy(rng.uniform(-np.pi, np.pi, 3) * np.array([1.0, 0.45, 1.0]))


def random_problem(
    rng: np.random.Generator, n_arms: int, diagonal: bool = False, scale: float = 50.0
) -> AllocationProblem:
    """Random grapples within 1 m of a random CoM, random SPD (or diagonal) costs, random h."""
    positions = rng.normal(size=(n_arms, 3))
    com = rng.normal(size=3) * 0.3
    if diagonal:
        costs = np.stack([np.diag(rng.uniform(0.2, 5.0, 6)) for _ in range(n_arms)])
    else:
        costs = np.stack([random_spd(rng, 6) for _ in range(n_arms)])
    return AllocationProblem(
        grasp_blocks=grasp_blocks(positions, com),
        cost_blocks=costs,
        required_wrench=rng.normal(size=6) * scale,
        arm_names=tuple(f"arm{i}" for i in range(n_arms)),
    )


def pose_json(rng: np.random.Generator, spread: float = 1.0) -> dict[str, Any]:
    """A random pose object of the wire."""
    return {
        "position": (rng.normal(size=3) * spread).tolist(),
        "orientation": quaternion_from_rotation(random_rotation(rng)).tolist(),
    }


def random_request(
    rng: np.random.Generator, n_arms: int, cost_kind: str, cost_frame: str
) -> dict[str, Any]:
    """A random solve request with a moving load; cost_kind: weight | diagonal | matrix."""
    arms = []
    for i in range(n_arms):
        if cost_kind == "weight":
            cost: dict[str, Any] = {"weight": float(rng.uniform(0.5, 3.0))}
        elif cost_kind == "diagonal":
            cost = {"diagonal": rng.uniform(0.2, 5.0, 6).tolist()}
        else:
            cost = {"matrix": random_spd(rng, 6).tolist()}
        arms.append(
            {
                "name": f"arm{i}",
                "grapple": pose_json(rng, 0.5),
                "cost": cost,
                "cost_frame": cost_frame,
            }
        )
    return {
        "load": {
            "mass": float(rng.uniform(1.0, 20.0)),
            "inertia": random_spd(rng, 3, 0.2).tolist(),
            "com": (rng.normal(size=3) * 0.1).tolist(),
            "pose": pose_json(rng),
            "twist": {
                "linear": rng.normal(size=3).tolist(),
                "angular": rng.normal(size=3).tolist(),
            },
            "acceleration": {
                "linear": rng.normal(size=3).tolist(),
                "angular": rng.normal(size=3).tolist(),
            },
        },
        "task_wrench": {
            "force": rng.normal(size=3).tolist(),
            "torque": rng.normal(size=3).tolist(),
        },
        "arms": arms,
    }


def random_columnar_batch(k: int, n: int = 2, seed: int = 5) -> dict[str, Any]:
    """A columnar batch of K problems with n arms and diagonal costs (the `.npz` input arrays),
    seeded: grapples of unit spread, a CoM near the origin, h of tens of N."""
    rng = np.random.default_rng(seed)
    return {
        "grapple_positions": rng.normal(size=(k, n, 3)),
        "com": rng.normal(size=(k, 3)) * 0.1,
        "required_wrench": rng.normal(size=(k, 6)) * 20,
        "cost_diagonal": rng.uniform(0.5, 3.0, size=(k, n, 6)),
    }
