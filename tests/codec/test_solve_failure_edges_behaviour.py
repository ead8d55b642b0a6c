"""Solve requests on a machine without solvers, and an unexpected failure inside the solve path.

The oracles: the error each request must get by docs/design.md §4 (its code, message and
pointer; ``internal`` names only the exception's class) and the service log, which names the
operation and keeps the traceback.
"""

from __future__ import annotations

import json
import logging
from typing import Any

import pytest

from allocsvc.codec import solve as codec_solve
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.solvers import SOLVERS
from tests.robots.scenes import two_ur5_box

PLAIN: dict[str, Any] = {
    "required_wrench": {"force": [0.0, 0.0, 20.0], "torque": [0.0, 1.0, 0.0]},
    "load": {},
    "arms": [
        {"name": "a", "grapple": {"position": [0.3, 0.0, 0.0]}},
        {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.0]}},
    ],
    "options": {"cross_check": True},
}
NO_SOLVER = {
    "code": "invalid_request",
    "message": "no solver is installed for the cross-check",
    "path": "/options/cross_check",
}


def test_cross_checked_requests_without_any_solver_each_get_the_missing_solver_error(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A batch of closed forms that ask for the default cross-check, no solver installed: the
    gathered cross-check cannot run, and each request gets the error, at its own index; a
    request without a cross-check in the same batch is still answered."""
    for name in list(SOLVERS):
        monkeypatch.delitem(SOLVERS, name)
    unchecked = dict(PLAIN, options={"cross_check": False})
    payload = json.dumps([PLAIN, dict(PLAIN, id=7), unchecked]).encode()
    outcome = handle_payload("solve", payload, OperationContext())
    assert outcome.ok and outcome.failed_items == 2
    first, second, third = json.loads(outcome.body)
    assert first == {"error": dict(NO_SOLVER, index=0)}
    assert second == {"error": dict(NO_SOLVER, index=1)}
    assert third["status"] == "optimal" and "cross_check" not in third
    lone = handle_payload("solve", json.dumps(PLAIN).encode(), OperationContext())
    assert not lone.ok and json.loads(lone.body) == {"error": NO_SOLVER}


def test_an_unexpected_failure_in_the_solve_path_is_internal_and_logged(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """The robot codec failing to load (a stand-in that raises) fails the robot request alone:
    ``internal`` with the exception's class, the log naming the solve and keeping the
    traceback; the plain request beside it is answered."""

    def missing() -> Any:
        raise ImportError("no robot codec here")

    monkeypatch.setattr(codec_solve, "_robot_codec", missing)
    plain = dict(PLAIN, options={"cross_check": False})
    with caplog.at_level(logging.ERROR, logger="allocsvc"):
        outcome = handle_payload("solve", json.dumps([two_ur5_box(), plain]).encode(),
                                 OperationContext())  # fmt: skip
    robot, answered = json.loads(outcome.body)
    assert robot == {
        "error": {
            "code": "internal",
            "message": "internal error (ImportError); see the service log",
            "index": 0,
        }
    }
    assert answered["status"] == "optimal"
    assert [record.getMessage() for record in caplog.records] == ["internal error in solve"]
    assert caplog.records[0].exc_info is not None
