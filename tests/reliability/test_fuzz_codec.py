"""Fuzzing the codec + dispatcher in-process: ≥ 10 000 malformed or mutated requests.

Structure-aware mutations of the shared vectors (hypothesis), random bytes, huge and tiny
numbers, deep nesting, huge arrays, wrong types, unknown fields. Every answer must be a reply
that validates against its reply schema, or an error whose code is on the closed list — and
never ``internal`` (that would be a bug), never an exception out of `handle_payload`.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import jsonschema_rs
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OPERATIONS, OperationContext
from allocsvc.codec.schemas import SCHEMA_BASE_URI, load_schema, schema_directory
from allocsvc.errors import ERROR_CODES

from .mutations import JSON_VALUES, SEEDS, mutated_requests, scaled_requests

# What the service adds to info replies (instance id, prefix, keys), so they validate too.
CONTEXT = OperationContext(
    single=True,
    cross_check_single=True,  # the service's default: cross-check replies are fuzzed too
    info={
        "instance_id": "fuzz",
        "prefix": "allocsvc",
        "keys": [f"allocsvc/{k}" for k in OPERATIONS],
    },
)


def _registry() -> jsonschema_rs.Registry:
    """Every schema file by its URI, for the reply schemas' cross-file references."""
    return jsonschema_rs.Registry(
        [
            (SCHEMA_BASE_URI + path.name, load_schema(path.name))
            for path in sorted(schema_directory().glob("*.schema.json"))
        ]
    )


# jsonschema-rs (compiled) rather than the pure-Python jsonschema: the fuzz runs check every one
# of their replies, and the pure-Python validator was a large share of their time. Built here,
# not with the codec's own `compiled`, so a fault there cannot hide one in a reply.
REGISTRY = _registry()
REPLY_VALIDATORS = {
    key: jsonschema_rs.validator_for(load_schema(f"{key}.reply.schema.json"), registry=REGISTRY)
    for key in OPERATIONS
    if (schema_directory() / f"{key}.reply.schema.json").exists()
}
ERROR_VALIDATOR = jsonschema_rs.validator_for(load_schema("error.schema.json"), registry=REGISTRY)


def check_answer(operation: str, payload: bytes) -> str:
    """Send `payload`, check the answer's shape, return "ok" or the error code."""
    outcome = handle_payload(operation, payload, CONTEXT)
    body = json.loads(outcome.body)
    if not outcome.ok:
        ERROR_VALIDATOR.validate(body)
        code = body["error"]["code"]
        assert code in ERROR_CODES and code != "internal", body
        return str(code)
    items = body if isinstance(body, list) else [body]
    for item in items:
        if "error" in item:
            ERROR_VALIDATOR.validate(item)
            assert item["error"]["code"] != "internal", item
        elif operation in REPLY_VALIDATORS:
            REPLY_VALIDATORS[operation].validate(item)
    return "ok"


def mutated_vectors_never_crash(seed_value: int) -> Callable[..., None]:
    """A test of 3000 mutated vectors drawn from its own seed.

    The 6000 mutated vectors run as two such tests: -n 2 can run them side by side, and neither
    alone comes near pytest-timeout on a machine whose other jobs starve it of CPU.
    """

    @seed(seed_value)
    @settings(
        max_examples=3000, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True
    )
    @given(mutated_requests())
    def test(mutated: tuple[str, Any]) -> None:
        operation, request = mutated
        check_answer(operation, json.dumps(request).encode())

    return test


test_mutated_vectors_never_crash = mutated_vectors_never_crash(1)
test_more_mutated_vectors_never_crash = mutated_vectors_never_crash(2)


@settings(
    max_examples=1500, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True
)
@given(scaled_requests())
def test_valid_requests_in_other_units_never_crash(scaled: tuple[str, Any, str, float]) -> None:
    """Valid vectors with masses, costs, lengths or wrenches ×1e±k: a reply that validates
    (a number wherever the schema wants one) or a listed error, never internal or null."""
    operation, request, _, _ = scaled
    check_answer(operation, json.dumps(request).encode())


@settings(
    max_examples=2500, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True
)
@given(st.sampled_from(sorted(OPERATIONS)), JSON_VALUES)
def test_arbitrary_json_never_crashes(operation: str, value: Any) -> None:
    check_answer(operation, json.dumps(value).encode())


@settings(
    max_examples=1500, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True
)
@given(st.sampled_from(sorted(OPERATIONS)), st.binary(max_size=64))
def test_random_bytes_never_crash(operation: str, payload: bytes) -> None:
    check_answer(operation, payload)


@pytest.mark.parametrize(
    ("depth", "arrays", "objects"),
    [
        (10, "ok", "invalid_request"),  # within the cap of 32 levels: answered (a batch) or refused
        (32, "ok", "too_large"),  # the object payload has one level more than its depth
        (33, "too_large", "too_large"),
        (200, "too_large", "too_large"),
        (5000, "too_large", "too_large"),  # beyond the parser's own limit (1024): still too_large
        (100_000, "too_large", "too_large"),
    ],
)
def test_deep_nesting_is_refused_not_crashed(depth: int, arrays: str, objects: str) -> None:
    payload = b"[" * depth + b"]" * depth
    assert check_answer("solve", payload) == arrays
    nested = b'{"load": ' + b'{"a": ' * depth + b"1" + b"}" * depth + b', "arms": []}'
    assert check_answer("solve", nested) == objects


@pytest.mark.parametrize("token", [b"NaN", b"Infinity", b"-Infinity", b"1e999"])
def test_non_finite_numbers_are_invalid_json(token: str) -> None:
    base = json.dumps(SEEDS[0].case["request"]).encode()
    payload = (
        base.replace(b"0.0", token, 1) if b"0.0" in base else base[:-1] + b', "x": ' + token + b"}"
    )
    assert check_answer("solve", payload) == "invalid_json"


def test_huge_array_is_answered() -> None:
    request = dict(SEEDS[0].case["request"])
    request["internal_wrench"] = [1.0] * 200_000
    assert check_answer("solve", json.dumps(request).encode()) == "invalid_request"
    many_arms = dict(request, arms=[{"name": str(i), "grapple": {}} for i in range(5000)])
    many_arms.pop("internal_wrench")
    assert check_answer("solve", json.dumps(many_arms).encode()) == "too_large"
