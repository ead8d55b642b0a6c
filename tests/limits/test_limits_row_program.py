"""A limited request solved from its packed rows (`allocsvc.allocation.limits.row_program`).

Its reply is the reply `allocate` gives on the request's full `AllocationProblem` (the same
program, scaling, DAQP call and certificate: the wrenches, cost and residual to round-off —
the variable scale comes from the request kernel's closed form there, from D h here — and the
same active limits and warnings); compiled and interpreted give the same bits; and what the
route does not settle — an infeasible request, a named solver other than DAQP, a cross-check —
is answered by `allocate` as before.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from allocsvc.allocation import allocate
from allocsvc.allocation.limits import row_program
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.codec.solve import problem_of
from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.solvers import daqp_native

from ..random_problems import random_request

CONTEXT = OperationContext(single=True, cross_check_single=False)


def _rotation_of(quaternion: list[float]) -> np.ndarray:
    """R of a unit quaternion [x, y, z, w] (the wire's order)."""
    x, y, z, w = quaternion
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _binding(seed: int, frame: str = "grapple", squeeze: bool = False) -> dict:  # type: ignore[type-arg]
    """A random 2–4-arm request whose closed form breaks one box: the first arm's force along
    the bound frame's z held to 60 % of what the closed form asks (the others unbounded but
    for generous boxes), with inscribed pyramid friction on the last arm."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 5))
    request = random_request(rng, n, ("weight", "diagonal", "matrix")[seed % 3], "grapple")
    if squeeze:
        request["internal_wrench"] = (rng.normal(size=6 * n) * 0.1).tolist()
    problem, _ = problem_of(request)
    closed = allocate(problem).wrenches
    assert closed is not None
    force = np.asarray(closed[0][:3])
    if frame == "grapple":
        force = _rotation_of(request["arms"][0]["grapple"]["orientation"]).T @ force
    along = float(force[2])
    box = {"frame": frame, "force_max": [1e4, 1e4, 1e4], "force_min": [-1e4, -1e4, -1e4]}
    if along > 0:
        box["force_max"][2] = 0.6 * along
    else:
        box["force_min"][2] = 0.6 * along
    request["arms"][0]["limits"] = box
    for arm in request["arms"][1:]:
        arm["limits"] = {"torque_max": [1e3, 1e3, 1e3]}
    return request


def _reply(request: dict) -> dict:  # type: ignore[type-arg]
    outcome = handle_payload("solve", json.dumps(request).encode(), CONTEXT)
    assert outcome.ok, outcome.body[:300]
    return json.loads(outcome.body)  # type: ignore[no-any-return]


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("frame", ["grapple", "task"])
def test_a_reply_from_the_rows_is_the_reply_of_allocate(seed: int, frame: str) -> None:
    request = _binding(seed, frame, squeeze=seed % 2 == 1)
    reply = _reply(request)
    problem, options = problem_of(request)
    expected = allocate(problem, options)
    assert reply["status"] == expected.status
    assert reply["method"] == expected.method
    if expected.status != "optimal" or expected.method != "daqp":
        return  # allocate's other routes answer these requests (the codec took them there)
    wrenches = np.array([arm["force"] + arm["torque"] for arm in reply["arms"]])
    scale = max(float(np.abs(wrenches).max()), 1.0)
    np.testing.assert_allclose(wrenches, expected.wrenches, rtol=0.0, atol=1e-12 * scale)
    assert reply["cost"] == pytest.approx(expected.cost, rel=1e-12)
    assert reply["residual"] == pytest.approx(expected.residual, rel=1e-6, abs=1e-12)
    assert [tuple(arm["limits"]) for arm in reply["active_limits"]] == list(expected.active_limits)
    assert [w["code"] for w in reply["warnings"]] == [d.code for d in expected.diagnostics]


def test_the_row_route_answers_the_binding_requests() -> None:
    """Most seeds bind and are settled by the rows (not sent on to `allocate`)."""
    if not daqp_native.available():
        pytest.skip("DAQP's C API layout is not known for this daqp")
    calls = []
    original = row_program.settle_request_limits

    def counting(*arguments):  # type: ignore[no-untyped-def]
        settled = original(*arguments)
        calls.append(settled is not None and settled.verdict == row_program.ROWS_SOLVED)
        return settled

    import allocsvc.codec.solve as codec_solve

    codec_solve.settle_request_limits = counting  # type: ignore[assignment]
    try:
        for seed in range(8):
            _reply(_binding(seed, "task"))
    finally:
        codec_solve.settle_request_limits = original  # type: ignore[assignment]
    assert len(calls) >= 6 and sum(calls) >= 6


def test_what_the_rows_do_not_settle_goes_to_allocate() -> None:
    request = _binding(0, "task")
    for arm in request["arms"]:  # every arm's force along z within ±1 N: h is out of reach
        arm["limits"] = {
            "frame": "task",
            "force_max": [1e4, 1e4, 1.0],
            "force_min": [-1e4, -1e4, -1.0],
        }
    request["options"] = {"on_infeasible": "least_squares"}
    reply = _reply(request)
    problem, options = problem_of(request)
    expected = allocate(problem, options)
    assert reply["status"] == expected.status == "infeasible"
    assert reply["unallocated_wrench"] is not None
    named = _binding(1, "task")
    named["options"] = {"solver": "quadprog"}
    assert _reply(named)["method"] == "quadprog"


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")
def test_compiled_and_interpreted_row_solves_give_the_same_bits() -> None:
    if not daqp_native.available():
        pytest.skip("DAQP's C API layout is not known for this daqp")
    from allocsvc.codec.limits import decode_limit_rows
    from allocsvc.codec.solve import decode_request
    from allocsvc.kernels import request_rows
    from allocsvc.kernels.requests import solve_packed, warm_up

    warm_up()
    row_program.install()
    compiled = row_program._kernel()
    assert compiled is not row_program._kernels.interpreted["solve_limited_rows"]
    for seed in range(6):
        request = _binding(seed, "task", squeeze=seed % 2 == 0)
        _, load_row, arm_rows = decode_request(0, request, False, 16)
        loads = np.array([load_row], dtype=float)
        arms = np.array(arm_rows, dtype=float).reshape(-1, request_rows.ARM_FIELDS)
        arm_out, summary = solve_packed(loads, arms, np.array([0, arms.shape[0]]))
        constraints = decode_limit_rows(request["arms"], arm_out, summary[0]).build()
        outs = []
        for function in (compiled, row_program._kernels.interpreted["solve_limited_rows"]):
            settings, structs = row_program._daqp_words()
            phi, active, results = function(
                arms, arm_out, summary[0], bool(loads[0, request_rows.LOAD_HAS_INTERNAL]),
                constraints.arm_rows, constraints.g, constraints.row_arm,
                row_program._PARAMETERS, settings, structs,
            )  # fmt: skip
            assert results[row_program.RESULT_STATUS] == row_program.SOLVED
            count = int(results[row_program.RESULT_ACTIVE])
            outs.append((phi.tobytes(), active[:count].tolist(), results.tobytes()))
        assert outs[0] == outs[1]
