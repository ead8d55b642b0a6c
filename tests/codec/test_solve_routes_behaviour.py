"""The routes of a solve request through the codec, as a caller sees each: the reply's fields
on every route, the cross-check taken in the request kernel's own call, a failure of that call,
and a deadline that runs out between the limits' solver stages.

Oracles: the scaled condition number of M = B C⁻¹ Bᵀ computed here from B and C; the same
request answered alone (`solve_items` on one item, cross-checked by the solver directly); a
solver stand-in only where a real one cannot be made to fail or to take time on demand.
"""

from __future__ import annotations

import copy
import logging
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from allocsvc.codec import solve as codec_solve
from allocsvc.codec.envelope import SCHEMA_VERSION, envelope
from allocsvc.codec.solve import problem_of, solve_items
from allocsvc.core.grasp import grasp_blocks
from allocsvc.errors import InvalidRequest, SolverFailed
from allocsvc.solvers import SOLVERS, QPSolution, QuadraticProgram, default_cross_check_solver

TORQUE_COST = 1e12
"""Each arm's torque cost: M's scaled condition number is then ≈ 3.9e10, past the 1e10 gate."""
POSITIONS = [[0.3, 0.1, 0.0], [-0.3, 0.0, 0.1]]
ILL: dict[str, Any] = {
    "id": "ill",
    "required_wrench": {"force": [0.0, 0.0, 20.0], "torque": [0.0, 0.0, 0.0]},
    "load": {},
    "arms": [
        {"name": name, "grapple": {"position": position},
         "cost": {"diagonal": [1.0, 1.0, 1.0, TORQUE_COST, TORQUE_COST, TORQUE_COST]}}
        for name, position in zip(("a", "b"), POSITIONS, strict=True)
    ],
}  # fmt: skip
BOUND = {"frame": "task", "force_max": [None, None, 4.0]}
"""Arm a may lift at most 4 N: the closed form's ≈ 10 N breaks it, and b can take the rest."""


def scaled_condition() -> float:
    """cond(S M S), S = diag(M)^-½, M = Σ B_i C_i⁻¹ B_iᵀ."""
    blocks = grasp_blocks(np.array(POSITIONS), np.zeros(3))
    c_inv = np.diag(1.0 / np.array([1.0, 1.0, 1.0, TORQUE_COST, TORQUE_COST, TORQUE_COST]))
    m = sum(block @ c_inv @ block.T for block in blocks)
    s = 1.0 / np.sqrt(np.diag(m))
    return float(np.linalg.cond(m * s[:, None] * s[None, :]))


def ill(limited: bool = False, **options: Any) -> dict[str, Any]:
    request = copy.deepcopy(ILL)
    if limited:
        request["arms"][0]["limits"] = copy.deepcopy(BOUND)
    if options:
        request["options"] = options
    return request


def answered(request: dict[str, Any], default_cross_check: bool = False) -> dict[str, Any]:
    [reply] = solve_items([request], default_cross_check, 16)
    assert isinstance(reply, dict), reply
    return reply


@pytest.mark.parametrize(
    ("limited", "options", "method"),
    [(False, {}, "closed_form"), (False, {"method": "qp", "solver": "daqp"}, "daqp"),
     (True, {}, "daqp"), (True, {"cross_check": True}, "daqp")],
    ids=["closed-form", "qp", "limits-rows", "limits-allocated"],
)  # fmt: skip
def test_an_ill_conditioned_answer_warns_on_every_route(
    limited: bool, options: dict[str, Any], method: str
) -> None:
    reply = answered(ill(limited, **options))
    assert (reply["id"], reply["status"], reply["method"]) == ("ill", "optimal", method)
    [warning] = reply["warnings"]
    assert sorted(warning) == ["code", "condition_number", "message"]
    assert warning["code"] == "ill_conditioned"
    assert warning["condition_number"] == pytest.approx(scaled_condition(), rel=1e-4)
    assert warning["message"].startswith(
        "M = B C^-1 B^T is ill-conditioned (scaled condition number 3.89e+10); relative residual "
    )
    forces = [arm["force"][2] for arm in reply["arms"]]
    assert sum(forces) == pytest.approx(20.0, rel=1e-9)
    if limited:
        assert forces[0] == pytest.approx(4.0, rel=1e-9)
        assert reply["active_limits"] == [
            {"name": "a", "limits": ["force_max.z"]},
            {"name": "b", "limits": []},
        ]


