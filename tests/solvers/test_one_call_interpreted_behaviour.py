"""The one-call cross-check's interpreted entry (`daqp_native.solve_and_cross_check`, the
source numba compiles; it runs with numba off too): its verdicts against the two steps apart
(the request kernel, then the gathered cross-check `cross_check_closed_forms`), request by
request, and against tolerances no answer meets.

`tests/solvers/test_solve_and_cross_check.py` checks the compiled entry and its bits; this
file keeps the verdict rule (`program_rows.equality_batch_decisions`) and the route around the
one call (`solve_and_cross_check_closed_forms`, `solve_requests_cross_checked`,
`DaqpBackend.solve_and_cross_check`, served here by the interpreted entry) in the fast subset
wherever numba is off.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest

from allocsvc import solvers
from allocsvc.allocation import cross_check_closed_forms, solve_and_cross_check_closed_forms
from allocsvc.kernels import program_rows
from allocsvc.kernels import request_rows as rows
from allocsvc.kernels import requests as request_kernel
from allocsvc.kernels.programs import equality_batch_layout
from allocsvc.solvers import daqp_, daqp_native
from allocsvc.solvers.daqp_ import _native_buffers
from allocsvc.solvers.quadratic_program import EqualityBatch
from allocsvc.tolerances import certificate_tolerance, cross_check_tolerance

from .test_solve_and_cross_check import _packed, _requests

pytestmark = pytest.mark.skipif(not daqp_native.available(), reason="DAQP's C API not usable")


def _one_call(
    seed: int, count: int, certificate: float, relative: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
    requests = _requests(seed, count)
    loads, arms, starts = _packed(requests)
    positions = np.arange(count, dtype=np.int64)
    layout, work = equality_batch_layout([6 * len(r["arms"]) for r in requests])
    settings, native = _native_buffers()
    arm_out = np.zeros((arms.shape[0], rows.ARM_OUT_FIELDS))
    summary = np.zeros((loads.shape[0], rows.OUT_FIELDS))
    verdicts = np.full((count, program_rows.VERDICTS), -1.0)
    ran = daqp_native.kernel("solve_and_cross_check", compiled=False)(
        loads, arms, starts, request_kernel.PARAMETERS, arm_out, summary, positions, layout,
        work, settings, native, certificate, relative, verdicts,
    )  # fmt: skip
    return loads, arms, starts, arm_out, summary, verdicts, bool(ran)


@pytest.mark.parametrize("seed", [3, 17])
def test_the_interpreted_one_call_decides_as_the_two_steps_apart(seed: int) -> None:
    """Five requests of 1–4 arms: every one decided, its difference, bound and agreement those
    of `cross_check_closed_forms` on the request kernel's own outputs."""
    certificate, relative = certificate_tolerance("daqp"), cross_check_tolerance("daqp")
    loads, arms, starts, arm_out, summary, verdicts, ran = _one_call(seed, 5, certificate, relative)
    assert ran
    expected_out, expected_summary = request_kernel.solve_packed(
        loads, arms, starts, compiled=False
    )
    assert arm_out.tobytes() == expected_out.tobytes()
    assert summary.tobytes() == expected_summary.tobytes()
    positions = np.arange(5, dtype=np.int64)
    checks = cross_check_closed_forms(
        EqualityBatch(loads, arms, expected_out, expected_summary, starts, positions), "daqp"
    )
    for r, (check, status) in enumerate(checks):
        assert status == "optimal"
        assert verdicts[r, program_rows.VERDICT_DECIDED] == 1.0
        assert verdicts[r, program_rows.VERDICT_DIFFERENCE] == check.max_abs_diff
        assert verdicts[r, program_rows.VERDICT_BOUND] == check.tolerance
        assert verdicts[r, program_rows.VERDICT_AGREES] == (1.0 if check.agrees else 0.0)
        size = float(np.abs(expected_out[starts[r] : starts[r + 1], :6]).max())
        assert check.tolerance == relative * (size if size > 0.0 else 1.0)
    differences = verdicts[:, program_rows.VERDICT_DIFFERENCE]
    assert len(set(differences.tolist())) == 5, "each request's own difference"


