"""The JSON Schemas of `schemas/`, compiled once per process with jsonschema-rs.

Cross-file references (``common.schema.json#/$defs/...``) resolve through a registry of every
schema file in the same directory, by their ``$id``. jsonschema-rs (a Rust validator over the
parsed Python objects) checks a typical solve request many times faster than fastjsonschema's
generated Python did (whose ``oneOf`` tried each branch with exceptions; figures in
docs/performance.md): the schema stays the one definition of a valid request, at a price the
hot path can pay.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jsonschema_rs
import orjson

from ..errors import InvalidRequest

SCHEMA_BASE_URI = "https://allocsvc.dev/schemas/"

MAX_MESSAGE_CHARS = 300
"""Error messages are cut to this length (a message quotes the offending value)."""


@functools.cache
def schema_directory() -> Path:
    """Where the schema files are: packaged beside the code, or the repository's `schemas/`."""
    packaged = Path(__file__).resolve().parent.parent / "_schemas"
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parents[2] / "schemas"


@functools.cache
def load_schema(name: str) -> dict[str, Any]:
    """The parsed schema file `name` (e.g. ``solve.request.schema.json``)."""
    with open(schema_directory() / name, encoding="utf-8") as handle:
        loaded: dict[str, Any] = json.load(handle)
    return loaded


@functools.cache
def _registry() -> Any:
    names = sorted(p.name for p in schema_directory().glob("*.schema.json"))
    return jsonschema_rs.Registry(
        [
            (load_schema(name).get("$id", SCHEMA_BASE_URI + name), load_schema(name))
            for name in names
        ]
    )


@functools.cache
def compiled(name: str) -> Any:
    """The compiled jsonschema-rs validator of schema file `name`."""
    return jsonschema_rs.validator_for(load_schema(name), registry=_registry())


def _escape(part: object) -> str:
    return str(part).replace("~", "~0").replace("/", "~1")


def _pointer(path: Any) -> str:
    return "".join("/" + _escape(part) for part in path)


def _most_specific(error: Any) -> Any:
    """For a failed ``oneOf``/``anyOf``, the branch error that got deepest into the value.

    A cost ``{"diagonal": [1, 2]}`` fails every branch; the useful one is "diagonal has too
    few items" at ``/cost/diagonal``, not "matrix is required" at ``/cost``.
    """
    while isinstance(
        error.kind,
        (jsonschema_rs.ValidationErrorKind.OneOfNotValid, jsonschema_rs.ValidationErrorKind.AnyOf),
    ):
        branches = [branch for branch in error.kind.context if branch]
        if not branches:
            return error
        candidates = [min(branch, key=lambda e: -len(e.instance_path)) for branch in branches]
        deepest = max(candidates, key=lambda e: len(e.instance_path))
        if len(deepest.instance_path) <= len(error.instance_path):
            return error
        error = deepest
    return error


def _value_at(data: Any, path: Any) -> Any:
    """The value at `path` (keys and indices) in `data`; None where the path leads nowhere."""
    for part in path:
        try:
            data = data[part]
        except (KeyError, IndexError, TypeError):
            return None
    return data


def to_invalid_request(error: Any, data: Any = None) -> InvalidRequest:
    """A jsonschema-rs `ValidationError` as `InvalidRequest`, its JSON Pointer to the field.

    An unknown property's pointer names that property, a missing one's the property itself,
    so a client sees ``/arms/0/colour`` or ``/load/mass``, not just the enclosing object.
    `data` is the validated value as the caller gave it: a library caller's ``inf`` or ``NaN``
    reaches the validator as JSON's ``null`` (JSON has no such numbers), so the message
    names the value given instead of a null the caller never wrote.
    """
    error = _most_specific(error)
    kind = error.kind
    path = list(error.instance_path)
    message = error.message
    given = None if data is None else _value_at(data, path)
    if isinstance(kind, jsonschema_rs.ValidationErrorKind.AdditionalProperties):
        unexpected = list(kind.unexpected)
        if unexpected:
            path.append(unexpected[0])
            message = f"unknown field(s): {', '.join(map(str, unexpected))}"
    elif isinstance(kind, jsonschema_rs.ValidationErrorKind.Required):
        path.append(kind.property)
        message = f"missing required field(s): {kind.property}"
    elif isinstance(given, float) and not math.isfinite(given):
        message = f"{given} is not a finite number"
        message = f"{_pointer(path)}: {message}" if path else message
    elif path:
        message = f"{_pointer(path)}: {message}"
    if len(message) > MAX_MESSAGE_CHARS:  # the validator quotes the value, which may be huge
        message = message[: MAX_MESSAGE_CHARS - 1] + "…"
    return InvalidRequest(message, _pointer(path))


def as_json_data(data: Any) -> Any:
    """`data` after a JSON round trip (numpy scalars and arrays become numbers and lists).

    Raises
    ------
    InvalidRequest
        If `data` has no JSON form.
    """
    try:
        return orjson.loads(orjson.dumps(data, option=orjson.OPT_SERIALIZE_NUMPY))
    except (TypeError, orjson.JSONEncodeError) as exc:
        raise InvalidRequest(f"the request is not JSON data: {exc}", "") from None


def validator(name: str) -> Callable[[Any], None]:
    """A function that raises `InvalidRequest` (with a JSON Pointer) when data breaks `name`."""
    schema = compiled(name)
    is_valid = schema.is_valid

    def validate(data: Any) -> None:
        try:
            if is_valid(data):
                return
            error = next(iter(schema.iter_errors(data)))
        except ValueError:
            # Not plain JSON data: a library caller's numpy scalars (np.float64 subclasses float
            # but jsonschema-rs reads exact types). Judge the JSON the data would be sent as.
            sent = as_json_data(data)
            if is_valid(sent):
                return
            error = next(iter(schema.iter_errors(sent)))
        raise to_invalid_request(error, data)

    return validate
