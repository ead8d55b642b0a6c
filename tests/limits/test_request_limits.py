"""A request's limits packed in the request's own pass and settled by one compiled call
(`allocsvc.allocation.limits.row_program.solve_request_limits`), and the library's
`allocate_with_limits` taking the same call first.

The spec rows the request decoder packs are the row builder's, arm by arm; the one call's
verdict, labels and answer are the same bits compiled and interpreted; a binding linear request
gets the same reply, to the bit, from the codec and from the library (`allocate_with_limits` on
`problem_of`), and that answer is cvxpy's optimum (the QP written out here from the request's
task-frame boxes) within the cross-check tolerance; the solver stages stop at the request's
deadline.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from allocsvc.allocation.limits import allocate_with_limits, row_program
from allocsvc.codec.limits import decode_limit_rows
from allocsvc.codec.solve import decode_request, encode_solve, problem_of, solve_items
from allocsvc.errors import SolverFailed
from allocsvc.kernels import limit_rows, request_rows
from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.kernels.requests import solve_packed
from allocsvc.solvers import SOLVERS, daqp_native
from allocsvc.tolerances import limits_cross_check_tolerance

from ..codec.test_solve_routes_behaviour import Slow
from ..random_problems import random_request
from .test_limit_row_kernels import _request_limits
from .test_limits_row_program import _binding

needs_daqp_entry = pytest.mark.skipif(
    not daqp_native.available(), reason="DAQP's C API layout is not known for this daqp"
)


def _kernel_run(request: dict) -> tuple:  # type: ignore[type-arg]
    """The decoded request, its rows and the request kernel's outputs."""
    entry, load_row, arm_rows = decode_request(0, request, False, 64)
    loads = np.array([load_row], dtype=float)
    arms = np.array(arm_rows, dtype=float).reshape(-1, request_rows.ARM_FIELDS)
    arm_out, summary = solve_packed(loads, arms, np.array([0, arms.shape[0]]))
    return entry, arms, arm_out, summary


@pytest.mark.parametrize("seed", range(3))
def test_the_request_pass_packs_the_rows_the_row_builder_packs(seed: int) -> None:
    rng = np.random.default_rng(seed)
    limits = _request_limits(rng)
    request = random_request(rng, len(limits), "diagonal", "task")
    for arm, arm_limits in zip(request["arms"], limits, strict=True):
        if arm_limits is not None:
            arm["limits"] = arm_limits
    entry, _, arm_out, summary = _kernel_run(request)
    spec = entry.limit_spec
    assert spec is not None and spec.error is None
    builder = decode_limit_rows(request["arms"], arm_out, summary[0])
    builder.build()
    assert spec.values == builder.spec
    assert spec.has_cones == builder.has_cones
    assert spec.block_names == tuple(builder.block_names)
    np.testing.assert_array_equal(spec.blocks, np.concatenate(builder.blocks))
    np.testing.assert_array_equal(spec.block_start, builder.block_start)
    assert len(spec.values) == limit_rows.SPEC_FIELDS * len(limits)


def test_a_bad_limit_is_refused_after_the_kernel_s_own_refusal() -> None:
    request = random_request(np.random.default_rng(3), 2, "weight", "task")
    request["arms"][1]["limits"] = {"force_min": [0.0, 0.0, 5.0], "force_max": [1.0, 1.0, 1.0]}
    [error] = solve_items([request], False, 16)
    assert isinstance(error, Exception) and error.path == "/arms/1/limits/force_max/2"
    request["arms"][0]["grapple"]["orientation"] = [0.0, 0.0, 0.0, 2.0]
    [error] = solve_items([request], False, 16)
    assert isinstance(error, Exception) and error.path == "/arms/0/grapple/orientation"