PLAIN: dict[str, Any] = {
    "required_wrench": {"force": [1.0, -2.0, 20.0], "torque": [0.5, 1.0, 0.0]},
    "load": {},
    "arms": [{"name": name, "grapple": {"position": position}}
             for name, position in zip(("a", "b"), POSITIONS, strict=True)],
}  # fmt: skip


def test_the_qp_route_returns_the_distribution_it_was_asked_for() -> None:
    reply = answered(
        dict(
            copy.deepcopy(PLAIN),
            options={"method": "qp", "solver": "daqp", "return_distribution": True},
        )
    )
    closed = answered(dict(copy.deepcopy(PLAIN), options={"return_distribution": True}))
    assert reply["method"] == "daqp" and closed["method"] == "closed_form"
    assert len(reply["distribution"]) == 12 and len(reply["distribution"][0]) == 6
    np.testing.assert_allclose(reply["distribution"], closed["distribution"], rtol=1e-12,
                               atol=1e-15)  # fmt: skip
    plain = answered(dict(copy.deepcopy(PLAIN), options={"method": "qp", "solver": "daqp"}))
    assert "distribution" not in plain


def _counting(monkeypatch: pytest.MonkeyPatch, name: str) -> list[int]:
    """Count the calls of codec.solve's `name` (the real function still answers)."""
    real = getattr(codec_solve, name)
    calls: list[int] = []

    def counted(*args: Any, **kwargs: Any) -> Any:
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(codec_solve, name, counted)
    return calls


