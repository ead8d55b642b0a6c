"""DAQP's answers judged at a certificate tolerance set between two of their own measures.

Each request's equality QP is solved to round-off: its stationarity (with DAQP's multipliers)
and its primal residual are both about 1e-16, not equal. At a tolerance between the two for
one request, its multipliers fit and its B·x = h residual does not, so that answer must not be
certified while the others are. The tolerance is DAQP's own table entry, set for the test, so
each route is seen to judge at the backend's tolerance: the one compiled call's verdict rule
(answered and finite and fitting and holding), the gathered cross-check's status (which names
the measures and the tolerance), on DAQP's native batch and on the route through its equality
solve, and the one-call route around it (which must not fall back to the default tolerance).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from allocsvc import solvers, tolerances
from allocsvc.allocation import cross_check_closed_forms, solve_and_cross_check_closed_forms
from allocsvc.kernels import program_rows
from allocsvc.kernels import request_rows as rows
from allocsvc.kernels import requests as request_kernel
from allocsvc.kernels.programs import equality_batch_layout
from allocsvc.solvers import daqp_, daqp_native
from allocsvc.solvers.daqp_ import DaqpBackend, _native_buffers
from allocsvc.solvers.quadratic_program import EqualityBatch
from allocsvc.solvers.solution import Certificate
from allocsvc.solvers.solve import solve_equality_batch
from allocsvc.tolerances import cross_check_tolerance

from .test_solve_and_cross_check import _packed, _requests

pytestmark = pytest.mark.skipif(not daqp_native.available(), reason="DAQP's C API not usable")

_SEED, _COUNT = 2, 4


def _one_call(requests: list[dict[str, Any]], certificate: float) -> tuple[Any, ...]:
    """The interpreted one call on `requests`: its verdicts and each request's measures
    (primal, stationarity, gap, needs_fit) as it left them in its workspace."""
    loads, arms, starts = _packed(requests)
    count = len(requests)
    layout, work = equality_batch_layout([6 * len(r["arms"]) for r in requests])
    settings, native = _native_buffers()
    arm_out = np.zeros((arms.shape[0], rows.ARM_OUT_FIELDS))
    summary = np.zeros((loads.shape[0], rows.OUT_FIELDS))
    verdicts = np.full((count, program_rows.VERDICTS), -1.0)
    ran = daqp_native.kernel("solve_and_cross_check", compiled=False)(
        loads, arms, starts, request_kernel.PARAMETERS, arm_out, summary,
        np.arange(count, dtype=np.int64), layout, work, settings, native, certificate,
        cross_check_tolerance("daqp"), verdicts,
    )  # fmt: skip
    assert ran
    measures = []
    for r in range(count):
        at = int(layout[program_rows.SECTION_MEASURES]) + program_rows.MEASURES * r
        m = work[at : at + program_rows.MEASURES]
        measures.append(
            (
                float(m[program_rows.MEASURE_PRIMAL]),
                float(m[program_rows.MEASURE_STATIONARITY]),
                float(m[program_rows.MEASURE_GAP]),
                float(m[program_rows.MEASURE_NEEDS_FIT]),
            )
        )
    return (loads, arms, starts, arm_out, summary), verdicts, measures


@pytest.fixture(scope="module")
def between() -> tuple[list[dict[str, Any]], float, list[tuple[float, float, float, float]]]:
    """The requests, a tolerance between request 0's stationarity and its primal residual, and
    every request's measures at DAQP's own tolerance."""
    requests = _requests(_SEED, _COUNT)
    _, _, measures = _one_call(requests, tolerances.certificate_tolerance("daqp"))
    primal, stationarity, gap, needs_fit = measures[0]
    assert needs_fit == 0.0 and gap == 0.0
    assert 0.0 < 2.0 * stationarity < primal, "the seed's request 0 must separate its measures"
    tolerance = math.sqrt(primal * stationarity)
    holding = [all(v <= tolerance for v in m[:3]) for m in measures]
    assert not holding[0] and any(holding[1:]), "one request fails at it, another holds"
    return requests, tolerance, measures


def _expected_decided(measures: list[tuple[float, ...]], tolerance: float) -> list[float]:
    return [1.0 if all(v <= tolerance for v in m[:3]) else 0.0 for m in measures]


def test_the_one_call_decides_only_answers_whose_measures_all_hold(between: Any) -> None:
    """Request 0's multipliers fit (no re-fit needed) but its primal residual exceeds the
    tolerance: not decided, left to the caller; each other request decided as its measures
    say."""
    requests, tolerance, measures = between
    _, verdicts, at_tolerance = _one_call(requests, tolerance)
    assert at_tolerance[0][3] == 0.0, "DAQP's multipliers fit at this tolerance"
    assert verdicts[:, program_rows.VERDICT_DECIDED].tolist() == _expected_decided(
        measures, tolerance
    )


class _DaqpThroughItsEqualitySolve(DaqpBackend):
    """DAQP with its own equality solve overridden (by itself), so the gathered cross-check
    takes the route through ``solve_equalities`` instead of the native batch call."""

    def solve_equalities(self, p: Any, q: Any, a: Any, b: Any, definite: Any = None) -> Any:
        return super().solve_equalities(p, q, a, b, definite=definite)


@pytest.mark.parametrize("backend", [DaqpBackend, _DaqpThroughItsEqualitySolve])
def test_the_gathered_cross_check_names_the_failed_measures_and_its_tolerance(
    between: Any, backend: type, monkeypatch: pytest.MonkeyPatch
) -> None:
    requests, tolerance, measures = between
    monkeypatch.setitem(tolerances.CERTIFICATE_TOLERANCE, "daqp", tolerance)
    monkeypatch.setitem(solvers.SOLVERS, "daqp", backend())
    loads, arms, starts = _packed(requests)
    arm_out, summary = request_kernel.solve_packed(loads, arms, starts, compiled=False)
    batch = EqualityBatch(loads, arms, arm_out, summary, starts, np.arange(_COUNT, dtype=np.int64))
    answers = solve_equality_batch(batch, "daqp")
    expected = [d == 1.0 for d in _expected_decided(measures, tolerance)]
    assert answers.found == expected
    primal, stationarity, gap, _ = measures[0]
    assert answers.statuses[0] == (
        "exitflag 1, but " + Certificate(primal, stationarity, gap, tolerance).describe()
    )
    assert f"tolerance {tolerance:.2g}" in answers.statuses[0]
    assert math.isnan(answers.differences[0])
    for r in range(1, _COUNT):
        assert answers.statuses[r] == "exitflag 1"
        assert (answers.differences[r] >= 0.0) == expected[r]


def test_the_one_call_route_judges_at_the_backends_tolerance(
    between: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Through `solve_and_cross_check_closed_forms` (DAQP's one call, interpreted): request 0 is
    left out of the decided checks — at the default tolerance (1e-6) it would stand — and its
    cross-check by the general route fails; the others are decided as the gathered route
    decides them."""
    requests, tolerance, _ = between
    monkeypatch.setitem(tolerances.CERTIFICATE_TOLERANCE, "daqp", tolerance)
    monkeypatch.setattr(
        daqp_,
        "_solve_and_cross_check",
        [daqp_native.kernel("solve_and_cross_check", compiled=False)],
    )
    monkeypatch.setitem(solvers.SOLVERS, "daqp", DaqpBackend())
    loads, arms, starts = _packed(requests)
    variables = [6 * len(r["arms"]) for r in requests]
    run = solve_and_cross_check_closed_forms(loads, arms, starts, list(range(_COUNT)), variables)
    assert run is not None
    arm_out, summary, checks = run
    general = cross_check_closed_forms(
        EqualityBatch(loads, arms, arm_out, summary, starts, np.arange(_COUNT, dtype=np.int64)),
        "daqp",
    )
    assert 0 not in checks
    assert general[0][1] == "cross_check_failed" and not general[0][0].agrees
    assert checks == {r: general[r] for r in range(_COUNT) if general[r][1] == "optimal"}
    assert len(checks) >= 1
