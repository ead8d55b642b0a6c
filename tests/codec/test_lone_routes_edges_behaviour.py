"""Lone payloads off the batched route, a lone request's budget, and a solve that recurses too
deeply, through the dispatch functions the service and the CLI call.

The oracles: `handle_payload` on each payload by itself (the one-payload path the other codec
tests check against the mathematics), the schema's rule for ``options.deadline_ms`` (a budget
counted from the payload's receipt, refused ``before solving`` once spent), and the error
mapping of docs/design.md §4.
"""

from __future__ import annotations

import json
from typing import Any

import pytest

from allocsvc.codec import solve as codec_solve
from allocsvc.codec.caps import Caps
from allocsvc.codec.dispatch import handle_lone, handle_payload
from allocsvc.codec.operations import BATCH_ITEM_MAX_DEPTH, OperationContext
from tests.robots.scenes import two_ur5_box

PLAIN: dict[str, Any] = {
    "required_wrench": {"force": [0.0, 0.0, 20.0], "torque": [0.0, 1.0, 0.0]},
    "load": {},
    "arms": [
        {"name": "a", "grapple": {"position": [0.3, 0.0, 0.0]}},
        {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.0]}},
    ],
}
MEASURED = [
    {"name": "a", "force": [0.0, 0.0, 12.0], "torque": [0.0, 0.0, 0.0]},
    {"name": "b", "force": [0.0, 0.0, 8.0], "torque": [0.0, 0.0, 0.0]},
]


def test_lone_items_of_an_operation_answered_item_by_item_each_get_their_own_outcome() -> None:
    """JSON Lines of ``decompose`` (not a batch operation), and of ``solve`` under a nesting
    cap no deeper than a batch of valid requests: each line gets exactly its outcome alone."""
    decompose = [
        {"load": {}, "arms": PLAIN["arms"], "measured": MEASURED},
        {"load": {}, "arms": PLAIN["arms"], "measured": MEASURED[:1]},
        [{"load": {}, "arms": PLAIN["arms"], "measured": MEASURED}],
    ]
    context = OperationContext()
    together = handle_lone("decompose", decompose, context)
    assert [outcome.ok for outcome in together] == [True, False, True]
    for item, outcome in zip(decompose, together, strict=True):
        assert outcome == handle_payload("decompose", json.dumps(item).encode(), context)
    cap = BATCH_ITEM_MAX_DEPTH["solve"]  # deep enough for a batch of valid requests, no deeper
    shallow = OperationContext(single=True, cross_check_single=True, caps=Caps(max_depth=cap))
    solve = [PLAIN, dict(PLAIN, id=2, colour="red"), [PLAIN]]
    together = handle_lone("solve", solve, shallow)
    assert [outcome.ok for outcome in together] == [True, False, True]
    for item, outcome in zip(solve, together, strict=True):
        assert outcome == handle_payload("solve", json.dumps(item).encode(), shallow)


def test_a_lone_request_whose_budget_is_spent_on_arrival_is_refused_before_solving() -> None:
    """A budget of 1 ns is gone by the time the request is decoded: the lone route (the
    service's receipt is read by `handle_payload`, not held in the context) refuses it, as the
    batch route refuses the same request as an item."""
    request = dict(PLAIN, options={"deadline_ms": 1e-6})
    context = OperationContext()
    assert context.received_at is None
    lone = handle_payload("solve", json.dumps(request).encode(), context)
    batch = handle_payload("solve", json.dumps([request]).encode(), context)
    assert not lone.ok
    for error in (json.loads(lone.body)["error"], json.loads(batch.body)[0]["error"]):
        assert (error["code"], error["path"]) == ("solver_failed", "/options/deadline_ms")
        assert error["message"].startswith("deadline of 1e-06 ms exceeded before solving (")


def test_a_solve_that_recurses_too_deeply_is_too_large(monkeypatch: pytest.MonkeyPatch) -> None:
    """A RecursionError inside the solve path (the robot codec, a stand-in that raises it) is
    ``too_large`` for that request, not ``internal``; the request beside it is answered."""

    def recursing() -> Any:
        raise RecursionError

    monkeypatch.setattr(codec_solve, "_robot_codec", recursing)
    outcome = handle_payload("solve", json.dumps([two_ur5_box(), PLAIN]).encode(),
                             OperationContext())  # fmt: skip
    robot, plain = json.loads(outcome.body)
    assert robot == {
        "error": {"code": "too_large", "message": "request nests too deeply", "index": 0}
    }
    assert plain["status"] == "optimal"
