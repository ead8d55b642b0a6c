"""The payload size cap at its edge, and an operation that fails unexpectedly, through
`handle_payload`.

The oracles: the cap as `Caps` states it (a payload of exactly ``max_payload_bytes`` is
served, one byte more is ``too_large`` with its size and the cap in the message), the closed
form of the two-arm grasp worked by hand, and the service log naming the operation that failed.
"""

from __future__ import annotations

import json
import logging
from typing import Any

import pytest

from allocsvc.codec import dispatch
from allocsvc.codec.caps import Caps
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext

CAP = 1024

PLAIN: dict[str, Any] = {
    "required_wrench": {"force": [0.0, 0.0, 20.0], "torque": [0.0, 0.0, 0.0]},
    "load": {},
    "arms": [
        {"name": "a", "grapple": {"position": [0.3, 0.0, 0.0]}},
        {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.0]}},
    ],
}


@pytest.mark.parametrize("operation", ["solve", "decompose"])
def test_a_payload_of_exactly_the_cap_is_served_and_one_byte_more_is_too_large(
    operation: str,
) -> None:
    context = OperationContext(caps=Caps(max_payload_bytes=CAP))
    request = dict(PLAIN)
    if operation == "decompose":
        request = {key: PLAIN[key] for key in ("load", "arms")}
        request["measured"] = [
            {"name": "a", "force": [0.0, 0.0, 10.0], "torque": [0.0, 0.0, 0.0]},
            {"name": "b", "force": [0.0, 0.0, 10.0], "torque": [0.0, 0.0, 0.0]},
        ]
    text = json.dumps(request).encode()
    at_cap = text + b" " * (CAP - len(text))  # trailing blanks are JSON whitespace
    outcome = handle_payload(operation, at_cap, context)
    assert outcome.ok, outcome.body
    reply = json.loads(outcome.body)
    if operation == "solve":
        # Two identical arms ±0.3 m from the CoM share the lift equally, no torque needed.
        assert [arm["force"] for arm in reply["arms"]] == [[0.0, 0.0, 10.0], [0.0, 0.0, 10.0]]
    over = handle_payload(operation, at_cap + b" ", context)
    assert not over.ok
    assert json.loads(over.body) == {
        "error": {
            "code": "too_large",
            "message": f"payload of {CAP + 1} bytes exceeds the cap of {CAP}",
        }
    }


def test_an_operation_that_fails_unexpectedly_is_internal_and_logged_by_name(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """A request of an operation answered item by item (not a batch operation) whose handler
    raises something other than an `AllocError`: the reply is ``internal`` naming the
    exception's class, never its text; the log names the operation, with the traceback."""

    def broken(item: Any, context: OperationContext) -> dict[str, Any]:
        raise KeyError("secret detail")

    monkeypatch.setitem(dispatch.OPERATIONS, "decompose", broken)
    with caplog.at_level(logging.ERROR, logger="allocsvc"):
        lone = handle_payload("decompose", json.dumps(PLAIN).encode(), OperationContext())
        batch = handle_payload("decompose", json.dumps([PLAIN]).encode(), OperationContext())
    internal = {"code": "internal", "message": "internal error (KeyError); see the service log"}
    assert not lone.ok
    assert json.loads(lone.body) == {"error": internal}
    assert batch.ok and batch.failed_items == 1
    assert json.loads(batch.body) == [{"error": dict(internal, index=0)}]
    messages = [record.getMessage() for record in caplog.records]
    assert messages == ["internal error in decompose", "internal error in decompose"]
    assert all(record.exc_info is not None for record in caplog.records)
