"""What the plain pass must take (`kernels.requests.pack_requests`, interpreted, numba on or
off): a load lighter than 1 kg, and the largest finite float in a field. The oracle is the
general decoder (`codec.solve.decode_request`): the same rows, to the bit."""

from __future__ import annotations

import copy
import marshal
import sys
from typing import Any

import numpy as np
import pytest

from allocsvc.codec.solve import decode_request
from allocsvc.kernels import request_bytes, requests

INERTIA = [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]]
BASE: dict[str, Any] = {
    "load": {"mass": 2.0, "inertia": INERTIA},
    "arms": [
        {"name": "a", "grapple": {"position": [0.3, 0.1, 0.0]}},
        {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.1]}},
    ],
}


def light() -> dict[str, Any]:
    item = copy.deepcopy(BASE)
    item["load"]["mass"] = 0.25
    return item


def largest() -> dict[str, Any]:
    item = copy.deepcopy(BASE)
    item["arms"][0]["grapple"]["position"][0] = sys.float_info.max
    return item


@pytest.mark.parametrize("item", [light(), largest()], ids=["light-load", "largest-float"])
def test_the_plain_pass_takes_it_and_packs_the_general_decoders_rows(item: dict[str, Any]) -> None:
    result = requests.pack_requests([marshal.dumps(item, 2)], [2], compiled=False)
    assert result is not None
    assert result.plain.tolist() == [request_bytes.PLAIN_YES]
    _, load_row, arm_rows = decode_request(0, item, False, 16)
    assert result.loads[0].tobytes() == np.array(load_row, dtype=float).tobytes()
    assert result.arms.tobytes() == np.array(arm_rows, dtype=float).tobytes()
