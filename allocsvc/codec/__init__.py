"""The one codec between JSON and the core's types, validated against `schemas/`.

Data flows one way: bytes → `parse_json` → schema validation (compiled once) → semantic checks
and conversion to core types → core/solvers → `encode_*` → bytes. Columnar arrays (``.npz``)
have their own module, `npz`, which needs numpy only.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "dump_json": "json_io",
    "parse_json": "json_io",
    "schema_directory": "schemas",
    "validator": "schemas",
}
"""Re-exports, loaded on first use (PEP 562): the columnar CLI imports `npz` alone and so does
not pay for orjson and jsonschema-rs at process start — `allocsvc.cli.columnar`."""


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)


__all__ = ["dump_json", "parse_json", "schema_directory", "validator"]
