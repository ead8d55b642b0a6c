"""The program kernels (scaling, certificate, the equality QP from the request kernel's rows).

Compiled and interpreted give the same bits; the certificate's measures equal a readable numpy
oracle written here; the equality QP built from the rows is the problem's `equality_qp`; and
the route that takes it (`solve_program`'s equality branch) still refuses a wrong answer: a
wrong closed form fails the cross-check, an uncertified solver answer is not found.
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
from allocsvc.kernels import program_rows, programs
from allocsvc.kernels import request_rows as rows
from allocsvc.kernels import requests as request_kernel
from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.solvers import SOLVERS, daqp_, daqp_native, equality_qp
from allocsvc.solvers.certificate import certify
from allocsvc.solvers.daqp_ import DaqpBackend
from allocsvc.solvers.quadratic_program import QuadraticProgram
from allocsvc.solvers.scaling import scale_program
from allocsvc.solvers.solution import Duals
from allocsvc.solvers.solve import solve_program

from ..random_problems import random_request

needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")


def random_program(rng: np.random.Generator, n: int, m_eq: int, m_in: int, bounded: bool) -> Any:
    """A convex program with entries spanning decades, and a point with multipliers."""
    root = rng.normal(size=(n, n)) * 10.0 ** rng.uniform(-3, 3)
    p = root @ root.T + np.eye(n)
    a = rng.normal(size=(m_eq, n)) * 10.0 ** rng.uniform(-2, 2, size=(m_eq, 1))
    g = rng.normal(size=(m_in, n))
    lower = np.where(rng.random(n) < 0.5, -np.inf, -rng.random(n)) if bounded else None
    upper = np.where(rng.random(n) < 0.5, np.inf, rng.random(n)) if bounded else None
    program = QuadraticProgram(
        P=p,
        q=rng.normal(size=n),
        A=a if m_eq else None,
        b=rng.normal(size=m_eq) if m_eq else None,
        G=g if m_in else None,
        h=rng.normal(size=m_in) if m_in else None,
        lb=lower,
        ub=upper,
    )
    duals = Duals(
        equality=rng.normal(size=m_eq) if m_eq else None,
        inequality=rng.normal(size=m_in) if m_in else None,
        bounds=rng.normal(size=n) if bounded else None,
    )
    return program, rng.normal(size=n), duals


PROGRAM_SHAPES = [(12, 6, 0, False), (12, 6, 8, True), (5, 0, 3, False), (7, 2, 0, True)]


def oracle_measures(program: QuadraticProgram, x: Any, duals: Duals) -> tuple[float, float, float]:
    """The KKT measures as `certificate` defines them, in numpy, with the given y."""
    px = program.P @ x
    gradient = px + program.q
    violation, gap = 0.0, 0.0
    if program.G is not None and program.h is not None:
        assert duals.inequality is not None
        z = np.maximum(duals.inequality, 0.0)
        slack = program.h - program.G @ x
        violation = max(violation, float(np.max(-np.minimum(slack, 0.0))))
        gradient = gradient + program.G.T @ z
        gap += float(z @ np.maximum(slack, 0.0))
    if program.lb is not None and program.ub is not None:
        assert duals.bounds is not None
        up, lo = np.isfinite(program.ub), np.isfinite(program.lb)
        z_up = np.where(up, np.maximum(duals.bounds, 0.0), 0.0)
        z_lo = np.where(lo, np.maximum(-duals.bounds, 0.0), 0.0)
        violation = max(violation, float(np.max((x - program.ub)[up], initial=0.0)))
        violation = max(violation, float(np.max((program.lb - x)[lo], initial=0.0)))
        gradient = gradient + z_up - z_lo
        gap += float(z_up[up] @ np.maximum(program.ub - x, 0.0)[up])
        gap += float(z_lo[lo] @ np.maximum(x - program.lb, 0.0)[lo])
    scale = max(1.0, float(np.abs(px).max()), float(np.abs(program.q).max()))
    if program.A is not None and program.b is not None:
        violation = max(violation, float(np.abs(program.A @ x - program.b).max()))
        y, *_ = np.linalg.lstsq(program.A.T, -gradient, rcond=None)
        gradient = gradient + program.A.T @ y
    objective = 0.5 * x @ px + program.q @ x
    return (
        violation / max(1.0, float(np.abs(x).max())),
        float(np.abs(gradient).max()) / scale,
        abs(gap) / max(1.0, abs(objective)),
    )


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("shape", PROGRAM_SHAPES)
def test_certificate_measures_equal_the_numpy_oracle(seed: int, shape: tuple[Any, ...]) -> None:
    program, x, duals = random_program(np.random.default_rng(seed), *shape)
    # y = None: the certificate fits y as the oracle does (least squares).
    certificate = certify(program, x, Duals(None, duals.inequality, duals.bounds), 1e-9)
    primal, stationarity, gap = oracle_measures(program, x, duals)
    assert certificate.primal_infeasibility == pytest.approx(primal, rel=1e-12, abs=1e-300)
    assert certificate.stationarity == pytest.approx(stationarity, rel=1e-9, abs=1e-15)
    assert certificate.gap == pytest.approx(gap, rel=1e-12, abs=1e-300)


def test_a_certificate_needs_finite_numbers() -> None:
    program, x, duals = random_program(np.random.default_rng(1), *PROGRAM_SHAPES[1])
    x[3] = np.nan
    assert not certify(program, x, duals, 1e-9).ok
    x[3] = np.inf
    assert not certify(program, x, duals, 1e-9).ok


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("shape", PROGRAM_SHAPES)
def test_scaling_rows_and_objective_by_powers_of_two(seed: int, shape: tuple[Any, ...]) -> None:
    """Each scaled row's largest entry is in [√½, √2); the answer maps back exactly."""
    program, _, _ = random_program(np.random.default_rng(seed), *shape)
    scaled, scaling = scale_program(program, 37.0)
    assert scaling.variable == 32.0
    for original, restated in ((program.A, scaled.A), (program.G, scaled.G)):
        if original is not None and restated is not None:
            largest = np.abs(restated).max(axis=1)
            assert np.all((largest >= np.sqrt(0.5)) & (largest < np.sqrt(2.0)))
            ratio = original / restated
            assert np.all(np.log2(ratio[np.isfinite(ratio) & (ratio != 0)]) % 1.0 == 0.0)
    assert np.sqrt(0.5) <= np.abs(scaled.P).max() < np.sqrt(2.0)


