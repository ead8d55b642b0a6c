"""The shared vectors, run in-process through the same dispatcher the service and CLI use."""

from __future__ import annotations

import json

import pytest

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OPERATIONS, OperationContext

from .vector_cases import VectorCase, check_outcome, load_cases, vector_params

SERVICE_CONTEXT = OperationContext(single=True, cross_check_single=True)


def test_there_are_vectors_for_every_basic_key() -> None:
    keys = {case.key for case in load_cases()}
    assert {"solve", "decompose"} <= keys


@pytest.mark.parametrize("case", vector_params())
def test_vector(case: VectorCase) -> None:
    assert case.key in OPERATIONS, f"vector for unknown operation {case.key!r}"
    outcome = handle_payload(case.key, case.payload, SERVICE_CONTEXT)
    check_outcome(case, outcome.ok, json.loads(outcome.body))
