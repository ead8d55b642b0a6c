"""The one codec between JSON and the core's types, validated against `schemas/`.

Data flows one way: bytes → `parse_json` → schema validation (compiled once) → semantic checks
and conversion to core types → core/solvers → `encode_*` → bytes.
"""

from .json_io import dump_json, parse_json
from .schemas import schema_directory, validator

__all__ = ["dump_json", "parse_json", "schema_directory", "validator"]
