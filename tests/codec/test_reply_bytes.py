"""Closed-form replies written as bytes straight from the kernel's rows: the same bytes as the
reply object, encoded, on every shared vector and on requests that reach each field."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from allocsvc.codec.json_io import dump_json
from allocsvc.codec.solve import solve_items
from allocsvc.errors import AllocError

from ..test_solve_path import BASE, requests_of_every_form
from ..vector_cases import load_cases


def _both_ways(items: list[Any], cross_check: bool) -> tuple[list[Any], int]:
    """Each item's reply as bytes (`encoded`) against the object's encoding; how many came as
    bytes."""
    written = solve_items(copy.deepcopy(items), cross_check, 16, encoded=True)
    objects = solve_items(copy.deepcopy(items), cross_check, 16, encoded=False)
    as_bytes = 0
    for index, (text, reference) in enumerate(zip(written, objects, strict=True)):
        if isinstance(reference, AllocError):
            assert isinstance(text, AllocError) and text.to_wire() == reference.to_wire(), index
            continue
        assert isinstance(reference, dict), index  # objects when not encoded
        if isinstance(text, bytes):
            as_bytes += 1
        assert dump_json(text) == dump_json(reference), (index, items[index])
    return written, as_bytes


def _solve_vector_requests() -> list[Any]:
    requests = []
    for case in load_cases():
        request = case.case.get("request")
        if case.key == "solve" and request is not None:
            requests.extend(request if isinstance(request, list) else [request])
    return requests


@pytest.mark.parametrize("cross_check", [False, True])
def test_every_solve_vector_gets_the_bytes_of_its_reply_object(cross_check: bool) -> None:
    requests = _solve_vector_requests()
    _, as_bytes = _both_ways(requests, cross_check)
    assert as_bytes >= 10  # the vectors reach the written replies, not only the objects


@pytest.mark.parametrize("cross_check", [False, True])
def test_every_request_form_gets_the_bytes_of_its_reply_object(cross_check: bool) -> None:
    requests = requests_of_every_form(3)
    _, as_bytes = _both_ways(requests, cross_check)
    assert as_bytes >= len(requests) // 2


def _named(names: list[str], **fields: Any) -> dict[str, Any]:
    request = copy.deepcopy(BASE)
    request["arms"] = [
        {**copy.deepcopy(BASE["arms"][index % len(BASE["arms"])]), "name": name}
        for index, name in enumerate(names)
    ]
    request.update(fields)
    return request


def test_names_ids_and_rare_fields_are_written_as_the_encoder_writes_them() -> None:
    requests = [
        _named(["50% arm", 'quote " and \\ back', "tab\tnew\nline"], id="%s %b %%"),
        _named(["ü€😀", "\u0001"], id="é\u2028"),
        _named(["a", "b"], id=2**64 - 1),
        _named(["a", "b"], id=-(2**63)),
        _named(["a", "b"], id=2**64),  # not echoed: out of the encoder's range
        _named(["a", "b"], options={"return_distribution": True}),
        _named(["a", "b", "c", "d"], options={"cross_check": True}),
        _named(["only"]),
        {  # ill-conditioned: a warning with its condition number
            "id": "cond",
            "load": {},
            "required_wrench": {"force": [1, 2, 3], "torque": [4, 5, 6]},
            "arms": [
                {"name": "a", "grapple": {"position": [1e6, 0.0, 0.0]}},
                {"name": "b", "grapple": {"position": [1e6, 1e-9, 0.0]}},
            ],
        },
        _named(["a", "b"], required_wrench={"force": [0.0, -0.0, 1e-300], "torque": [1e30, 0, 0]}),
    ]
    slack = _named(["a", "b"], id="slack")
    for arm in slack["arms"]:
        arm["limits"] = {"force_max": [1e4, 1e4, 1e4]}
    requests.append(slack)  # the closed form within its limits: active limits written
    written, as_bytes = _both_ways(requests, False)
    assert as_bytes == len(requests)
    warned = written[8]
    assert isinstance(warned, bytes) and b'"ill_conditioned"' in warned
    assert isinstance(written[-1], bytes) and b'"active_limits":[' in written[-1]
    _, checked = _both_ways(requests, True)
    assert checked == len(requests) - 1  # limits, cross-checked: `allocate` answers, an object
