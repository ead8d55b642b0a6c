"""Fuzzing the codec + dispatcher in-process: ≥ 10 000 malformed or mutated requests.

Structure-aware mutations of the shared vectors (hypothesis), random bytes, huge and tiny
numbers, deep nesting, huge arrays, wrong types, unknown fields. Every answer must be a reply
that validates against its reply schema, or an error whose code is on the closed list — and
never ``internal`` (that would be a bug), never an exception out of `handle_payload`.
"""

from __future__ import annotations

import json
from typing import Any

import jsonschema
import pytest
import referencing
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from allocsvc.codec.schemas import SCHEMA_BASE_URI, load_schema, schema_directory
from allocsvc.dispatch import handle_payload
from allocsvc.errors import ERROR_CODES
from allocsvc.operations import OPERATIONS, OperationContext

from ..vector_cases import load_cases

# What the service adds to info replies (instance id, prefix, keys), so they validate too.
CONTEXT = OperationContext(single=True, cross_check_single=False, info={
    "instance_id": "fuzz", "prefix": "allocsvc", "keys": [f"allocsvc/{k}" for k in OPERATIONS]})
SEEDS = [c for c in load_cases() if "request" in c.case and isinstance(c.case["request"], dict)
         and "reply" in c.case["expect"] and c.key in OPERATIONS]


def _registry() -> referencing.Registry:
    resources = []
    for path in schema_directory().glob("*.schema.json"):
        resources.append((SCHEMA_BASE_URI + path.name,
                          referencing.Resource.from_contents(load_schema(path.name))))
    return referencing.Registry().with_resources(resources)


REGISTRY = _registry()
REPLY_VALIDATORS = {
    key: jsonschema.Draft202012Validator(load_schema(f"{key}.reply.schema.json"),
                                         registry=REGISTRY)
    for key in OPERATIONS if (schema_directory() / f"{key}.reply.schema.json").exists()
}
ERROR_VALIDATOR = jsonschema.Draft202012Validator(load_schema("error.schema.json"),
                                                  registry=REGISTRY)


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


SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(-(2**70), 2**70),
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([0.0, -0.0, 1e-308, 5e-324, 1e308, -1e308, 1e-12, 1e12]),
    st.text(max_size=8),
)
JSON_VALUES = st.recursive(
    SCALARS,
    lambda children: st.one_of(st.lists(children, max_size=6),
                               st.dictionaries(st.text(max_size=6), children, max_size=6)),
    max_leaves=20,
)


def _paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(value, dict):
        for key, child in value.items():
            out.extend(_paths(child, (*prefix, key)))
    elif isinstance(value, list):
        for index, child in enumerate(value):
            out.extend(_paths(child, (*prefix, index)))
    return out


def _replace(value: Any, path: tuple[Any, ...], new: Any) -> Any:
    if not path:
        return new
    copy = list(value) if isinstance(value, list) else dict(value)
    copy[path[0]] = _replace(value[path[0]], path[1:], new)
    return copy


def _delete(value: Any, path: tuple[Any, ...]) -> Any:
    if len(path) == 1:
        copy = list(value) if isinstance(value, list) else dict(value)
        del copy[path[0]]
        return copy
    copy = list(value) if isinstance(value, list) else dict(value)
    copy[path[0]] = _delete(value[path[0]], path[1:])
    return copy


@st.composite
def mutated_requests(draw: st.DrawFn) -> tuple[str, Any]:
    case = draw(st.sampled_from(SEEDS))
    request: Any = case.case["request"]
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(request)
        path = draw(st.sampled_from(paths))
        action = draw(st.sampled_from(["replace", "delete", "add_field", "wrap", "grow"]))
        if action == "replace":
            request = _replace(request, path, draw(JSON_VALUES))
        elif action == "delete" and path:
            request = _delete(request, path)
        elif action == "add_field":
            target = request
            for part in path:
                target = target[part]
            if isinstance(target, dict):
                request = _replace(request, path, {**target, draw(st.text(max_size=5)): 1})
        elif action == "wrap":
            node = request
            for part in path:
                node = node[part]
            request = _replace(request, path, [node])
        elif action == "grow":
            node = request
            for part in path:
                node = node[part]
            if isinstance(node, list) and node:
                request = _replace(request, path, node * draw(st.integers(2, 40)))
    return case.key, request


@settings(max_examples=6000, deadline=None, suppress_health_check=list(HealthCheck),
          derandomize=True)
@given(mutated_requests())
def test_mutated_vectors_never_crash(mutated: tuple[str, Any]) -> None:
    operation, request = mutated
    check_answer(operation, json.dumps(request).encode())


@settings(max_examples=2500, deadline=None, suppress_health_check=list(HealthCheck),
          derandomize=True)
@given(st.sampled_from(sorted(OPERATIONS)), JSON_VALUES)
def test_arbitrary_json_never_crashes(operation: str, value: Any) -> None:
    check_answer(operation, json.dumps(value).encode())


@settings(max_examples=1500, deadline=None, suppress_health_check=list(HealthCheck),
          derandomize=True)
@given(st.sampled_from(sorted(OPERATIONS)), st.binary(max_size=64))
def test_random_bytes_never_crash(operation: str, payload: bytes) -> None:
    check_answer(operation, payload)


@pytest.mark.parametrize("depth", [10, 33, 200, 5000, 100_000])
def test_deep_nesting_is_refused_not_crashed(depth: int) -> None:
    payload = b"[" * depth + b"]" * depth
    assert check_answer("solve", payload) in {"ok", "too_large", "invalid_request",
                                              "invalid_json"}
    nested = b'{"load": ' + b'{"a": ' * depth + b"1" + b"}" * depth + b', "arms": []}'
    assert check_answer("solve", nested) in {"too_large", "invalid_request", "invalid_json"}


@pytest.mark.parametrize("token", [b"NaN", b"Infinity", b"-Infinity", b"1e999"])
def test_non_finite_numbers_are_invalid_json(token: str) -> None:
    base = json.dumps(SEEDS[0].case["request"]).encode()
    payload = base.replace(b"0.0", token, 1) if b"0.0" in base else base[:-1] + b', "x": ' + \
        token + b"}"
    assert check_answer("solve", payload) == "invalid_json"


def test_huge_array_is_answered() -> None:
    request = dict(SEEDS[0].case["request"])
    request["internal_wrench"] = [1.0] * 200_000
    assert check_answer("solve", json.dumps(request).encode()) == "invalid_request"
    many_arms = dict(request, arms=[{"name": str(i), "grapple": {}} for i in range(5000)])
    many_arms.pop("internal_wrench")
    assert check_answer("solve", json.dumps(many_arms).encode()) == "too_large"
