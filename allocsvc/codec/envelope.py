"""What every request and reply shares: ``id``, ``schema_version``, version checks."""

from __future__ import annotations

from typing import Any

from ..errors import InvalidRequest, UnsupportedVersion

SCHEMA_VERSION = 1
"""The wire-contract version this code speaks."""


def check_envelope(request: Any) -> None:
    """Refuse a non-object request and a newer ``schema_version`` before anything else.

    The version is checked before schema validation: a v2 request may use fields v1 does not
    know, and "unsupported_version" is the honest answer to it, not "unknown field".
    """
    if not isinstance(request, dict):
        raise InvalidRequest("a request must be a JSON object", "")
    version = request.get("schema_version", SCHEMA_VERSION)
    if isinstance(version, int) and not isinstance(version, bool) and version > SCHEMA_VERSION:
        raise UnsupportedVersion(
            f"schema_version {version} is newer than this service knows ({SCHEMA_VERSION})",
            "/schema_version",
        )


def request_id(request: Any) -> Any:
    """The request's ``id`` if it is a string or an integer JSON can carry back (64 bits),
    else None (it is never guessed)."""
    if isinstance(request, dict):
        value = request.get("id")
        if isinstance(value, str):
            return value
        if isinstance(value, int) and not isinstance(value, bool) and _ID_MIN <= value <= _ID_MAX:
            return value
    return None


_ID_MIN, _ID_MAX = -(2**63), 2**64 - 1
"""The integers the reply encoder writes (orjson: signed or unsigned 64-bit)."""


def envelope(request: dict[str, Any]) -> dict[str, Any]:
    """The first fields of every reply: ``id`` (when given) and ``schema_version``."""
    rid = request_id(request)
    if rid is None:
        return {"schema_version": SCHEMA_VERSION}
    return {"id": rid, "schema_version": SCHEMA_VERSION}