def test_no_certificate_holds_at_a_tolerance_of_zero() -> None:
    """A certificate tolerance of 0: DAQP's answers are right to round-off, not exactly, so no
    request is decided; the caller's general route says why."""
    *_, verdicts, ran = _one_call(29, 4, 0.0, cross_check_tolerance("daqp"))
    assert ran
    assert (verdicts[:, program_rows.VERDICT_DECIDED] == 0.0).all()


def test_no_answer_agrees_within_a_cross_check_tolerance_of_zero() -> None:
    """A relative cross-check tolerance of 0 with the certificate's own: every request is
    decided, none agrees (no re-solve equals the closed form to every bit), each bound is 0."""
    *_, verdicts, ran = _one_call(31, 4, certificate_tolerance("daqp"), 0.0)
    assert ran
    assert (verdicts[:, program_rows.VERDICT_DECIDED] == 1.0).all()
    assert (verdicts[:, program_rows.VERDICT_BOUND] == 0.0).all()
    assert (verdicts[:, program_rows.VERDICT_AGREES] == 0.0).all()
    assert (verdicts[:, program_rows.VERDICT_DIFFERENCE] > 0.0).all()


@pytest.fixture
def interpreted_one_call(monkeypatch: pytest.MonkeyPatch) -> None:
    """DAQP's one call served by its interpreted entry (the same source and bits as the
    compiled one, `test_solve_and_cross_check.py`), so the route around it runs with numba
    off too; and a DAQP backend object of its own, so its route is looked up afresh (the
    route of the registry's object may have been looked up before)."""
    monkeypatch.setattr(
        daqp_,
        "_solve_and_cross_check",
        [daqp_native.kernel("solve_and_cross_check", compiled=False)],
    )
    monkeypatch.setitem(solvers.SOLVERS, "daqp", daqp_.DaqpBackend())


def _apart(
    loads: np.ndarray, arms: np.ndarray, starts: np.ndarray, positions: list[int]
) -> tuple[np.ndarray, np.ndarray, list[Any]]:
    arm_out, summary = request_kernel.solve_packed(loads, arms, starts, compiled=False)
    batch = EqualityBatch(
        loads, arms, arm_out, summary, starts, np.array(positions, dtype=np.int64)
    )
    return arm_out, summary, cross_check_closed_forms(batch)


@pytest.mark.usefixtures("interpreted_one_call")
def test_the_one_call_route_answers_as_the_two_steps_apart() -> None:
    """Seven requests, four of them cross-checked in the one call: the kernel's outputs and
    each cross-check (solver, difference, tolerance, agreement, status) those of the two steps
    apart, to the bit."""
    requests = _requests(23, 7)
    loads, arms, starts = _packed(requests)
    positions = [0, 2, 3, 6]
    variables = [6 * len(requests[k]["arms"]) for k in positions]
    run = solve_and_cross_check_closed_forms(loads, arms, starts, positions, variables)
    assert run is not None
    arm_out, summary, checks = run
    expected_out, expected_summary, expected_checks = _apart(loads, arms, starts, positions)
    assert arm_out.tobytes() == expected_out.tobytes()
    assert summary.tobytes() == expected_summary.tobytes()
    assert sorted(checks) == positions
    for position, expected in zip(positions, expected_checks, strict=True):
        assert checks[position] == expected
        assert expected[0].solver == "daqp" and expected[1] == "optimal"


