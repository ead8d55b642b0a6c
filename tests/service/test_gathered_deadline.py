"""Lone requests answered together keep their own ``options.deadline_ms``: each budget counts
from that request's own receipt, not from the earliest receipt of the group it was answered in.

The service answers lone ``solve`` requests that arrive together in one pass
(`allocsvc.codec.lone.handle_lone_payloads`, called with each payload's receipt); these tests
call it as the service does, with receipts set in the past, and compare each reply with the one
the same payload gets alone (`handle_payload`, the one-request path).
"""

from __future__ import annotations

import json
import time
from typing import Any

import numpy as np

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.lone import handle_lone_payloads
from allocsvc.codec.operations import OperationContext

from ..random_problems import random_request

CONTEXT = OperationContext(cross_check_single=True)
BUDGET_MS = 500.0
"""A budget far longer than one solve and far shorter than `LONG_AGO_S`."""
LONG_AGO_S = 5.0
"""How long before now the early receipts are set [s]."""


def _payload(seed: int, budget_ms: float | None = None) -> bytes:
    request: dict[str, Any] = random_request(np.random.default_rng(seed), 2, "weight", "grapple")
    request["id"] = seed
    if budget_ms is not None:
        request.setdefault("options", {})["deadline_ms"] = budget_ms
    return json.dumps(request).encode()


def _answer(payloads: list[bytes], received_at: list[float]) -> list[Any]:
    context = CONTEXT.received(min(received_at))
    return [
        (outcome.ok, json.loads(outcome.body))
        for outcome in handle_lone_payloads("solve", payloads, context, received_at)
    ]


def test_a_budget_counts_from_its_own_receipt_not_the_groups_earliest() -> None:
    now = time.monotonic()
    early_without_budget = _payload(1)
    fresh_with_budget = _payload(2, BUDGET_MS)
    replies = _answer([early_without_budget, fresh_with_budget], [now - LONG_AGO_S, now])
    (ok_early, early), (ok_fresh, fresh) = replies
    assert ok_early and early["status"] == "optimal"
    # counted from the group's earliest receipt it would be 5 s old: refused
    assert ok_fresh and fresh["status"] == "optimal", fresh
    alone = handle_payload("solve", fresh_with_budget, CONTEXT.received(time.monotonic()))
    assert json.loads(alone.body) == fresh


def test_a_budget_spent_before_the_group_is_refused_alone() -> None:
    now = time.monotonic()
    stale_with_budget = _payload(3, BUDGET_MS)
    fresh_with_budget = _payload(4, BUDGET_MS)
    fresh_without_budget = _payload(5)
    replies = _answer(
        [fresh_without_budget, stale_with_budget, fresh_with_budget],
        [now, now - LONG_AGO_S, now],
    )
    assert [ok for ok, _ in replies] == [True, False, True]
    refused = replies[1][1]["error"]
    assert refused["code"] == "solver_failed" and refused["path"] == "/options/deadline_ms"
    assert replies[0][1]["status"] == replies[2][1]["status"] == "optimal"
    assert [reply["id"] for ok, reply in replies if ok] == [5, 4]


def test_requests_without_a_budget_get_the_bytes_they_get_alone() -> None:
    now = time.monotonic()
    payloads = [_payload(seed) for seed in range(6, 10)]
    context = CONTEXT.received(now - LONG_AGO_S)
    together = handle_lone_payloads("solve", payloads, context, [now - LONG_AGO_S] * 4)
    alone = [handle_payload("solve", payload, CONTEXT) for payload in payloads]
    assert [outcome.body for outcome in together] == [outcome.body for outcome in alone]
    assert all(outcome.ok for outcome in together)
