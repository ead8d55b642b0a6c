"""JSON bytes in and out (orjson: ≈ 3× faster than the stdlib, and strict about NaN/Infinity)."""

from __future__ import annotations

from typing import Any

import orjson

from ..errors import InvalidJson


def parse_json(payload: bytes | str) -> Any:
    """Parse a JSON payload.

    Raises
    ------
    InvalidJson
        If it is not JSON (NaN, Infinity and numbers that overflow a double are not JSON).
    """
    try:
        return orjson.loads(payload)
    except orjson.JSONDecodeError as exc:
        raise InvalidJson(f"payload is not valid JSON: {exc}") from None


def dump_json(value: Any) -> bytes:
    """Serialise a reply; numpy arrays and scalars are accepted, NaN becomes null."""
    return orjson.dumps(value, option=orjson.OPT_SERIALIZE_NUMPY)