@needs_numba
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("shape", PROGRAM_SHAPES)
def test_compiled_and_interpreted_program_kernels_give_the_same_bits(
    seed: int, shape: tuple[Any, ...]
) -> None:
    request_kernel.warm_up()
    program, x, duals = random_program(np.random.default_rng(seed), *shape)
    n = x.shape[0]
    a, b = programs.rows_of(program.A, program.b, n)
    g, h = programs.rows_of(program.G, program.h, n)
    lower, upper = programs.bounds_of(program.lb, program.ub, n)
    inputs = (program.P, program.q, a, b, g, h, lower, upper)
    y = np.zeros(0) if duals.equality is None else duals.equality
    z = np.zeros(0) if duals.inequality is None else duals.inequality
    z_bounds = np.zeros(0) if duals.bounds is None else duals.bounds
    outputs = {}
    for compiled in (True, False):
        scaled = [np.empty_like(part) for part in inputs]
        programs.kernel("scale_program_arrays", compiled=compiled)(*inputs, 8.0, *scaled)
        gradient, measures = np.empty(n), np.empty(program_rows.MEASURES)
        programs.kernel("certificate_measures", compiled=compiled)(
            *inputs, x, y, z, z_bounds, np.zeros(n + 2), 1e-9, gradient, measures
        )
        definite = programs.kernel("positive_definite", compiled=compiled)(
            program.P, np.empty_like(program.P)
        )
        outputs[compiled] = [part.tobytes() for part in (*scaled, gradient, measures)], definite
    assert outputs[True] == outputs[False]


def solved_rows(request: dict[str, Any], compiled: bool) -> Any:
    """The request kernel's arrays of one request, as the codec holds them."""
    _, load_row, arm_rows = solve_codec.decode_request(0, request, True, 64)
    loads = np.array([load_row], dtype=float)
    arms = np.array(arm_rows, dtype=float).reshape(-1, rows.ARM_FIELDS)
    starts = np.array([0, arms.shape[0]], dtype=np.int64)
    arm_out, summary = request_kernel.solve_packed(loads, arms, starts, compiled=compiled)
    return solve_codec._Solved(loads, arms, arm_out, summary)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("internal", [False, True])
