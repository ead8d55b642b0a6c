"""A request the request kernel refuses because its scaled M has no Cholesky factor (M finite,
its diagonal > 0: grapples 1e10 m out, 1 m apart), in one batch with good requests: refused
alone with its own error, every request after it answered as alone."""

from __future__ import annotations

import copy
from typing import Any

from allocsvc.codec.solve import solve_items
from allocsvc.errors import AllocError

INERTIA = [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]]
GOOD: dict[str, Any] = {
    "required_wrench": {"force": [0.0, 0.0, 20.0], "torque": [0.0, 0.0, 0.0]},
    "load": {"mass": 2.0, "inertia": INERTIA},
    "arms": [
        {"name": "a", "grapple": {"position": [0.3, 0.0, 0.0]}},
        {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.0]}},
    ],
}
SINGULAR_MESSAGE = (
    "M = B C^-1 B^T is numerically singular: the lever arms or the costs span more than "
    "floating-point precision"
)


def far() -> dict[str, Any]:
    item = copy.deepcopy(GOOD)
    item["arms"][0]["grapple"]["position"] = [1e10, 0.0, 0.0]
    item["arms"][1]["grapple"]["position"] = [1e10, 1.0, 0.0]
    return item


def test_a_grasp_without_a_factor_is_refused_alone_in_its_batch() -> None:
    alone = solve_items([copy.deepcopy(GOOD)], False, 16)[0]
    assert isinstance(alone, dict) and alone["status"] == "optimal", alone
    results = solve_items([far(), copy.deepcopy(GOOD), far(), copy.deepcopy(GOOD)], False, 16)
    for refused in results[0::2]:
        assert isinstance(refused, AllocError), refused
        assert (refused.code, refused.message, refused.path) == (
            "invalid_request",
            SINGULAR_MESSAGE,
            "/arms",
        )
    assert results[1::2] == [alone, alone]
