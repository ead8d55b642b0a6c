"""The shared vectors of `schemas/vectors/`, sent to the live service over Zenoh."""

from __future__ import annotations

import json
from collections.abc import Iterator

import pytest
import zenoh

from ..vector_cases import VectorCase, check_outcome, vector_params
from .conftest import RunningService


@pytest.fixture(scope="module")
def session(service: RunningService) -> Iterator[zenoh.Session]:
    """One plain Zenoh client session for all vectors."""
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("client"))
    config.insert_json5("connect/endpoints", json.dumps([service.endpoint]))
    opened = zenoh.open(config)
    yield opened
    opened.close()


@pytest.fixture(scope="module")
def served_keys(service: RunningService) -> set[str]:
    """Operation names this build serves (vectors of later operations are skipped)."""
    with service.client() as client:
        return {key.rsplit("/", 1)[1] for key in client.info()["keys"]}


@pytest.mark.parametrize("case", vector_params())
def test_vector_over_zenoh(session: zenoh.Session, served_keys: set[str], case: VectorCase) -> None:
    assert case.key in served_keys, f"the service does not serve {case.key!r}"
    replies = list(session.get(f"allocsvc/{case.key}", payload=case.payload, timeout=30.0))
    assert len(replies) == 1, "exactly one reply, never a timeout"
    reply = replies[0]
    if reply.ok is not None:
        assert str(reply.ok.encoding) == "application/json"
        check_outcome(case, True, json.loads(reply.ok.payload.to_bytes()))
    else:
        assert reply.err is not None
        assert str(reply.err.encoding) == "application/json"
        check_outcome(case, False, json.loads(reply.err.payload.to_bytes()))
