"""The one-call cross-check's interpreted entry (`daqp_native.solve_and_cross_check`, the
source numba compiles; it runs with numba off too): its verdicts against the two steps apart
(the request kernel, then the gathered cross-check `cross_check_closed_forms`), request by
request, and against tolerances no answer meets.

`tests/solvers/test_solve_and_cross_check.py` checks the compiled entry and its bits; this
file keeps the verdict rule (`program_rows.equality_batch_decisions`) in the fast subset
wherever numba is off.
"""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.allocation import cross_check_closed_forms
from allocsvc.kernels import program_rows
from allocsvc.kernels import request_rows as rows
from allocsvc.kernels import requests as request_kernel
from allocsvc.kernels.programs import equality_batch_layout
from allocsvc.solvers import daqp_native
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
