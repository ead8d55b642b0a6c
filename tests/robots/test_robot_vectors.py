"""schemas/vectors/robots.json holds what the oracle gives for its own requests (the cases
themselves run with every other vector, in tests/test_vectors.py and in every client)."""

from __future__ import annotations

import json

from ..vector_cases import assert_matches
from .robot_vectors import VECTOR_FILE, vector_file


def test_the_robot_vectors_are_the_oracle_s() -> None:
    written = json.loads(VECTOR_FILE.read_text(encoding="utf-8"))
    assert_matches(vector_file(), written, 1e-9)
    assert_matches(written, vector_file(), 1e-9)
    lifts = [case for case in written["cases"] if "reply" in case["expect"]]
    ratios = [arm["effort_ratio"] for case in lifts for arm in case["expect"]["reply"]["arms"]]
    assert min(ratios) < 1.0 < max(ratios)  # one case within the limits, one beyond
