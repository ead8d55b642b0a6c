"""The cross-check of a gathered group (`cross_check_batch`): the same verdict, to the bit, as
the cross-check of each request alone, from the same kernel run; compiled and interpreted batch
kernels alike; and a wrong closed form or an uncertified answer still fails, request by request.
"""

from __future__ import annotations

import functools
import json
from typing import Any

import numpy as np
import pytest

from allocsvc.codec import solve as solve_codec
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.kernels import programs
from allocsvc.kernels import request_rows as rows
from allocsvc.kernels import requests as request_kernel
from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.solvers import SOLVERS
from allocsvc.solvers.cross_check import CrossCheck, cross_check, cross_check_batch
from allocsvc.solvers.daqp_ import DaqpBackend
from allocsvc.solvers.quadratic_program import EqualityBatch

from ..random_problems import random_request


def _requests(seed: int, count: int) -> list[dict[str, Any]]:
    """Requests of 1–4 arms, every cost form and frame, some with an internal wrench."""
    rng = np.random.default_rng(seed)
    requests = []
    for index in range(count):
        n_arms = 1 + (seed + index) % 4
        request = random_request(
            rng,
            n_arms,
            ("diagonal", "matrix", "weight")[index % 3],
            ("task", "load", "grapple")[(seed + index) % 3],
        )
        if index % 2:
            request["internal_wrench"] = rng.normal(size=6 * n_arms).tolist()
        requests.append(request)
    return requests


def _run(requests: list[dict[str, Any]]) -> tuple[Any, np.ndarray]:
    """The request kernel's arrays of `requests` in one run, and its arm offsets."""
    load_rows, arm_rows, starts = [], [], [0]
    for request in requests:
        _, load_row, arm_row = solve_codec.decode_request(0, request, True, 64)
        load_rows.append(load_row)
        arm_rows += arm_row
        starts.append(starts[-1] + len(request["arms"]))
    loads = np.array(load_rows, dtype=float)
    arms = np.array(arm_rows, dtype=float).reshape(-1, rows.ARM_FIELDS)
    arm_start = np.array(starts, dtype=np.int64)
    arm_out, summary = request_kernel.solve_packed(loads, arms, arm_start)
    assert (summary[:, rows.OUT_STATUS] == rows.SOLVED).all()
    return solve_codec._Solved(loads, arms, arm_out, summary), arm_start


def _batch(solved: Any, arm_start: np.ndarray, positions: list[int]) -> EqualityBatch:
    return EqualityBatch(
        solved.loads,
        solved.arms,
        solved.arm_out,
        solved.summary,
        arm_start,
        np.array(positions, dtype=np.int64),
    )


def _alone(solved: Any, arm_start: np.ndarray, position: int, solver: str = "daqp") -> CrossCheck:
    """`cross_check` of one request of `solved` by itself: its equality QP from the kernel's
    rows and its φ (the one-request route the batch must agree with)."""
    first, last = int(arm_start[position]), int(arm_start[position + 1])
    phi = solved.arm_out[first:last, rows.ARM_OUT_WRENCH : rows.ARM_OUT_WRENCH + 6]
    program = solve_codec.equality_program(solved, position, first, last)
    return cross_check(program, np.ascontiguousarray(phi).reshape(-1), solver)


@pytest.mark.parametrize("seed", range(4))
def test_the_batch_gives_each_request_its_own_cross_check(seed: int) -> None:
    """Every field of each request's check equals `cross_check` on that request's equality QP
    and φ alone (the one-request route, `solve_program` on its rows): same bits."""
    solved, arm_start = _run(_requests(seed, 7))
    positions = [0, 2, 3, 5, 6] if seed % 2 else list(range(7))
    checks = cross_check_batch(_batch(solved, arm_start, positions), "daqp")
    assert len(checks) == len(positions)
    for position, check in zip(positions, checks, strict=True):
        alone = _alone(solved, arm_start, position)
        assert check.agrees and alone.agrees
        assert check == alone


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")
def test_the_interpreted_batch_kernels_give_the_same_bits(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the compiled program kernels (numba missing or still loading): the same checks."""
    solved, arm_start = _run(_requests(11, 5))
    batch = _batch(solved, arm_start, list(range(5)))
    compiled = cross_check_batch(batch, "daqp")
    monkeypatch.setattr(
        "allocsvc.solvers.solve.kernel", functools.partial(programs.kernel, compiled=False)
    )
    interpreted = cross_check_batch(batch, "daqp")
    assert compiled == interpreted


def test_a_wrong_closed_form_fails_only_its_own_request() -> None:
    """One request's φ moved off its optimum: that request disagrees, the others agree."""
    solved, arm_start = _run(_requests(5, 4))
    first = int(arm_start[2])
    solved.arm_out[first, rows.ARM_OUT_WRENCH + 1] += 1e-6 * (
        1.0 + float(np.abs(solved.arm_out[:, rows.ARM_OUT_WRENCH : rows.ARM_OUT_WRENCH + 6]).max())
    )
    checks = cross_check_batch(_batch(solved, arm_start, [0, 1, 2, 3]), "daqp")
    assert [check.agrees for check in checks] == [True, True, False, True]
    assert checks[2].max_abs_diff > checks[2].tolerance


class _OffDaqp(DaqpBackend):
    """DAQP whose answers are feasible but moved off the optimum along the null space of A."""

    def solve_equalities(self, p: Any, q: Any, a: Any, b: Any, **keywords: Any) -> Any:
        x, y, status = super().solve_equalities(p, q, a, b, **keywords)
        assert x is not None
        return x + 1e-4 * np.linalg.svd(a)[2][-1], y, status


def test_an_uncertified_answer_is_no_agreement(monkeypatch: pytest.MonkeyPatch) -> None:
    """The certificate decides, not feasibility: every request of the batch disagrees, with no
    difference reported (nothing was found)."""
    solved, arm_start = _run(_requests(6, 3))
    monkeypatch.setitem(SOLVERS, "daqp", _OffDaqp())
    checks = cross_check_batch(_batch(solved, arm_start, [0, 1, 2]), "daqp")
    assert all(not check.agrees and np.isnan(check.max_abs_diff) for check in checks)


def test_a_batch_payload_gets_the_replies_of_its_requests_alone() -> None:
    """Cross-checked items of one payload (checked in one batch) reply as each would alone."""
    requests = _requests(9, 5)
    for request in requests:
        request["options"] = {"cross_check": True}
    context = OperationContext(single=True, cross_check_single=False)
    together = json.loads(handle_payload("solve", json.dumps(requests).encode(), context).body)
    alone = [
        json.loads(handle_payload("solve", json.dumps(request).encode(), context).body)
        for request in requests
    ]
    assert together == alone
    assert all(reply["cross_check"]["agrees"] for reply in together)
