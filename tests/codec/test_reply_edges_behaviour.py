"""Edges of the operations' replies through `handle_payload`: the info reply's envelope, and a
plan whose budget runs out only while its reply is being encoded (cut, not answered late)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pytest

from allocsvc.codec import operations
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.envelope import SCHEMA_VERSION
from allocsvc.codec.operations import OperationContext

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_info_reply_echoes_the_request_id() -> None:
    outcome = handle_payload("info", b'{"id": "which-caps"}', OperationContext())
    reply = json.loads(outcome.body)
    assert outcome.ok, reply
    assert (reply["id"], reply["schema_version"]) == ("which-caps", SCHEMA_VERSION)
    assert list(reply)[:2] == ["id", "schema_version"]


def test_a_plan_late_only_once_its_reply_is_encoded_is_cut(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Every check up to the last sample passes (the plan is small and quick); the reply's
    encoding then takes longer than the budget (the real encoder, after a pause): the check
    once the reply is built cuts it."""
    request = json.loads((EXAMPLES / "two_ur5_carry.json").read_text())
    request["trajectory"]["rate"] = 2.0
    for arm in request["arms"]:
        del arm["robot"]
    request["options"] = {"deadline_ms": 400}
    encode = operations.encode_plan
    encoded: list[int] = []

    def slow_encode(*args: Any) -> dict[str, Any]:
        time.sleep(0.8)
        encoded.append(1)
        return encode(*args)

    assert handle_payload("plan", json.dumps(request).encode(), OperationContext()).ok  # warm
    monkeypatch.setattr(operations, "encode_plan", slow_encode)
    context = OperationContext().received(time.monotonic())
    outcome = handle_payload("plan", json.dumps(request).encode(), context)
    assert not outcome.ok, "a reply after its deadline"
    error = json.loads(outcome.body)["error"]
    assert (error["code"], error["path"]) == ("solver_failed", "/options/deadline_ms")
    message = error["message"]
    assert message.startswith("deadline of 400 ms exceeded after the plan ("), message
    assert encoded == [1]