@pytest.mark.parametrize("count", [1, 3])
def test_default_cross_checks_are_decided_for_the_whole_payload_at_once(
    count: int, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """Requests cross-checked by the default solver get their check from the request kernel's
    own call (where compiled) or the payload's group call, never one by one, and nothing
    fails on the way; each check is the one the solver named explicitly gives."""
    requests = [copy.deepcopy(PLAIN) for _ in range(count)]
    for index, request in enumerate(requests):
        request["required_wrench"]["force"][2] += index
    default = default_cross_check_solver()
    expected = [answered(dict(request, options={"cross_check_solver": default}), True)
                for request in requests]  # fmt: skip
    alone = _counting(monkeypatch, "cross_check_equality_program")
    with caplog.at_level(logging.WARNING, logger="allocsvc"):
        replies = solve_items(requests, True, 16)
    assert alone == []
    assert caplog.records == []
    assert replies == expected
    for reply in replies:
        assert isinstance(reply, dict) and reply["cross_check"]["agrees"] is True


@pytest.mark.parametrize("count", [1, 3])
def test_a_failure_of_the_one_call_is_logged_and_the_requests_still_cross_checked(
    count: int, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    requests = [copy.deepcopy(PLAIN) for _ in range(count)]
    expected = [answered(request, True) for request in requests]

    def broken(*args: Any, **kwargs: Any) -> Any:
        raise RuntimeError("the one call broke")

    monkeypatch.setattr(codec_solve, "solve_and_cross_check_lone", broken)
    monkeypatch.setattr(codec_solve, "solve_and_cross_check_closed_forms", broken)
    with caplog.at_level(logging.ERROR, logger="allocsvc"):
        replies = solve_items(requests, True, 16)
    assert replies == expected
    message = (
        "the one-call cross-check of a lone request failed"
        if count == 1
        else f"the one-call cross-check of {count} requests failed"
    )
    assert [record.getMessage() for record in caplog.records] == [message]


@pytest.mark.parametrize("count", [1, 3])
def test_when_the_payloads_cross_checks_fail_each_request_is_cross_checked_alone(
    count: int, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """The one call and the group call both fail: each failure is logged, and every request
    still gets the cross-check it asked for, by itself."""
    requests = [copy.deepcopy(PLAIN) for _ in range(count)]
    expected = [answered(request, True) for request in requests]

    def broken(*args: Any, **kwargs: Any) -> Any:
        raise RuntimeError("broke")

    for name in ("solve_and_cross_check_lone", "solve_and_cross_check_closed_forms",
                 "cross_check_closed_forms"):  # fmt: skip
        monkeypatch.setattr(codec_solve, name, broken)
    with caplog.at_level(logging.ERROR, logger="allocsvc"):
        replies = solve_items(requests, True, 16)
    assert replies == expected
    one_call = (
        "the one-call cross-check of a lone request failed"
        if count == 1
        else f"the one-call cross-check of {count} requests failed"
    )
    assert [record.getMessage() for record in caplog.records] == [
        one_call,
        f"the cross-check of a group of {count} requests failed",
    ]


@dataclass
class Slow:
    """DAQP after a pause (a solver that takes long), under a name of its own."""

    pause_s: float
    name: str = "slow"
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        time.sleep(self.pause_s)
        return QPSolution(self.name, None, False, "gave up after its pause", self.pause_s)


@pytest.mark.parametrize("cross_check", [False, True])
def test_a_deadline_that_runs_out_during_a_solver_stage_stops_the_next_stage(
    cross_check: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The first solver of the limits takes longer than the whole budget: the stage after it
    refuses to start, and the error names that stage (not the end of the solve)."""
    monkeypatch.setitem(SOLVERS, "slow", Slow(pause_s=0.8))
    request = ill(True, solver="slow", deadline_ms=400, cross_check=cross_check)
    [error] = solve_items([request], False, 16, time.monotonic())
    assert isinstance(error, SolverFailed), error
    assert error.path == "/options/deadline_ms"
    assert error.message.startswith(
        "deadline of 400 ms exceeded before certifying infeasibility ("
    ), error.message


def test_the_options_of_a_request_keep_their_defaults() -> None:
    _, options = problem_of(dict(copy.deepcopy(PLAIN), options={"strict": True}))
    assert (options.method, options.solver, options.cross_check, options.on_infeasible) == (
        "auto",
        None,
        False,
        "report",
    )
    assert options.strict and not options.return_distribution


def test_unknown_fields_are_all_named() -> None:
    [error] = solve_items([dict(copy.deepcopy(PLAIN), colour=1, flavour=2)], False, 16)
    assert isinstance(error, InvalidRequest)
    assert error.message == "unknown field(s): colour, flavour"


SURFACE = {
    "required_wrench": {"force": [6.0, 0.0, 20.0], "torque": [0.0, 0.0, 0.0]},
    "load": {},
    "arms": [
        {"name": "a", "grapple": {"position": [0.3, 0.0, 0.0]},
         "limits": {"friction": {"mu": 0.2, "model": "surface",
                                 "patch": {"half_length": 0.05, "half_width": 0.03}}}},
        {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.0]}},
    ],
}  # fmt: skip
"""Arm a on a surface contact with μ = 0.2: its closed-form share (3 N sideways on 10 N) slips,
so its pad's friction rows bind at |f_x| = μ f_z and b takes the rest of the sideways force."""


def test_a_binding_surface_pad_is_settled_by_the_rows_and_named(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    settled = _counting(monkeypatch, "settle_request_limits")
    reply = answered(copy.deepcopy(SURFACE))
    assert settled == [1]
    assert (reply["status"], reply["method"]) == ("optimal", "daqp")
    assert reply["active_limits"] == [
        {"name": "a", "limits": ["surface_friction"]},
        {"name": "b", "limits": []},
    ]
    a, b = (np.array(arm["force"]) for arm in reply["arms"])
    assert a[0] == pytest.approx(0.2 * a[2], rel=1e-9)
    np.testing.assert_allclose(a + b, [6.0, 0.0, 20.0], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    ("request_id", "expected"),
    [("x-1", {"id": "x-1", "schema_version": SCHEMA_VERSION}),
     (7, {"id": 7, "schema_version": SCHEMA_VERSION}),
     (2.5, {"schema_version": SCHEMA_VERSION}), (None, {"schema_version": SCHEMA_VERSION})],
)  # fmt: skip
def test_every_reply_starts_with_its_envelope(request_id: Any, expected: dict[str, Any]) -> None:
    """The id echoed when it is a string or an integer (else left out), and the schema's
    version always."""
    assert envelope({} if request_id is None else {"id": request_id}) == expected
    if request_id != 2.5:
        request = copy.deepcopy(PLAIN)
        if request_id is not None:
            request["id"] = request_id
        reply = answered(request)
        assert {key: reply[key] for key in expected} == expected
        assert ("id" in reply) is (request_id is not None)
