"""JSON bytes in and out (orjson: ≈ 3× faster than the stdlib, and strict about NaN/Infinity)."""

from __future__ import annotations

from typing import Any

import orjson

from ..errors import InvalidJson, TooLarge


def parse_json(payload: bytes | str) -> Any:
    """Parse a JSON payload.

    Raises
    ------
    InvalidJson
        If it is not JSON (NaN, Infinity and numbers that overflow a double are not JSON).
    TooLarge
        If it nests deeper than the parser's limit (1024).
    """
    try:
        return orjson.loads(payload)
    except orjson.JSONDecodeError as exc:
        if "depth limit" in str(exc):
            # orjson ≥ 3.11 stops at 1024 levels, far beyond any request of the contract.
            raise TooLarge(f"payload nests too deeply: {exc}") from None
        raise InvalidJson(f"payload is not valid JSON: {exc}") from None


def dump_json(value: Any) -> bytes:
    """Serialise a reply; numpy arrays and scalars are accepted, NaN becomes null."""
    return orjson.dumps(value, option=orjson.OPT_SERIALIZE_NUMPY)