def _cases() -> list[dict]:  # type: ignore[type-arg]
    slack = random_request(np.random.default_rng(11), 3, "matrix", "grapple")
    for arm in slack["arms"]:
        arm["limits"] = {"force_max": [1e5, 1e5, 1e5]}
    pad = _binding(5, "grapple")
    pad["arms"][-1]["limits"] = {
        "friction": {
            "mu": 0.8,
            "model": "surface",
            "patch": {"half_length": 0.1, "half_width": 0.1},
        }
    }
    cone = _binding(2, "task")
    cone["arms"][-1]["limits"] = {"friction": {"mu": 0.5}, "force_norm_max": 1e4}
    return [slack, _binding(0, "task"), _binding(1, "grapple", squeeze=True), pad, cone]


@needs_daqp_entry
@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")
def test_compiled_and_interpreted_request_limits_give_the_same_bits() -> None:
    from allocsvc.kernels.requests import warm_up

    warm_up()
    row_program.install()
    compiled = row_program._kernel("solve_request_limits")
    interpreted = row_program._kernels.interpreted["solve_request_limits"]
    assert compiled is not interpreted
    verdicts = set()
    for request in _cases():
        entry, arms, arm_out, summary = _kernel_run(request)
        spec = np.array(entry.limit_spec.values).reshape(-1, limit_rows.SPEC_FIELDS)
        outs = []
        for function in (compiled, interpreted):
            settings, structs, _, _ = row_program._scratch(0)
            out = np.zeros(row_program.RESULTS + arms.shape[0] * 6)
            labels = np.zeros((64, 2), dtype=np.int64)
            verdict, count = function(
                arms, arm_out, summary[0], "internal_wrench" in request, spec,
                entry.limit_spec.blocks, entry.limit_spec.block_start, True,
                row_program._PARAMETERS, settings, structs, out, labels,
            )  # fmt: skip
            outs.append((verdict, count, out.tobytes(), labels[:count].tolist()))
        assert outs[0] == outs[1]
        verdicts.add(outs[0][0])
    assert verdicts == {row_program.STANDS, row_program.ROWS_SOLVED, row_program.NOT_SETTLED}


def _cvxpy_optimum(request: dict, problem) -> np.ndarray:  # type: ignore[no-untyped-def, type-arg]
    """min Σ φ_iᵀC_iφ_i − 2 φ_intᵀCφ s.t. Bφ = h and the request's task-frame boxes (the arms
    after the first: torque_max only), written out from the request itself."""
    import cvxpy as cp

    n = problem.n_arms
    phi = cp.Variable(6 * n)
    cost = sum(
        cp.quad_form(phi[6 * i : 6 * i + 6], cp.psd_wrap(problem.cost_blocks[i])) for i in range(n)
    )
    if problem.internal_wrench is not None:
        weighted = np.concatenate(
            [problem.cost_blocks[i] @ problem.internal_wrench[6 * i : 6 * i + 6] for i in range(n)]
        )
        cost = cost - 2 * weighted @ phi
    grasp = np.concatenate(list(problem.grasp_blocks), axis=1)
    constraints = [grasp @ phi == problem.required_wrench]
    for i, arm in enumerate(request["arms"]):
        box = arm["limits"]
        assert box.get("frame") == "task"
        for name, part, sign in (("force_max", 0, 1.0), ("force_min", 0, -1.0),
                                 ("torque_max", 3, 1.0)):  # fmt: skip
            if name in box:
                constraints.append(sign * phi[6 * i + part : 6 * i + part + 3]
                                   <= sign * np.array(box[name]))  # fmt: skip
    cp.Problem(cp.Minimize(cost), constraints).solve(solver=cp.CLARABEL)
    return np.asarray(phi.value)


