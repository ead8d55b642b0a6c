"""The shared vectors over HTTP, through zenohd's REST plugin.

``python3 -m tests.clients.http_vectors URL``, URL the plugin's base (``http://127.0.0.1:8000``).
Each case is a ``GET URL/<prefix>/<key>`` with the payload as body; the plugin answers a JSON array
of ``{key, value, encoding, timestamp}``, one entry per Zenoh reply, where an error reply is the
entry keyed ``"ERROR"`` (its value is the service's ``{"error": {...}}``). Prints FAIL lines, then
``http: N passed, M failed``; exit 0 only if none failed.
"""

from __future__ import annotations

import json
import sys
import urllib.request
from typing import Any

from tests.vector_cases import VectorCase, check_outcome, load_cases


def rest_get(base: str, key: str, payload: bytes, timeout: float = 30.0) -> list[dict[str, Any]]:
    """GET base/key with `payload` as body; the plugin's JSON array."""
    request = urllib.request.Request(
        f"{base.rstrip('/')}/{key}",
        data=payload,
        method="GET",
        headers={"Content-Type": "application/json", "Accept": "application/json"},
    )
    with urllib.request.urlopen(request, timeout=timeout) as response:
        entries = json.loads(response.read())
    assert isinstance(entries, list), f"not a JSON array: {entries!r}"
    return entries


def unwrap(entries: list[dict[str, Any]]) -> tuple[bool, Any]:
    """(ok, body) of the first entry: a reply's value, or an ERROR entry's error JSON."""
    if not entries:
        raise LookupError("no reply: no allocsvc instance answered")
    first = entries[0]
    return first["key"] != "ERROR", first["value"]


def run(base: str, prefix: str = "allocsvc") -> tuple[int, int, int, list[str]]:
    """(passed, failed, skipped, failure lines) of every vector case."""
    ok, info = unwrap(rest_get(base, f"{prefix}/info", b"{}"))
    served = set(info["keys"]) if ok else None
    passed = failed = skipped = 0
    failures = []
    case: VectorCase
    for case in load_cases():
        key = f"{prefix}/{case.key}"
        if served is not None and key not in served:
            skipped += 1
            continue
        try:
            check_outcome(case, *unwrap(rest_get(base, key, case.payload)))
            passed += 1
        except (AssertionError, LookupError, OSError, KeyError, ValueError) as exc:
            failed += 1
            reason = " ".join(str(exc).split())[:300]
            failures.append(f"FAIL {case.test_id} {case.case['description']}: {reason}")
    return passed, failed, skipped, failures


def main(argv: list[str]) -> int:
    """Print the failures and the closing line; 0 if none failed."""
    if len(argv) < 2:
        print("usage: python3 -m tests.clients.http_vectors http://127.0.0.1:8000", file=sys.stderr)
        return 2
    passed, failed, skipped, failures = run(argv[1], argv[2] if len(argv) > 2 else "allocsvc")
    for line in failures:
        print(line)
    print(f"http: {passed} passed, {failed} failed" + (f", {skipped} skipped" if skipped else ""))
    return 0 if failed == 0 and passed > 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