@pytest.mark.usefixtures("interpreted_one_call")
def test_a_lone_request_through_the_one_call_route_twice() -> None:
    """One request, twice (the second run reuses this thread's buffers), in a thread that has
    never cross-checked (its buffers made there) and here: the two steps' answer each time."""
    (request,) = _requests(5, 1)
    loads, arms, starts = _packed([request])
    expected_out, expected_summary, expected_checks = _apart(loads, arms, starts, [0])
    runs: list[Any] = []

    def twice() -> None:
        for _ in range(2):
            runs.append(
                solve_and_cross_check_closed_forms(
                    loads, arms, starts, [0], [6 * len(request["arms"])]
                )
            )

    thread = threading.Thread(target=twice)
    thread.start()
    thread.join()
    twice()
    assert len(runs) == 4
    for run in runs:
        assert run is not None
        assert run[0].tobytes() == expected_out.tobytes()
        assert run[1].tobytes() == expected_summary.tobytes()
        assert run[2] == {0: expected_checks[0]}


@pytest.mark.usefixtures("interpreted_one_call")
def test_a_refused_request_in_the_one_call_route_leaves_the_cross_checks_to_the_caller() -> None:
    requests = _requests(7, 3)
    requests[1]["load"].setdefault("pose", {})["orientation"] = [0.0, 0.0, 0.0, 2.0]
    loads, arms, starts = _packed(requests)
    run = solve_and_cross_check_closed_forms(
        loads, arms, starts, [0, 1, 2], [6 * len(r["arms"]) for r in requests]
    )
    assert run is not None
    arm_out, summary, checks = run
    assert checks == {}
    assert summary[1, rows.OUT_STATUS] == rows.LOAD_QUATERNION_NOT_UNIT
    expected_out, expected_summary = request_kernel.solve_packed(
        loads, arms, starts, compiled=False
    )
    for k in (0, 2):
        assert summary[k].tobytes() == expected_summary[k].tobytes()
        first, last = starts[k], starts[k + 1]
        assert arm_out[first:last].tobytes() == expected_out[first:last].tobytes()


@pytest.mark.usefixtures("interpreted_one_call")
@pytest.mark.parametrize("seed", [5, 6, 8])
def test_a_lone_request_s_prepared_call_answers_as_the_two_steps_apart(seed: int) -> None:
    """`solve_and_cross_check_lone` (the call prepared once per thread and arm count) on
    requests of 1–4 arms, each twice (the second reuses the prepared call and its buffers):
    the kernel's outputs and the check those of the two steps apart, to the bit."""
    from allocsvc.allocation import solve_and_cross_check_lone

    (request,) = _requests(seed, 1)
    loads, arms, starts = _packed([request])
    expected_out, expected_summary, expected_checks = _apart(loads, arms, starts, [0])
    for _ in range(2):
        run = solve_and_cross_check_lone(loads, arms)
        assert run is not None
        arm_out, summary, check = run
        assert arm_out.tobytes() == expected_out.tobytes()
        assert summary.tobytes() == expected_summary.tobytes()
        assert check == expected_checks[0]


@pytest.mark.usefixtures("interpreted_one_call")
def test_an_answer_smaller_than_one_is_cross_checked_relative_to_its_own_size() -> None:
    """Requests scaled down so that max|φ| < 1 N: the cross-check's tolerance is the relative
    tolerance times max|φ| (no floor at 1), in the one call and in the two steps apart."""
    requests = _requests(13, 3)
    for request in requests:
        request["load"]["mass"] *= 1e-4
        request["load"]["inertia"] = (np.asarray(request["load"]["inertia"]) * 1e-4).tolist()
        for part in ("force", "torque"):
            request["task_wrench"][part] = [v * 1e-4 for v in request["task_wrench"][part]]
        request.pop("internal_wrench", None)
    loads, arms, starts = _packed(requests)
    positions = [0, 1, 2]
    run = solve_and_cross_check_closed_forms(
        loads, arms, starts, positions, [6 * len(r["arms"]) for r in requests]
    )
    assert run is not None
    arm_out, _, checks = run
    _, _, apart = _apart(loads, arms, starts, positions)
    relative = cross_check_tolerance("daqp")
    for k in positions:
        size = float(np.abs(arm_out[starts[k] : starts[k + 1], :6]).max())
        assert 0.0 < size < 1.0
        assert checks[k][0].tolerance == apart[k][0].tolerance == relative * size
