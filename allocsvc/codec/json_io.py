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
    """Serialise a reply; numpy arrays and scalars are accepted, NaN becomes null.

    A reply already written as JSON bytes (`allocsvc.codec.solve` writes its closed-form
    replies so) is returned as it is, and one inside a batch array is embedded as it is.
    """
    if isinstance(value, bytes):
        return value
    if isinstance(value, list):
        value = [orjson.Fragment(item) if isinstance(item, bytes) else item for item in value]
    return orjson.dumps(value, option=orjson.OPT_SERIALIZE_NUMPY)


def dump_numbers(numbers: list[float]) -> list[bytes]:
    """Each of `numbers` as the JSON text `dump_json` writes for it (``null`` for NaN and ±∞),
    written in one call."""
    return orjson.dumps(numbers, option=orjson.OPT_SERIALIZE_NUMPY)[1:-1].split(b",")
