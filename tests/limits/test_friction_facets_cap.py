"""A friction pyramid's number of faces is capped: each face is a row of the problem, and an
unbounded count let one small request occupy a worker for minutes and gigabytes.

The cap is the schema's ``maximum`` and the library's `MAX_FRICTION_FACETS` alike; a request
beyond it is refused by name (``invalid_request`` at the field's JSON Pointer), one at it is
solved, and its rows are the pyramid of that many faces.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from allocsvc.allocation.limits import FrictionLimits
from allocsvc.allocation.limits.arm_limits import MAX_FRICTION_FACETS
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.errors import InvalidRequest

ROOT = Path(__file__).resolve().parents[2]


def _pinch(facets: int) -> dict[str, Any]:
    """examples/friction_grasp.json with both contacts as pyramids of `facets` faces."""
    request = json.loads((ROOT / "examples" / "friction_grasp.json").read_text())
    for arm in request["arms"]:
        arm["limits"]["friction"].update(model="pyramid", facets=facets)
    return request


def _reply(request: dict[str, Any]) -> dict[str, Any]:
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    reply: dict[str, Any] = json.loads(outcome.body)
    return reply


def test_the_schema_states_the_librarys_cap() -> None:
    schema = json.loads((ROOT / "schemas" / "solve.request.schema.json").read_text())
    found = []

    def walk(node: Any) -> None:
        if isinstance(node, dict):
            if "facets" in node and isinstance(node["facets"], dict):
                found.append(node["facets"])
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)

    walk(schema)
    assert found and all(
        facets.get("maximum") == MAX_FRICTION_FACETS and facets.get("minimum") == 3
        for facets in found
    )


@pytest.mark.parametrize("arm", [0, 1])
def test_a_pyramid_beyond_the_cap_is_refused_at_its_field(arm: int) -> None:
    request = _pinch(4)
    request["arms"][arm]["limits"]["friction"]["facets"] = MAX_FRICTION_FACETS + 1
    reply = _reply(request)
    assert reply["error"]["code"] == "invalid_request", reply
    assert reply["error"]["path"] == f"/arms/{arm}/limits/friction/facets", reply
    with pytest.raises(InvalidRequest) as caught:
        FrictionLimits(mu=0.5, model="pyramid", facets=MAX_FRICTION_FACETS + 1)
    assert caught.value.path == "/facets"


def test_a_pyramid_at_the_cap_is_solved_within_its_faces() -> None:
    """The answer keeps every face of the 256-face pyramid: |f_t| ≤ μ cos(π/k) f_n along each
    face normal, checked here from the reply's forces and the grapples' axes."""
    reply = _reply(_pinch(MAX_FRICTION_FACETS))
    assert reply["status"] == "optimal", reply
    request = _pinch(MAX_FRICTION_FACETS)
    k = MAX_FRICTION_FACETS
    for arm, answer in zip(request["arms"], reply["arms"], strict=True):
        # The grapple's axes in the task frame (the load is at rest at the origin).
        force = _rotation(arm["grapple"]["orientation"]).T @ np.array(answer["force"])
        mu = arm["limits"]["friction"]["mu"]
        angles = 2.0 * math.pi * np.arange(k) / k
        faces = np.cos(angles) * force[0] + np.sin(angles) * force[1]
        allowed = mu * math.cos(math.pi / k) * force[2]
        assert np.max(faces - allowed) <= 1e-7 * max(1.0, float(np.abs(force).max()))


def _rotation(quaternion: list[float]) -> np.ndarray:
    """The rotation of a unit quaternion [x, y, z, w] (the wire's order)."""
    x, y, z, w = quaternion
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
