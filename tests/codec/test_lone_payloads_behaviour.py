"""Payloads answered together (the service's gathered lone requests, a JSON Lines chunk) get
exactly the outcome each would get alone; the nesting cap and the failure paths of a payload.

The oracle is `handle_payload` on each payload by itself: the one-payload path every other
test checks against the schema and the mathematics. The cases mix what the together-paths
must keep apart: a plain request, one the schema refuses, a request nested beyond the cap, a
batch, invalid JSON and a payload over the size cap.
"""

from __future__ import annotations

import json
import logging
import time
from typing import Any

import pytest

from allocsvc.codec import dispatch
from allocsvc.codec.caps import Caps
from allocsvc.codec.deadline import deadline_checker
from allocsvc.codec.dispatch import handle_lone, handle_payload
from allocsvc.codec.lone import handle_lone_payloads
from allocsvc.codec.operations import OperationContext
from allocsvc.errors import InvalidRequest, SolverFailed

CAPS = Caps(max_payload_bytes=4096, max_depth=12)
SERVICE = OperationContext(single=True, cross_check_single=True, caps=CAPS)

PLAIN: dict[str, Any] = {
    "id": 1,
    "required_wrench": {"force": [0.0, 0.0, 20.0], "torque": [0.0, 1.0, 0.0]},
    "load": {},
    "arms": [
        {"name": "a", "grapple": {"position": [0.3, 0.0, 0.0]}},
        {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.0]}},
    ],
}


def nested(depth: int) -> dict[str, Any]:
    """An object `depth` levels deep, objects only (no brackets of arrays)."""
    value: dict[str, Any] = {}
    for _ in range(depth - 1):
        value = {"a": value}
    return value


REFUSED = dict(PLAIN, id=2, colour="red")  # an unknown field: refused by the schema
DEEP = dict(PLAIN, id=3, extra=nested(20))  # refused, and nested beyond the cap of 12
OTHER = dict(PLAIN, id=4, options={"cross_check": False})


def body(outcome: dispatch.Outcome) -> Any:
    return json.loads(outcome.body)


def alone(payload: bytes, context: OperationContext = SERVICE) -> dispatch.Outcome:
    return handle_payload("solve", payload, context)


def test_a_refused_request_nested_beyond_the_cap_is_too_large_and_others_are_not() -> None:
    assert body(alone(json.dumps(DEEP).encode())) == {
        "error": {"code": "too_large", "message": "payload nests deeper than 12 levels"}
    }
    refused = body(alone(json.dumps(REFUSED).encode()))
    assert refused["error"]["code"] == "invalid_request"
    assert refused["error"]["path"] == "/colour"


def test_the_nesting_cap_counts_objects_as_well_as_arrays() -> None:
    """A payload whose only deep nesting is objects is walked too (and so is one for an
    operation that is not answered in batches)."""
    payload = json.dumps(DEEP).encode()
    assert payload.count(b"[") < CAPS.max_depth < payload.count(b"{")
    assert body(alone(payload))["error"]["code"] == "too_large"
    for operation in ("info", "decompose"):
        outcome = handle_payload(operation, json.dumps(nested(20)).encode(), SERVICE)
        assert not outcome.ok
        assert body(outcome) == {
            "error": {"code": "too_large", "message": "payload nests deeper than 12 levels"}
        }


ITEMS = [PLAIN, REFUSED, DEEP, [PLAIN, REFUSED], OTHER]


def test_lone_items_answered_together_get_each_its_own_outcome() -> None:
    together = handle_lone("solve", ITEMS, SERVICE)
    assert [outcome.ok for outcome in together] == [True, False, False, True, True]
    for item, outcome in zip(ITEMS, together, strict=True):
        assert outcome == alone(json.dumps(item).encode()), item
    assert "cross_check" in body(together[0]) and "cross_check" not in body(together[4])


@pytest.mark.parametrize("item", [PLAIN, REFUSED, DEEP])
def test_one_lone_item_is_answered_as_it_would_be_alone(item: dict[str, Any]) -> None:
    (outcome,) = handle_lone("solve", [item], SERVICE)
    assert outcome == alone(json.dumps(item).encode())


def test_gathered_payloads_get_the_bytes_each_would_get_alone() -> None:
    payloads = [json.dumps(item).encode() for item in ITEMS]
    payloads += [b"{not json", json.dumps(dict(PLAIN, pad="x" * 5000)).encode()]
    gathered = handle_lone_payloads("solve", payloads, SERVICE)
    assert len(gathered) == len(payloads)
    for payload, outcome in zip(payloads, gathered, strict=True):
        assert outcome == alone(payload)
    assert body(gathered[-1])["error"]["code"] == "too_large"
    assert body(gathered[-2])["error"]["code"] == "invalid_json"


