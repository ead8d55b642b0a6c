"""A gathered group whose batched cross-check fails (a fault injected into the batch call, the
one-request route left real) still gives every request its own reply: each is then
cross-checked alone, as it would be on its own."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

from allocsvc.codec import solve as solve_codec
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext

from ..random_problems import random_request


def _failing_batch(*_: Any, **__: Any) -> Any:
    raise RuntimeError("the batch failed")


def test_a_failed_group_cross_check_leaves_each_request_its_own_reply(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    rng = np.random.default_rng(21)
    requests = [random_request(rng, 2 + index % 2, "diagonal", "task") for index in range(3)]
    for request in requests:
        request["options"] = {"cross_check": True}
    context = OperationContext(single=True, cross_check_single=False)
    payload = json.dumps(requests).encode()
    expected = json.loads(handle_payload("solve", payload, context).body)
    monkeypatch.setattr(solve_codec, "cross_check_closed_forms", _failing_batch)
    outcome = handle_payload("solve", payload, context)
    replies = json.loads(outcome.body)
    assert outcome.ok and isinstance(replies, list) and len(replies) == 3
    assert replies == expected
    assert all(reply["status"] == "optimal" and reply["cross_check"]["agrees"] for reply in replies)
