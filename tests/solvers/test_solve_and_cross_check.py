"""The request kernel's run and the cross-check in one compiled call
(`allocation.solve_and_cross_check_closed_forms`, DAQP's `solve_and_cross_check`): the same
bits as the request kernel alone followed by the gathered cross-check (`cross_check_closed_forms`)
on its outputs; a refused request leaves the cross-check to the caller; a subclass that changes
DAQP's equality solve is never bypassed; and the one rule of the certificate and of the
cross-check's tolerance.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from allocsvc.allocation import cross_check_closed_forms, solve_and_cross_check_closed_forms
from allocsvc.codec import solve as solve_codec
from allocsvc.kernels import program_rows
from allocsvc.kernels import request_rows as rows
from allocsvc.kernels import requests as request_kernel
from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.solvers import daqp_native
from allocsvc.solvers.daqp_ import DaqpBackend
from allocsvc.solvers.quadratic_program import EqualityBatch
from allocsvc.solvers.solution import Certificate

from ..random_problems import random_request

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="the one-call route is compiled only")


def _packed(requests: list[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    load_rows, arm_rows, starts = [], [], [0]
    for request in requests:
        _, load_row, arm_row = solve_codec.decode_request(0, request, True, 64)
        load_rows.append(load_row)
        arm_rows += arm_row
        starts.append(starts[-1] + len(request["arms"]))
    loads = np.array(load_rows, dtype=float)
    arms = np.array(arm_rows, dtype=float).reshape(-1, rows.ARM_FIELDS)
    return loads, arms, np.array(starts, dtype=np.int64)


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


@pytest.fixture(scope="module", autouse=True)
def _compiled() -> None:
    request_kernel.warm_up()
    assert daqp_native.installed() and daqp_native.available()


def _apart(
    loads: np.ndarray, arms: np.ndarray, starts: np.ndarray, positions: list[int]
) -> tuple[np.ndarray, np.ndarray, list[Any]]:
    """The two steps apart: the compiled request kernel, then the gathered cross-check."""
    arm_out, summary = request_kernel.solve_packed(loads, arms, starts, compiled=True)
    batch = EqualityBatch(
        loads, arms, arm_out, summary, starts, np.array(positions, dtype=np.int64)
    )
    return arm_out, summary, cross_check_closed_forms(batch)


@pytest.mark.parametrize("seed", [3, 17, 29])
def test_one_call_gives_the_bits_of_the_two_steps_apart(seed: int) -> None:
    requests = _requests(seed, 7)
    loads, arms, starts = _packed(requests)
    positions = [0, 2, 3, 6]
    variables = [6 * len(requests[k]["arms"]) for k in positions]
    run = solve_and_cross_check_closed_forms(loads, arms, starts, positions, variables)
    assert run is not None
    arm_out, summary, checks = run
    expected_out, expected_summary, expected_checks = _apart(loads, arms, starts, positions)
    assert arm_out.tobytes() == expected_out.tobytes()
    assert summary.tobytes() == expected_summary.tobytes()
    assert sorted(checks) == positions  # every answer certified as it stands
    for position, expected in zip(positions, expected_checks, strict=True):
        assert checks[position] == expected
        assert expected[0].agrees and expected[1] == "optimal"


@pytest.mark.parametrize("seed", [5, 11])
def test_a_lone_request_gives_the_bits_of_the_two_steps_apart(seed: int) -> None:
    (request,) = _requests(seed, 1)
    loads, arms, starts = _packed([request])
    for _ in range(2):  # the second run reuses this thread's buffers
        run = solve_and_cross_check_closed_forms(
            loads, arms, starts, [0], [6 * len(request["arms"])]
        )
        assert run is not None
        expected_out, expected_summary, expected_checks = _apart(loads, arms, starts, [0])
        assert run[0].tobytes() == expected_out.tobytes()
        assert run[1].tobytes() == expected_summary.tobytes()
        assert run[2] == {0: expected_checks[0]}


def test_a_refused_request_leaves_every_cross_check_to_the_caller() -> None:
    requests = _requests(7, 3)
    # refused by the request kernel, not by the schema
    requests[1]["load"].setdefault("pose", {})["orientation"] = [0.0, 0.0, 0.0, 2.0]
    loads, arms, starts = _packed(requests)
    run = solve_and_cross_check_closed_forms(
        loads, arms, starts, [0, 1, 2], [6 * len(r["arms"]) for r in requests]
    )
    assert run is not None
    arm_out, summary, checks = run
    assert checks == {}
    assert summary[1, rows.OUT_STATUS] == rows.LOAD_QUATERNION_NOT_UNIT
    expected_out, expected_summary = request_kernel.solve_packed(loads, arms, starts, compiled=True)
    for k in (0, 2):  # the solved requests are answered as by the request kernel alone
        assert summary[k].tobytes() == expected_summary[k].tobytes()
        first, last = starts[k], starts[k + 1]
        assert arm_out[first:last].tobytes() == expected_out[first:last].tobytes()


def test_a_subclass_that_changes_the_equality_solve_is_not_bypassed() -> None:
    class Changed(DaqpBackend):
        def solve_equalities(self, *arguments: Any) -> Any:
            return super().solve_equalities(*arguments)

    loads, arms, starts = _packed(_requests(2, 1))
    buffers = np.zeros(1, dtype=np.int64), np.zeros(1), np.zeros(1, dtype=np.int64)
    verdicts = np.zeros((1, program_rows.VERDICTS))
    assert (
        Changed().solve_and_cross_check(
            loads, arms, starts, buffers[2], buffers[0], buffers[1], 1e-9, 1e-7, verdicts
        )
        is None
    )
    assert (
        DaqpBackend().solve_and_cross_check(
            loads, arms, starts, *_lone_layout(6 * (starts[1] - starts[0])), 1e-9, 1e-7, verdicts
        )
        is not None
    )


def _lone_layout(size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from allocsvc.kernels.programs import equality_batch_layout

    layout, work = equality_batch_layout([int(size)])
    return np.zeros(1, dtype=np.int64), layout, work


def test_the_certificate_rule_is_one_rule() -> None:
    tolerance = 1e-9
    assert Certificate.holds(tolerance, 0.0, 0.0, tolerance)
    assert not Certificate.holds(tolerance * 1.0000001, 0.0, 0.0, tolerance)
    assert not Certificate.holds(0.0, math.nan, 0.0, tolerance)
    assert Certificate(0.0, 0.0, tolerance, tolerance).ok
    assert not Certificate(0.0, 0.0, 2 * tolerance, tolerance).ok


def test_the_cross_check_bound_is_one_rule() -> None:
    assert program_rows.cross_check_bound(1e-7, 2.0, 5e-8) == (1e-7, True)
    assert program_rows.cross_check_bound(1.01e-7, 2.0, 5e-8) == (1e-7, False)
    tolerance, agrees = program_rows.cross_check_bound(math.nan, 1.0, 1e-7)
    assert tolerance == 1e-7 and not agrees


def test_the_one_call_compiled_and_interpreted_give_the_same_bits() -> None:
    from allocsvc.kernels.programs import equality_batch_layout
    from allocsvc.solvers.daqp_ import _native_buffers

    requests = _requests(13, 3)
    loads, arms, starts = _packed(requests)
    positions = np.array([0, 1, 2], dtype=np.int64)
    outputs = []
    for compiled in (True, False):
        entry = daqp_native.kernel("solve_and_cross_check", compiled=compiled)
        layout, work = equality_batch_layout([6 * len(r["arms"]) for r in requests])
        settings, native = _native_buffers()
        arm_out = np.zeros((arms.shape[0], rows.ARM_OUT_FIELDS))
        summary = np.zeros((loads.shape[0], rows.OUT_FIELDS))
        verdicts = np.zeros((3, program_rows.VERDICTS))
        ran = entry(
            loads, arms, starts, request_kernel.PARAMETERS, arm_out, summary, positions, layout,
            work, settings, native, 1e-9, 1e-7, verdicts,
        )  # fmt: skip
        assert ran
        outputs.append((arm_out.tobytes(), summary.tobytes(), verdicts.tobytes()))
    assert outputs[0] == outputs[1]
    assert (verdicts[:, program_rows.VERDICT_DECIDED] == 1.0).all()


@pytest.mark.parametrize("seed", [5, 23])
def test_the_prepared_lone_call_gives_the_bits_of_the_two_steps_apart(seed: int) -> None:
    from allocsvc.allocation import solve_and_cross_check_lone

    # 1–4 arms in turns, twice each: prepared calls of several sizes share this thread.
    for _ in range(2):
        for request in _requests(seed, 4):
            loads, arms, starts = _packed([request])
            run = solve_and_cross_check_lone(loads, arms)
            assert run is not None
            expected_out, expected_summary, expected_checks = _apart(loads, arms, starts, [0])
            assert run[0].tobytes() == expected_out.tobytes()
            assert run[1].tobytes() == expected_summary.tobytes()
            assert run[2] == expected_checks[0]


def test_the_prepared_lone_call_leaves_a_refused_request_to_the_caller() -> None:
    from allocsvc.allocation import solve_and_cross_check_lone

    (request,) = _requests(7, 1)
    request["load"].setdefault("pose", {})["orientation"] = [0.0, 0.0, 0.0, 2.0]
    loads, arms, _ = _packed([request])
    run = solve_and_cross_check_lone(loads, arms)
    assert run is not None
    assert run[1][0, rows.OUT_STATUS] == rows.LOAD_QUATERNION_NOT_UNIT
    assert run[2] is None


def test_the_prepared_lone_call_refuses_rows_that_do_not_fit_it() -> None:
    from allocsvc.solvers.solve import prepare_lone_cross_check

    requests = _requests(3, 2)  # 1 and 2 arms
    loads, arms, _ = _packed(requests)
    prepared = prepare_lone_cross_check("daqp", 1)
    assert prepared is not None
    with pytest.raises(ValueError, match="do not fit"):
        prepared(loads[:1], arms)  # 3 arm rows for a call prepared for 1
    with pytest.raises(ValueError, match="do not fit"):
        prepared(loads, arms[:1])  # two load rows
    assert prepared(loads[:1], arms[:1]) is not None


def test_the_prepared_lone_call_on_another_thread_gives_the_same_bits() -> None:
    """Prepared on this thread (its compiled call bound to this thread's DAQP scratch), called
    on another: that call goes through the backend's route, with that thread's scratch, and
    gives the same arm outputs, summary and verdicts."""
    import threading

    from allocsvc.solvers.solve import prepare_lone_cross_check

    loads, arms, _ = _packed(_requests(4, 1))
    prepared = prepare_lone_cross_check("daqp", arms.shape[0])
    assert prepared is not None
    here = prepared(loads, arms)
    assert here is not None and here.verdicts is not None
    found: list[Any] = []
    thread = threading.Thread(target=lambda: found.append(prepared(loads, arms)))
    thread.start()
    thread.join()
    there = found[0]
    assert there is not None and there.verdicts == here.verdicts
    assert there.arm_out.tobytes() == here.arm_out.tobytes()
    assert there.summary.tobytes() == here.summary.tobytes()


def test_the_prepared_lone_call_follows_the_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    from allocsvc.allocation import solve_and_cross_check_lone
    from allocsvc.solvers import SOLVERS

    class Changed(DaqpBackend):
        def solve_equalities(self, *arguments: Any) -> Any:
            return super().solve_equalities(*arguments)

    loads, arms, _ = _packed(_requests(2, 1))
    assert solve_and_cross_check_lone(loads, arms) is not None  # prepared for the DAQP backend
    monkeypatch.setitem(SOLVERS, "daqp", Changed())
    assert solve_and_cross_check_lone(loads, arms) is None  # the new backend's answers count
    monkeypatch.undo()
    assert solve_and_cross_check_lone(loads, arms) is not None


def test_a_lone_request_replies_as_in_a_gathered_group() -> None:
    """The codec's lone route (the prepared call) and its gathered route (positions) give the
    same reply bytes."""
    import orjson

    for request in _requests(31, 4):
        lone = solve_codec.solve_items([request], True, 64)
        gathered = solve_codec.solve_items([request, request], True, 64)
        assert isinstance(lone[0], dict) and "cross_check" in lone[0]
        assert orjson.dumps(lone[0]) == orjson.dumps(gathered[0]) == orjson.dumps(gathered[1])