def test_a_gathered_request_with_a_budget_counts_it_from_its_own_receipt() -> None:
    now = time.monotonic()
    timed = dict(PLAIN, options={"deadline_ms": 50})
    payloads = [json.dumps(timed).encode(), json.dumps(PLAIN).encode()]
    late, on_time = handle_lone_payloads("solve", payloads, SERVICE, [now - 10.0, now - 10.0])
    error = body(late)["error"]
    assert (error["code"], error["path"]) == ("solver_failed", "/options/deadline_ms")
    assert error["message"].startswith("deadline of 50 ms exceeded before solving (")
    assert on_time == alone(payloads[1])


def test_a_deadline_checker_is_bound_only_to_a_budget_and_a_receipt() -> None:
    item = {"options": {"deadline_ms": 5}}
    assert deadline_checker(item, None) is None
    assert deadline_checker({"options": {}}, time.monotonic()) is None
    assert deadline_checker({}, time.monotonic()) is None
    check = deadline_checker(item, time.monotonic() - 1.0)
    assert check is not None
    with pytest.raises(SolverFailed) as raised:
        check("before stage 2")
    assert raised.value.path == "/options/deadline_ms"
    assert raised.value.message.startswith("deadline of 5 ms exceeded before stage 2 (")
    fresh = deadline_checker({"options": {"deadline_ms": 60_000}}, time.monotonic())
    assert fresh is not None
    fresh("stage")  # within its budget: no error


def test_a_batch_operation_that_fails_fails_each_item_and_logs_once(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """An unexpected failure of the batch operation itself: every item gets ``internal``, the
    log names the operation; an `AllocError` it raises is every item's error."""

    def broken(items: list[Any], context: OperationContext, received_at: float | None) -> list[Any]:
        raise RuntimeError("boom")

    monkeypatch.setitem(dispatch.BATCH_OPERATIONS, "solve", broken)
    with caplog.at_level(logging.ERROR, logger="allocsvc"):
        outcome = handle_payload("solve", json.dumps([PLAIN, OTHER]).encode(), SERVICE)
    internal = {"code": "internal", "message": "internal error (RuntimeError); see the service log"}
    assert body(outcome) == [{"error": dict(internal, index=i)} for i in (0, 1)]
    assert [record.getMessage() for record in caplog.records] == ["internal error in solve"]

    def refusing(
        items: list[Any], context: OperationContext, received_at: float | None
    ) -> list[Any]:
        raise InvalidRequest("refused as a whole", "/x")

    monkeypatch.setitem(dispatch.BATCH_OPERATIONS, "solve", refusing)
    outcome = handle_payload("solve", json.dumps([PLAIN, OTHER]).encode(), SERVICE)
    refused = {"code": "invalid_request", "message": "refused as a whole", "path": "/x"}
    assert body(outcome) == [{"error": dict(refused, index=i)} for i in (0, 1)]


def test_an_operation_that_recurses_too_deeply_is_too_large(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def recursing(item: Any, context: OperationContext) -> dict[str, Any]:
        raise RecursionError

    monkeypatch.setitem(dispatch.OPERATIONS, "info", recursing)
    assert body(handle_payload("info", b"{}", SERVICE)) == {
        "error": {"code": "too_large", "message": "request nests too deeply"}
    }


def test_a_lone_payload_whose_batch_operation_fails_gets_its_error_reply(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """A lone request takes its own route into the batch operation: an unexpected failure
    there is ``internal`` (an error reply, logged once with its traceback), an `AllocError` it
    raises is the reply's error; a refused lone request nested beyond the cap is
    ``too_large``; the operation is handed the payload's receipt."""
    seen: list[float | None] = []

    def broken(items: list[Any], context: OperationContext, received_at: float | None) -> list[Any]:
        seen.append(received_at)
        raise RuntimeError("boom")

    monkeypatch.setitem(dispatch.BATCH_OPERATIONS, "solve", broken)
    before = time.monotonic()
    with caplog.at_level(logging.ERROR, logger="allocsvc"):
        outcome = alone(json.dumps(PLAIN).encode())
    assert not outcome.ok
    message = "internal error (RuntimeError); see the service log"
    assert body(outcome) == {"error": {"code": "internal", "message": message}}
    assert [record.getMessage() for record in caplog.records] == ["internal error in solve"]
    assert caplog.records[0].exc_info is not None
    assert seen[0] is not None and before <= seen[0] <= time.monotonic()
    given = OperationContext(single=True, cross_check_single=True, caps=CAPS).received(12.5)
    alone(json.dumps(PLAIN).encode(), given)
    assert seen[1] == 12.5

    def refusing(
        items: list[Any], context: OperationContext, received_at: float | None
    ) -> list[Any]:
        raise InvalidRequest("refused as a whole", "/x")

    monkeypatch.setitem(dispatch.BATCH_OPERATIONS, "solve", refusing)
    outcome = alone(json.dumps(PLAIN).encode())
    assert not outcome.ok
    assert body(outcome) == {
        "error": {"code": "invalid_request", "message": "refused as a whole", "path": "/x"}
    }
    outcome = alone(json.dumps(DEEP).encode())
    assert body(outcome) == {
        "error": {"code": "too_large", "message": "payload nests deeper than 12 levels"}
    }
