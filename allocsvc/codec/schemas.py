"""The JSON Schemas of `schemas/`, compiled once per process with fastjsonschema.

Cross-file references (``common.schema.json#/$defs/...``) resolve against the same directory.
"""

from __future__ import annotations

import functools
import json
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import fastjsonschema

from ..errors import InvalidRequest

SCHEMA_BASE_URI = "https://allocsvc.dev/schemas/"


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


def _resolve(uri: str) -> dict[str, Any]:
    name = uri.split("#", 1)[0].rsplit("/", 1)[-1]
    return load_schema(name)


@functools.cache
def _compiled(name: str) -> Callable[[Any], Any]:
    return fastjsonschema.compile(  # type: ignore[no-any-return]
        load_schema(name), handlers={"https": _resolve, "http": _resolve}
    )


_INDEX = re.compile(r"\[(\d+)\]")
_UNKNOWN = re.compile(r"must not contain \{'([^']*)'")


def _pointer(error: fastjsonschema.JsonSchemaValueException) -> str:
    """JSON Pointer of the failing field, with the unknown property's name appended if any."""
    parts = [str(p) for p in (error.path or [])[1:]]
    match = _UNKNOWN.search(error.message or "")
    if match:
        parts.append(match.group(1))
    elif error.rule == "required" and isinstance(error.value, dict):
        missing = [k for k in (error.rule_definition or []) if k not in error.value]
        if missing:
            parts.append(str(missing[0]))
    return "".join("/" + p.replace("~", "~0").replace("/", "~1") for p in parts)


def validator(name: str) -> Callable[[Any], None]:
    """A function that raises `InvalidRequest` (with a JSON Pointer) when data breaks `name`."""
    compiled = _compiled(name)

    def validate(data: Any) -> None:
        try:
            compiled(data)
        except fastjsonschema.JsonSchemaValueException as exc:
            message = _INDEX.sub(r"/\1", (exc.message or "invalid").replace("data", "request", 1))
            if exc.rule == "required" and isinstance(exc.value, dict):
                missing = [k for k in (exc.rule_definition or []) if k not in exc.value]
                message = f"missing required field(s): {', '.join(map(str, missing))}"
            raise InvalidRequest(message, _pointer(exc)) from None

    return validate
