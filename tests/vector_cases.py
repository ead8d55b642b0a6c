"""The shared vectors of `schemas/vectors/` as pytest cases, with the one matching rule.

The rule (schemas/vectors.schema.json, the same in every language): numbers match within the
case's absolute tolerance; arrays match element-wise with equal length; objects match over the
expected keys only; strings, booleans and null match exactly.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

VECTOR_DIR = Path(__file__).resolve().parents[1] / "schemas" / "vectors"
DEFAULT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class VectorCase:
    """One case of a vector file."""

    file: str
    index: int
    key: str
    case: dict[str, Any]

    @property
    def payload(self) -> bytes:
        """The bytes to send: raw_payload verbatim, or the request as JSON."""
        if "raw_payload" in self.case:
            return str(self.case["raw_payload"]).encode()
        return json.dumps(self.case["request"]).encode()

    @property
    def tolerance(self) -> float:
        """Absolute tolerance for every number of the expected reply."""
        return float(self.case.get("tolerance", DEFAULT_TOLERANCE))

    @property
    def test_id(self) -> str:
        """A readable pytest id."""
        return f"{self.file}[{self.index}]"


def load_cases() -> list[VectorCase]:
    """Every case of every vector file, in file order."""
    cases = []
    for path in sorted(VECTOR_DIR.glob("*.json")):
        data = json.loads(path.read_text(encoding="utf-8"))
        for index, case in enumerate(data["cases"]):
            cases.append(VectorCase(path.stem, index, case.get("key", data["key"]), case))
    return cases


def vector_params() -> list[Any]:
    """`load_cases()` as pytest params with readable ids."""
    return [pytest.param(case, id=case.test_id) for case in load_cases()]


def assert_matches(expected: Any, actual: Any, tolerance: float, path: str = "") -> None:
    """Assert that `actual` matches `expected` under the vector rule; name the path if not."""
    where = path or "/"
    if isinstance(expected, bool) or expected is None or isinstance(expected, str):
        assert actual == expected, f"{where}: expected {expected!r}, got {actual!r}"
    elif isinstance(expected, (int, float)):
        assert isinstance(actual, (int, float)) and not isinstance(actual, bool), (
            f"{where}: expected a number {expected!r}, got {actual!r}"
        )
        assert abs(actual - expected) <= tolerance, (
            f"{where}: expected {expected!r} ± {tolerance:g}, got {actual!r}"
        )
    elif isinstance(expected, list):
        assert isinstance(actual, list), f"{where}: expected an array, got {actual!r}"
        assert len(actual) == len(expected), (
            f"{where}: expected {len(expected)} items, got {len(actual)}"
        )
        for i, (e, a) in enumerate(zip(expected, actual, strict=True)):
            assert_matches(e, a, tolerance, f"{path}/{i}")
    elif isinstance(expected, dict):
        assert isinstance(actual, dict), f"{where}: expected an object, got {actual!r}"
        for key, value in expected.items():
            assert key in actual, f"{where}: missing key {key!r} in {sorted(actual)}"
            assert_matches(value, actual[key], tolerance, f"{path}/{key}")
    else:  # pragma: no cover — JSON has no other types
        raise AssertionError(f"{where}: unexpected expected value {expected!r}")


def check_outcome(case: VectorCase, ok: bool, body: Any) -> None:
    """Check one answer (ok = not a whole-query error) against the case's expectation."""
    expect = case.case["expect"]
    if "error" in expect:
        assert not ok, f"expected error {expect['error']}, got a reply: {body!r}"
        assert body["error"]["code"] == expect["error"], body
    else:
        assert ok, f"expected a reply, got error {body!r}"
        assert_matches(expect["reply"], body, case.tolerance)
