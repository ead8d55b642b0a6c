"""A compressed columnar archive is held to what its problems need before it is inflated.

Stored members are views of the payload; compressed ones are inflated whole by numpy, so a
payload of a few kilobytes could become gigabytes. `handle_columnar` (what the service runs
for every ``application/x-npz`` query) must refuse such an archive by the sizes in its zip
directory, and still answer a compressed archive of honest size exactly as the stored one.
"""

from __future__ import annotations

import ast
import io
import json

import numpy as np
import pytest

from allocsvc.codec.columnar import handle_columnar
from allocsvc.codec.npz import read_npz

from .test_columnar import columnar_batch

MAX_PROBLEMS = 1000
MAX_ARMS = 8


def _compressed(arrays: dict[str, np.ndarray]) -> bytes:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]
    return buffer.getvalue()


def _stored(arrays: dict[str, np.ndarray]) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)  # type: ignore[arg-type]
    return buffer.getvalue()


def _error(payload: bytes) -> dict[str, str]:
    outcome = handle_columnar("solve", payload, MAX_PROBLEMS, MAX_ARMS)
    assert not outcome.ok
    error: dict[str, str] = json.loads(bytes(outcome.body))["error"]
    return error


def test_a_compressed_archive_of_honest_size_is_answered_as_the_stored_one() -> None:
    arrays = columnar_batch(50)
    compressed = handle_columnar("solve", _compressed(arrays), MAX_PROBLEMS, MAX_ARMS)
    stored = handle_columnar("solve", _stored(arrays), MAX_PROBLEMS, MAX_ARMS)
    assert compressed.ok and stored.ok
    for name, array in read_npz(bytes(stored.body)).items():
        assert np.array_equal(read_npz(bytes(compressed.body))[name], array)


def test_a_member_that_inflates_beyond_its_problems_is_refused_before_inflating() -> None:
    """10 problems of 2 arms need (9·2 + 9)·10 entries; a com of 8 MB zeros deflates to a few
    kilobytes. Read first, it would be a shape error; the directory's sizes say too_large."""
    arrays = columnar_batch(10)
    arrays["com"] = np.zeros((1_000_000, 1))
    payload = _compressed(arrays)
    assert len(payload) < 100_000
    error = _error(payload)
    assert error["code"] == "too_large"
    assert "inflate" in error["message"]


def test_caps_and_names_are_checked_from_the_directory_and_the_header() -> None:
    error = _error(_compressed(columnar_batch(MAX_PROBLEMS + 1)))
    assert (error["code"], error["path"]) == ("too_large", "/grapple_positions")
    error = _error(_compressed(columnar_batch(5, n=MAX_ARMS + 1)))
    assert (error["code"], error["path"]) == ("too_large", "/grapple_positions")
    error = _error(_compressed({**columnar_batch(5), "extra": np.zeros(3)}))
    assert (error["code"], error["path"]) == ("invalid_request", "/extra")
    error = _error(_compressed({"com": np.zeros((5, 3)), "required_wrench": np.zeros((5, 6))}))
    assert (error["code"], error["path"]) == ("invalid_request", "/grapple_positions")


def test_the_caps_check_reads_the_header_without_ast(monkeypatch: pytest.MonkeyPatch) -> None:
    """`ast` is not safe on several threads (CPython 3.11 before 3.11.8), and the service checks
    payloads on several: the header of a compressed member is parsed by pattern."""

    def no_ast(text: str) -> None:
        raise AssertionError(f"ast.literal_eval({text!r}) in the caps check")

    payload = _compressed(columnar_batch(MAX_PROBLEMS + 1))
    monkeypatch.setattr(ast, "literal_eval", no_ast)
    error = _error(payload)
    assert (error["code"], error["path"]) == ("too_large", "/grapple_positions")
