"""The wire contract in schemas/ is self-consistent: valid 2020-12 schemas, valid vector files.

Checks only the JSON files (with jsonschema, the reference implementation, and with jsonschema-rs,
which the codec compiles the request schemas with); no allocsvc code is imported.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from referencing import Registry, Resource

SCHEMAS_DIR = Path(__file__).resolve().parents[1] / "schemas"
VECTORS_DIR = SCHEMAS_DIR / "vectors"
BASE_URI = "https://allocsvc.dev/schemas/"
DRAFT_2020_12 = "https://json-schema.org/draft/2020-12/schema"
KEYS_WITH_SCHEMAS = ("solve", "decompose", "info", "motion", "plan")
CODE_CHECK_MARK = "(code check)"

SCHEMA_FILES = sorted(SCHEMAS_DIR.glob("*.schema.json"))
VECTOR_FILES = sorted(VECTORS_DIR.glob("*.json"))


def load_json(path: Path) -> Any:
    return json.loads(path.read_text(encoding="utf-8"))


SCHEMAS: dict[str, dict[str, Any]] = {path.name: load_json(path) for path in SCHEMA_FILES}
REGISTRY: Registry = Registry().with_resources(
    (schema["$id"], Resource.from_contents(schema)) for schema in SCHEMAS.values()
)

# Minimal valid requests, used to check that unknown fields are rejected.
MINIMAL_REQUESTS: dict[str, dict[str, Any]] = {
    "solve": {"load": {}, "required_wrench": {}, "arms": [{"name": "a", "grapple": {}}]},
    "decompose": {
        "load": {},
        "arms": [{"name": "a", "grapple": {}}],
        "measured": [{"name": "a", "force": [0, 0, 0], "torque": [0, 0, 0]}],
    },
    "info": {},
    "motion": {
        "trajectory": {"samples": [{"t": 0, "pose": {}}]},
        "arms": [{"name": "a", "grapple": {}}],
    },
    "plan": {
        "trajectory": {"samples": [{"t": 0, "pose": {}}]},
        "load": {"mass": 1, "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
        "arms": [{"name": "a", "grapple": {}}],
    },
}


def validator(filename: str) -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator(SCHEMAS[filename], registry=REGISTRY)


def request_validator(key: str) -> jsonschema.Draft202012Validator:
    return validator(f"{key}.request.schema.json")


def iter_cases() -> Iterator[tuple[str, str, dict[str, Any]]]:
    """(file name, key, case) for every case of every vector file."""
    for path in VECTOR_FILES:
        doc = load_json(path)
        for case in doc["cases"]:
            yield path.name, case.get("key", doc["key"]), case


def case_id(item: tuple[str, str, dict[str, Any]]) -> str:
    return f"{item[0]}:{item[2]['description'][:50]}"


CASES = list(iter_cases())


def walk(node: Any, pointer: str = "") -> Iterator[tuple[str, dict[str, Any]]]:
    """Every (JSON Pointer, subschema object) in a schema document."""
    if isinstance(node, dict):
        yield pointer, node
        for key, value in node.items():
            if key in ("default", "const", "enum", "examples"):
                continue  # instance values, not subschemas
            yield from walk(value, f"{pointer}/{key.replace('~', '~0').replace('/', '~1')}")
    elif isinstance(node, list):
        for index, value in enumerate(node):
            yield from walk(value, f"{pointer}/{index}")


@pytest.mark.parametrize("path", SCHEMA_FILES, ids=lambda p: p.name)
def test_schema_is_valid_draft_2020_12(path: Path) -> None:
    schema = load_json(path)
    assert schema["$schema"] == DRAFT_2020_12
    assert schema["$id"] == BASE_URI + path.name
    jsonschema.Draft202012Validator.check_schema(schema)


@pytest.mark.parametrize("path", SCHEMA_FILES, ids=lambda p: p.name)
def test_every_ref_resolves(path: Path) -> None:
    schema = SCHEMAS[path.name]
    resolver = REGISTRY.resolver(base_uri=schema["$id"])
    for pointer, node in walk(schema):
        ref = node.get("$ref")
        if isinstance(ref, str) and not pointer.endswith("/properties"):
            resolver.lookup(ref)  # raises if unresolvable


@pytest.mark.parametrize("path", SCHEMA_FILES, ids=lambda p: p.name)
def test_ref_has_no_sibling_constraints(path: Path) -> None:
    # Draft-07-era validators (other languages' clients) ignore keywords beside $ref; only
    # annotations may sit there.
    annotations = {"$ref", "description", "default", "title", "$comment"}
    for pointer, node in walk(SCHEMAS[path.name]):
        if isinstance(node.get("$ref"), str) and not pointer.endswith("/properties"):
            assert set(node) <= annotations, (
                f"{path.name}#{pointer}: {sorted(set(node) - annotations)}"
            )


@pytest.mark.parametrize("path", SCHEMA_FILES, ids=lambda p: p.name)
def test_defaults_are_documented_and_valid(path: Path) -> None:
    schema = SCHEMAS[path.name]
    for pointer, node in walk(schema):
        if "default" not in node or pointer.endswith("/properties"):
            continue
        assert "default" in node.get("description", ""), (
            f"{path.name}#{pointer}: undocumented default"
        )
        check = jsonschema.Draft202012Validator(
            {"$ref": f"{schema['$id']}#{pointer}"}, registry=REGISTRY
        )
        assert check.is_valid(node["default"]), f"{path.name}#{pointer}: default does not validate"


@pytest.mark.parametrize("key", KEYS_WITH_SCHEMAS)
def test_request_schema_is_closed(key: str) -> None:
    schema = SCHEMAS[f"{key}.request.schema.json"]
    assert schema["additionalProperties"] is False
    request = MINIMAL_REQUESTS[key]
    assert request_validator(key).is_valid(request)
    assert not request_validator(key).is_valid({**request, "unknown_field": 1})


@pytest.mark.parametrize("key", ["solve", "decompose"])
def test_request_schema_rejects_unknown_nested_fields(key: str) -> None:
    check = request_validator(key)
    for where in ("load", "arm", "grapple"):
        request = copy.deepcopy(MINIMAL_REQUESTS[key])
        target = {
            "load": request["load"],
            "arm": request["arms"][0],
            "grapple": request["arms"][0]["grapple"],
        }
        target[where]["unknown_field"] = 1
        assert not check.is_valid(request), where


def test_reply_schemas_are_open() -> None:
    replies: dict[str, dict[str, Any]] = {
        "solve.reply.schema.json": {
            "schema_version": 1,
            "status": "optimal",
            "method": "closed_form",
            "arms": [{"name": "a", "force": [0, 0, 1], "torque": [0, 0, 0], "future": 1}],
            "required_wrench": {"force": [0, 0, 1], "torque": [0, 0, 0]},
            "cost": 1.0,
            "residual": 0.0,
            "warnings": [],
        },
        "decompose.reply.schema.json": {
            "schema_version": 1,
            "split": "physical",
            "arms": [],
            "net_wrench": {"force": [0, 0, 0], "torque": [0, 0, 0]},
            "counteractive_norm": 0.0,
            "warnings": [],
        },
        "info.reply.schema.json": {
            "name": "allocsvc",
            "version": "0.1.0",
            "schema_version": 1,
            "instance_id": "i-1",
            "prefix": "allocsvc",
            "keys": ["allocsvc/solve"],
            "solvers": [],
            "default_solver": None,
            "cross_check_solver": None,
            "limits": {"max_payload_bytes": 1, "max_arms": 1, "max_batch": 1, "max_depth": 1},
        },
        "error.schema.json": {
            "error": {"code": "internal", "message": "bug", "path": "/arms/0/name"}
        },
    }
    for filename, reply in replies.items():
        assert validator(filename).is_valid(reply), filename
        assert validator(filename).is_valid({**reply, "field_from_the_future": True}), filename


def test_error_body_is_closed_and_codes_agree() -> None:
    check = validator("error.schema.json")
    assert not check.is_valid({"error": {"code": "internal", "message": "x", "trace": "..."}})
    assert not check.is_valid({"error": {"code": "oops", "message": "x"}})
    assert not check.is_valid({"error": {"code": "internal", "message": "x", "path": "arms/0"}})
    codes = SCHEMAS["common.schema.json"]["$defs"]["error"]["properties"]["code"]["enum"]
    vector_codes = SCHEMAS["vectors.schema.json"]["$defs"]["case"]["properties"]["expect"]["oneOf"][
        1
    ]
    assert vector_codes["properties"]["error"]["enum"] == codes


@pytest.mark.parametrize("path", VECTOR_FILES, ids=lambda p: p.name)
def test_vector_file_is_valid(path: Path) -> None:
    validator("vectors.schema.json").validate(load_json(path))


def test_vectors_schema_rejects_malformed_cases() -> None:
    check = validator("vectors.schema.json")

    def doc(case: dict[str, Any]) -> dict[str, Any]:
        return {"description": "d", "key": "solve", "cases": [{"description": "c", **case}]}

    assert check.is_valid(doc({"request": {}, "expect": {"error": "invalid_request"}}))
    assert check.is_valid(doc({"raw_payload": "{", "expect": {"error": "invalid_json"}}))
    assert not check.is_valid(doc({"expect": {"error": "invalid_request"}}))
    assert not check.is_valid(
        doc({"request": {}, "raw_payload": "{", "expect": {"error": "invalid_json"}})
    )
    assert not check.is_valid(doc({"request": {}, "expect": {"reply": {}, "error": "internal"}}))
    assert not check.is_valid(doc({"request": {}, "expect": {"error": "no_such_code"}}))
    assert not check.is_valid(doc({"request": {}, "expect": {"reply": []}}))
    assert not check.is_valid(doc({"batch": True, "request": {}, "expect": {"reply": []}}))
    assert not check.is_valid(doc({"batch": True, "request": [], "expect": {"reply": {}}}))
    assert not check.is_valid(doc({"key": "nope", "request": {}, "expect": {"reply": {}}}))


def expected_items(case: dict[str, Any]) -> list[tuple[Any, Any]]:
    """(request, expected) pairs: one for a plain case, one per item for a batch case."""
    expect = case["expect"]
    if not case.get("batch"):
        return [(case["request"], expect)]
    if "error" in expect:  # the whole batch fails
        return []
    return [
        (item, {"error": e["error"]["code"]} if "error" in e else {"reply": e})
        for item, e in zip(case["request"], expect["reply"], strict=True)
    ]


@pytest.mark.parametrize("item", [c for c in CASES if "request" in c[2]], ids=case_id)
def test_vector_request_agrees_with_request_schema(item: tuple[str, str, dict[str, Any]]) -> None:
    """Reply cases pass the schema; invalid_request cases fail it unless marked (code check)."""
    _, key, case = item
    assert key in KEYS_WITH_SCHEMAS, f"vector for {key!r}, which has no request schema"
    check = request_validator(key)
    for request, expect in expected_items(case):
        errors = [e.message for e in check.iter_errors(request)]
        if "reply" in expect or CODE_CHECK_MARK in case["description"]:
            assert not errors, errors
        elif expect["error"] == "invalid_request":
            assert errors, "the schema accepts it: mark the case (code check) or tighten the schema"


@pytest.mark.parametrize("item", [c for c in CASES if "reply" in c[2]["expect"]], ids=case_id)
def test_expected_reply_fields_exist(item: tuple[str, str, dict[str, Any]]) -> None:
    _, key, case = item
    assert key in KEYS_WITH_SCHEMAS, f"vector for {key!r}, which has no reply schema"
    known = set(SCHEMAS[f"{key}.reply.schema.json"]["properties"])
    replies = case["expect"]["reply"] if case.get("batch") else [case["expect"]["reply"]]
    for reply in replies:
        if case.get("batch") and set(reply) == {"error"}:
            assert validator("error.schema.json").is_valid(
                {"error": {"message": "x", **reply["error"]}}
            ), reply
            continue
        assert set(reply) <= known, sorted(set(reply) - known)


def test_jsonschema_rs_agrees_with_jsonschema() -> None:
    import jsonschema_rs

    registry = jsonschema_rs.Registry(
        [(load_json(path)["$id"], load_json(path)) for path in SCHEMA_FILES]
    )
    compiled = {
        key: jsonschema_rs.validator_for(
            load_json(SCHEMAS_DIR / f"{key}.request.schema.json"), registry=registry
        )
        for key in KEYS_WITH_SCHEMAS
    }
    checked = 0
    for _, key, case in CASES:
        if "request" not in case or key not in compiled:
            continue
        requests = case["request"] if case.get("batch") else [case["request"]]
        for request in requests:
            fast_ok = compiled[key].is_valid(request)
            assert fast_ok == request_validator(key).is_valid(request), case["description"]
            checked += 1
    assert checked > 0