def test_the_equality_program_from_the_rows_is_the_problems(seed: int, internal: bool) -> None:
    """P = 2C, q = −2Cφ_int, A = B, b = h: the same program as `equality_qp` of the problem the
    codec builds (from the same arrays, through `core.grasp` and `core.cost`)."""
    rng = np.random.default_rng(seed)
    n_arms = 1 + seed % 4
    request = random_request(rng, n_arms, ("diagonal", "matrix", "weight")[seed % 3], "grapple")
    if internal:
        request["internal_wrench"] = rng.normal(size=6 * n_arms).tolist()
    reference = equality_qp(solve_codec.problem_of(request)[0])
    compiled_programs = []
    for compiled in [False, True] if HAVE_NUMBA else [False]:
        solved = solved_rows(request, compiled)
        program = solve_codec.equality_program(solved, 0, 0, n_arms).program()
        assert program.A is not None and program.b is not None and reference.A is not None
        np.testing.assert_array_equal(program.P, reference.P)
        np.testing.assert_array_equal(program.A, reference.A)
        np.testing.assert_array_equal(program.b, reference.b)
        np.testing.assert_allclose(program.q, reference.q, rtol=1e-13, atol=1e-13)
        compiled_programs.append(program.q.tobytes())
    assert len(set(compiled_programs)) == 1  # compiled and interpreted: the same bits


