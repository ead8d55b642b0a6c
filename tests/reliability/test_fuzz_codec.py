"""Fuzzing the codec + dispatcher in-process: ≥ 10 000 malformed or mutated requests.

Structure-aware mutations of the shared vectors (seeded, `mutations.py`), random bytes, huge and
tiny numbers, deep nesting, huge arrays, wrong types, unknown fields. Every answer must be a reply
that validates against its reply schema, or an error whose code is on the closed list — and
never ``internal`` (that would be a bug), never an exception out of `handle_payload`.
"""

from __future__ import annotations

import json
import random
from collections.abc import Iterator

import jsonschema_rs
import pytest

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OPERATIONS, OperationContext
from allocsvc.codec.schemas import SCHEMA_BASE_URI, load_schema, schema_directory
from allocsvc.errors import ERROR_CODES

from .mutations import SEEDS, json_value, mutated_request, scaled_request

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


def check_every_answer(payloads: Iterator[tuple[str, bytes]]) -> int:
    """`check_answer` on each (operation, payload); a failure names the payload. Returns how
    many were checked."""
    count = 0
    for count, (operation, payload) in enumerate(payloads, 1):
        try:
            check_answer(operation, payload)
        except Exception as error:
            raise AssertionError(f"payload {count} to {operation}: {payload[:2000]!r}") from error
    return count


def mutated_payloads(seed: int, count: int) -> Iterator[tuple[str, bytes]]:
    rng = random.Random(seed)
    for _ in range(count):
        operation, request = mutated_request(rng)
        yield operation, json.dumps(request).encode()


def test_mutated_vectors_never_crash() -> None:
    assert check_every_answer(mutated_payloads(1, 6000)) == 6000


def test_valid_requests_in_other_units_never_crash() -> None:
    """Valid vectors with masses, costs, lengths or wrenches ×1e±k: a reply that validates
    (a number wherever the schema wants one) or a listed error, never internal or null."""
    rng = random.Random(3)
    scaled = (scaled_request(rng) for _ in range(1500))
    payloads = ((operation, json.dumps(request).encode()) for operation, request, _, _ in scaled)
    assert check_every_answer(payloads) == 1500


def test_arbitrary_json_never_crashes() -> None:
    rng = random.Random(4)
    operations = sorted(OPERATIONS)
    payloads = ((rng.choice(operations), json.dumps(json_value(rng)).encode()) for _ in range(2500))
    assert check_every_answer(payloads) == 2500


def test_random_bytes_never_crash() -> None:
    rng = random.Random(5)
    operations = sorted(OPERATIONS)
    payloads = ((rng.choice(operations), rng.randbytes(rng.randint(0, 64))) for _ in range(1500))
    assert check_every_answer(payloads) == 1500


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
