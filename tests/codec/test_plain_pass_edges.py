"""The plain pass on the edges of the schema, inside batches: each named case below, between a
plain request and an item that is not an object, gets the bytes the general decoder gives.

Now that every batch and gathered group of two or more requests goes the plain pass, a value
it took that the schema refuses (or one it read differently) would change a reply. The oracle is
the general decoder alone (`decode_request`: the JSON schema, then the code's checks), run on
the same payloads; the cases are the boundaries the compiled check decides itself — integer
widths, bool-for-number, signed zeros, denormals, empty and non-ASCII strings, exact-one-of
costs, enums, extra keys at each level — and what it must leave to the general decoder.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import numpy as np
import pytest

from allocsvc.codec import solve as solve_codec
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.errors import AllocError
from allocsvc.kernels import requests

SERVICE = OperationContext(single=True, cross_check_single=True)
ARM = {"name": "a", "grapple": {"position": [0.3, 0, 0], "orientation": [0, 0, 0, 1]}}
BASE: dict[str, Any] = {
    "id": "r",
    "load": {"mass": 2.0, "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
    "arms": [ARM, {"name": "b", "grapple": {"position": [-0.3, 0, 0]}}],
}


def _with(path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    request = copy.deepcopy(BASE)
    parent = request
    for key in path[:-1]:
        parent = parent[key]
    parent[path[-1]] = value
    return request


CASES = {
    "id int32 max": _with(("id",), 2**31 - 1),
    "id int32 min": _with(("id",), -(2**31)),
    "id past int32": _with(("id",), 2**31),
    "id past uint64": _with(("id",), 2**64),
    "id bool": _with(("id",), True),
    "id float": _with(("id",), 1.5),
    "id null": _with(("id",), None),
    "id non-ASCII": _with(("id",), "ü-1"),
    "schema_version bool": _with(("schema_version",), True),
    "schema_version float": _with(("schema_version",), 1.0),
    "schema_version 2": _with(("schema_version",), 2),
    "schema_version 0": _with(("schema_version",), 0),
    "mass bool": _with(("load", "mass"), True),
    "mass -0.0": _with(("load", "mass"), -0.0),
    "mass denormal": _with(("load", "mass"), 5e-324),
    "quaternion bool": _with(("arms", 0, "grapple", "orientation"), [0, 0, 0, True]),
    "quaternion -0.0": _with(("arms", 0, "grapple", "orientation"), [-0.0, 0, 0, 1]),
    "quaternion not unit": _with(("arms", 0, "grapple", "orientation"), [0, 0, 0, 2]),
    "inertia indefinite": _with(("load", "inertia"), [[1, 0, 0], [0, 1, 0], [0, 0, -1]]),
    "weight 0": _with(("arms", 0, "cost"), {"weight": 0}),
    "weight -0.0": _with(("arms", 0, "cost"), {"weight": -0.0}),
    "weight bool": _with(("arms", 0, "cost"), {"weight": True}),
    "two cost forms": _with(("arms", 0, "cost"), {"weight": 1, "diagonal": [1] * 6}),
    "empty cost": _with(("arms", 0, "cost"), {}),
    "diagonal with 0": _with(("arms", 0, "cost"), {"diagonal": [1, 1, 1, 1, 1, 0]}),
    "name empty": _with(("arms", 0, "name"), ""),
    "name non-ASCII": _with(("arms", 0, "name"), "ä"),
    "name repeated": _with(("arms", 0, "name"), "b"),
    "cost_frame case": _with(("arms", 1, "cost_frame"), "Load"),
    "method case": _with(("options",), {"method": "QP"}),
    "cross_check int": _with(("options",), {"cross_check": 1}),
    "strict int": _with(("options",), {"strict": 1}),
    "deadline bool": _with(("options",), {"deadline_ms": True}),
    "deadline 0": _with(("options",), {"deadline_ms": 0}),
    "deadline -0.0": _with(("options",), {"deadline_ms": -0.0}),
    "unknown solver": _with(("options",), {"solver": "nope"}),
    "unknown option": _with(("options",), {"colour": 1}),
    "internal short": _with(("internal_wrench",), [0.0] * 11),
    "internal bool": _with(("internal_wrench",), [True] + [0.0] * 11),
    "unknown top key": _with(("colour",), 1),
    "unknown twist key": _with(("load", "twist"), {"linear": [0, 0, 0], "lin": 1}),
    "limits null": _with(("arms", 1, "limits"), None),
    "robot null": _with(("arms", 1, "robot"), None),
    "arm not an object": _with(("arms", 1), 3),
    "arms empty": _with(("arms",), []),
}


OBJECT_CASES = {  # what a Python caller of the library can pass, and JSON cannot carry
    "mass past float64": _with(("load", "mass"), 10**400),
    "internal past float64": _with(("internal_wrench",), [10**400] + [0.0] * 11),
    "mass numpy": _with(("load", "mass"), np.float64(2.0)),
    "gravity tuple": _with(("gravity",), (0.0, 0.0, -9.81)),
    "id past int64": _with(("id",), 2**63),
}


def _pass(plain: bool, patch: pytest.MonkeyPatch) -> None:
    if plain:  # interpreted (no compile needed): the same bits as compiled, tested apart
        pack = requests.pack_requests
        patch.setattr(requests, "pack_requests", lambda e, c: pack(e, c, compiled=False))
        patch.setattr(requests, "ready", lambda: True)
        patch.setattr(solve_codec, "PLAIN_PASS_MIN_REQUESTS", 2)
    else:
        patch.setattr(solve_codec, "PLAIN_PASS_MIN_REQUESTS", 1 << 60)


def _replies(payload: bytes, plain: bool, monkeypatch: pytest.MonkeyPatch) -> bytes:
    with monkeypatch.context() as patch:
        _pass(plain, patch)
        outcome = handle_payload("solve", payload, SERVICE)
    return bytes(outcome.body)


def _answers(items: list[Any], plain: bool, monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    with monkeypatch.context() as patch:
        _pass(plain, patch)
        results = solve_codec.solve_items(items, False, 16)
    return [r.to_wire() if isinstance(r, AllocError) else r for r in results]


@pytest.mark.parametrize("name", sorted(CASES))
def test_an_edge_case_in_a_batch_gets_the_general_decoders_bytes(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    payload = json.dumps([CASES[name], BASE, 7, CASES[name]]).encode()
    general = _replies(payload, False, monkeypatch)
    assert _replies(payload, True, monkeypatch) == general
    replies = json.loads(general)
    assert "error" not in replies[1] and replies[2]["error"]["index"] == 2  # the neighbours'


@pytest.mark.parametrize("name", sorted(OBJECT_CASES))
def test_a_python_callers_edge_case_gets_the_general_decoders_answer(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    items = [OBJECT_CASES[name], BASE, OBJECT_CASES[name]]
    general = _answers(items, False, monkeypatch)
    assert _answers(items, True, monkeypatch) == general
    assert general[1]["status"] == "optimal"