def test_a_wrong_closed_form_fails_the_cross_check_of_the_service(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A closed form that is off (the kernel's φ perturbed) is ``cross_check_failed``."""
    request = random_request(np.random.default_rng(3), 3, "matrix", "load")

    def off_by_a_little(*arguments: Any, **keywords: Any) -> Any:
        arm_out, summary = request_kernel.solve_packed(*arguments, **keywords)
        arm_out[:, rows.ARM_OUT_WRENCH + 1] += 1e-6 * (1.0 + np.abs(arm_out[:, 1]).max())
        return arm_out, summary

    real_solve_requests = daqp_native.solve_requests

    def off_in_the_one_call(*arguments: Any) -> None:
        real_solve_requests(*arguments)
        arm_out = arguments[4]
        arm_out[:, rows.ARM_OUT_WRENCH + 1] += 1e-6 * (1.0 + np.abs(arm_out[:, 1]).max())

    context = OperationContext(single=True, cross_check_single=True)
    named = {**request, "options": {"cross_check_solver": "daqp"}}  # the two steps apart
    for sent in (request, named):
        right = json.loads(handle_payload("solve", json.dumps(sent).encode(), context).body)
        assert right["status"] == "optimal" and right["cross_check"]["agrees"]
    # The request kernel's φ moved, in the one compiled call (its interpreted twin, the same
    # source, reading the moved kernel) and in the kernel run alone before the cross-check.
    monkeypatch.setattr(daqp_native, "solve_requests", off_in_the_one_call)
    one_call = daqp_native.kernel("solve_and_cross_check", compiled=False)
    monkeypatch.setattr(daqp_, "_solve_and_cross_check", [one_call])
    monkeypatch.setattr(solve_codec, "solve_packed", off_by_a_little)
    for sent in (request, named):
        wrong = json.loads(handle_payload("solve", json.dumps(sent).encode(), context).body)
        assert wrong["status"] == "cross_check_failed"
        assert wrong["cross_check"]["agrees"] is False
        assert wrong["cross_check"]["max_abs_diff"] > wrong["cross_check"]["tolerance"]


class _OffDaqp(DaqpBackend):
    """DAQP whose equality answers are moved off the optimum along the constraints' null space
    (still feasible: only the certificate's stationarity can tell)."""

    def solve_equalities(self, p: Any, q: Any, a: Any, b: Any, **keywords: Any) -> Any:
        x, y, status = super().solve_equalities(p, q, a, b, **keywords)
        assert x is not None
        null = np.linalg.svd(a)[2][-1]
        return x + 1e-4 * null, y, status


def test_an_answer_off_the_optimum_is_not_certified(monkeypatch: pytest.MonkeyPatch) -> None:
    problem, _ = solve_codec.problem_of(
        random_request(np.random.default_rng(4), 2, "diagonal", "task")
    )
    program = equality_qp(problem)
    assert solve_program(program, "daqp").found
    monkeypatch.setitem(SOLVERS, "daqp", _OffDaqp())
    solution = solve_program(program, "daqp")
    assert not solution.found and solution.x is None
    assert "not certified" in solution.status
    assert solution.certificate is not None and solution.certificate.stationarity > 1e-9


def test_the_equality_route_serves_the_interpreted_kernels_too(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Without the compiled program kernels (numba missing or still loading), the same answer."""
    problem, _ = solve_codec.problem_of(
        random_request(np.random.default_rng(6), 3, "matrix", "grapple")
    )
    program = equality_qp(problem)
    first = solve_program(program, "daqp")
    monkeypatch.setattr(programs, "kernel", functools.partial(programs.kernel, compiled=False))
    monkeypatch.setattr("allocsvc.solvers.solve.kernel", programs.kernel)
    monkeypatch.setattr("allocsvc.solvers.certificate.kernel", programs.kernel)
    second = solve_program(program, "daqp")
    assert first.found and second.found and first.x is not None and second.x is not None
    assert first.x.tobytes() == second.x.tobytes()


@needs_numba
def test_a_large_program_waits_for_the_compiled_kernels() -> None:
    """From `COMPILE_MIN_VARIABLES` on, interpreted loops would cost n² Python steps per call."""
    large = programs.kernel("certificate_measures", variables=programs.COMPILE_MIN_VARIABLES)
    assert large is not programs.kernel("certificate_measures", compiled=False)
    assert hasattr(large, "signatures")  # a numba dispatcher


@pytest.mark.parametrize("seed", range(4))
def test_the_fused_build_and_scale_is_building_then_scaling(seed: int) -> None:
    """`scaled_equality_program_of_rows` writes the same bits as `equality_program_of_rows`
    followed by `scale_program_arrays`, compiled and interpreted alike; and `solve_program` on
    the rows gives the same bits as on the program built from them."""
    rng = np.random.default_rng(40 + seed)
    n_arms = 1 + seed
    request = random_request(rng, n_arms, ("diagonal", "matrix")[seed % 2], "load")
    if seed % 2:
        request["internal_wrench"] = rng.normal(size=6 * n_arms).tolist()
    n = 6 * n_arms
    s = program_rows.power_of_two(float(rng.uniform(0.1, 1e3)))
    outputs = []
    for compiled in [False, True] if HAVE_NUMBA else [False]:
        equality = solve_codec.equality_program(solved_rows(request, compiled), 0, 0, n_arms)
        built = equality.program()
        p, q, a = np.empty((n, n)), np.empty(n), np.empty((6, n))
        fused = [np.empty((n, n)), np.empty(n), np.empty((6, n)), np.empty(6)]
        programs.kernel("scaled_equality_program_of_rows", compiled=compiled)(
            equality.arms, equality.arm_out, 0, n_arms, equality.has_internal,
            equality.required_wrench, s, p, q, a, *fused,
        )  # fmt: skip
        none, empty = np.zeros((0, n)), np.zeros(0)
        apart = [np.empty((n, n)), np.empty(n), np.empty((6, n)), np.empty(6)]
        programs.kernel("scale_program_arrays", compiled=compiled)(
            built.P, built.q, built.A, built.b, none, empty, empty, empty, s, *apart,
            none, empty, empty, empty,
        )  # fmt: skip
        for one, other in zip(fused, apart, strict=True):
            assert one.tobytes() == other.tobytes()
        outputs.append(b"".join(part.tobytes() for part in fused))
        unit = float(np.abs(equality.required_wrench).max())
        from_rows = solve_program(equality, "daqp", variable_scale=unit)
        from_program = solve_program(built, "daqp", variable_scale=unit)
        assert from_rows.found and from_rows.x is not None and from_program.x is not None
        assert from_rows.x.tobytes() == from_program.x.tobytes()
    assert len(set(outputs)) == 1


def test_the_cross_check_on_rows_refuses_an_answer_off_the_optimum(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The service's cross-check (the rows' route) with a DAQP whose answers are feasible but
    off the optimum: not certified, so the reply is ``cross_check_failed``, never optimal."""
    request = random_request(np.random.default_rng(8), 2, "matrix", "grapple")
    context = OperationContext(single=True, cross_check_single=True)
    monkeypatch.setitem(SOLVERS, "daqp", _OffDaqp())
    reply = json.loads(handle_payload("solve", json.dumps(request).encode(), context).body)
    assert reply["status"] == "cross_check_failed"
    assert reply["cross_check"]["solver"] == "daqp" and reply["cross_check"]["agrees"] is False
