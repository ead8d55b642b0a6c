"""The plain pass (`kernels.requests.pack_requests`) on the payloads where its own paths part:
one request against two, and options that carry strings (solver names).

The oracle is the general decoder (`codec.solve.decode_request`): the plain pass must take
each of these requests and pack exactly its rows. Interpreted (`compiled=False`), so it runs the
same source with numba on or off.
"""

from __future__ import annotations

import copy
import marshal
from typing import Any

import numpy as np
import pytest

from allocsvc.codec.solve import decode_request
from allocsvc.kernels import request_bytes, requests

BASE: dict[str, Any] = {
    "required_wrench": {"force": [1.0, -2.0, 20.0], "torque": [0.5, 0.0, -0.25]},
    "load": {},
    "arms": [
        {"name": "a", "grapple": {"position": [0.3, 0.1, 0.0]}, "cost": {"weight": 2.0}},
        {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.1]}},
    ],
}
OPTIONS = [
    {"solver": "daqp"},
    {"cross_check_solver": "quadprog", "cross_check": True},
    {"solver": None, "strict": True, "cross_check_solver": "daqp"},
]


def general_rows(request: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    _, load_row, arm_rows = decode_request(0, request, False, 16)
    return np.array(load_row, dtype=float), np.array(arm_rows, dtype=float).reshape(2, -1)


def packed(items: list[dict[str, Any]]) -> requests.PackedRequests:
    result = requests.pack_requests(
        [marshal.dumps(item, 2) for item in items], [len(item["arms"]) for item in items],
        compiled=False,
    )  # fmt: skip
    assert result is not None
    return result


@pytest.mark.parametrize("count", [1, 2, 3])
def test_each_request_of_a_payload_is_packed_as_the_general_decoder_packs_it(count: int) -> None:
    items = []
    for index in range(count):
        item = copy.deepcopy(BASE)
        item["required_wrench"]["force"][2] += 10.0 * index
        item["arms"][1]["grapple"]["position"][0] -= 0.1 * index
        items.append(item)
    result = packed(items)
    assert result.plain.tolist() == [request_bytes.PLAIN_YES] * count
    assert result.taken == count
    assert result.arm_start.tolist() == [2 * index for index in range(count + 1)]
    for index, item in enumerate(items):
        loads, arms = general_rows(item)
        assert result.loads[index].tobytes() == loads.tobytes()
        assert result.arms[2 * index : 2 * index + 2].tobytes() == arms.tobytes()


@pytest.mark.parametrize("options", OPTIONS)
def test_options_with_solver_names_are_taken(options: dict[str, Any]) -> None:
    item = dict(copy.deepcopy(BASE), options=options)
    result = packed([item, copy.deepcopy(BASE)])
    assert result.plain.tolist() == [request_bytes.PLAIN_YES] * 2
    loads, arms = general_rows(item)
    assert result.loads[0].tobytes() == loads.tobytes()
    assert result.arms[:2].tobytes() == arms.tobytes()
