"""The ROS face keeps the service's byte cap: an oversized CDR payload is refused before it is
decoded, with the service's ``too_large`` error in the response's error fields."""

from __future__ import annotations

import json
from collections.abc import Iterator

import pytest
import zenoh

from allocsvc.codec.caps import Caps
from allocsvc.codec.operations import OperationContext
from allocsvc.ros.interfaces import Interfaces
from allocsvc.ros.messages import message_from
from allocsvc.ros.node import RosNode

CAP_BYTES = 512


@pytest.fixture
def node() -> Iterator[RosNode]:
    """A node on a real Zenoh session that listens nowhere (the answers are called directly)."""
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("peer"))
    config.insert_json5("listen/endpoints", "[]")
    config.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(config)
    try:
        yield RosNode(session, OperationContext(caps=Caps(max_payload_bytes=CAP_BYTES)))
    finally:
        session.close()


def _solve_error(node: RosNode, payload: bytes) -> tuple[str, str]:
    response = node.interfaces.decode(
        node.answer_solve(payload), Interfaces.store_name("Solve", "Response")
    )
    return response.error_code, response.error_message


def test_a_cdr_payload_over_the_byte_cap_is_too_large(node: RosNode) -> None:
    code, message = _solve_error(node, bytes(CAP_BYTES + 1))
    assert code == "too_large"
    assert str(CAP_BYTES) in message
    commands = node.interfaces.decode(
        node.answer_state(bytes(CAP_BYTES + 1)), "allocsvc_interfaces/msg/WrenchCommands"
    )
    assert commands.error_code == "too_large"


def test_a_foreign_payload_under_the_cap_is_an_invalid_request(node: RosNode) -> None:
    code, _ = _solve_error(node, b"\x00\x01" + bytes(10))
    assert code == "invalid_request"


def test_a_translation_that_fails_unexpectedly_is_still_answered_as_internal(
    node: RosNode,
) -> None:
    """Whatever goes wrong between decoding and the JSON request, the request gets its
    response: ``internal`` with the request's id, not silence until the client's timeout."""
    request_type = Interfaces.store_name("Solve", "Request")
    message = message_from(node.interfaces.store, request_type, {"id": "r1"})
    payload = node.interfaces.encode(message, request_type)

    def broken(_: object) -> dict[str, object]:
        raise KeyError("a field the translation did not expect")

    decoded, reply, error = node._answer("solve", payload, request_type, broken)
    assert decoded.id == "r1" and reply is None
    assert error is not None and error["code"] == "internal"