@needs_daqp_entry
@pytest.mark.parametrize("seed", range(10))
def test_the_library_and_the_codec_give_the_same_answer_to_the_bit(seed: int) -> None:
    request = _binding(seed, "task", squeeze=seed % 2 == 1)
    for arm in request["arms"][1:]:
        arm["limits"]["frame"] = "task"
    [reply] = solve_items([request], False, 16)
    assert isinstance(reply, dict)
    problem, options = problem_of(request)
    allocation = allocate_with_limits(problem, options)
    assert encode_solve(request, [a["name"] for a in request["arms"]], allocation) == reply
    assert reply["method"] == "daqp" and reply["status"] == "optimal"
    oracle = _cvxpy_optimum(request, problem)
    wrenches = np.array([arm["force"] + arm["torque"] for arm in reply["arms"]]).reshape(-1)
    scale = max(float(np.abs(problem.required_wrench).max()), float(np.abs(wrenches).max()))
    assert np.abs(wrenches - oracle).max() <= limits_cross_check_tolerance("cvxpy") * scale


@needs_daqp_entry
@pytest.mark.parametrize("seed", range(3))
def test_the_library_and_the_codec_agree_to_the_bit_when_d_is_asked_for(seed: int) -> None:
    """One rule for the rows route: a binding request that asks for D takes the same route in
    the codec and in `allocate_with_limits`, so the two replies are the same bits."""
    request = _binding(seed, "task", squeeze=seed % 2 == 1)
    request["options"] = {**request.get("options", {}), "return_distribution": True}
    [reply] = solve_items([request], False, 16)
    assert isinstance(reply, dict) and reply["status"] == "optimal"
    assert len(reply["distribution"]) == 6 * len(request["arms"])
    problem, options = problem_of(request)
    allocation = allocate_with_limits(problem, options)
    assert encode_solve(request, [a["name"] for a in request["arms"]], allocation) == reply


def test_the_library_s_solver_stages_stop_at_the_checkpoint() -> None:
    request = _binding(0, "task")
    for arm in request["arms"]:  # h out of reach: every stage of the infeasible route runs
        arm["limits"] = {"frame": "task", "force_max": [1e4, 1e4, 1.0], "force_min": [-1e4] * 3}
    problem, options = problem_of(request)
    stages: list[str] = []

    def record(stage: str) -> None:
        stages.append(stage)

    allocate_with_limits(problem, options, checkpoint=record)
    assert stages == ["before the first solver of the limits", "before certifying infeasibility"]

    def stop(stage: str) -> None:
        if stage == "before certifying infeasibility":
            raise SolverFailed(f"deadline exceeded {stage}", "/options/deadline_ms")

    with pytest.raises(SolverFailed, match="before certifying infeasibility"):
        allocate_with_limits(problem, options, checkpoint=stop)


def test_a_long_limits_solve_past_the_deadline_is_cut(monkeypatch: pytest.MonkeyPatch) -> None:
    """16 arms of 256-facet pyramids that h overwhelms, their first limits solver taking longer
    than the whole budget (a stand-in that pauses 0.8 s against a 400 ms budget, so the cut
    does not hang on how fast this machine decodes): the budget runs out inside the limits path
    and the next stage refuses to start, named."""
    monkeypatch.setitem(SOLVERS, "slow", Slow(pause_s=0.8))
    request = random_request(np.random.default_rng(7), 16, "diagonal", "task")
    for arm in request["arms"]:
        arm["limits"] = {
            "frame": "task",
            "force_max": [1.0, 1.0, 1.0],
            "friction": {"mu": 0.3, "model": "pyramid", "facets": 256, "normal_min": 0.0},
        }
    [unlimited] = solve_items([request], False, 64, time.monotonic())
    assert isinstance(unlimited, dict) and unlimited["status"] == "infeasible"
    request["options"] = {"solver": "slow", "deadline_ms": 400}
    [error] = solve_items([request], False, 64, time.monotonic())
    assert isinstance(error, SolverFailed) and error.path == "/options/deadline_ms"
    inner = ("certifying infeasibility", "the fallback solvers")
    assert any(f"exceeded before {stage} (" in str(error) for stage in inner), str(error)
