"""Cost frames (§ IV.4 point 5) through the codec: invariance under a change of task frame."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from allocsvc.allocation import allocate
from allocsvc.codec.solve import problem_of
from allocsvc.core.spatial import quaternion_from_rotation, rotation_from_quaternion

from .random_problems import random_request, random_rotation


def _solve(request: dict[str, Any]) -> np.ndarray:
    problem, options = problem_of(request)
    wrenches = allocate(problem, options).wrenches
    assert wrenches is not None
    return wrenches


def _move_task_frame(request: dict[str, Any], rotation: np.ndarray, offset: np.ndarray) -> dict:
    """The same physical situation described in a new task frame T' = (rotation, offset)·T."""
    moved = copy.deepcopy(request)
    load = moved["load"]
    pose = load["pose"]
    pose["position"] = (rotation @ np.asarray(pose["position"]) + offset).tolist()
    pose["orientation"] = quaternion_from_rotation(
        rotation @ rotation_from_quaternion(pose["orientation"])
    ).tolist()
    for part in ("twist", "acceleration"):
        for key in ("linear", "angular"):
            load[part][key] = (rotation @ np.asarray(load[part][key])).tolist()
    for key in ("force", "torque"):
        moved["task_wrench"][key] = (rotation @ np.asarray(moved["task_wrench"][key])).tolist()
    moved["gravity"] = (rotation @ np.array([0.0, 0.0, -9.81])).tolist()
    return moved


def _rotate_wrenches(wrenches: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    return np.concatenate([wrenches[:, :3] @ rotation.T, wrenches[:, 3:] @ rotation.T], axis=1)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize(
    ("cost_kind", "frame"),
    [
        ("diagonal", "load"),
        ("matrix", "load"),
        ("diagonal", "grapple"),
        ("matrix", "grapple"),
        ("weight", "task"),
    ],
)
def test_invariant_under_change_of_task_frame(seed: int, cost_kind: str, frame: str) -> None:
    rng = np.random.default_rng(seed)
    request = random_request(rng, 3, cost_kind, frame)
    rotation, offset = random_rotation(rng), rng.normal(size=3) * 2
    original = _solve(request)
    moved = _solve(_move_task_frame(request, rotation, offset))
    np.testing.assert_allclose(moved, _rotate_wrenches(original, rotation), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_block_isotropic_task_cost_is_invariant(seed: int) -> None:
    """diag(a·I3, b·I3) stated in the task frame penalises no task direction."""
    rng = np.random.default_rng(seed)
    request = random_request(rng, 3, "weight", "task")
    for arm in request["arms"]:
        a, b = rng.uniform(0.5, 4.0, 2)
        arm["cost"] = {"diagonal": [a, a, a, b, b, b]}
    rotation = random_rotation(rng)
    original = _solve(request)
    moved = _solve(_move_task_frame(request, rotation, rng.normal(size=3)))
    np.testing.assert_allclose(moved, _rotate_wrenches(original, rotation), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_anisotropic_task_cost_is_not_invariant_by_design(seed: int) -> None:
    rng = np.random.default_rng(seed)
    request = random_request(rng, 3, "diagonal", "task")
    for arm in request["arms"]:
        arm["cost"] = {"diagonal": [1.0, 1.0, 50.0, 1.0, 1.0, 1.0]}
    rotation = random_rotation(rng)
    original = _solve(request)
    moved = _solve(_move_task_frame(request, rotation, rng.normal(size=3)))
    assert np.max(np.abs(moved - _rotate_wrenches(original, rotation))) > 1e-3
