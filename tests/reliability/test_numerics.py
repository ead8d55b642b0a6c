"""Ill-conditioned inputs answer accurately (relative residual ≤ 1e-9) or carry a warning.

Lever arms from 1e-6 to 1e4 m, cost ratios up to 1e12, nearly singular inertia: never a silent
bad answer. Runs through the codec, as a request would.
"""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext

RELATIVE_RESIDUAL = 1e-9
LEVERS = [1e-6, 1e-3, 1.0, 1e2, 1e4]
COST_RATIOS = [1.0, 1e6, 1e12]


def _request(lever: float, ratio: float, inertia_floor: float, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    directions = rng.normal(size=(3, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    arms = []
    for i, direction in enumerate(directions):
        weight = ratio ** (i / 2)  # 1, √ratio, ratio
        arms.append(
            {
                "name": f"arm{i}",
                "grapple": {"position": (lever * direction).tolist()},
                "cost": {"diagonal": [weight] * 3 + [weight * ratio**0.5] * 3},
            }
        )
    inertia = np.diag([1.0, 1.0, inertia_floor])
    return {
        "load": {
            "mass": 5.0,
            "inertia": inertia.tolist(),
            "twist": {"angular": rng.normal(size=3).tolist()},
            "acceleration": {
                "linear": rng.normal(size=3).tolist(),
                "angular": rng.normal(size=3).tolist(),
            },
        },
        "arms": arms,
        "options": {"cross_check": False},
    }


def _net_wrench(request: dict, reply: dict) -> np.ndarray:
    """B·φ recomputed independently from the reply (plain cross products)."""
    net = np.zeros(6)
    for arm, wrench in zip(request["arms"], reply["arms"], strict=True):
        r = np.asarray(arm["grapple"]["position"])
        f, t = np.asarray(wrench["force"]), np.asarray(wrench["torque"])
        net[:3] += f
        net[3:] += t + np.cross(r, f)
    return net


@pytest.mark.parametrize(
    ("lever", "ratio", "inertia_floor"), list(itertools.product(LEVERS, COST_RATIOS, [1.0, 1e-12]))
)
def test_accurate_or_flagged(lever: float, ratio: float, inertia_floor: float) -> None:
    request = _request(lever, ratio, inertia_floor, seed=int(np.log10(lever) + 10))
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    assert outcome.ok, outcome.body
    reply = json.loads(outcome.body)
    h = np.concatenate([reply["required_wrench"]["force"], reply["required_wrench"]["torque"]])
    relative = np.max(np.abs(_net_wrench(request, reply) - h)) / max(1.0, np.max(np.abs(h)))
    warned = [w for w in reply["warnings"] if w["code"] == "ill_conditioned"]
    assert relative <= RELATIVE_RESIDUAL or warned, (relative, reply["warnings"])
    assert reply["residual"] / max(1.0, np.max(np.abs(h))) <= RELATIVE_RESIDUAL or warned
    if warned:
        assert warned[0]["condition_number"] > 1.0


def test_extreme_geometry_is_flagged_with_its_condition_number() -> None:
    """Two grapples 1 nm apart, 1000 km from the CoM (beyond any real lever): flagged."""
    arms = [
        {"name": "a", "grapple": {"position": [1e6, 0.0, 0.0]}},
        {"name": "b", "grapple": {"position": [1e6, 1e-9, 0.0]}},
    ]
    request = {
        "load": {},
        "required_wrench": {"force": [1, 2, 3], "torque": [4, 5, 6]},
        "arms": arms,
    }
    reply = json.loads(
        handle_payload("solve", json.dumps(request).encode(), OperationContext()).body
    )
    warned = [w for w in reply["warnings"] if w["code"] == "ill_conditioned"]
    assert warned and warned[0]["condition_number"] > 1e10


def test_numerically_singular_geometry_is_an_error_not_an_answer() -> None:
    arms = [
        {"name": "a", "grapple": {"position": [1e8, 0.0, 0.0]}},
        {"name": "b", "grapple": {"position": [1e8, 1e-9, 0.0]}},
    ]
    request = {
        "load": {},
        "required_wrench": {"force": [1, 2, 3], "torque": [4, 5, 6]},
        "arms": arms,
    }
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    assert not outcome.ok
    # The geometry is to blame (M = B C^-1 B^T has no correct digit), not a solver.
    error = json.loads(outcome.body)["error"]
    assert error["code"] == "invalid_request"
    assert error["path"] == "/arms"
    assert "singular" in error["message"] or "not finite" in error["message"]
